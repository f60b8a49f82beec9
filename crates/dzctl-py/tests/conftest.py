"""Shared fixtures: the repository root, the CLI binary, and a small sweep."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[3]


def _cli() -> Path:
    env = os.environ.get("DZCTL_BIN")
    candidates = [Path(env)] if env else []
    target = os.environ.get("CARGO_TARGET_DIR")
    if target:
        candidates.append(Path(target) / "release" / "dzctl")
    candidates.append(ROOT / "target" / "release" / "dzctl")
    for c in candidates:
        if c.is_file():
            return c
    pytest.fail(
        "the dzctl CLI is needed to compare against: build it with "
        "`cargo build --release -p dzctl` or set DZCTL_BIN (looked in "
        + ", ".join(str(c) for c in candidates)
        + ")"
    )


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Runs the dzctl CLI from the repository root; returns the CompletedProcess."""
    exe = _cli()

    def call(*args: str, check: bool = True) -> subprocess.CompletedProcess:
        p = subprocess.run(
            [str(exe), *args], cwd=ROOT, capture_output=True, text=True, timeout=600
        )
        if check and p.returncode != 0:
            raise AssertionError(f"dzctl {' '.join(args)} failed: {p.stderr}")
        return p

    return call


@pytest.fixture
def in_root(monkeypatch):
    """Runs the test from the repository root (scenario paths as in the README)."""
    monkeypatch.chdir(ROOT)
    return ROOT


def quick_sweep(runs: int = 6) -> dict:
    """Paper case 2 shortened to 3 min with coarse rows; a_cbi drawn so that some runs fail
    validation (|a_cbi| >= 1), which the table, the summary and the merge must carry."""
    return {
        "name": "quick",
        "base": str(ROOT / "scenarios" / "paper-case2.toml"),
        "runs": runs,
        "seed": 11,
        "output_dt": 0.05,
        "set": {"simulation": {"horizon": 3.0}, "claims": {"settle_time": 0.5}},
        "vary": [
            {"field": "plant.a_cbi", "dist": "uniform", "low": 0.5, "high": 1.5},
            {"field": "plant.tau_v", "dist": "uniform", "low": 0.08, "high": 0.12},
        ],
    }


QUICK_TOML = """name = "quick"
base = "{base}"
runs = {runs}
seed = 11
output_dt = 0.05

[set]
simulation.horizon = 3.0
claims.settle_time = 0.5

[[vary]]
field = "plant.a_cbi"
dist = "uniform"
low = 0.5
high = 1.5

[[vary]]
field = "plant.tau_v"
dist = "uniform"
low = 0.08
high = 0.12
"""


def quick_sweep_file(dir: Path, runs: int = 6) -> Path:
    p = dir / "quick.toml"
    p.write_text(QUICK_TOML.format(base=ROOT / "scenarios" / "paper-case2.toml", runs=runs))
    return p
