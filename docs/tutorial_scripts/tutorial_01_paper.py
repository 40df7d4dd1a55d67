"""
1. The paper in ten minutes
===========================

The paper (G. K. Kamath, K. Jagannathan, G. Raina, "Stability, convergence and
Hopf bifurcation analyses of the classical car-following model") studies four
cars behind a leader under the Gazis-Herman-Rothery law. This tutorial asks its
questions of that platoon and checks every answer by a second route: the
characteristic equation itself, and a simulation of the nonlinear model.

Run it yourself with ``PYTHONPATH=build/python /usr/bin/python3 THIS_FILE``.
"""

# %%
# The platoon
# -----------
# ``ccfm.default()`` is the paper's platoon, the one ``ccfm analyze`` reads when
# given no file: m = 2, l = 1, the leader's final speed U = 10 m/s, and four
# followers with headways of 20 m. Vehicle 3's delay is pi/7 s, the critical one.
import math

import matplotlib.pyplot as plt
import numpy as np

import ccfm

s = ccfm.default()
doc = ccfm.analyze(s)
for v in doc["vehicles"]:
    print(f"vehicle {v['index']}: alpha {v['alpha']}, tau {v['tau']:.4f} s, kappa beta* tau = {v['beta_tau']:.4f}, "
          f"{v['regime']}")

# %%
# Every verdict is a statement about g tau = kappa beta* tau, where
# beta* = alpha U^m / b^l. Computed by hand for each follower, it is the number
# ccfm reports, and the thresholds are 1/e (non-oscillatory), 1/2 (string
# stable) and pi/2 (locally stable).
U, b, m, l = 10.0, 20.0, 2.0, 1.0
for v in doc["vehicles"]:
    g_tau = v["alpha"] * U**m / b**l * v["tau"]
    assert abs(g_tau - v["beta_tau"]) < 1e-12 * g_tau
    assert v["locally_stable"] == (g_tau < math.pi / 2 * (1 - 1e-12))
    assert v["string_stable"] == (g_tau <= 0.5)
    assert v["non_oscillatory"] == (g_tau <= 1 / math.e)
print("critical vehicle:", doc["platoon"]["critical_vehicle"])

# %%
# The roots behind the verdicts
# -----------------------------
# Follower i's characteristic equation is lambda + g e^(-lambda tau) = 0. ccfm
# solves it exactly with the Lambert W function. Here is the check: the residual
# of each root it returns. The rightmost root's real part is the rate of
# convergence with its sign changed.
v1 = doc["vehicles"][0]
g, tau = v1["beta_tau"] / v1["tau"], v1["tau"]
roots = ccfm.characteristic_roots(g, tau, [0, -1, 1, -2, 2, 3])
for lam in roots:
    residual = abs(lam + g * np.exp(-lam * tau))
    print(f"lambda = {lam.real:+.4f} {lam.imag:+.4f}i   residual {residual:.1e}")
    assert residual < 1e-10 * g
assert abs(-max(r.real for r in roots) - v1["convergence_rate"]) < 1e-12

# %%
# The paper's "0.45" is past the boundary
# ---------------------------------------
# The paper sets vehicle 3's delay to 0.45 s and calls the platoon stable. The
# critical delay is tau_cr = pi / (2 kappa beta*) = pi/7 = 0.4488 s, so at 0.45 s
# vehicle 3 is (just) unstable, and the gain at which it loses stability is
# kappa_cr = pi / (2 beta* tau) = 0.997.
past = ccfm.analyze(ccfm.default({"vehicle.3.tau": 0.45}))["vehicles"][2]
beta3 = 0.7 * U**m / b**l
print(f"tau = 0.45 s: {past['regime']}; kappa_cr = {past['kappa_cr']:.4f}, tau_cr = {past['tau_cr']:.4f} s")
assert not past["locally_stable"]
assert abs(past["tau_cr"] - math.pi / (2 * beta3)) < 1e-12
assert abs(past["kappa_cr"] - math.pi / (2 * beta3 * 0.45)) < 1e-12

# %%
# A simulation of the nonlinear model
# -----------------------------------
# The analysis is linear. ``ccfm.simulate`` integrates the nonlinear delay
# equations (RK4 on a 0.01 s step, 400 s). The paper expects vehicle 3, at its
# critical delay, to settle on a limit cycle. It does not: with m != 0 every
# spacing with equal speeds is an equilibrium, so the oscillation drifts the
# headway and dies out. Vehicle 3 ends far from its nominal 20 m.
tr = ccfm.simulate(s)
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.6))
for i in range(1, 5):
    ax1.plot(tr.time, tr.speed[:, i], label=f"vehicle {i}")
    ax2.plot(tr.time, tr.headway[:, i], label=f"vehicle {i}")
ax1.set(xlabel="time (s)", ylabel="speed (m/s)", xlim=(0, 100))
ax2.set(xlabel="time (s)", ylabel="headway (m)")
ax1.legend(fontsize=8)
fig.tight_layout()

final3 = tr.headway[-1, 3]
print(f"vehicle 3's final headway: {final3:.2f} m (nominal 20 m)")
assert final3 > 25.0
# The run has settled: every relative speed is small at the end.
assert np.nanmax(np.abs(tr.relative_speed[-1, 1:])) < 0.01

# %%
# Where next: tutorial 2 asks the same questions of a platoon of your own, and
# :doc:`../mathematics` derives each threshold.
