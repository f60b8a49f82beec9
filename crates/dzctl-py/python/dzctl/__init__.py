"""dzctl: the robust observer-based adaptive controller with dead-zone Lyapunov functions of
Rincón, Restrepo & Hoyos (Computation 2021), from Python.

Run a scenario (a path, a TOML string or a dict) and get its time series as numpy arrays::

    import dzctl
    r = dzctl.run("scenarios/paper-case2.toml")
    r.timeseries["x1"]          # numpy array, the CLI's timeseries.csv column bit for bit
    r.claims                    # the claims report
    r.figures("out/case2")      # the CLI's figures

Other entry points: ``check``, ``load_scenario``, ``reproduce``, ``compare`` (every controller
on one scenario, as ``dzctl compare``), ``sweep`` (with ``client=`` a
Dask client, shards run as Dask tasks), ``merge``, ``sweep_merge``, and ``Controller`` for a loop
closed around your own simulator or hardware. Errors are ``DzctlError`` subclasses whose message
is the CLI's one line. See docs/python.md.
"""

from __future__ import annotations

from typing import Any, Optional

from . import _dzctl
from ._dzctl import (
    Controller,
    DzctlError,
    OutputError,
    ParamError,
    Run,
    RunError,
    ScenarioError,
    StepOutput,
    SweepError,
    SweepResult,
    __version__,
    check,
    check_sweep,
    compare,
    load_scenario,
    merge,
    reproduce,
    run,
    sweep_merge,
)

__all__ = [
    "Controller",
    "DzctlError",
    "OutputError",
    "ParamError",
    "Run",
    "RunError",
    "ScenarioError",
    "StepOutput",
    "SweepError",
    "SweepResult",
    "__version__",
    "check",
    "check_sweep",
    "compare",
    "load_scenario",
    "merge",
    "reproduce",
    "run",
    "sweep",
    "sweep_merge",
]


def sweep(
    sweep: Any,
    *,
    shard: Optional[Any] = None,
    threads: Optional[int] = None,
    client: Optional[Any] = None,
    shards: Optional[int] = None,
) -> SweepResult:
    """Runs a Monte-Carlo sweep and returns a ``SweepResult`` (per-run table and summary).

    ``sweep`` is a path to a sweep file, a TOML string or a dict with the structure of a file
    (docs/sweeps.md; the ``base`` of a string or a dict is resolved from the current folder).

    Without ``client`` the runs go on this machine's threads (``threads``, default one per
    core); ``shard="K/N"`` or ``(K, N)`` runs only the runs i with i % N == K - 1, as
    ``dzctl sweep --shard K/N``.

    With ``client`` (a ``dask.distributed.Client``) the sweep is split into ``shards`` shards
    (default: the cluster's worker threads), each run as one Dask task, and merged exactly as
    ``dzctl sweep-merge`` merges them: the result writes the same bytes as the single-machine
    sweep. See ``dzctl.dask.sweep``.

    Raises ``SweepError`` for an invalid sweep or shard.
    """
    if client is not None:
        if shard is not None:
            raise SweepError("shard: give either shard= or client=, not both")
        from . import dask as _dask

        return _dask.sweep(sweep, client, shards=shards, threads=threads)
    if shards is not None:
        raise SweepError("shards: only used with client=; to run one shard, use shard='K/N'")
    return _dzctl.sweep(sweep, shard=shard, threads=threads)

