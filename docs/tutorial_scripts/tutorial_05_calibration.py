"""
5. Calibrating a record
=======================

``calibrate`` fits each follower of an observed record to the model, with
confidence intervals, and warns when the fit cannot be trusted. We make a
record whose truth we know (a simulation with measurement noise added), fit it,
check that the intervals hold the truth, and then fit a record the model cannot
explain, to read the warnings.
"""

# %%
# A record with a known truth
# ---------------------------
# Two followers behind a leader that slows down and speeds up twice, sampled at
# 10 Hz for 150 s, with 5 cm of noise on the positions and 5 cm/s on the speeds
# (about what a good radar and GPS give).
import matplotlib.pyplot as plt
import numpy as np

import ccfm

truth = [{"alpha": 0.12, "tau": 0.5}, {"alpha": 0.15, "tau": 0.35}]


def record(lag=0.0, noise=0.05, seed=11):
    s = ccfm.build(m=2.0, l=1.0, leader={"speed": 20.0, "profile": "sine", "amplitude": 2.0, "period": 40.0},
                   simulation={"duration": 150.0, "step": 0.01, "sample_every": 0.1},
                   vehicles=[dict(v, headway=30.0, actuator_lag=lag) for v in truth])
    tr = ccfm.simulate(s)
    rng = np.random.default_rng(seed)
    x = tr.position + rng.normal(0.0, noise, tr.position.shape)
    u = tr.speed + rng.normal(0.0, noise, tr.speed.shape)
    return [{"time_s": tr.time, "leader_position_m": x[:, k - 1], "leader_speed_mps": u[:, k - 1],
             "follower_position_m": x[:, k], "follower_speed_mps": u[:, k]} for k in (1, 2)]


doc, fits = ccfm.calibrate(record())
for v, t in zip(doc["vehicles"], truth):
    (a_lo, a_hi), (t_lo, t_hi) = v["ci"]["alpha"], v["ci"]["tau"]
    print(f"{v['label']}: alpha {v['alpha']:.4f} in [{a_lo:.4f}, {a_hi:.4f}] (truth {t['alpha']}), "
          f"tau {v['tau']:.4f} in [{t_lo:.4f}, {t_hi:.4f}] s (truth {t['tau']}); "
          f"spacing RMSE {v['rmse_spacing_m'] * 100:.1f} cm")
    # The intervals are 95% ones: each holds its truth in 19 fits of 20. This record's
    # seed is fixed, so the check is deterministic; another seed may miss one in twenty.
    for key in ("alpha", "tau"):
        lo, hi = v["ci"][key]
        assert lo <= t[key] <= hi, (key, lo, hi)
print("warnings:", doc["warnings"] or "none")

# %%
# The fitted driver, and what the model says of it: each follower's regime at its
# observed mean speed and spacing, taken as an equilibrium.
for v in doc["vehicles"]:
    r = v["regime"]
    print(f"{v['label']}: at {r['speed_mps']:.2f} m/s and {r['headway_m']:.2f} m, "
          f"kappa beta* tau = {r['beta_tau']:.3f}; "
          f"locally stable {r['locally_stable']}, non-oscillatory {r['non_oscillatory']}, "
          f"string stable {r['string_stable']}")

fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
for label, f in fits.items():
    axes[0].plot(f["time_s"], f["observed_spacing_m"], ".", ms=1.5, label=f"{label} observed")
    axes[0].plot(f["time_s"], f["fitted_spacing_m"], "-", lw=1, label=f"{label} fitted")
    axes[1].plot(f["time_s"], f["observed_spacing_m"] - f["fitted_spacing_m"], lw=0.8, label=label)
axes[0].set_ylabel("spacing (m)")
axes[1].set(xlabel="time (s)", ylabel="residual (m)")
axes[0].legend(fontsize=7, ncol=2)
fig.tight_layout()

# %%
# A record the model cannot explain
# ---------------------------------
# The same drivers with a 0.6 s actuator lag (the car reaches the commanded
# acceleration only through T a' = a_cmd - a), recorded with 1 cm of noise
# (5 cm would hide a misfit of this size). Fitted with alpha and tau alone,
# the residuals are no longer noise: they are correlated in time and well above
# the record's noise level, and ``calibrate`` says so. Fitting the lag too
# (``fit=("alpha", "tau", "actuator_lag")``) brings the residuals back to the
# noise.
lagged = record(lag=0.6, noise=0.01)
doc_wrong, _ = ccfm.calibrate(lagged)
print("alpha, tau only:")
for v in doc_wrong["vehicles"]:
    print(f"  {v['label']}: RMSE {v['rmse_spacing_m'] * 100:.1f} cm, lag-1 autocorrelation "
          f"{v['residual_autocorrelation']:.2f}; {'; '.join(v['warnings'])}")
assert all(any("not noise" in w or "noise-like" in w for w in v["warnings"]) for v in doc_wrong["vehicles"])

doc_lag, _ = ccfm.calibrate(lagged, fit=("alpha", "tau", "actuator_lag"))
print("with the lag:")
for v in doc_lag["vehicles"]:
    print(f"  {v['label']}: lag {v['actuator_lag']:.3f} s, RMSE {v['rmse_spacing_m'] * 100:.1f} cm")
    lo, hi = v["ci"]["actuator_lag"]
    assert lo <= 0.6 <= hi
    assert v["rmse_spacing_m"] < 0.5 * min(w["rmse_spacing_m"] for w in doc_wrong["vehicles"])
