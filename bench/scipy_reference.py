#!/usr/bin/env python3
"""SciPy reference for dzctl's continuous-time reactor runs (bench/compare.sh drives it).

Integrates the same closed loop as `dzctl_sim::run::run_continuous` -- the batch reactor of
`crates/dzctl-sim/src/plant/reactor.rs` (volume integrated, C_bi sine, known term
f_1a = -(C_im - x1)/v_m) with the observer and controller of `crates/dzctl-core` (eqs. 7, 48, 54,
58-85 with e1 = x1_hat - y_d and eq. 80's sign, the reference model as two first-order filters,
the bumpless start at loop closure) -- with `scipy.integrate.solve_ivp` (LSODA and Radau) at the
scenario's rtol/atol, segment by segment at the same discontinuities (loop closure, command
steps, kinks of the signals), on the same output grid.  Parameters, initial states and the
command are read from the scenario TOML itself, with the same defaults as
`crates/dzctl-sim/src/scenario.rs`.

Each solve of the whole case is timed in-process (time.perf_counter, median of --repeats >= 5).
With --dzctl-csv (dzctl's `timeseries.csv` from `dzctl run SCENARIO --out DIR`) the trajectory
is compared with dzctl's on the common output grid: max |dx1| and max |du|.

Usage: bench/.venv/bin/python bench/scipy_reference.py scenarios/paper-case1.toml \
           [--dzctl-csv out/paper-case1/timeseries.csv] [--repeats 7] [--json OUT.json]
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import statistics
import sys
import time
import tomllib
from dataclasses import dataclass

import numpy as np
import scipy
from scipy.integrate import solve_ivp

# ------------------------------------------------------------------------------------------
# Scenario: the same defaults as crates/dzctl-sim/src/scenario.rs
# ------------------------------------------------------------------------------------------


def ZERO(t):  # noqa: N802 -- the zero signal, recognised by identity to skip its calls
    return 0.0


def signal(spec: dict):
    """A `Signal` of crates/dzctl-sim/src/signal.rs: (function of t, breakpoints)."""
    kind = spec["kind"]
    if kind == "zero":
        return ZERO, []
    if kind == "constant":
        v = float(spec["value"])
        return (lambda t: v), []
    if kind == "sine":
        off = float(spec.get("offset", 0.0))
        amp = float(spec["amplitude"])
        per = float(spec["period"])
        ph = float(spec.get("phase", 0.0))
        w = 2.0 * math.pi / per
        return (lambda t: off + amp * math.sin(w * t + ph)), []
    if kind == "smooth_ramp":
        t0, t1 = float(spec["t_start"]), float(spec["t_end"])
        a, b = float(spec["from"]), float(spec["to"])

        def ramp(t):
            if t <= t0:
                return a
            if t >= t1:
                return b
            s = (t - t0) / (t1 - t0)
            return a + (b - a) * 0.5 * (1.0 - math.cos(math.pi * s))

        return ramp, [t0, t1]
    if kind == "table":
        ts = [float(x) for x in spec["t"]]
        vs = [float(x) for x in spec["value"]]
        return (lambda t: interpolate(ts, vs, t)), list(ts)
    raise SystemExit(f"unsupported signal kind {kind!r}")


def interpolate(ts, vs, t):
    """Piecewise-linear, constant beyond the ends (signal.rs `interpolate`)."""
    if t <= ts[0]:
        return vs[0]
    if t >= ts[-1]:
        return vs[-1]
    lo, hi = 0, len(ts)
    while lo < hi:  # partition_point(|x| x <= t)
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    i = lo
    w = (t - ts[i - 1]) / (ts[i] - ts[i - 1])
    return vs[i - 1] + w * (vs[i] - vs[i - 1])


def command(spec: dict):
    """The command r(t) of crates/dzctl-sim/src/command.rs: (function of t, breakpoints)."""
    kind = spec["kind"]
    if kind == "steps":
        initial = float(spec["initial"])
        steps = [(float(a), float(b)) for a, b in spec.get("steps", [])]

        def r(t):
            v = initial
            for ts, val in steps:
                if t >= ts:
                    v = val
                else:
                    break
            return v

        return r, [s[0] for s in steps]
    if kind == "table":
        ts = [float(x) for x in spec["t"]]
        rs = [float(x) for x in spec["r"]]
        return (lambda t: interpolate(ts, rs, t)), list(ts)
    if kind == "ph":
        ph = spec["ph"]
        a_tot, bps = signal(spec["a_tot"])
        h = 10.0 ** (-float(ph["ph_target"]))
        k_w, k_a = float(ph["k_w"]), float(ph["k_a"])
        k_b1, k_b2 = float(ph["k_b1"]), float(ph["k_b2"])
        b_u, m_u = float(ph["b_u"]), float(ph["m_u"])
        carb = b_u * (k_b1 * h + 2.0 * k_b1 * k_b2) / (h * h + k_b1 * h + k_b1 * k_b2)
        # ph.rs base_for_ph: C_b = K_w/H + A K_a/(K_a + H) + carbonate - H - M_u, linear in A.
        c0 = k_w / h + carb - h - m_u
        c1 = k_a / (k_a + h)
        return (lambda t: c0 + a_tot(t) * c1), bps
    raise SystemExit(f"unsupported command kind {kind!r}")


@dataclass
class Case:
    name: str
    path: str
    # plant
    tau_v: float
    c_bi_mean: float
    a_cbi: float
    tau_cbi: float
    v0: float
    integrated: bool
    c_im: float
    v_m: float
    c_b0: float
    q_bf0: float
    delta_1a: object
    delta_2b: object
    plant_bps: list
    # observer / controller
    eps: float
    k_o: float
    a_2: float
    gamma_a: float
    gamma_b: float
    b_m: float
    k_c1: float
    k_c2: float
    tau_t1: float
    k_f: float
    a_m: float
    u_min: float
    u_max: float
    f1a_floor: float
    bumpless: bool
    init: list  # x1_hat, x2_hat, th1, th2, t1f, z1, y_d
    t_close: float
    u_open: float
    r: object
    cmd_bps: list
    horizon: float
    output_dt: float
    rtol: float
    atol: float
    method: str
    sample_time: float | None = None


def load_case(path: str) -> Case:
    with open(path, "rb") as f:
        d = tomllib.load(f)
    p = d["plant"]
    if p["kind"] != "reactor":
        raise SystemExit(f"{path}: only the reactor plant is modelled here, not {p['kind']!r}")
    o, c, s = d["observer"], d["controller"], d["simulation"]
    ol = d.get("open_loop", {})
    d1a, b1 = signal(p.get("delta_1a", {"kind": "zero"}))
    d2b, b2 = signal(p.get("delta_2b", {"kind": "zero"}))
    r, cb = command(d["command"])
    c_b0 = float(p["c_b0"])
    x1_hat0 = float(o.get("x1_hat0", c_b0))
    th0 = [float(x) for x in o.get("theta_hat0", [0.0, 0.0])]
    init = [
        x1_hat0,
        float(o.get("x2_hat0", 0.0)),
        th0[0],
        th0[1],
        float(c.get("t1f0", 0.0)),
        float(c.get("z1_0", x1_hat0)),
        float(c.get("y_d0", x1_hat0)),
    ]
    return Case(
        name=d["name"],
        path=path,
        tau_v=float(p["tau_v"]),
        c_bi_mean=float(p["c_bi_mean"]),
        a_cbi=float(p["a_cbi"]),
        tau_cbi=float(p["tau_cbi"]),
        v0=float(p["v0"]),
        integrated=p.get("volume", "integrated") == "integrated",
        c_im=float(p.get("c_im", p["c_bi_mean"])),
        v_m=float(p.get("v_m", p["v0"])),
        c_b0=c_b0,
        q_bf0=float(p["q_bf0"]),
        delta_1a=d1a,
        delta_2b=d2b,
        plant_bps=b1 + b2,
        eps=float(o["eps"]),
        k_o=float(o["k_o"]),
        a_2=float(o["a_2"]),
        gamma_a=float(o["gamma_a"]),
        gamma_b=float(o["gamma_b"]),
        b_m=float(o["b_m"]),
        k_c1=float(c["k_c1"]),
        k_c2=float(c["k_c2"]),
        tau_t1=float(c["tau_t1"]),
        k_f=float(c["k_f"]),
        a_m=float(c["a_m"]),
        u_min=float(c["u_min"]),
        u_max=float(c["u_max"]),
        f1a_floor=float(c.get("f1a_floor", 1e-6)),
        bumpless=c.get("start", "bumpless") == "bumpless",
        init=init,
        t_close=float(ol.get("duration", 0.0)),
        u_open=float(ol.get("u", 0.0)),
        r=r,
        cmd_bps=cb,
        horizon=float(s["horizon"]),
        output_dt=float(s["output_dt"]),
        rtol=float(s.get("rtol", 1e-8)),
        atol=float(s.get("atol", 1e-12)),
        method=s.get("method", "bdf"),
        sample_time=s.get("sample_time"),
    )


def segment_bounds(c: Case) -> list[float]:
    """run.rs `segment_bounds`."""
    h = c.horizon
    b = [t for t in c.cmd_bps + c.plant_bps + [c.t_close] if 0.0 < t < h]
    b += [0.0, h]
    b.sort()
    out = []
    for t in b:
        if out and abs(t - out[-1]) <= 1e-12 * max(h, 1.0):
            continue
        out.append(t)
    return out


def output_grid(horizon: float, dt: float) -> np.ndarray:
    """run.rs `output_grid`."""
    n = int(math.floor(horizon / dt + 1e-9))
    g = [min(k * dt, horizon) for k in range(n + 1)]
    if horizon - g[n] > 1e-9 * dt:
        g.append(horizon)
    return np.array(g)


# ------------------------------------------------------------------------------------------
# The closed loop: state [C_b, Q_bf, v, x1_hat, x2_hat, th1, th2, T1f, z1, y_d]
# ------------------------------------------------------------------------------------------


def make_loop(c: Case, auto: bool, filters_run: bool):
    """(rhs(t, y) -> list, u_of(t, y) -> float) for one segment's drive (run.rs `LoopOde`)."""
    eps, k_o, a_2 = c.eps, c.k_o, c.a_2
    gamma_a, gamma_b, b_m = c.gamma_a, c.gamma_b, c.b_m
    k_c1, k_c2, tau_t1, k_f, a_m = c.k_c1, c.k_c2, c.tau_t1, c.k_f, c.a_m
    u_min, u_max, floor = c.u_min, c.u_max, c.f1a_floor
    c_im, v_m, tau_v, v0 = c.c_im, c.v_m, c.tau_v, c.v0
    cbar, acbi, wcbi = c.c_bi_mean, c.a_cbi, 2.0 * math.pi / c.tau_cbi
    integrated = c.integrated
    d1a, d2b, rfun = c.delta_1a, c.delta_2b, c.r
    four_a2 = 4.0 * a_2
    inv_tau = 1.0 / tau_t1
    u_man = c.u_open
    # Manual input clamped to the limits (law.rs Drive::Manual; saturate_input maps NaN to u_min).
    u_man = u_max if u_man > u_max else (u_man if u_man >= u_min else u_min)
    sin, fabs = math.sin, math.fabs
    zero_d1a, zero_d2b = d1a is ZERO, d2b is ZERO

    def rhs(t, y, want_u=False):
        cb, q, v, xh1, xh2, th1, th2, t1f, z1, yd = y
        # known terms, eq. (100): f_1b = f_2c = 0
        f1a = -(c_im - cb) / v_m
        # observer, eqs. (28), (46), (41), (48), (7a), (54)
        xb = xh1 - cb
        if xb > eps:
            fv1 = xb - eps
        elif xb < -eps:
            fv1 = xb + eps
        else:
            fv1 = 0.0
        if xb >= eps:
            sx = 1.0
        elif xb <= -eps:
            sx = -1.0
        else:
            sx = xb / eps
        phi0 = fabs(f1a)
        g1 = -k_o * fv1 - f1a * f1a * fv1 / four_a2 - sx * (phi0 * th1 + th2)
        dxh1 = -f1a * xh2 + g1
        afv = fabs(fv1)
        # reference model: y_d' = a_m (z1 - y_d)
        yd_dot = a_m * (z1 - yd)
        # controller, eqs. (58), (69), (70), (67), (76), (75), (80), (74), (85)
        e1 = xh1 - yd
        if e1 >= eps:
            s, ds = 1.0, 0.0
        elif e1 <= -eps:
            s, ds = -1.0, 0.0
        else:
            se = e1 / eps
            s = se * (2.0 - fabs(se))
            ds = (2.0 / eps) * (1.0 - fabs(e1) / eps)
        nf = -f1a
        if not nf >= floor:
            nf = floor
        t1 = fabs(k_c1 * e1 - yd_dot + g1) / nf + k_f
        dt1f = (t1 - t1f) * inv_tau
        x2df = -s * t1f
        dx2df = -(s * dt1f + t1f * ds * (dxh1 - yd_dot))
        e2 = xh2 - x2df
        unc = (-k_c2 * f1a * f1a * e2 + a_2 * xh2 + dx2df) / b_m
        if auto:  # eq. (2); NaN maps to u_min as in deadzone.rs saturate_input
            u = u_max if unc > u_max else (unc if unc >= u_min else u_min)
        else:
            u = u_man
        if want_u:
            return u
        # plant, eqs. (98a)-(98c)
        vol = v if integrated else v0
        dcb = (cbar * (1.0 + acbi * sin(wcbi * t)) - cb) * q / vol
        dq = (u - q) / tau_v
        if not zero_d1a:
            dcb += d1a(t)
        if not zero_d2b:
            dq += d2b(t)
        if filters_run:
            dz1, dyd, dt1 = a_m * (rfun(t) - z1), yd_dot, dt1f
        else:
            dz1, dyd, dt1 = 0.0, 0.0, 0.0
        return [
            dcb,
            dq,
            q if integrated else 0.0,
            dxh1,
            -a_2 * xh2 + b_m * u,
            gamma_a * afv * phi0,
            gamma_b * afv,
            dt1,
            dz1,
            dyd,
        ]

    def u_of(t, y):
        return rhs(t, y, True)

    def t1_bumpless(y):
        """T_1 at e1 = 0, y_d' = 0 (law.rs `start_bumpless`)."""
        cb, _, _, xh1, _, th1, th2 = y[:7]
        f1a = -(c_im - cb) / v_m
        xb = xh1 - cb
        fv1 = xb - eps if xb > eps else (xb + eps if xb < -eps else 0.0)
        sx = 1.0 if xb >= eps else (-1.0 if xb <= -eps else xb / eps)
        g1 = -k_o * fv1 - f1a * f1a * fv1 / four_a2 - sx * (fabs(f1a) * th1 + th2)
        nf = -f1a
        if not nf >= floor:
            nf = floor
        return fabs(g1) / nf + k_f

    return rhs, u_of, t1_bumpless


