#!/usr/bin/env python3
"""Paper case 2 in python-control, side by side with dzctl (docs/PERFORMANCE.md).

The closed loop (reactor + observer + controller, the equations of bench/scipy_reference.py,
which follow crates/dzctl-core and crates/dzctl-sim) is one `control.nlsys` per segment and is
simulated with `control.input_output_response`, segment by segment at the same discontinuities
as dzctl (loop closure, command kinks), with the bumpless start at the closure written by hand
(python-control has no events). Two settings:
- `same`: solve_ivp_method LSODA with the scenario's rtol/atol (1e-8 / 1e-12), as dzctl;
- `default`: python-control's default solver settings (RK45, rtol 1e-3, atol 1e-6).
For each: median wall time of --repeats solves, max |dx1| and |du| against dzctl's
timeseries.csv on the output grid, and the closed-loop reversals of u larger than 1 % of
u_max - u_min (the claims report's chatter amplitude), counted by the same rule for dzctl's u.

Usage: python bench/python_control_case2.py [--dzctl target/release/dzctl] [--repeats 3]
(needs numpy, scipy, control; from the repository root).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

import control as ct
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scipy_reference as ref  # noqa: E402

SCENARIO = "scenarios/paper-case2.toml"


def simulate(c, method: str | None, rtol: float | None, atol: float | None):
    """Segment by segment as run.rs `run_continuous`; returns (t, x1, u) on the output grid."""
    bounds = ref.segment_bounds(c)
    grid = ref.output_grid(c.horizon, c.output_dt)
    y = np.array([c.c_b0, c.q_bf0, c.v0] + c.init, dtype=float)
    kw = {}
    if method is not None:
        kw = dict(solve_ivp_method=method, solve_ivp_kwargs=dict(rtol=rtol, atol=atol))
    ts, x1s, us = [], [], []
    gi = 0
    for a, b in zip(bounds[:-1], bounds[1:]):
        closed = a >= c.t_close
        rhs, u_of, t1b = ref.make_loop(c, auto=closed, filters_run=closed or not c.bumpless)
        if closed and abs(a - c.t_close) <= 1e-12 * max(c.horizon, 1.0) and c.bumpless:
            y[8] = y[9] = y[3]  # the reset at the closure, by hand: reference model at x1_hat
            y[7] = t1b(y)  # T1f = T1
        loop = ct.nlsys(
            lambda t, x, u, params: rhs(t, x), None, states=10, inputs=0, outputs=10,
            name="closed_loop",
        )
        start = gi
        while gi < len(grid) and grid[gi] <= b:
            gi += 1
        T = grid[start:gi]
        if len(T) == 0 or T[0] != a:
            T = np.insert(T, 0, a)
            first = 1
        else:
            first = 0
        if T[-1] != b:
            T = np.append(T, b)
            last = len(T) - 1
        else:
            last = len(T)
        resp = ct.input_output_response(loop, T, 0, X0=y, **kw)
        Y = resp.states
        y = Y[:, -1].copy()
        keep = slice(first, last)
        ts.append(T[keep])
        x1s.append(Y[0, keep])
        us.append(np.array([u_of(t, Y[:, k]) for k, t in zip(range(keep.start, keep.stop), T[keep])]))
    return np.concatenate(ts), np.concatenate(x1s), np.concatenate(us)


def reversals(u: np.ndarray, amp: float) -> int:
    """Reversals of u: changes of direction after a move of more than `amp` (hysteresis)."""
    n, direction, extreme = 0, 0, u[0]
    for v in u[1:]:
        if direction >= 0 and v < extreme - amp:
            n += direction > 0
            direction, extreme = -1, v
        elif direction <= 0 and v > extreme + amp:
            n += direction < 0
            direction, extreme = 1, v
        elif (direction >= 0 and v > extreme) or (direction <= 0 and v < extreme):
            extreme = v
    return n


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--dzctl", default="target/release/dzctl")
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    c = ref.load_case(SCENARIO)
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([a.dzctl, "run", SCENARIO, "--out", d], check=True, capture_output=True)
        t_dz, x_dz, u_dz = ref.read_dzctl_csv(os.path.join(d, "timeseries.csv"))
    closed = t_dz >= c.t_close
    amp = 0.01 * (c.u_max - c.u_min)
    print(f"python-control {ct.__version__}; dzctl reversals of u: {reversals(u_dz[closed], amp)}")
    for label, method, rtol, atol in (("same", "LSODA", c.rtol, c.atol), ("default", None, None, None)):
        times = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            t, x1, u = simulate(c, method, rtol, atol)
            times.append(time.perf_counter() - t0)
        assert len(t) == len(t_dz) and np.max(np.abs(t - t_dz)) < 1e-9, "grids differ"
        print(
            f"{label:8s} median {statistics.median(times):8.3f} s  max|dx1| {np.max(np.abs(x1 - x_dz)):.2e}"
            f"  max|du| {np.max(np.abs(u - u_dz)):.2e}  u reversals {reversals(u[closed], amp)}"
        )


if __name__ == "__main__":
    main()
