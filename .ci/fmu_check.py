#!/usr/bin/env python3
"""Validate and simulate the dzctl controller FMU with FMPy, against `dzctl run --sample-time`.

usage: fmu_check.py FMU SCENARIO.toml RUST_TIMESERIES.csv SAMPLE_TIME OUT_DIR

1. fmpy.validation.validate_fmu: no problem may be reported.
2. Closed loop: the reactor of eqs. (98)-(101) in Python (classical RK4, input held, the same
   arithmetic in the same order as crates/dzctl-sim) around the FMU, driven through FMPy's
   FMU2Slave: set x1, r, f_1a, f_1b, f_2c at t_k, fmi2DoStep(t_k, Ts), read u_k, integrate the
   plant over [t_k, t_k + Ts] with u_k. x1, u and u_nc must agree with the Rust sampled run to
   1e-12 (relative).
3. fmpy.simulate_fmu with input signals: x1 and r of the Rust run replayed into the FMU (open
   loop); the FMU's u after the step from t_k must be the Rust u_k (FMPy forms its own step sizes
   as differences of grid times; the FMU takes sizes equal to rounding as equal), 1e-12.
4. A rejected parameter: eps = -1 makes fmi2ExitInitializationMode fail with a message naming eps.
"""
import csv
import math
import os
import sys
import tomllib

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
from fmpy.fmi2 import fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE
from fmpy.validation import validate_fmu


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = rows[0]
    cols = {h: [] for h in head}
    for r in rows[1:]:
        for h, v in zip(head, r):
            cols[h].append(float(v))
    return cols


def rel(a, b):
    return abs(a - b) / max(abs(a), abs(b), 1e-300)


class Reactor:
    """eqs. (98)-(101), as crates/dzctl-sim/src/plant/reactor.rs (volume integrated, no deltas)."""

    def __init__(self, p):
        assert p["kind"] == "reactor" and p.get("volume", "integrated") == "integrated"
        assert p.get("delta_1a", {"kind": "zero"})["kind"] == "zero"
        assert p.get("delta_2b", {"kind": "zero"})["kind"] == "zero"
        self.tau_v = float(p["tau_v"])
        self.c_bi_mean = float(p["c_bi_mean"])
        self.a_cbi = float(p["a_cbi"])
        self.tau_cbi = float(p["tau_cbi"])
        self.c_im = float(p.get("c_im", p["c_bi_mean"]))
        self.v_m = float(p.get("v_m", p["v0"]))
        self.x0 = [float(p["c_b0"]), float(p["q_bf0"]), float(p["v0"])]

    def c_bi(self, t):
        return self.c_bi_mean * (1.0 + self.a_cbi * math.sin(2.0 * math.pi * t / self.tau_cbi))

    def deriv(self, t, x, u):
        v = x[2]
        return [(self.c_bi(t) - x[0]) * x[1] / v + 0.0, (u - x[1]) / self.tau_v + 0.0, x[1]]

    def known(self, x1):
        return (-(self.c_im - x1) / self.v_m, 0.0, 0.0)

    def rk4_held(self, t, x, u, h):
        """crates/dzctl-sim/src/plant/mod.rs rk4_held."""
        n = len(x)
        k1 = self.deriv(t, x, u)
        k2 = self.deriv(t + 0.5 * h, [x[i] + 0.5 * h * k1[i] for i in range(n)], u)
        k3 = self.deriv(t + 0.5 * h, [x[i] + 0.5 * h * k2[i] for i in range(n)], u)
        k4 = self.deriv(t + h, [x[i] + h * k3[i] for i in range(n)], u)
        return [x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]) for i in range(n)]


class PhCommand:
    """Appendix A, r = slope * A_tot(t) + offset (crates/dzctl-sim/src/ph.rs, command.rs)."""

    def __init__(self, c):
        assert c["kind"] == "ph" and c["a_tot"]["kind"] == "smooth_ramp"
        ph = {k: float(v) for k, v in c["ph"].items()}
        h = 10.0 ** (-ph["ph_target"])
        carbonate = ph["b_u"] * (ph["k_b1"] * h + 2.0 * ph["k_b1"] * ph["k_b2"]) / (
            h * h + ph["k_b1"] * h + ph["k_b1"] * ph["k_b2"])
        anions = ph["k_w"] / h + 0.0 * ph["k_a"] / (ph["k_a"] + h) + carbonate
        self.slope = ph["k_a"] / (ph["k_a"] + h)
        self.offset = anions - h - ph["m_u"]
        a = c["a_tot"]
        self.t0, self.t1 = float(a["t_start"]), float(a["t_end"])
        self.a0, self.a1 = float(a["from"]), float(a["to"])

    def a_tot(self, t):
        if t <= self.t0:
            return self.a0
        if t >= self.t1:
            return self.a1
        s = (t - self.t0) / (self.t1 - self.t0)
        return self.a0 + (self.a1 - self.a0) * 0.5 * (1.0 - math.cos(math.pi * s))

    def eval(self, t):
        return self.slope * self.a_tot(t) + self.offset


class Fmu:
    def __init__(self, path, name):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages = []

        def logger(env, instance, status, category, message):
            self.messages.append((status, message.decode(errors="replace")))

        self._logger = fmi2CallbackLoggerTYPE(logger)
        self._alloc = fmi2CallbackAllocateMemoryTYPE(lambda n, s: None)
        self._free = fmi2CallbackFreeMemoryTYPE(lambda p: None)
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory = self._alloc
        cb.freeMemory = self._free
        self.s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                           modelIdentifier=self.md.coSimulation.modelIdentifier,
                           instanceName=name)
        self.s.instantiate(callbacks=cb, loggingOn=False)

    def set(self, **kv):
        self.s.setReal([self.vr[k] for k in kv], list(kv.values()))

    def get(self, *names):
        return self.s.getReal([self.vr[n] for n in names])


