"""dzctl.sweep against `dzctl sweep`: the same table and summary, byte for byte; shards merge
exactly as sweep-merge merges them; results survive pickling (what Dask does with them)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import dzctl
from conftest import quick_sweep, quick_sweep_file

FILES = ["runs.csv", "sweep.json", "summary.json", "summary.md"]


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    return quick_sweep_file(tmp_path_factory.mktemp("sweep"))


@pytest.fixture(scope="module")
def cli_out(cli, sweep_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("cli-sweep")
    cli("sweep", str(sweep_file), "--out", str(out), "--no-plots", "-j", "2")
    return out


def test_sweep_writes_the_cli_files(sweep_file, cli_out, tmp_path):
    res = dzctl.sweep(str(sweep_file))
    res.write(tmp_path, plots=False)
    for f in FILES:
        assert (tmp_path / f).read_bytes() == (cli_out / f).read_bytes(), f
    assert res.runs_csv() == (cli_out / "runs.csv").read_text()


def test_dict_sweep_gives_the_same_table(sweep_file):
    a = dzctl.sweep(str(sweep_file))
    b = dzctl.sweep(quick_sweep())
    assert a.runs_csv() == b.runs_csv()
    assert a.fingerprint == b.fingerprint


def test_table_columns(sweep_file):
    res = dzctl.sweep(str(sweep_file))
    runs = res.runs
    assert list(runs["index"]) == list(range(6))
    ok = runs["ok"]
    assert ok.dtype == np.bool_ and 0 < ok.sum() < 6, "the quick sweep has failed runs"
    assert np.all(np.isnan(runs["iae_e1"][~ok])) and np.all(np.isfinite(runs["iae_e1"][ok]))
    assert all(e.startswith("invalid draw") for e, o in zip(runs["error"], ok) if not o)
    assert np.all(np.abs(runs["plant.a_cbi"][ok]) < 1)
    s = res.summary
    assert s["runs"] == 6 and s["ok"] == int(ok.sum()) and s["failed"] == 6 - int(ok.sum())
    pd = pytest.importorskip("pandas")
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and list(df.index) == list(range(6))


def test_shards_merge_to_the_whole_sweep(sweep_file, cli, tmp_path):
    whole = dzctl.sweep(str(sweep_file))
    shards = [dzctl.sweep(str(sweep_file), shard=f"{k}/3") for k in (2, 3, 1)]
    assert [s.shard for s in shards] == [(2, 3), (3, 3), (1, 3)]
    assert sum(len(s) for s in shards) == 6
    merged = dzctl.merge(shards)
    assert merged.shard is None
    whole.write(tmp_path / "whole", plots=False)
    merged.write(tmp_path / "merged", plots=False)
    for f in FILES:
        assert (tmp_path / "whole" / f).read_bytes() == (tmp_path / "merged" / f).read_bytes()
    # and the CLI merges the shard folders written from Python into the same bytes
    dirs = []
    for s in shards:
        d = tmp_path / f"shard{s.shard[0]}"
        s.write(d, plots=False)
        dirs.append(str(d))
    cli("sweep-merge", *dirs, "--out", str(tmp_path / "cli-merged"), "--no-plots")
    for f in FILES:
        assert (tmp_path / "cli-merged" / f).read_bytes() == (tmp_path / "whole" / f).read_bytes()
    again = dzctl.sweep_merge(dirs)
    assert again.runs_csv() == whole.runs_csv()


def test_results_pickle_to_the_same_result(sweep_file):
    s = dzctl.sweep(str(sweep_file), shard=(1, 2))
    t = pickle.loads(pickle.dumps(s))
    assert t.runs_csv() == s.runs_csv() and t.manifest_json() == s.manifest_json()
    assert t.shard == (1, 2)


def test_check_sweep(sweep_file):
    info = dzctl.check_sweep(str(sweep_file))
    assert info["runs"] == 6 and info["fields"] == ["plant.a_cbi", "plant.tau_v"]
