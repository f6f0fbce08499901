"""`validate` is as strict as `run`: it builds what a run builds up to the first step.

Given the shipped scenarios and a corpus of broken ones (each of which passed `validate`
before and then failed, or flew nonsense, in `run`), when they are validated, then every
broken one is refused with its field path and exit status 2, and every accepted one flies
without failing on its input.
"""

import math
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
import tomli_w

from morphnav.airframes import load_airframe
from morphnav.dynamics import TrimError, trim
from morphnav.simulation.closed_loop import ClosedLoop
from morphnav.simulation.preflight import check_scenario_file, preflight, stall_speed
from morphnav.simulation.scenario import ScenarioError, load_scenario, scenario_from_dict

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "scenarios").glob("*.toml"))
URBAN = ROOT / "scenarios" / "paper-d-urban.toml"
MERIDIAN = ROOT / "src" / "morphnav" / "airframes" / "meridian.toml"
KT = 1852 / 3600


def _urban():
    return tomllib.loads(URBAN.read_text())


def _set(data, path, value):
    node = data
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return data


def _broken_airframe(tmp_path, name, edit):
    data = tomllib.loads(MERIDIAN.read_text())
    edit(data)
    p = tmp_path / f"{name}.toml"
    p.write_text(tomli_w.dumps(data))
    return p.name


def _no_safety(d):
    d["obstacles"][1].pop("sigma_lat")
    d["obstacles"][1]["safety_lat"] = math.inf


def _mutual_inf(d):
    d["aircraft"][0]["mutual_avoidance"] = True
    d["aircraft"][0]["avoidance_safety"] = math.inf


# (name, edit of the urban scenario, expected field path and words)
BROKEN = [
    ("unknown airframe", lambda d, t: _set(d, ["aircraft", 0, "airframe"], "concorde"),
     "aircraft[0].airframe: unknown airframe 'concorde'"),
    ("zero-mass airframe file",
     lambda d, t: _set(d, ["aircraft", 0, "airframe"], _broken_airframe(
         t, "zero-mass", lambda a: a["mass"].__setitem__("mass", "0 kg"))),
     "aircraft[0].airframe: zero-mass.toml: mass.mass: Input should be greater than 0"),
    ("airframe without lift",
     lambda d, t: _set(d, ["aircraft", 0, "airframe"], _broken_airframe(
         t, "no-lift", lambda a: (a["aero"].__setitem__("CL0", -1.0),
                                  a["aero"].__setitem__("CL_alpha", 0.0)))),
     "aircraft[0].airframe: meridian: its stall speed inf kt is not below its cruise"),
    ("airframe name with ../", lambda d, t: _set(d, ["aircraft", 0, "airframe"],
                                                 "../airframes/meridian"),
     "aircraft[0].airframe: must be an airframe name"),
    ("20 kt", lambda d, t: _set(d, ["aircraft", 0, "initial", "airspeed"], "20 kt"),
     "aircraft[0].initial.airspeed: 20 kt is below the meridian's stall speed 54 kt"),
    ("400 kt", lambda d, t: _set(d, ["aircraft", 0, "initial", "airspeed"], "400 kt"),
     "aircraft[0].initial.airspeed: 400 kt is above the run's envelope"),
    ("1e30 kt", lambda d, t: _set(d, ["aircraft", 0, "initial", "airspeed"], "1e30 kt"),
     "aircraft[0].initial.airspeed: must be at most 1000 m/s"),
    ("200 kt, beyond the thrust",
     lambda d, t: _set(d, ["aircraft", 0, "initial", "airspeed"], "200 kt"),
     "aircraft[0].initial: the meridian cannot be trimmed at 200 kt"),
    ("30 deg climb", lambda d, t: _set(d, ["aircraft", 0, "initial", "flight_path"], "30 deg"),
     "aircraft[0].initial: the meridian cannot be trimmed at 100 kt and a 30 deg flight path"),
    ("start below ground",
     lambda d, t: _set(d, ["aircraft", 0, "initial", "position"], ["0 ft", "0 ft", "-5 ft"]),
     "aircraft[0].initial.position[2]: the aircraft must start above the ground"),
    ("v_od 5 kt", lambda d, t: _set(d, ["aircraft", 0, "planner", "v_od"], "5 kt"),
     "aircraft[0].planner.v_od: 5 kt is below the meridian's stall speed in a 45 deg bank"),
    ("v_od 200 kt", lambda d, t: _set(d, ["aircraft", 0, "planner", "v_od"], "200 kt"),
     "aircraft[0].planner.v_od: the meridian cannot fly level at 200 kt"),
    ("bank_max beyond stall at v_od",
     lambda d, t: _set(d, ["aircraft", 0, "controller", "bank_max"], "75 deg"),
     "aircraft[0].controller.bank_max: 75 deg stalls the meridian at v_od 100 kt"),
    ("safety_lat = inf", lambda d, t: _no_safety(d), "obstacles[1].safety_lat"),
    ("mutual-avoidance safety inf", lambda d, t: _mutual_inf(d),
     "aircraft[0].avoidance_safety"),
    ("start 1e30 ft away",
     lambda d, t: _set(d, ["aircraft", 0, "initial", "position"], ["1e30 ft", "0 ft", "300 ft"]),
     "aircraft[0].initial.position: [0] must be between -1e+06 m and 1e+06 m"),
    ("duration not a multiple of the NMPC step",
     lambda d, t: _set(d, ["timing", "duration"], "0.25 s"),
     "duration: must be a multiple of nmpc_step (0.1 s), got 0.25 s"),
    ("plant_step 1e-300 s", lambda d, t: _set(d, ["timing", "plant_step"], "1e-300 s"),
     "timing.plant_step: must be between 0.0001 s and 0.05 s"),
    ("JSBSim aircraft JSBSim does not have",
     lambda d, t: _set(d, ["aircraft", 0, "plant"],
                       {"engine": "jsbsim", "aircraft": "no-such-aircraft"}),
     "aircraft[0].plant"),
    ("plant scale of a parameter the airframe does not have",
     lambda d, t: _set(d, ["aircraft", 0, "plant_airframe_scale"], {"aero.CL_nothing": 1.1}),
     "aircraft[0].plant_airframe_scale.aero.CL_nothing"),
]