def closed_loop(fmu_path, sc, ts):
    plant, cmd = Reactor(sc["plant"]), PhCommand(sc["command"])
    sim = sc["simulation"]
    horizon, plant_max_step = float(sim["horizon"]), float(sim.get("plant_max_step", 1e-3))
    f = Fmu(fmu_path, "closed_loop")
    f.s.setupExperiment(startTime=0.0)
    f.s.enterInitializationMode()
    f.s.exitInitializationMode()
    samples = math.floor(horizon / ts + 1e-9)
    substeps = max(1, math.ceil(ts / plant_max_step))
    h = ts / substeps
    x = list(plant.x0)
    rows = []
    for k in range(samples + 1):
        t = k * ts
        meas = x[0]
        r = cmd.eval(t)
        f1a, f1b, f2c = plant.known(meas)
        f.set(x1=meas, r=r, f_1a=f1a, f_1b=f1b, f_2c=f2c)
        f.s.doStep(currentCommunicationPoint=t, communicationStepSize=ts)
        u, u_nc = f.get("u", "u_nc")
        rows.append((t, x[0], u, u_nc, r))
        if k < samples:
            for j in range(substeps):
                x = plant.rk4_held(t + j * h, x, u, h)
    f.s.terminate()
    f.s.freeInstance()
    return rows


def main():
    fmu_path, scenario, rust_csv, ts, out_dir = sys.argv[1:6]
    ts = float(ts)
    os.makedirs(out_dir, exist_ok=True)
    ok = True

    problems = validate_fmu(fmu_path)
    print(f"fmpy validate_fmu: {len(problems)} problems")
    for p in problems:
        print(f"  {p}")
    ok &= not problems

    with open(scenario, "rb") as fh:
        sc = tomllib.load(fh)
    rust = read_csv(rust_csv)
    rows = closed_loop(fmu_path, sc, ts)
    with open(os.path.join(out_dir, "fmu_closed_loop.csv"), "w") as fh:
        fh.write("t,x1,u,u_nc,r\n")
        for r in rows:
            fh.write(",".join(repr(v) for v in r) + "\n")
    n = len(rust["t"])
    if n != len(rows):
        print(f"closed loop: {len(rows)} samples, Rust run {n}: FAIL")
        return 1
    for i, col in ((1, "x1"), (2, "u"), (3, "u_nc"), (4, "r")):
        worst = max(rel(rows[k][i], rust[col][k]) for k in range(n))
        good = worst <= 1e-12
        ok &= good
        print(f"closed loop through FMU2Slave, {col}: {n} samples, largest relative deviation "
              f"from dzctl run --sample-time {worst:.3e}: {'ok' if good else 'FAIL'}")
    moving = sum(1 for r in rows if r[2] > 0.0)
    ok &= moving > n // 2
    print(f"  u > 0 at {moving} of {n} samples (the loop is closed and acting)")

    # 3. simulate_fmu, Rust x1 and r replayed as input signals.
    t = np.array(rust["t"])
    x1 = np.array(rust["x1"])
    c_im = float(sc["plant"].get("c_im", sc["plant"]["c_bi_mean"]))
    v_m = float(sc["plant"].get("v_m", sc["plant"]["v0"]))
    sig = np.zeros(n, dtype=[("time", np.float64), ("x1", np.float64), ("r", np.float64),
                             ("f_1a", np.float64), ("f_1b", np.float64), ("f_2c", np.float64)])
    sig["time"], sig["x1"], sig["r"] = t, x1, np.array(rust["r"])
    sig["f_1a"] = -(c_im - x1) / v_m
    res = simulate_fmu(fmu_path, start_time=0.0, stop_time=float(t[-1]), output_interval=ts,
                       input=sig, output=["u", "u_nc", "x1_hat", "auto"])
    # res at t_{k+1} holds the sample taken at t_k.
    m = min(len(res) - 1, n - 1)
    worst_u = max(rel(res["u"][k + 1], rust["u"][k]) for k in range(m))
    worst_unc = max(rel(res["u_nc"][k + 1], rust["u_nc"][k]) for k in range(m))
    good = worst_u <= 1e-12 and worst_unc <= 1e-12 and m >= n - 2
    ok &= good
    print(f"fmpy simulate_fmu, Rust x1 and r as input signals: {m} steps, largest relative "
          f"deviation of u {worst_u:.3e}, of u_nc {worst_unc:.3e}: {'ok' if good else 'FAIL'}")
    closes = int(np.argmax(res["auto"]))
    print(f"  loop closes at t = {res['time'][closes]:g} (open_loop_duration = "
          f"{sc.get('open_loop', {}).get('duration', 0.0)})")

    # 4. a rejected parameter is named.
    f = Fmu(fmu_path, "bad")
    f.s.setupExperiment(startTime=0.0)
    f.s.enterInitializationMode()
    f.set(eps=-1.0)
    try:
        f.s.exitInitializationMode()
        print("eps = -1: fmi2ExitInitializationMode succeeded: FAIL")
        ok = False
    except Exception as e:  # FMPy raises on fmi2Error
        named = any("eps" in m for _, m in f.messages)
        ok &= named
        print(f"eps = -1 rejected ({type(e).__name__}); logged: "
              f"{f.messages[-1][1] if f.messages else '(nothing)'}: {'ok' if named else 'FAIL'}")
    f.s.freeInstance()

    print("FMU check: " + ("passed" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
