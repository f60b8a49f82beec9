# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # dzctl from Python: paper case 2, a gain change, a sweep, and a loop closed in Python
#
# Rincón, Restrepo & Hoyos (Computation 2021), Section 5, second case: a batch reactor whose
# base concentration C_b follows the command of Appendix A's pH model, open loop for
# t in [0, 2) min. Run from the repository root (`pip install ./crates/dzctl-py` first).

# %%
import os
from pathlib import Path

import matplotlib

matplotlib.use(os.environ.get("MPLBACKEND", "Agg"))
import matplotlib.pyplot as plt
import numpy as np

import dzctl

ROOT = Path.cwd()
while not (ROOT / "scenarios").is_dir() and ROOT != ROOT.parent:
    ROOT = ROOT.parent
CASE2 = ROOT / "scenarios" / "paper-case2.toml"

# %% [markdown]
# ## Reproduce case 2
# `dzctl.run` takes a path, a TOML string or a dict. The time series are numpy arrays with the
# columns of the CLI's `timeseries.csv`, bit for bit.

# %%
run = dzctl.run(CASE2)
ts = run.timeseries
print(run)
for c in run.claims:
    print(f"[{'holds' if c['holds'] else 'FAILS'}] {c['id']}: {c['value']:.3g} (bound {c['bound']:.3g})")

# %%
fig, ax = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
ax[0].plot(ts["t"], ts["x1"], label="C_b = x1")
ax[0].plot(ts["t"], ts["y_d"], "--", label="y_d")
ax[0].plot(ts["t"], ts["x1_hat"], ":", label="x1_hat")
ax[0].set_ylabel("mol/L")
ax[0].legend()
ax[1].plot(ts["t"], ts["e1"])
eps = run.scenario["observer"]["eps"]
ax[1].axhspan(-eps, eps, alpha=0.2, label="±ε")
ax[1].set_ylabel("e1")
ax[1].legend()
ax[2].plot(ts["t"], ts["u"], label="u (Q_bf, L/min)")
ax[2].plot(ts["t"], ts["u_nc"], alpha=0.5, label="u_nc")
ax[2].set_ylim(-0.05, 0.25)
ax[2].set_xlabel("t (min)")
ax[2].legend()
fig.tight_layout()

# %% [markdown]
# The CLI's figures (Figures 2 and 4 of the paper) are one call away:

# %%
out = ROOT / "target" / "notebook"
print([Path(p).name for p in run.figures(out / "case2")])

# %% [markdown]
# ## Change a gain
# `load_scenario` gives the scenario as a dict with every default filled in; change a field and
# run it. Here k_c2 (Table 1: 0.4) is doubled and halved.

# %%
base = dzctl.load_scenario(CASE2)
fig, ax = plt.subplots(figsize=(8, 3))
for k_c2 in (0.2, 0.4, 0.8):
    d = dzctl.load_scenario(CASE2)
    d["controller"]["k_c2"] = k_c2
    r = dzctl.run(d)
    m = r.metrics
    print(f"k_c2 = {k_c2}: max |e1| settled {m['max_abs_e1_settled']:.2e}, "
          f"u total variation {m['u_total_variation']:.3f}")
    ax.plot(r.timeseries["t"], r.timeseries["u"], label=f"k_c2 = {k_c2}")
ax.set_xlabel("t (min)")
ax.set_ylabel("u")
ax.legend()

# %% [markdown]
# ## A small sweep
# 16 runs of a shortened case 2 with the true A_cbi and τ_v drawn (the controller keeps the
# nominal model). `dzctl.sweep(..., client=dask_client)` runs the same on a Dask cluster.

# %%
spec = {
    "name": "notebook",
    "base": str(CASE2),
    "runs": 16,
    "seed": 3,
    "output_dt": 0.01,
    "set": {"simulation": {"horizon": 6.0}, "plant": {"c_im": 3.0, "v_m": 2.0}},
    "vary": [
        {"field": "plant.a_cbi", "dist": "uniform", "low": 0.0, "high": 0.3},
        {"field": "plant.tau_v", "dist": "normal", "mean": 0.1, "std": 0.01, "low": 0.05},
    ],
}
res = dzctl.sweep(spec)
df = res.to_pandas() if __import__("importlib").util.find_spec("pandas") else None
runs = res.runs
print(res, "claims held:", {c["id"]: c["fraction"] for c in res.summary["claims"]})
fig, ax = plt.subplots(figsize=(6, 3))
ax.scatter(runs["plant.a_cbi"], runs["max_abs_tracking_settled"], c=runs["plant.tau_v"])
ax.set_xlabel("A_cbi")
ax.set_ylabel("max |x1 - y_d| settled")

# %% [markdown]
# ## Close the loop around a plant written in Python
# `Controller.step` is the sampled-data controller of dzctl-core. The plant here is the
# batch reactor of eqs. (98)–(101) written in numpy and integrated by RK4 under a zero-order
# hold; the controller is told only the nominal C_bi and volume.

# %%
ctrl = dzctl.Controller.from_scenario(CASE2)
p = base["plant"]
Ts, horizon, t_close = 0.01, 12.0, base["open_loop"]["duration"]


def reactor(t, x, u):
    """Eqs. (98)-(101): x = (C_b, Q_bf, v); C_bi varies sinusoidally around its mean."""
    c_b, q, v = x
    c_bi = p["c_bi_mean"] * (1 + p["a_cbi"] * np.sin(2 * np.pi * t / p["tau_cbi"]))
    return np.array([q / v * (c_bi - c_b), (u - q) / p["tau_v"], q])


def command(t):
    return float(np.interp(t, ts["t"], ts["r"]))  # the scenario's command, from the run above


x = np.array([p["c_b0"], p["q_bf0"], p["v0"]])
log = []
for k in range(int(round(horizon / Ts)) + 1):
    t = k * Ts
    if t >= t_close and ctrl.mode == "manual":
        ctrl.set_mode("auto")
    f_1a = -(3.0 - x[0]) / 2.0  # known model: C_im = 3 mol/L, v_m = 2 L (eq. 100)
    out = ctrl.step(x[0], command(t), f_1a, 0.0 if k == 0 else Ts)
    log.append((t, x[0], out["y_d"], out["u"]))
    h = Ts / 10
    for j in range(10):  # RK4 with the input held
        tj = t + j * h
        k1 = reactor(tj, x, out["u"])
        k2 = reactor(tj + h / 2, x + h / 2 * k1, out["u"])
        k3 = reactor(tj + h / 2, x + h / 2 * k2, out["u"])
        k4 = reactor(tj + h, x + h * k3, out["u"])
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
log = np.array(log)
err = np.abs(log[:, 1] - log[:, 2])[log[:, 0] >= t_close + 1.0]
print(f"Python plant, dzctl controller: max |x1 - y_d| after settling = {err.max():.2e} mol/L")
assert np.all((log[:, 3] >= 0.0) & (log[:, 3] <= 0.2))

fig, ax = plt.subplots(figsize=(8, 3))
ax.plot(log[:, 0], log[:, 1], label="x1 (Python plant)")
ax.plot(log[:, 0], log[:, 2], "--", label="y_d")
ax.set_xlabel("t (min)")
ax.legend()
