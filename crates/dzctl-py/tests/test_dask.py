"""Sweeps on a Dask LocalCluster with 2 worker processes: the merged result is byte-identical
to the single-machine sweep and to `dzctl sweep`."""

from __future__ import annotations

import pytest

import dzctl
import dzctl.dask
from conftest import quick_sweep, quick_sweep_file

distributed = pytest.importorskip("dask.distributed")

FILES = ["runs.csv", "sweep.json", "summary.json", "summary.md"]


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


def test_local_cluster_sweep_equals_the_single_machine_sweep(client, cli, tmp_path):
    f = quick_sweep_file(tmp_path, runs=8)
    single = dzctl.sweep(str(f))
    dist = dzctl.sweep(str(f), client=client, shards=4)
    assert dist.shard is None and len(dist) == 8
    # the sweep file is sent as an absolute path; the CLI gets the same path
    cli("sweep", str(f), "--out", str(tmp_path / "cli"), "--no-plots")
    single.write(tmp_path / "single", plots=False)
    dist.write(tmp_path / "dask", plots=False)
    for name in FILES:
        a = (tmp_path / "dask" / name).read_bytes()
        assert a == (tmp_path / "single" / name).read_bytes(), name
        assert a == (tmp_path / "cli" / name).read_bytes(), name


def test_default_shards_use_every_worker_and_dicts_work(client):
    res = dzctl.dask.sweep(quick_sweep(), client)
    assert res.runs_csv() == dzctl.sweep(quick_sweep()).runs_csv()


def test_an_invalid_sweep_fails_on_the_client(client):
    with pytest.raises(dzctl.SweepError, match="runs"):
        dzctl.sweep(dict(quick_sweep(), runs=0), client=client)


def test_two_sweeps_on_one_client_do_not_share_results(client):
    """Task keys are unique per call: a second, different sweep with the same number of
    shards gets its own results, not the first sweep's."""
    a = dzctl.sweep(quick_sweep(), client=client, shards=2)
    b = dzctl.sweep(dict(quick_sweep(), seed=99), client=client, shards=2)
    assert a.runs_csv() == dzctl.sweep(quick_sweep()).runs_csv()
    assert b.runs_csv() == dzctl.sweep(dict(quick_sweep(), seed=99)).runs_csv()
    assert a.runs_csv() != b.runs_csv()
