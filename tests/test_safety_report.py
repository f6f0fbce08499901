"""A small real campaign (3 CPA encounters, 8 s, each flown by the morphing planner, the
APF baseline and with avoidance off): the planners block of summary.json and summary.html
aggregates each run's own metrics, and ``morphnav safety-report`` writes docs/safety.md
whose counts are summary.json's, with figures beside it and re-run commands that fly the
campaign's runs."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from morphnav.campaign import cli_run, load_campaign
from morphnav.campaign.dispersions import dispersed_data
from morphnav.campaign.metrics import TRACKING_KEYS, run_metrics, software_label
from morphnav.campaign.report import PLANNER_MEASURES
from morphnav.campaign.safety_report import HMD_DRAW, outcome_points
from morphnav.campaign.store import RunStore
from morphnav.cli import app
from morphnav.results.metrics import compute_metrics
from morphnav.simulation.closed_loop import ClosedLoop
from morphnav.simulation.scenario import load_scenario

AIRCRAFT = """
[[base.aircraft]]
name = "{name}"
initial = {{ position = ["0 ft", "0 ft", "1500 ft"], airspeed = "100 kt" }}
planner = {{ v_od = "100 kt", phi_max = "45 deg", gamma_max = "8 deg" }}
mutual_avoidance = true
avoidance_radius = "5 m"
avoidance_safety = 60.0
[[base.aircraft.trajectories]]
point = ["0 ft", "0 ft", "1500 ft"]
heading = "0 deg"
xi_app_max = "45 deg"
k_xi = "0.01 / ft"
gamma_app_max = "8 deg"
k_gamma = "0.005 / ft"
"""

CAMPAIGN = """
name = "ci-safety"
description = "three short CPA encounters, two planners and avoidance off"
runs = 3
seed = 5
compare_unmitigated = true
planners = ["morphing", "apf"]
worst = 2

[cpa]
min_start_range = "1000 ft"

[cpa.ownship]
height = "1500 ft"
heading = { dist = "uniform", low = "0 deg", high = "360 deg" }
speed = "95 kt"

[[cpa.intruders]]
time_to_cpa = "6 s"
hmd = { dist = "uniform", low = "-300 ft", high = "300 ft" }
vmd = "0 ft"
approach_angle = { dist = "choice", values = ["90 deg", "180 deg", "-135 deg"] }
speed = "100 kt"
role = "intruder"

