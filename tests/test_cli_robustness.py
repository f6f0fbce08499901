"""`morphnav robustness` on the command line (it passed the preflight's result, not the
scenario, and failed with "'Prepared' object has no attribute 'name'")."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from morphnav.cli import app

ROOT = Path(__file__).resolve().parents[1]


def test_robustness_flies_a_scenario_file_and_writes_both_files(tmp_path):
    # given the crosswind-front scenario cut to 8 s
    text = (ROOT / "scenarios" / "crosswind-front.toml").read_text()
    text = text.replace('duration = "35 s"', 'duration = "8 s"', 1)
    assert 'duration = "8 s"' in text
    f = tmp_path / "front.toml"
    f.write_text(text)
    # when the command runs with a 2 s steady window
    res = CliRunner().invoke(app, ["robustness", str(f), "--out", str(tmp_path / "r"),
                                   "--steady-window", "2 s"])
    # then it exits 0 and writes the comparison of that scenario, robust and plain
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "r" / "robustness.json").read_text())
    assert (tmp_path / "r" / "robustness.md").is_file()
    assert "crosswind" in json.dumps(data)
