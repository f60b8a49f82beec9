"""dzctl.compare: the CLI's comparison from Python."""

from __future__ import annotations

import json
import math

import pytest

import dzctl

MSD = "scenarios/mass-spring-damper.toml"


def _nan_to_none(v):
    """The JSON file writes a NaN (a metric without data) as null."""
    if isinstance(v, float) and math.isnan(v):
        return None
    if isinstance(v, dict):
        return {k: _nan_to_none(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_nan_to_none(x) for x in v]
    return v


def test_compare_writes_what_the_cli_writes(root, tmp_path):
    out = tmp_path / "cmp"
    c = dzctl.compare(root / MSD, out, controllers="paper,pid")
    assert [r["name"] for r in c["controllers"]] == ["paper", "pid"]
    for f in ["comparison.json", "comparison.md", "comparison.csv", "overlay.png", "overlay.svg",
              "paper/timeseries.csv", "pid/timeseries.csv", "manifest.json"]:
        assert (out / f).is_file(), f
    assert json.loads((out / "comparison.json").read_text()) == _nan_to_none(c)
    # the paper's claims apply, the PID's do not
    paper, pid = c["controllers"]
    assert paper["claims_apply"] and not pid["claims_apply"]
    assert all(cl["status"] == "not_applicable" for cl in pid["claims"])
    assert pid["window"]["iae"] > 0


def test_compare_errors(root, tmp_path):
    with pytest.raises(ValueError, match="unknown controller `lqr`"):
        dzctl.compare(root / MSD, tmp_path / "a", controllers="paper,lqr")
    # a scenario without a [controllers.pid] table
    with pytest.raises(dzctl.ScenarioError, match="controllers"):
        dzctl.compare(root / "scenarios/paper-case1.toml", tmp_path / "b", controllers="pid")
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