def _write(tmp_path, data, name="s.toml"):
    p = tmp_path / name
    p.write_text(tomli_w.dumps(data))
    return p


def _validate(path):
    return subprocess.run([sys.executable, "-m", "morphnav", "validate", str(path)],
                          capture_output=True, text=True, timeout=120)


@pytest.mark.parametrize("name, edit, expected", BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_scenarios_are_refused_with_their_field_path(tmp_path, name, edit, expected):
    data = _urban()
    edit(data, tmp_path)
    p = _write(tmp_path, data)
    with pytest.raises(ScenarioError) as err:
        check_scenario_file(p)
    assert any(expected in line for line in err.value.problems), err.value.problems
    assert all(line.startswith("s.toml: ") for line in err.value.problems)


def test_validate_command_exits_2_and_names_the_field(tmp_path):
    data = _set(_urban(), ["aircraft", 0, "initial", "airspeed"], "20 kt")
    res = _validate(_write(tmp_path, data))
    assert res.returncode == 2
    assert "aircraft[0].initial.airspeed: 20 kt is below the meridian's stall speed" in res.stderr
    assert "Traceback" not in res.stderr + res.stdout


def test_every_problem_is_reported_not_only_the_first(tmp_path):
    data = _urban()
    _set(data, ["aircraft", 0, "initial", "airspeed"], "20 kt")
    _set(data, ["aircraft", 0, "planner", "v_od"], "5 kt")
    with pytest.raises(ScenarioError) as err:
        check_scenario_file(_write(tmp_path, data))
    assert len(err.value.problems) == 2


def test_run_refuses_with_the_same_problems_as_validate(tmp_path):
    # given a scenario that the schema accepts but the airframe cannot fly
    data = _set(_urban(), ["aircraft", 0, "initial", "flight_path"], "30 deg")
    sc = scenario_from_dict(data, "s.toml")
    with pytest.raises(ScenarioError) as by_validate:
        preflight(sc, "s.toml")
    # then building the run raises the same problems (before: a TrimError from the loop)
    with pytest.raises(ScenarioError) as by_run:
        ClosedLoop(sc)
    assert [p.removeprefix("s.toml: ") for p in by_validate.value.problems] == \
        by_run.value.problems


def test_the_stall_speed_is_the_model_s_own():
    # given the Meridian: just above its stall speed it trims below the stall blend angle,
    # just below it no trim within the angle-of-attack envelope exists
    af = load_airframe("meridian")
    vs = stall_speed(af)
    assert 45 * KT < vs < 60 * KT  # docs/meridian-airframe.md: "stall ~52 kt"
    assert trim(af, 1.05 * vs).alpha < af.aero.alpha0
    with pytest.raises(TrimError):
        trim(af, 0.97 * vs)


def test_airframe_paths_are_taken_from_the_scenario_folder(tmp_path, monkeypatch):
    # given an airframe file beside the scenario, named by a relative path
    sub = tmp_path / "case"
    sub.mkdir()
    (sub / "my-plane.toml").write_text(MERIDIAN.read_text())
    data = _set(_urban(), ["aircraft", 0, "airframe"], "my-plane.toml")
    p = _write(sub, data)
    # when validated from another working directory
    monkeypatch.chdir(tmp_path)
    prepared = check_scenario_file(p)
    # then the file beside the scenario is the one loaded
    assert prepared.scenario.aircraft[0].airframe == str((sub / "my-plane.toml").resolve())
    assert prepared.aircraft[0].airframe.name == "meridian"


def _short(path: Path, seconds: float = 1.0) -> dict:
    """The scenario cut to its first seconds, its relative file paths made absolute (the
    copy is written elsewhere)."""
    data = tomllib.loads(path.read_text())
    data["timing"]["duration"] = f"{seconds} s"
    for o in data.get("obstacles", []):
        if "from" in o:
            o["from"] = str((path.parent / o["from"]).resolve())
    return data


ACCEPTED = [(p.stem, lambda p=p: _short(p)) for p in SHIPPED] + [
    ("urban at 70 kt, v_od 80 kt", lambda: _set(_set(_short(URBAN), ["aircraft", 0, "initial",
                                                "airspeed"], "70 kt"),
                                           ["aircraft", 0, "planner", "v_od"], "80 kt")),
    ("urban at 130 kt level", lambda: _set(_set(_short(URBAN), ["aircraft", 0, "initial",
                                           "airspeed"], "130 kt"),
                                      ["aircraft", 0, "initial", "flight_path"], "0 deg")),
]


@pytest.mark.parametrize("name, make", ACCEPTED, ids=[a[0] for a in ACCEPTED])
def test_what_validate_accepts_run_flies_without_failing_on_input(tmp_path, name, make):
    # given a scenario validate accepts (exit 0)
    p = _write(tmp_path, make(), "ok.toml")
    res = _validate(p)
    assert res.returncode == 0, res.stderr
    # when it is flown for its first second with the real NMPC
    sc = load_scenario(p)
    record = ClosedLoop(sc, prepared=preflight(sc)).run()
    # then it ends as flown, not on its input (error, non-finite state, envelope at t = 0)
    assert record.status not in ("error", "non_finite"), record.event
    assert not (record.status == "envelope" and record.event.time == 0.0), record.event
    assert record.columns["t"][-1] == pytest.approx(1.0)


def test_the_run_starts_from_the_prepared_trim_at_the_scenario_position():
    sc = load_scenario(URBAN)
    prepared = preflight(sc)
    start = prepared.aircraft[0]
    assert start.trim.max_residual < 1e-7
    assert start.trim.gamma == pytest.approx(math.radians(6))
    assert start.state[9:12] == pytest.approx([0.0, 0.0, -326.7 * 0.3048])  # NED: down = -H
    loop = ClosedLoop(sc, prepared=prepared)
    assert loop.craft[0].plant.x == pytest.approx(start.state)


def test_a_start_jsbsim_cannot_trim_is_refused_by_validate_as_by_run(tmp_path):
    # given the C172 urban scenario with the Meridian as the NMPC's model, started at 70 kt
    # in a 10 deg climb: the Meridian trims there, JSBSim's c172p does not
    data = tomllib.loads((ROOT / "scenarios" / "jsbsim-c172-urban.toml").read_text())
    a = data["aircraft"][0]
    a["airframe"], a["planner"]["v_od"] = "meridian", "100 kt"
    a["initial"]["airspeed"], a["initial"]["flight_path"] = "70 kt", "10 deg"
    p = _write(tmp_path, data)
    # when validated: refused, the one problem naming the field and JSBSim's trim
    with pytest.raises(ScenarioError) as err:
        check_scenario_file(p)
    assert len(err.value.problems) == 1, err.value.problems
    line = err.value.problems[0]
    assert line.startswith("s.toml: aircraft[0].initial: JSBSim cannot trim the c172p at "
                           "70 kt and a 10 deg flight path")
    # and the run refuses it with the same words, before flying (exit 2, bad input)
    res = subprocess.run([sys.executable, "-m", "morphnav", "run", str(p), "--out",
                          str(tmp_path / "out")], capture_output=True, text=True, timeout=300)
    assert res.returncode == 2, res.stdout + res.stderr
    assert "JSBSim cannot trim the c172p" in res.stderr and "Traceback" not in res.stderr
    assert not (tmp_path / "out").exists()
    # the same aircraft at its identification point trims and passes
    a["initial"]["airspeed"], a["initial"]["flight_path"] = "100 kt", "0 deg"
    check_scenario_file(_write(tmp_path, data))
