"""
2. Your own platoon
===================

Six cars at motorway speed, with a reaction delay of 0.8 s: which sensitivity is
safe, how fast does each car settle, does a disturbance grow down the platoon,
and what happens when the leader brakes hard? Each answer of the linear analysis
is checked against a simulation of the nonlinear model.
"""

# %%
# Choosing the sensitivity
# ------------------------
# We take the GHR law with m = 0 and l = 1 (the acceleration grows with the
# relative speed and falls with the spacing), a delay of 0.8 s, a speed of
# 25 m/s and 30 m headways. ``ccfm.design`` gives the sensitivity ranges: below
# the first bound the car settles without oscillating, below the second no
# disturbance is amplified down the platoon, below the third it is stable.
import math

import matplotlib.pyplot as plt
import numpy as np

import ccfm

tau, U, b = 0.8, 25.0, 30.0
d = ccfm.design(tau, U, b, m=0.0, l=1.0)
print({k: round(d[k], 4) for k in ("non_oscillatory_alpha_max", "string_stable_alpha_max", "stable_alpha_max")})
# With m = 0, l = 1 the gain is g = alpha / b, so the bounds are b/(e tau), b/(2 tau), pi b/(2 tau).
assert abs(d["non_oscillatory_alpha_max"] - b / (math.e * tau)) < 1e-9
assert abs(d["string_stable_alpha_max"] - b / (2 * tau)) < 1e-9
assert abs(d["stable_alpha_max"] - math.pi * b / (2 * tau)) < 1e-9


def platoon(alpha, leader, duration=120.0, perturbation=None):
    sim = {"duration": duration, "step": 0.01, "sample_every": 0.05}
    if perturbation:
        sim["perturbation"] = perturbation
    return ccfm.build(m=0.0, l=1.0, leader=leader, simulation=sim,
                      vehicles=[{"alpha": alpha, "tau": tau, "headway": b, "count": 6}])


# %%
# How fast: the rate against a simulation
# ---------------------------------------
# A calm design (alpha at 80% of the non-oscillatory bound) and a nervous one
# (alpha = 30, between the string-stability and stability bounds). The first
# car is kicked by -0.5 m/s behind a steady leader; its relative speed then
# obeys the linearised equation, so it decays as exp(-rate t) once the kick has
# passed. The slope of log|v_1| fitted over the simulation is that rate.
#
# There is a catch, and it is the point of the GHR law: any spacing with equal
# speeds is an equilibrium, and the kick moves car 1 to another one (with m = 0
# the law conserves u - alpha ln h, so ``analyze`` knows where: its
# ``operating_range.final_spacing``). The decay is the rate at that spacing,
# not at the nominal 30 m.
calm, nervous = 0.8 * d["non_oscillatory_alpha_max"], 30.0
steady = {"speed": U, "profile": "constant"}
kick = {"vehicle": 1, "speed": -0.5}
s_calm = platoon(calm, steady, duration=40.0, perturbation=kick)
a = ccfm.analyze(s_calm)
nominal_rate = a["vehicles"][0]["convergence_rate"]
h1 = a["platoon"]["operating_range"]["final_spacing"][0]
rate = ccfm.convergence_rate(calm / h1, tau)
tr = ccfm.simulate(s_calm)
v1 = np.abs(tr.relative_speed[:, 1])
window = (v1 < 1e-3) & (v1 > 1e-9) & (tr.time > 2.0)
slope = np.polyfit(tr.time[window], np.log(v1[window]), 1)[0]
print(f"calm: {a['vehicles'][0]['regime']}; rate at the nominal 30 m {nominal_rate:.4f} 1/s, "
      f"at the settled {h1:.3f} m {rate:.4f} 1/s; simulated {-slope:.4f} 1/s")
# The fit sees the slowest root alone once the faster real one (rate ~2.5 1/s)
# has decayed: 1e-3 leaves room for the sampling and the fit, not for a wrong rate.
assert abs(-slope - rate) < 1e-3 * rate
assert abs(-slope - nominal_rate) > 0.05 * nominal_rate
print(f"settled spacing {h1:.4f} m, simulated {tr.headway[-1, 1]:.4f} m")
assert abs(tr.headway[-1, 1] - h1) < 1e-6 * h1

# %%
# Does a disturbance grow down the platoon?
# -----------------------------------------
# The leader dips by 3 m/s for 5 s. A string-stable platoon passes the dip on
# with a smaller peak at every car; a string-unstable one amplifies it, car by
# car, as the transfer function's peak gain says.
dip = {"speed": U, "profile": "dip", "depth": 3.0, "time": 5.0, "duration": 5.0}
fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
for ax, alpha, name in ((axes[0], calm, "calm"), (axes[1], nervous, "nervous")):
    s = platoon(alpha, dip, duration=80.0)
    verdict = ccfm.analyze(s)["platoon"]
    tr = ccfm.simulate(s)
    peaks = np.nanmax(np.abs(tr.speed[:, 1:] - U), axis=0)
    for i in range(1, 7):
        ax.plot(tr.time, tr.speed[:, i], lw=1, label=f"car {i}")
    ax.set(title=f"{name}: alpha = {alpha:.1f}, string stable: {verdict['string_stable']}", xlabel="time (s)")
    print(name, "peak speed deviations, car 1 to 6:", np.round(peaks, 3))
    growing = np.all(np.diff(peaks) > 0)
    assert growing == (not verdict["string_stable"])
axes[0].set_ylabel("speed (m/s)")
axes[1].legend(fontsize=7)
fig.tight_layout()

# %%
# A braking leader
# ----------------
# The leader brakes from 25 to 18 m/s at once. With m = 0 the law conserves
# u_i - kappa alpha_i ln(h_i(t - tau_i)), so each car's spacing at the new speed
# is known before the run: h = b exp((18 - 25) / alpha). ``analyze`` reports it
# under ``operating_range`` (the spacing the run settles to, and the verdicts
# there), and the simulation ends there.
brake = {"speed": 18.0, "profile": "step", "initial_speed": U, "time": 5.0}
s = platoon(calm, brake, duration=150.0)
op = ccfm.analyze(s)["platoon"]["operating_range"]
tr = ccfm.simulate(s)
predicted = b * math.exp((18.0 - U) / calm)
print(f"settled spacing: predicted {predicted:.3f} m, analyze {op['final_spacing'][0]:.3f} m, "
      f"simulated {tr.headway[-1, 1]:.3f} m; closest approach {np.nanmin(tr.headway[:, 1:]):.2f} m")
assert abs(op["final_spacing"][0] - predicted) < 1e-9 * predicted
assert abs(tr.headway[-1, 1] - predicted) < 1e-6 * predicted

# %%
# Braking to 10 m/s is another matter: the settled spacing would be
# b exp(-15 / alpha) = 7.7 m, and on the way there the second car runs into the
# first. The model breaks down at a collision, so ccfm stops the run there, says
# when, which car and why, and keeps what it computed up to then (a warning
# here; ``check=True`` raises ``ccfm.SimulationStopped`` instead).
hard = dict(brake, speed=10.0)
tr = ccfm.simulate(platoon(calm, hard, duration=150.0))
print(tr.status, "at", round(tr.time[-1], 2), "s; closest approach", round(float(np.nanmin(tr.headway[:, 1:])), 3), "m")
assert tr.status == "collision"
try:
    ccfm.simulate(platoon(calm, hard, duration=150.0), check=True)
    raise AssertionError("a collision must raise with check=True")
except ccfm.SimulationStopped as stop:
    print("check=True:", stop)
