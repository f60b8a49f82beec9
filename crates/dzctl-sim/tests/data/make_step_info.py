"""Writes step_info_cases.json: a few sampled step responses and python-control's step_info of
each, the reference for crates/dzctl-sim/tests/performance_metrics.rs.

    python3 -m venv /tmp/pc && /tmp/pc/bin/pip install control numpy scipy
    /tmp/pc/bin/python crates/dzctl-sim/tests/data/make_step_info.py

python-control measures a response from zero at t = 0; dzctl's step_metrics measures the change
y - y0 from the step time. A case with a step at t_step and an initial value y0 is therefore given
to python-control as (t - t_step, y - y0), computed here in float64 exactly as the Rust side does.
"""

import json
import os

import control
import numpy as np


def case(name, t, y, t_step=0.0, band=0.02, rise=(0.1, 0.9)):
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    i0 = int(np.searchsorted(t, t_step, side="left"))
    tw, yw = t[i0:], y[i0:]
    info = control.step_info(yw - yw[0], tw - t_step,
                             SettlingTimeThreshold=band, RiseTimeLimits=rise)
    return {
        "name": name,
        "t": t.tolist(),
        "y": y.tolist(),
        "t_step": t_step,
        "settling_band": band,
        "rise_limits": list(rise),
        "python_control_version": control.__version__,
        "step_info": {k: float(v) for k, v in info.items()},
    }


cases = []

# 1. Underdamped second order, zeta = 0.3, w_n = 2, uniform grid (step_response).
sys2 = control.tf([4.0], [1.0, 1.2, 4.0])
t = np.linspace(0.0, 20.0, 801)
_, y = control.step_response(sys2, t)
cases.append(case("second_order_zeta0.3", t, y))

# 2. Non-minimum phase (-s + 1)/(s^2 + s + 1), scaled by -2.5 (a falling step with
#    undershoot), offset y0 = 0.7, step at t = 3, 5 % band, 5-95 % rise.
sys3 = control.tf([-1.0, 1.0], [1.0, 1.0, 1.0])
tt = np.linspace(0.0, 15.0, 601)
_, yy = control.step_response(sys3, tt)
t = np.concatenate([np.linspace(0.0, 3.0, 31)[:-1], 3.0 + tt])
y = np.concatenate([np.full(30, 0.7), 0.7 - 2.5 * yy])
cases.append(case("nonminimum_phase_falling_offset", t, y, t_step=3.0, band=0.05,
                  rise=(0.05, 0.95)))

# 3. First order, tau = 0.7, on a non-uniform grid (denser early), analytic.
s = np.linspace(0.0, 1.0, 400)
t = 8.0 * s ** 2
y = 2.0 * (1.0 - np.exp(-t / 0.7))
cases.append(case("first_order_nonuniform", t, y))

# 4. A noisy damped oscillation on a random (seeded) non-uniform grid.
rng = np.random.default_rng(20211)
t = np.cumsum(rng.uniform(0.005, 0.03, 700))
t = t - t[0]
y = 1.0 - np.exp(-0.8 * t) * np.cos(3.0 * t) + 0.003 * rng.standard_normal(t.size)
cases.append(case("noisy_oscillation_random_grid", t, y))

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "step_info_cases.json")
with open(out, "w") as f:
    json.dump(cases, f)
for c in cases:
    print(c["name"], {k: round(v, 6) for k, v in c["step_info"].items()})