[base]
name = "encounter"
seed = 1
aircraft_collisions = true
[base.timing]
duration = "8 s"
""" + AIRCRAFT.format(name="ownship") + AIRCRAFT.format(name="intruder")

VARIANT = {"morphing": "mitigated", "apf": "apf"}


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    d = tmp_path_factory.mktemp("safety")
    path = d / "ci-safety.toml"
    path.write_text(CAMPAIGN)
    out = d / "out"
    summary = cli_run(path, out, workers=1, progress=False)
    rows = RunStore(out).read().to_pylist()
    return path, out, summary, rows


def _arm(rows, variant):
    return sorted((r for r in rows if r["variant"] == variant), key=lambda r: r["run"])


def test_every_run_row_has_the_deviation_and_effort_metrics(flown):
    _, _, _, rows = flown
    assert len(rows) == 9
    for r in rows:
        for k in TRACKING_KEYS:
            assert math.isfinite(r[k]) and r[k] >= 0, (r["run"], r["variant"], k)
        assert r["rms_track_distance_m"] <= r["max_track_distance_m"]
        assert r["off_track_s"] <= r["simulated_s"] + 1e-9
        assert r["software"] == software_label()  # the worker runs this checkout
    # avoidance off flies the nominal tracks: far less deviation and effort than avoiding
    for run in range(3):
        by = {r["variant"]: r for r in rows if r["run"] == run}
        assert by["unmitigated"]["max_track_distance_m"] < by["mitigated"]["max_track_distance_m"]
        assert by["unmitigated"]["surface_travel_rad"] < by["mitigated"]["surface_travel_rad"]


def test_planners_block_aggregates_the_rows(flown):
    _, out, summary, rows = flown
    block = summary["planners"]
    assert set(block) == {"morphing", "apf"}
    for p, b in block.items():
        arm = _arm(rows, VARIANT[p])
        assert b["runs_compared"] == len(arm) == 3
        for ev in ("collision", "nmac"):
            assert b["events"][ev]["count"] == sum(bool(r[ev]) for r in arm)
            assert b["events"][ev]["lower_95"] <= b["events"][ev]["rate"] \
                <= b["events"][ev]["upper_95"]
        for key in PLANNER_MEASURES:
            x = np.array([r[key] for r in arm], dtype=float)
            x = x[np.isfinite(x)]
            d = b[key]
            assert d["n"] == x.size
            if x.size:
                assert d["min"] == pytest.approx(x.min())
                assert d["max"] == pytest.approx(x.max())
                assert d["p50"] == pytest.approx(np.median(x))
        un = [r["nmac"] for r in _arm(rows, "unmitigated")]
        assert b["risk_ratio"]["nmac"]["events_off"] == sum(un)
        assert b["risk_ratio"]["nmac"]["events_on"] == b["events"]["nmac"]["count"]
    # the same block as written to summary.json, and shown in summary.html
    assert json.loads((out / "summary.json").read_text())["planners"] == block
    html = (out / "summary.html").read_text()
    assert "Planners side by side" in html
    assert "Worst runs: separation (apf planner)" in html
    section = html[html.index("Planners side by side"):html.index("Distributions")]
    for key in PLANNER_MEASURES:
        if key != "min_clearance_m":  # no obstacle: hidden
            assert key in section
    for p, b in block.items():
        cells = re.search(rf"<tr><td>{p}</td><td>3</td>(.*?)</tr>", section).group(1)
        assert f"{b['events']['nmac']['count']} (" in cells
        med = b["max_track_distance_m"]["p50"]
        assert f"{med:.4g}" in section


def test_a_rows_metrics_are_those_of_the_run_flown_again(flown):
    # the worst APF run's file flies the run again: the same row, and metrics.json's
    # per-aircraft values give the row's (the largest over the aircraft)
    _, out, summary, rows = flown
    w = summary["planners"]["apf"]["worst"]["separation"][0]
    sc = load_scenario(out / w["scenario_file"])
    assert all(a.planner.method == "apf" for a in sc.aircraft)
    record = ClosedLoop(sc).run()
    again = run_metrics(record)
    row = next(r for r in rows if r["run"] == w["run"] and r["variant"] == "apf")
    for k in (*TRACKING_KEYS, "min_separation_m", "nmac"):
        assert again[k] == row[k], k
    per_ac = compute_metrics(record)["aircraft"]
    for k in TRACKING_KEYS:
        assert max(a[k] for a in per_ac) == pytest.approx(row[k], rel=1e-12)


def test_the_drawn_cpa_geometry_is_recorded_with_each_run(flown):
    path, out, summary, rows = flown
    camp = load_campaign(path)
    from morphnav.campaign.report import summarize

    _, _, cols = summarize(out)
    for variant in ("mitigated", "apf", "unmitigated"):
        x, sep, nmac = outcome_points(cols[variant], HMD_DRAW)
        drawn = [dispersed_data(camp, i)[1]["draws"][HMD_DRAW] for i in range(3)]
        np.testing.assert_allclose(x, drawn)
        assert list(nmac) == [r["nmac"] for r in _arm(rows, variant)]
        np.testing.assert_allclose(sep, [r["min_separation_m"] for r in _arm(rows, variant)])
    assert all(abs(v) <= 300 * 0.3048 for v in x)


def test_safety_report_counts_are_summary_json(flown, tmp_path):
    _, out, _, _ = flown
    page = tmp_path / "docs" / "safety.md"
    res = CliRunner().invoke(app, ["safety-report", str(out), "--out", str(page)])
    assert res.exit_code == 0, res.output
    md = page.read_text()
    summary = json.loads((out / "summary.json").read_text())
    # what was flown
    assert "## ci-safety" in md
    assert f"seed {summary['seed']}, {summary['runs']} runs asked, " \
           f"{summary['finished']} finished" in md
    assert re.search(r"morphnav \d+\.\d+\S*, commit ", md)
    # and the software that flew the runs, as each row records it
    assert summary["software"] and all(v.startswith("morphnav ") for v in summary["software"])
    assert f"flown with: {', '.join(summary['software'])}" in md
    assert re.search(r"Generated on \d{4}-\d\d-\d\d", md)
    # counts, rates and intervals per arm
    arms = {**summary["planners"], "unmitigated": summary["unmitigated"]}
    rows = RunStore(out).read().to_pylist()
    for name, b in arms.items():
        line = next(ln for ln in md.splitlines() if ln.startswith(f"| {name} | "))
        # mid-air collisions counted from the rows' own flags, each one also an NMAC
        mine = _arm(rows, VARIANT.get(name, name))
        assert b["events"]["midair"]["count"] == sum(r["midair"] for r in mine)
        assert all(r["nmac"] for r in mine if r["midair"])
        for ev in ("midair", "nmac", "any"):
            r = b["events"][ev]
            assert f"{r['count']}, {r['rate']:.3g} ({r['lower_95']:.3g} – " \
                   f"{r['upper_95']:.3g})" in line, (name, ev, line)
    for p in ("morphing", "apf"):
        rr = summary["planners"][p]["risk_ratio"]["nmac"]
        assert f"| {p} | nmac | {rr['events_on']} | {rr['events_off']} | " \
               f"{rr['ratio']:.3g} | {rr['lower_95']:.3g} – {rr['upper_95']:.3g} |" in md
    # figures beside the page, linked relatively
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert {Path(x).name for x in links} == {
        "safety-ci-safety-separation-cdf.png", "safety-ci-safety-outcome-hmd.png",
        "safety-ci-safety-outcome-approach.png"}
    for x in links:
        assert not Path(x).is_absolute()
        assert (page.parent / x).read_bytes()[:4] == b"\x89PNG"
    # the worst encounters of each avoiding arm, with a command whose file exists
    cmds = re.findall(r"`morphnav run ([^`]+)`", md)
    assert any(c.endswith("-apf.toml") for c in cmds)
    assert any(c.endswith(f"run-{summary['worst']['separation'][0]['run']:05d}.toml")
               for c in cmds)
    for c in cmds:
        assert Path(c).is_file()


def test_the_page_says_how_each_aircraft_avoids_and_tells_two_flights_apart(flown, tmp_path):
    import shutil

    from morphnav.campaign.safety_report import safety_markdown

    # given the campaign's directory and a copy of it (the same campaign name twice)
    _, out, _, _ = flown
    again = tmp_path / "again"
    shutil.copytree(out, again)
    # when one page is written from both
    md = safety_markdown([out, again], tmp_path / "safety.md")
    # then the first section has the campaign's name, the second its directory too
    heads = [ln for ln in md.splitlines() if ln.startswith("## ")]
    assert heads == ["## ci-safety", f"## ci-safety ({again})"]
    # and each says how run 0's aircraft avoid: the equipped ownship with the vertical
    # resolution, the intruder (role "intruder") flying its track
    line = ("- aircraft (run 0): ownship (avoids, coordinated, vertical resolution on); "
            "intruder (does not avoid the others)")
    assert md.count(line) == 2


def test_safety_report_refuses_a_directory_that_is_no_campaign(tmp_path):
    res = CliRunner().invoke(app, ["safety-report", str(tmp_path), "--out",
                                   str(tmp_path / "s.md")])
    assert res.exit_code == 2
    assert "not a campaign directory" in res.output
    assert not (tmp_path / "s.md").exists()


def test_a_campaign_of_several_encounter_types_gets_a_row_per_type(tmp_path):
    # given a summary of two encounter types (as summarize writes them), lengths in m
    from morphnav.campaign.safety_report import _encounter_table
    from morphnav.results.display import unit_system

    summary = {"per_encounter": {
        "A": {"runs": 7, "collisions": 1, "nmac": 0, "not_completed": 1,
              "min_clearance_m": -0.5, "min_separation_m": None},
        "column": {"runs": 3, "collisions": 0, "nmac": 0, "not_completed": 0,
                   "min_clearance_m": 9.031, "min_separation_m": None}}}
    applies = {"min_clearance_m": True, "min_separation_m": False}
    # then each type's counts and clearance are the summary's, in the page's unit
    lines = _encounter_table(summary, applies, unit_system("imperial"))
    assert lines[0] == ("| encounter | runs | collision | NMAC | not completed | "
                        "min clearance (ft) |")
    assert lines[2] == f"| A | 7 | 1 | 0 | 1 | {-0.5 / 0.3048:.4g} |"
    assert lines[3] == f"| column | 3 | 0 | 0 | 0 | {9.031 / 0.3048:.4g} |"
