"""Timings of the Python bindings, side by side with the CLI's in-process bench.

    python bench/python_bench.py [--repeats 15] [--rounds 5] [--dzctl target/release/dzctl]

Run from the repository root with dzctl installed (pip install ./crates/dzctl-py). Prints
medians:
- dzctl.run(paper case 2) from Python, against `dzctl bench --sink trace` (the same run into
  an in-memory trace, timed inside the CLI) and the cost of handing the columns to numpy;
- Controller.step from Python, per call (dict of every signal returned);
- Controller.run_samples, per sample, replaying the inputs of the sampled run of case 2 with
  dt = 0.001 (one sub-step per sample, as the criterion bench `step/auto` of dzctl-core).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import time

import numpy as np

import dzctl

CASE2 = "scenarios/paper-case2.toml"


def median_time(f, repeats: int, warmup: int = 2) -> float:
    for _ in range(warmup):
        f()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--dzctl", default="target/release/dzctl")
    a = ap.parse_args()

    # 1. whole runs: rounds alternating the CLI's in-process bench and dzctl.run, so that both
    # see the same load on a shared machine; the ratio is the median of the rounds' ratios.
    sc = dzctl.load_scenario(CASE2)
    cli_ms, py_ms, ratios = [], [], []
    for _ in range(a.rounds):
        cli = subprocess.run(
            [a.dzctl, "bench", CASE2, "--sink", "trace", "--repeats", str(a.repeats), "--json"],
            capture_output=True, text=True, check=True,
        )
        c_ms = 1000 * json.loads(cli.stdout)["results"][0]["median_s"]
        p_ms = 1000 * median_time(lambda: dzctl.run(sc), a.repeats)
        cli_ms.append(c_ms)
        py_ms.append(p_ms)
        ratios.append(p_ms / c_ms)
    r = dzctl.run(sc)
    cols = [np.array(v) for v in r.timeseries.values()]
    # what building numpy arrays of that size costs when the data has to be copied
    copy_ms = 1000 * median_time(lambda: [np.array(c, copy=True) for c in cols], a.repeats)
    print(f"dzctl.run(case 2)              {statistics.median(py_ms):8.2f} ms  (median of {a.rounds} rounds x {a.repeats})")
    print(f"dzctl bench --sink trace       {statistics.median(cli_ms):8.2f} ms  -> ratio {statistics.median(ratios):.3f} (median of the rounds' ratios; {min(ratios):.3f} to {max(ratios):.3f})")
    print(f"copying the {len(cols)} columns ({len(cols[0])} rows) {copy_ms:8.3f} ms (the binding moves them instead)")

    # 2. Controller.step
    run = dzctl.run(sc, sample_time=0.001)
    ts = run.timeseries
    f_1a = -(3.0 - ts["x1"]) / 2.0
    k0 = int(np.argmax(ts["t"] >= 3.0))
    x1, rr, fa = (list(map(float, v[k0:k0 + 5000])) for v in (ts["x1"], ts["r"], f_1a))

    def steps():
        c = dzctl.Controller.from_scenario(sc)
        c.set_mode("auto")
        step = c.step
        for i in range(5000):
            step(x1[i], rr[i], fa[i], 0.001)

    step_ns = 1e9 * median_time(steps, a.repeats) / 5000
    print(f"Controller.step from Python    {step_ns:8.1f} ns per call")

    # 3. run_samples
    X1, R, FA = (np.ascontiguousarray(v[k0:]) for v in (ts["x1"], ts["r"], f_1a))

    def samples():
        c = dzctl.Controller.from_scenario(sc)
        c.set_mode("auto")
        c.run_samples(X1, R, FA, 0.001)

    rs_ns = 1e9 * median_time(samples, a.repeats) / len(X1)
    print(f"Controller.run_samples         {rs_ns:8.1f} ns per sample ({len(X1)} samples)")


if __name__ == "__main__":
    main()
