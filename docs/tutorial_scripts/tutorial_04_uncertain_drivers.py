"""
4. Uncertain drivers
====================

Real drivers are not the paper's: their sensitivity and delay vary from car to
car and from day to day. Given ranges (intervals) or distributions for them,
``robust`` says what holds for every driver in the ranges, how likely each
criterion fails, and which parameter drives the failure. Here each of those
numbers is checked by a second computation.
"""

# %%
# The platoon
# -----------
# The paper's four followers with +-20% on every alpha and tau (vehicle 3's delay
# shortened to 0.35 s, so that the nominal platoon is stable). Any number in a
# scenario may be an interval ``{ min, max }`` (uniform in Monte Carlo) or a
# distribution (``normal``, ``lognormal``, ``truncated_normal``); every command
# but ``robust`` uses the nominal value.
import math

import matplotlib.pyplot as plt
import numpy as np

import ccfm

text = """
m = 2.0
l = 1.0
[leader]
speed = 10.0
[[vehicle]]
alpha = { min = 0.4, max = 0.6 }
tau = { min = 0.4, max = 0.6 }
headway = 20.0
[[vehicle]]
alpha = { min = 0.48, max = 0.72 }
tau = { min = 0.32, max = 0.48 }
headway = 20.0
[[vehicle]]
alpha = { min = 0.56, max = 0.84 }
tau = { min = 0.28, max = 0.42 }
headway = 20.0
[[vehicle]]
alpha = { min = 0.64, max = 0.96 }
tau = { min = 0.24, max = 0.36 }
headway = 20.0
"""
s = ccfm.from_toml(text)
doc, draws = ccfm.robust(s, samples=20000, seed=7)
wc = doc["worst_case"]
print("guaranteed stable over the ranges:", wc["locally_stable"])
print("worst kappa beta* tau =", round(wc["beta_tau_max"], 4), "at vehicle", wc["critical_vehicle"])

# %%
# The worst case is a corner
# --------------------------
# g tau = kappa alpha U^m tau / b^l grows with alpha and with tau, so its
# largest value over the box is at the largest alpha and tau of some vehicle:
# no search is needed, and ccfm's worst case is exact (``exact: true``).
U, b = 10.0, 20.0
corners = [a * U**2 / b * t for a, t in ((0.6, 0.6), (0.72, 0.48), (0.84, 0.42), (0.96, 0.36))]
print("largest g tau per vehicle:", np.round(corners, 4))
assert wc["exact"] and abs(wc["beta_tau_max"] - max(corners)) < 1e-12
assert wc["locally_stable"] == (max(corners) < math.pi / 2)

# %%
# How likely is a failure?
# ------------------------
# ``probability`` gives each failure's Monte Carlo estimate with a 95% Wilson
# interval. Two checks: every draw's verdict is the closed form applied to that
# draw's numbers (the drawn values are in ``draws``), and a Monte Carlo of our
# own, with numpy's generator, lands within the sampling error.
p = doc["probability"]["locally_unstable"]
print(f"P(locally unstable) = {p['estimate']:.4f}, 95% interval [{p['ci_low']:.4f}, {p['ci_high']:.4f}]")
g_tau = np.stack([draws[f"vehicle.{i}.alpha"] * U**2 / b * draws[f"vehicle.{i}.tau"] for i in range(1, 5)])
assert np.array_equal(draws["locally_unstable"] == 1, np.any(g_tau >= math.pi / 2, axis=0))

rng = np.random.default_rng(2026)
n = 200000
box = [((0.4, 0.6), (0.4, 0.6)), ((0.48, 0.72), (0.32, 0.48)),
       ((0.56, 0.84), (0.28, 0.42)), ((0.64, 0.96), (0.24, 0.36))]
ours = np.zeros(n, dtype=bool)
for (a_lo, a_hi), (t_lo, t_hi) in box:
    ours |= rng.uniform(a_lo, a_hi, n) * U**2 / b * rng.uniform(t_lo, t_hi, n) >= math.pi / 2
q = ours.mean()
sigma = math.sqrt(q * (1 - q) / n + p["estimate"] * (1 - p["estimate"]) / 20000)
print(f"numpy's own Monte Carlo: {q:.4f} (difference {abs(q - p['estimate']) / sigma:.1f} standard errors)")
assert abs(q - p["estimate"]) < 4 * sigma

# %%
# What drives it
# --------------
# ``sensitivity`` holds each uncertain key's first-order Sobol index for each
# failure: the share of the failure indicator's variance that key explains
# alone. The figure shows the failure probability against the key with the
# largest index, from the draws in ten equal-count bins.
idx = doc["sensitivity"]["locally_unstable"]
ranked = sorted(idx.items(), key=lambda kv: -kv[1]["index"])
for key, v in ranked[:4]:
    print(f"  {key}: {v['index']:.3f} +- {v['stderr']:.3f}")
top = ranked[0][0]
order = np.argsort(draws[top])
bins = np.array_split(order, 10)
centres = [draws[top][i].mean() for i in bins]
rates = [draws["locally_unstable"][i].mean() for i in bins]
fig, ax = plt.subplots(figsize=(6, 3.6))
ax.plot(centres, rates, "o-")
ax.set(xlabel=top, ylabel="P(locally unstable)", title=f"failure against its main driver, {top}")
fig.tight_layout()
# The failure probability must rise across the driver's range: a larger alpha or tau only raises g tau.
assert rates[-1] > rates[0]
