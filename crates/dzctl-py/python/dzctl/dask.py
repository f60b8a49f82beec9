"""Sweeps on a Dask cluster: each shard of a sweep is one Dask task, and the shard results are
merged exactly as ``dzctl sweep-merge`` merges shard folders.

    from dask.distributed import Client, LocalCluster
    import dzctl, dzctl.dask
    with Client(LocalCluster(n_workers=2, threads_per_worker=1)) as client:
        res = dzctl.dask.sweep("sweeps/paper-case2-robustness.toml", client)
    res.write("out/sweep-robustness")

The workers need dzctl installed (the same version: the merge checks it). A sweep given as a
path or with a relative ``base`` is read on the client and sent to the workers as a dict whose
``base`` is absolute, so workers need the scenario file at the same path (a shared file system,
as on a cluster), or pass a dict whose ``base`` is a path valid on the workers.
"""

from __future__ import annotations

import os
import uuid
from typing import Any, Optional

from . import _dzctl


def _portable(spec: Any) -> Any:
    """The sweep as something a worker can load: a path made absolute, or a dict/TOML text
    whose relative ``base`` is made absolute from this process's current folder."""
    if isinstance(spec, dict):
        base = spec.get("base")
        if isinstance(base, str) and not os.path.isabs(base):
            spec = dict(spec, base=os.path.abspath(base))
        return spec
    if isinstance(spec, (str, os.PathLike)):
        text = os.fspath(spec)
        if os.path.isfile(text):
            return os.path.abspath(text)
        return text
    return spec


def _run_shard(spec: Any, k: int, n: int, threads: Optional[int]) -> _dzctl.SweepResult:
    return _dzctl.sweep(spec, shard=(k, n), threads=threads)


def sweep(
    spec: Any,
    client: Any,
    *,
    shards: Optional[int] = None,
    threads: Optional[int] = 1,
) -> _dzctl.SweepResult:
    """Runs sweep ``spec`` (path, TOML string or dict) on the Dask cluster of ``client``.

    The sweep is validated here first (a bad file raises ``SweepError`` before any task is
    sent), then split into ``shards`` shards (default: the cluster's total worker threads), one
    Dask task each, running with ``threads`` threads (default 1: Dask already runs one task per
    worker thread). The shard results come back pickled (as the texts of their ``sweep.json``
    and ``runs.csv``) and are merged by ``dzctl.merge`` with the checks of ``sweep-merge``.
    """
    spec = _portable(spec)
    # Validate on the client: errors name the file and field here, not in a worker's log.
    info = _dzctl.check_sweep(spec)
    if shards is None:
        workers = client.scheduler_info().get("workers", {})
        shards = max(1, sum(int(w.get("nthreads", 1)) for w in workers.values()))
    if shards < 1:
        raise _dzctl.SweepError(f"shards: must be at least 1, got {shards}")
    shards = min(shards, info["runs"])
    # Keys unique to this call: Dask returns the stored result of a key it still holds, and two
    # calls (another sweep, or the same one again) must not share results.
    tag = f"{info['name']}-{info['fingerprint']}-{uuid.uuid4().hex[:12]}"
    futures = [
        client.submit(_run_shard, spec, k, shards, threads, pure=False, key=f"dzctl-{tag}-shard-{k}-of-{shards}")
        for k in range(1, shards + 1)
    ]
    parts = client.gather(futures)
    return _dzctl.merge(list(parts))
