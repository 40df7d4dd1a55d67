"""
3. Past the boundary
====================

The linear analysis says where a platoon loses stability. What happens past that
point is nonlinear: the oscillation may settle on a cycle whose size grows
smoothly (supercritical), jump to a large one (subcritical), or, for the GHR law
with m != 0, there may be no cycle at all. ccfm answers with the Hopf normal form
(``hopf``), simulations across the boundary (``bifurcation``) and the branch of
periodic orbits itself (``orbits``); here the three are checked against each other.
"""

# %%
# The paper's platoon: no limit cycle
# -----------------------------------
# The paper expects a limit cycle past kappa_cr. Under the GHR law with m != 0
# every spacing with equal speeds is an equilibrium, and the oscillation moves
# the platoon along that continuum instead: ``hopf`` calls the point elliptic,
# and the headway drifts.
import math

import matplotlib.pyplot as plt
import numpy as np

import ccfm

h = ccfm.hopf(ccfm.default())
print(h["classification"], "at kappa_cr =", round(h["kappa_cr"], 6), "; the headway drifts:", h["headway_drifts"])
print(h["explanation"][:300], "...")
assert h["classification"] == "elliptic"
# The boundary is the linear analysis's: kappa_cr = pi / (2 beta* tau) for the critical vehicle.
v3 = ccfm.analyze(ccfm.default())["vehicles"][2]
assert abs(h["kappa_cr"] - math.pi / (2 * v3["beta_tau"])) < 1e-9

# %%
# A law with a spacing policy: a real cycle
# -----------------------------------------
# One IDM driver (0.3 s reaction delay) behind a leader at 20 m/s has an
# isolated equilibrium, and past kappa_cr a stable cycle: the Hopf point is
# supercritical, and the normal form predicts the relative speed's amplitude
# A = K sqrt(kappa - kappa_cr) near it.
s = ccfm.from_toml("""
[model]
law = "idm"
[leader]
speed = 20
[[vehicle]]
a_max = 1.2
b_comf = 1.8
v0 = 30
time_headway = 1.2
s0 = 3
tau = 0.3
[simulation]
duration = 600
step = 0.01
window = 20
""")
h = ccfm.hopf(s)
kc, K = h["kappa_cr"], h["amplitude_coefficient"]
print(f"{h['classification']} at kappa_cr = {kc:.6f}, period {h['period']:.4f} s, K = {K:.4f} m/s")
assert h["classification"] == "supercritical" and h["limit_cycle_side"] == "above"

# %%
# The branch of periodic orbits
# -----------------------------
# ``ccfm.orbits`` starts at the Hopf point and continues the cycles in kappa by
# collocation, each with its Floquet multipliers (stable when every nontrivial
# one is inside the unit circle). Near the Hopf point its amplitudes must agree
# with the normal form, to within a relative error that shrinks like
# kappa - kappa_cr.
o = ccfm.orbits(s, steps=20)
pts = o["points"][1:]
kappa = np.array([p["parameter"] for p in pts])
amp = np.array([p["relative_speed_amplitude_mps"] for p in pts])
print(f"{len(pts)} orbits from kappa {kappa[0]:.4f} to {kappa[-1]:.4f}, all stable: {all(p['stable'] for p in pts)}")
for k, a in list(zip(kappa, amp))[:3]:
    eps = k - kc
    rel = abs(a - K * math.sqrt(eps)) / a
    print(f"  kappa - kappa_cr = {eps:.4f}: orbit {a:.5f} m/s, normal form {K * math.sqrt(eps):.5f} m/s ({rel:.2%})")
    # O(eps): measured 0.22 times eps / kappa_cr here; half of it leaves room, not a wrong order.
    assert rel < 0.5 * eps / kc
assert abs(o["points"][0]["period_s"] - h["period"]) < 1e-9 * h["period"]

# %%
# Simulations on the branch
# -------------------------
# A simulation finds the stable cycle only after its transient has died, but it
# is an independent route to the same number: ``ccfm.bifurcation`` runs the
# model from a small kick at each kappa and measures the amplitude over the
# final window. At the branch's kappas the two agree to the simulation's
# accuracy (RK4 on a 0.01 s step over 600 s).
sims = ccfm.bifurcation(s, kappa[[1, 5, 9]])
for k, a_sim in zip(sims["kappa"], sims["window_amplitude"]):
    a_orb = amp[np.argmin(abs(kappa - k))]
    print(f"  kappa {k:.4f}: simulated {a_sim:.5f} m/s, orbit {a_orb:.5f} m/s")
    assert abs(a_sim - a_orb) < 1e-3 * a_orb

fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(kappa, amp, "-", color="C0", label="stable orbits (collocation)")
grid = np.linspace(kc, kappa[-1], 100)
ax.plot(grid, K * np.sqrt(grid - kc), "--", color="C1", label="normal form K sqrt(kappa - kappa_cr)")
ax.plot(sims["kappa"], sims["window_amplitude"], "o", color="C2", label="simulations")
ax.axvline(kc, color="0.6", lw=0.8)
ax.set(xlabel="kappa", ylabel="relative speed amplitude (m/s)", title="IDM follower past its Hopf point")
ax.legend(fontsize=8)
fig.tight_layout()