def simulate(c: Case, method: str, rtol: float, atol: float, dense: bool = True):
    """The whole case, segment by segment as run.rs `run_continuous`.

    Returns (t, Y, segs) with Y the states on the output grid (dense=True) or at the segment
    ends only, and segs the per-segment data needed to evaluate u afterwards."""
    bounds = segment_bounds(c)
    grid = output_grid(c.horizon, c.output_dt)
    y = np.array([c.c_b0, c.q_bf0, c.v0] + c.init, dtype=float)
    gi = 0
    ts, ys, segs = [], [], []
    nfev = njev = nlu = nsteps = 0
    tc = c.t_close
    for a, b in zip(bounds[:-1], bounds[1:]):
        closed = a >= tc
        rhs, u_of, t1b = make_loop(c, auto=closed, filters_run=closed or not c.bumpless)
        if closed and abs(a - tc) <= 1e-12 * max(c.horizon, 1.0) and tc > 0.0 and c.bumpless:
            y[8] = y[9] = y[3]  # reference model at rest at x1_hat
            y[7] = t1b(y)  # T1f = T1
        start = gi
        while gi < len(grid) and grid[gi] <= b:
            gi += 1
        t_eval, extra = None, False
        if dense:
            t_eval = grid[start:gi]
            if len(t_eval) == 0 or t_eval[-1] != b:
                t_eval, extra = np.append(t_eval, b), True  # for the end state only
        sol = solve_ivp(rhs, (a, b), y, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
        if sol.status != 0:
            raise RuntimeError(f"{method} failed in [{a}, {b}]: {sol.message}")
        nfev += int(sol.nfev)
        njev += int(sol.njev)
        nlu += int(sol.nlu)
        y = sol.y[:, -1].copy()
        if dense:
            keep = len(sol.t) - 1 if extra else len(sol.t)
            ts.append(sol.t[:keep])
            ys.append(sol.y[:, :keep])
            segs.append((u_of, keep))
        else:
            nsteps += len(sol.t) - 1
    stats = {"nfev": nfev, "njev": njev, "nlu": nlu}
    if not dense:
        stats["steps"] = nsteps
        return None, y, stats
    return np.concatenate(ts), np.concatenate(ys, axis=1), (segs, stats)


def u_on_grid(t, Y, segs) -> np.ndarray:
    """u at every output time, with each segment's drive (run.rs `emit`)."""
    u = np.empty(len(t))
    i = 0
    for u_of, n in segs:
        for k in range(i, i + n):
            u[k] = u_of(t[k], Y[:, k])
        i += n
    return u


# ------------------------------------------------------------------------------------------
# dzctl's trajectory
# ------------------------------------------------------------------------------------------


def read_dzctl_csv(path: str):
    with open(path, newline="") as f:
        rd = csv.reader(f)
        head = next(rd)
        ix = {n: i for i, n in enumerate(head)}
        rows = [[float(x) for x in r] for r in rd]
    a = np.array(rows)
    return a[:, ix["t"]], a[:, ix["x1"]], a[:, ix["u"]]


def compare(t_ref, x_ref, u_ref, t, x1, u):
    if len(t_ref) != len(t) or np.max(np.abs(t_ref - t)) > 1e-9:
        raise SystemExit("dzctl's grid and the reference grid differ")
    dx = np.abs(x1 - x_ref)
    du = np.abs(u - u_ref)
    kx, ku = int(np.argmax(dx)), int(np.argmax(du))
    return {
        "max_dx1": float(dx[kx]),
        "t_max_dx1": float(t[kx]),
        "max_du": float(du[ku]),
        "t_max_du": float(t[ku]),
        "rms_du": float(np.sqrt(np.mean(du * du))),
        "n_du_above_1e-6": int(np.sum(du > 1e-6)),
        "points": len(t),
    }


# ------------------------------------------------------------------------------------------


def time_method(c: Case, method: str, repeats: int, dense: bool):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = simulate(c, method, c.rtol, c.atol, dense=dense)
        times.append(time.perf_counter() - t0)
    return times, out


def time_rhs_call(c: Case, calls: int = 20000) -> float:
    """Median (of 5) wall time of one closed-loop right-hand-side call, the counterpart of
    `LoopState::evaluate` plus the plant (the criterion bench `evaluate/auto`)."""
    rhs, _, _ = make_loop(c, auto=True, filters_run=True)
    y = np.array([c.c_b0, c.q_bf0, c.v0] + c.init, dtype=float)
    y[3] += 0.5 * c.eps  # x1_hat off x1, inside the band
    y[7] = 0.004
    per = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(calls):
            rhs(1.0, y)
        per.append((time.perf_counter() - t0) / calls)
    return statistics.median(per)


def match_accuracy(c: Case, t_ref, x_ref, target: float, repeats: int) -> dict:
    """LSODA at the loosest scaled tolerances whose max |dx1| from the reference is <= target,
    timed with t_eval on the grid (median_s) and without (bare_median_s)."""
    scan, best = [], None
    for f in (1, 3, 10, 30, 100, 300, 1000):
        t, Y, _ = simulate(c, "LSODA", c.rtol * f, c.atol * f, dense=True)
        err = float(np.max(np.abs(Y[0] - x_ref)))
        scan.append({"factor": f, "rtol": c.rtol * f, "atol": c.atol * f, "max_dx1": err})
        if err <= target:
            best = scan[-1]
    out = {"target_max_dx1": target, "scan": scan, "chosen": best}
    if best is not None:
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            simulate(c, "LSODA", best["rtol"], best["atol"], dense=True)
            times.append(time.perf_counter() - t0)
        out["median_s"] = statistics.median(times)
        out["min_s"] = min(times)
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            simulate(c, "LSODA", best["rtol"], best["atol"], dense=False)
            times.append(time.perf_counter() - t0)
        out["bare_median_s"] = statistics.median(times)
        out["bare_min_s"] = min(times)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scenario")
    ap.add_argument("--dzctl-csv", help="dzctl's timeseries.csv for the same scenario")
    ap.add_argument("--repeats", type=int, default=7, help="timed solves per method (>= 5)")
    ap.add_argument("--methods", default="LSODA,Radau")
    ap.add_argument(
        "--reference",
        action="store_true",
        help="also solve with Radau at rtol 1e-12 / atol 1e-16 and report every trajectory's "
        "distance from it",
    )
    ap.add_argument(
        "--match-accuracy",
        action="store_true",
        help="with --reference and --dzctl-csv: also time LSODA at the loosest tolerances "
        "(scenario's times 1, 3, 10, ..., 1000) whose max |dx1| from the reference is still "
        "within dzctl's",
    )
    ap.add_argument("--json", help="write the results here")
    a = ap.parse_args(argv)
    if a.repeats < 5:
        ap.error("--repeats must be at least 5")
    c = load_case(a.scenario)
    if c.sample_time is not None:
        raise SystemExit(f"{a.scenario}: sampled-data runs are not modelled here")
    res = {
        "scenario": a.scenario,
        "name": c.name,
        "rtol": c.rtol,
        "atol": c.atol,
        "segments": segment_bounds(c),
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "methods": {},
    }
    res["rhs_call_s"] = time_rhs_call(c)
    dz = read_dzctl_csv(a.dzctl_csv) if a.dzctl_csv else None
    traj = {}
    for m in a.methods.split(","):
        times, (t, Y, (segs, stats)) = time_method(c, m, a.repeats, dense=True)
        btimes, (_, _, bstats) = time_method(c, m, a.repeats, dense=False)
        u = u_on_grid(t, Y, segs)
        traj[m] = (t, Y[0], u)
        entry = {
            "median_s": statistics.median(times),
            "min_s": min(times),
            "times_s": times,
            "bare_median_s": statistics.median(btimes),
            "bare_min_s": min(btimes),
            "steps": bstats["steps"],
            **stats,
        }
        if dz is not None:
            entry["vs_dzctl"] = compare(t, Y[0], u, *dz)
        res["methods"][m] = entry
        print(
            f"{c.name} {m}: median {entry['median_s'] * 1e3:.1f} ms (grid output), "
            f"{entry['bare_median_s'] * 1e3:.1f} ms (no output), {entry['steps']} steps, "
            f"{stats['nfev']} rhs evals",
            file=sys.stderr,
        )
    if a.reference:
        t, Y, (segs, _) = simulate(c, "Radau", 1e-12, 1e-16, dense=True)
        u = u_on_grid(t, Y, segs)
        ref = {}
        for m, (tm, xm, um) in traj.items():
            ref[m] = compare(t, Y[0], u, tm, xm, um)
        if dz is not None:
            ref["dzctl"] = compare(t, Y[0], u, *dz)
        res["vs_tight_radau"] = ref
        if a.match_accuracy and dz is not None:
            res["lsoda_matched"] = match_accuracy(c, t, Y[0], ref["dzctl"]["max_dx1"], a.repeats)
    text = json.dumps(res, indent=2)
    if a.json:
        with open(a.json, "w") as f:
            f.write(text + "\n")
    else:
        print(text)


if __name__ == "__main__":
    main()
