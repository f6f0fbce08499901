"""``--quiet`` and ``--json`` on run and validate: a JSON summary alone on stdout (SI),
no progress or notes; problems as JSON too; ``--units`` refused when unknown."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def morphnav(*args, cwd=None):
    env = {**os.environ}
    env.pop("MORPHNAV_QUIET", None)
    return subprocess.run([sys.executable, "-m", "morphnav", *args], capture_output=True,
                          text=True, timeout=600, cwd=cwd, env=env)


def test_validate_json_for_a_good_and_a_bad_scenario(tmp_path):
    res = morphnav("validate", str(ROOT / "scenarios" / "paper-c-combined.toml"), "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["valid"] is True and d["aircraft"] == 3 and d["duration_s"] == 26.0
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "scenarios" / "paper-c-combined.toml").read_text()
                   .replace('duration = "26 s"', 'duration = "26 kg"'))
    res = morphnav("validate", str(bad), "--json")
    assert res.returncode == 2
    d = json.loads(res.stdout)
    assert d["valid"] is False
    assert any("timing.duration" in p for p in d["problems"])


def test_validate_quiet_prints_nothing_when_valid():
    res = morphnav("validate", str(ROOT / "scenarios" / "paper-c-combined.toml"), "--quiet")
    assert res.returncode == 0 and res.stdout == "" and res.stderr == ""


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("short")
    sc = tmp / "short.toml"
    sc.write_text((ROOT / "scenarios" / "paper-c-combined.toml").read_text()
                  .replace('duration = "26 s"', 'duration = "1 s"'))
    res = morphnav("run", str(sc), "--out", str(tmp / "out"), "--json", "--units",
                   "imperial")
    return tmp, res


def test_run_json_is_one_object_on_stdout_and_nothing_else(short_run):
    tmp, res = short_run
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)  # the whole of stdout is one JSON object
    assert d["status"] == "completed" and d["simulated_s"] == pytest.approx(1.0)
    assert Path(d["files"]["report"]).is_file()
    metrics = json.loads(Path(d["files"]["metrics"]).read_text())
    assert d["metrics"]["min_clearance_m"] == metrics["min_clearance_m"]  # SI, as measured
    assert "simulated" not in res.stderr and "compiling" not in res.stderr


def test_unknown_units_are_refused_before_flying():
    res = morphnav("run", str(ROOT / "scenarios" / "paper-c-combined.toml"), "--units",
                   "metric")
    assert res.returncode == 2
    assert "--units: must be one of si, imperial, got 'metric'" in res.stderr
    assert "Traceback" not in res.stderr


def test_every_command_defaults_to_out_slash_name(tmp_path):
    # given no --out, when filters and demo write, then they write under out/NAME
    cfg = ROOT / "src" / "morphnav" / "control" / "examples" / "weighting.toml"
    res = morphnav("filters", str(cfg), cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert list((tmp_path / "out" / "weighting").glob("*.png"))
    res = morphnav("demo", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (tmp_path / "out" / "demo" / "airframes-report.json").is_file()
    # and the help of every writing command says so
    for cmd in ("run", "campaign", "field", "filters", "demo"):
        text = morphnav(cmd, "--help").stdout
        assert "default out/" in " ".join(text.split()), cmd


def test_validate_takes_a_campaign_file_and_is_as_strict_as_campaign(tmp_path):
    # given the shipped single-obstacle campaign: valid, as a campaign
    good = ROOT / "campaigns" / "single-obstacle.toml"
    res = morphnav("validate", str(good), "--json")
    assert res.returncode == 0, res.stderr
    d = json.loads(res.stdout)
    assert d["valid"] is True and d["kind"] == "campaign" and d["encounters"] == 4
    # given the same campaign with a dispersion of the planners' speed down to 20 kt
    text = good.read_text() + ('\n[[dispersions]]\npath = "aircraft[*].planner.v_od"\n'
                               'op = "set"\ndist = "uniform"\nlow = "20 kt"\nhigh = "100 kt"\n')
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('"../scenarios/', f'"{ROOT / "scenarios"}/'))
    # when validated: refused (exit 2), the problems naming the field
    res = morphnav("validate", str(bad), "--json")
    assert res.returncode == 2
    d = json.loads(res.stdout)
    assert d["valid"] is False and d["kind"] == "campaign"
    assert any("planner.v_od" in p for p in d["problems"]), d["problems"]
    # and `campaign` refuses the same file with the same problems, before flying
    res = morphnav("campaign", str(bad), "--out", str(tmp_path / "out"), "--runs", "2")
    assert res.returncode == 2
    for p in d["problems"]:
        assert p in " ".join(res.stderr.split()), p
    assert not (tmp_path / "out").exists()
