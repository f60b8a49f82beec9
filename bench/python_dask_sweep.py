"""Speed of a sweep on a Dask LocalCluster (2 worker processes, 1 thread each) against
`dzctl sweep -j 2` and the in-process `dzctl.sweep(threads=2)`, on this machine.

    python bench/python_dask_sweep.py [--runs 1000] [--dzctl target/release/dzctl]

The sweep is sweeps/paper-case2-robustness.toml with `runs` lowered. Wall times of the whole
sweep (median of --repeats); the cluster's start is timed apart. The merged Dask result is
checked to equal the single-machine table.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import tempfile
import time

import dzctl
from dask.distributed import Client, LocalCluster

SWEEP = "sweeps/paper-case2-robustness.toml"


def timed(f, repeats):
    ts, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dzctl", default="target/release/dzctl")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        text = open(SWEEP).read().replace("runs = 10000", f"runs = {a.runs}")
        text = text.replace('base = "../scenarios/', f'base = "{os.path.abspath("scenarios")}/')
        f = os.path.join(d, "sweep.toml")
        open(f, "w").write(text)
        cli_s, _ = timed(lambda: subprocess.run(
            [a.dzctl, "sweep", f, "-j", "2", "--no-plots", "--out", os.path.join(d, "cli")],
            check=True, capture_output=True), a.repeats)
        local_s, local = timed(lambda: dzctl.sweep(f, threads=2), a.repeats)
        t0 = time.perf_counter()
        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
        start_s = time.perf_counter() - t0
        try:
            dask2_s, dask2 = timed(lambda: dzctl.sweep(f, client=client, shards=2), a.repeats)
            dask8_s, dask8 = timed(lambda: dzctl.sweep(f, client=client, shards=8), a.repeats)
        finally:
            client.close()
            cluster.close()
        assert dask2.runs_csv() == local.runs_csv() == dask8.runs_csv()
    print(f"{a.runs} runs of case 2 (robustness sweep), median of {a.repeats}:")
    print(f"  dzctl sweep -j 2 (CLI, writes outputs)   {cli_s:7.2f} s")
    print(f"  dzctl.sweep(threads=2) in-process        {local_s:7.2f} s")
    print(f"  Dask LocalCluster 2x1, 2 shards          {dask2_s:7.2f} s  -> speed-up vs CLI {cli_s / dask2_s:.2f}")
    print(f"  Dask LocalCluster 2x1, 8 shards          {dask8_s:7.2f} s  -> speed-up vs CLI {cli_s / dask8_s:.2f}")
    print(f"  (cluster start {start_s:.2f} s, not included)")


if __name__ == "__main__":
    main()
