"""dzctl.Controller against the Rust sampled-data run: the same inputs give the same outputs,
bit for bit, whether stepped one call at a time or through run_samples."""

from __future__ import annotations

import numpy as np
import pytest

import dzctl

CASE2 = "scenarios/paper-case2.toml"
TS = 0.01


@pytest.fixture(scope="module")
def sampled(root):
    """The Rust sampled run of case 2 (every sample recorded: output_dt < ts), and the inputs
    its controller saw: x1 (no noise), r, and f_1a = -(c_im - x1)/v_m (eq. 100)."""
    sc = dzctl.load_scenario(root / CASE2)
    run = dzctl.run(sc, sample_time=TS)
    ts = run.timeseries
    plant = sc["plant"]
    c_im = plant["c_im"] if plant.get("c_im") is not None else plant["c_bi_mean"]
    v_m = plant["v_m"] if plant.get("v_m") is not None else plant["v0"]
    f_1a = -(c_im - ts["x1"]) / v_m
    return sc, ts, f_1a


def test_step_agrees_with_the_rust_sampled_run(sampled):
    sc, ts, f_1a = sampled
    c = dzctl.Controller.from_scenario(sc)
    assert c.mode == "manual"
    t_close = sc["open_loop"]["duration"]
    n = len(ts["t"])
    assert n == 1201
    for k in range(n):
        if ts["t"][k] >= t_close - 1e-12 and c.mode == "manual":
            c.set_mode("auto")
        out = c.step(ts["x1"][k], ts["r"][k], f_1a[k], 0.0 if k == 0 else TS)
        for name in ("u", "u_nc", "x1_hat", "x2_hat", "theta1", "theta2", "y_d", "e1", "T1",
                     "T1f", "x2df", "e2"):
            assert out[name] == ts[name][k], (k, name, out[name], ts[name][k])
        assert out["fault"] is None
    assert c.mode == "auto"
    st = c.state
    assert st["x1_hat"] == ts["x1_hat"][-1] and st["theta_hat"] == (ts["theta1"][-1],
                                                                     ts["theta2"][-1])


def test_run_samples_agrees_with_step_and_the_rust_run(sampled):
    sc, ts, f_1a = sampled
    c = dzctl.Controller.from_scenario(sc)
    k_close = int(np.argmax(ts["t"] >= sc["open_loop"]["duration"] - 1e-12))
    dt = np.full(len(ts["t"]), TS)
    dt[0] = 0.0
    parts = []
    for lo, hi in ((0, k_close), (k_close, len(dt))):
        if lo == k_close:
            c.set_mode("auto")
        parts.append(c.run_samples(ts["x1"][lo:hi], ts["r"][lo:hi], f_1a[lo:hi], dt[lo:hi]))
    for name in ("u", "u_nc", "x1_hat", "theta1", "T1f", "e2"):
        got = np.concatenate([p[name] for p in parts])
        assert np.array_equal(got, ts[name]), name
    assert not np.concatenate([p["fault"] for p in parts]).any()


def test_a_scalar_dt_is_every_sample_s_dt(sampled):
    sc, ts, f_1a = sampled
    a = dzctl.Controller.from_scenario(sc)
    b = dzctl.Controller.from_scenario(sc)
    n = 150
    ra = a.run_samples(ts["x1"][:n], ts["r"][:n], f_1a[:n], TS)
    dt = np.full(n, TS)
    rb = b.run_samples(ts["x1"][:n], ts["r"][:n], f_1a[:n], dt)
    assert np.array_equal(ra["x1_hat"], rb["x1_hat"])


PARAMS = dict(eps=0.003, k_o=0.2, a_2=10.0, gamma_a=1.0, gamma_b=1.0, k_c1=5e-5, k_c2=0.4,
              tau_t1=0.001, k_f=0.0031, a_m=2.0, b_m=10.0, u_min=0.0, u_max=0.2)


def test_faults_hold_the_last_input_and_never_leak_nan():
    c = dzctl.Controller(PARAMS, {"x1_hat": 0.5}, mode="auto")
    f = lambda x1: -(3.0 - x1) / 2.0  # noqa: E731
    u = None
    for k in range(50):
        out = c.step(0.5, 0.6, f(0.5), 0.01)
        u = out["u"]
    out = c.step(float("nan"), 0.6, f(0.5), 0.01)
    assert out["fault"] is not None and "measurement" in out["fault"]
    assert out["u"] == u and np.isfinite(out["u"])
    res = c.run_samples(np.array([np.nan, np.inf, 0.5]), np.full(3, 0.6), np.full(3, f(0.5)), 0.01)
    assert list(res["fault"]) == [True, True, False]
    assert np.all(np.isfinite(res["u"])) and res["u"].min() >= 0.0 and res["u"].max() <= 0.2


def test_step_returns_every_signal_and_the_mode():
    c = dzctl.Controller(PARAMS, mode="manual", manual_u=0.05)
    out = c.step(0.1, 0.1, -1.45, 0.0)
    assert out["u"] == 0.05 and out["mode"] == "manual"
    for k in ("u_nc", "x1_hat", "x2_hat", "theta1", "theta2", "e1", "T1", "T1f", "x2df", "e2",
              "y_d", "yd_dot", "saturated", "consecutive_faults", "fallback_active"):
        assert k in out
    assert c.params["f1a_floor"] == 1e-6 and c.params["eps"] == 0.003
    d = dict(out)
    assert d == out.to_dict() and len(d) == len(out) == 25 and list(d) == out.keys()
    assert d["u"] == out.u == out["u"] and out.fault is None and out.mode == "manual"
    assert out.get("nope", 7) == 7
    with pytest.raises(KeyError):
        out["nope"]


def test_run_samples_rejects_ragged_arrays():
    c = dzctl.Controller(PARAMS)
    with pytest.raises(dzctl.ParamError, match="`r` has 2 samples, x1 has 3"):
        c.run_samples(np.zeros(3), np.zeros(2), np.full(3, -1.0), 0.01)
