"""dzctl.run against the CLI: same columns, same values bit for bit, same files."""

from __future__ import annotations

import csv
import json
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import dzctl

CASE2 = "scenarios/paper-case2.toml"


def read_csv(path: Path) -> dict:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, body = rows[0], rows[1:]
    return {n: np.array([float(r[j]) for r in body]) for j, n in enumerate(names)}, names


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(
        np.ascontiguousarray(a, dtype=np.float64).view(np.uint64),
        np.ascontiguousarray(b, dtype=np.float64).view(np.uint64),
    )


@pytest.fixture(scope="module")
def case2_cli(cli, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli-case2")
    cli("run", CASE2, "--out", str(out))
    return out


@pytest.fixture(scope="module")
def case2(root):
    return dzctl.run(root / CASE2)


def test_timeseries_equals_the_cli_csv_bit_for_bit(case2, case2_cli):
    cols, names = read_csv(case2_cli / "timeseries.csv")
    assert case2.columns == names
    assert list(case2.timeseries) == names
    assert len(case2) == len(cols["t"]) == 12001
    for n in names:
        a = case2.timeseries[n]
        assert a.dtype == np.float64 and a.ndim == 1
        assert same_bits(a, cols[n]), n


def test_written_files_equal_the_cli_files(case2, case2_cli, tmp_path):
    files = case2.write(tmp_path)
    assert sorted(Path(f).name for f in files) == sorted(
        ["timeseries.csv", "observer.png", "observer.svg", "controller.png", "controller.svg",
         "claims.md", "claims.json"]
    )
    for name in ["timeseries.csv", "claims.md", "claims.json", "controller.svg", "observer.svg"]:
        assert (tmp_path / name).read_bytes() == (case2_cli / name).read_bytes(), name
    for name in ["controller.png", "observer.png"]:
        assert (tmp_path / name).stat().st_size > 10_000


def test_figures_are_the_cli_figures(case2, case2_cli, tmp_path):
    files = case2.figures(tmp_path / "figs")
    assert len(files) == 4
    assert (tmp_path / "figs" / "controller.svg").read_bytes() == (
        case2_cli / "controller.svg"
    ).read_bytes()


def test_claims_and_metrics(case2, case2_cli):
    report = json.loads((case2_cli / "claims.json").read_text())
    assert [c["id"] for c in case2.claims] == [c["id"] for c in report["claims"]]
    for mine, theirs in zip(case2.claims, report["claims"]):
        assert set(mine) >= {"id", "holds", "value", "bound", "text"}
        assert mine["holds"] == theirs["holds"]
        assert mine["status"] == theirs["status"]
        assert mine["value"] == theirs["value"] or (
            np.isnan(mine["value"]) and theirs["value"] is None
        )
        assert mine["text"] == theirs["statement"]
    assert case2.health == report["health"]
    assert case2.metrics["rows"] == 12001
    assert case2.metrics["t_close"] == 2.0
    assert case2.summary["rows"] == 12001 and case2.summary["steps"] > 0


def test_the_timeseries_cannot_be_changed_behind_the_run(case2):
    with pytest.raises(ValueError):
        case2.timeseries["x1"][0] = 1.0


def test_dict_scenarios_equal_file_scenarios(root, case2):
    d = dzctl.load_scenario(root / CASE2)
    assert d["observer"]["eps"] == 0.003 and d["simulation"]["rtol"] == 1e-8
    from_dict = dzctl.run(d)
    for n in case2.columns:
        assert same_bits(from_dict.timeseries[n], case2.timeseries[n]), n
    assert from_dict.claims == case2.claims


def test_raw_toml_dict_and_text_equal_the_file(root, case2):
    tomllib = pytest.importorskip("tomllib")
    text = (root / CASE2).read_text()
    raw = tomllib.loads(text)
    for scenario in (raw, text):
        r = dzctl.run(scenario)
        assert same_bits(r.timeseries["u"], case2.timeseries["u"])
        assert same_bits(r.timeseries["x1"], case2.timeseries["x1"])


def test_a_changed_gain_changes_the_run(root, case2):
    d = dzctl.load_scenario(root / CASE2)
    d["controller"]["k_c2"] = 0.8
    r = dzctl.run(d)
    assert not same_bits(r.timeseries["u"], case2.timeseries["u"])
    assert r.scenario["controller"]["k_c2"] == 0.8


def test_sample_time_runs_the_sampled_controller(root, cli, tmp_path):
    r = dzctl.run(root / CASE2, sample_time=0.01)
    assert r.summary["sample_time"] == 0.01
    cli("run", CASE2, "--sample-time", "0.01", "--out", str(tmp_path))
    cols, _ = read_csv(tmp_path / "timeseries.csv")
    assert same_bits(r.timeseries["u"], cols["u"])
    u = r.timeseries["u"]
    assert np.all(np.isfinite(u)) and u.min() >= 0.0 and u.max() <= 0.2


def test_a_baseline_runs_through_the_same_pipeline(root, cli, tmp_path):
    msd = "scenarios/mass-spring-damper.toml"
    r = dzctl.run(root / msd, controller="pid")
    assert r.columns[:7] == ["t", "x1", "x2", "y", "r", "u_nc", "u"]
    assert "x1_hat" not in r.columns
    assert all(c["status"] == "not_applicable" for c in r.claims)
    cli("run", msd, "--controller", "pid", "--out", str(tmp_path / "cli"))
    cols, names = read_csv(tmp_path / "cli" / "timeseries.csv")
    assert r.columns == names
    for n in names:
        assert same_bits(r.timeseries[n], cols[n]), n
    files = {Path(f).name for f in r.write(tmp_path / "py")}
    assert {"timeseries.csv", "overlay.png", "result.json", "claims.json"} <= files
    for name in ["timeseries.csv", "result.json", "claims.json", "overlay.svg"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    with pytest.raises(dzctl.ScenarioError, match="unknown controller `pd`"):
        dzctl.run(root / msd, controller="pd")


def test_to_pandas(case2):
    pd = pytest.importorskip("pandas")
    df = case2.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == case2.columns
    assert same_bits(df["x1"].to_numpy(), case2.timeseries["x1"])


def test_check_returns_the_conditions(root, cli):
    conds = dzctl.check(root / CASE2)
    out = cli("check", CASE2).stdout
    assert len(conds) == out.count(": value ")
    for c in conds:
        assert c["verdict"] in ("holds", "fails", "unknown")
        assert c["statement"] in out


def test_the_gil_is_released_during_runs(root):
    """Two threads run two scenarios: with the GIL held through a run, the second thread could
    not even start its call until the first returned, and the calls would not overlap."""
    text = (root / CASE2).read_text().replace("horizon = 12.0", "horizon = 60.0")
    spans = {}

    def work(name):
        t0 = time.perf_counter()
        dzctl.run(text)
        spans[name] = (t0, time.perf_counter())

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    (a0, a1), (b0, b1) = spans[0], spans[1]
    overlap = min(a1, b1) - max(a0, b0)
    shorter = min(a1 - a0, b1 - b0)
    assert overlap > 0.5 * shorter, (spans, overlap)


def test_reproduce_writes_what_the_cli_writes(cli, tmp_path):
    mine, theirs = tmp_path / "py", tmp_path / "cli"
    runs = dzctl.reproduce(mine)
    cli("reproduce", "--out", str(theirs))
    assert [r.name for r in runs] == ["paper-case1", "paper-case2", "paper-case1-reachable"]
    for f in ["index.md", "claims.json", "paper-case2/timeseries.csv", "paper-case1/claims.md"]:
        assert (mine / f).read_bytes() == (theirs / f).read_bytes(), f


def test_a_claim_without_data_is_not_evaluated():
    """A settling time longer than the run: the settled claims are not evaluated, and the
    health names the empty window (as claims.json does)."""
    sc = dzctl.load_scenario("scenarios/paper-case2.toml")
    sc["claims"]["settle_time"] = 100.0
    r = dzctl.run(sc)
    by_id = {c["id"]: c for c in r.claims}
    assert by_id["tracking_e1_converges"]["status"] == "not_evaluated"
    assert by_id["tracking_e1_converges"]["holds"] is False
    assert r.health["empty_windows"]
