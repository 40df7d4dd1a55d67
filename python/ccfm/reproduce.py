"""Make every figure of the paper, reproduced and corrected, into one directory
with an index.html: figures with captions and, per checked claim of the paper,
what the paper says and what ccfm finds."""
from __future__ import annotations

import html
import math
import os
import pathlib
import shutil
import signal
import sys
import tempfile
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

import ccfm
from . import figures as F
from ._ccfm import InputError


# Signals received by `python3 -m ccfm` (its handlers append here).
STOP_REQUESTED: list[int] = []


def _say(progress: bool, msg: str) -> None:
    if progress:
        print(f"reproduce: {msg}", file=sys.stderr, flush=True)


def reproduce(out: str = "results", progress: bool = True) -> dict:
    """Make every figure, its CSV and index.html in ``out``.

    Everything is made in a staging directory beside ``out`` and moved in only
    when complete (index.html last, with signals held off), so an interrupted
    or failed run leaves ``out`` as it was. Raises InputError when ``out`` is
    not a directory that can be written."""
    out = os.path.abspath(out)
    if os.path.exists(out) and not os.path.isdir(out):
        raise InputError(f"--out {out}: exists and is not a directory")
    parent = os.path.dirname(out)
    try:
        os.makedirs(parent, exist_ok=True)
        stage = tempfile.mkdtemp(prefix="." + os.path.basename(out) + ".partial-", dir=parent)
    except OSError as e:
        raise InputError(f"--out {out}: cannot write there ({e.strerror})") from None
    try:
        result = _make_all(stage, progress)
        if STOP_REQUESTED:  # a signal whose KeyboardInterrupt was swallowed on the way
            raise KeyboardInterrupt
        _check_parent_alive()
        _move_into(stage, out)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
    _say(progress, f"wrote {os.path.join(out, 'index.html')}")
    return result


def _check_parent_alive() -> None:
    """Started by ``ccfm reproduce`` (CCFM_PARENT_PID set): publish nothing once
    that process is gone (a SIGKILL it could not forward), whatever the signals did."""
    parent = os.environ.get("CCFM_PARENT_PID")
    if parent and parent.isdigit() and os.getppid() != int(parent):
        raise KeyboardInterrupt


def _move_into(stage: str, out: str) -> None:
    """Renames the staged files into ``out`` (same file system), index.html last,
    with SIGINT and SIGTERM blocked so that the set is not cut in half."""
    blocked = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
    try:
        try:
            os.makedirs(out, exist_ok=True)
        except OSError as e:
            raise InputError(f"--out {out}: cannot create the directory ({e.strerror})") from None
        names = sorted(os.listdir(stage), key=lambda n: n == "index.html")
        for name in names:
            try:
                os.replace(os.path.join(stage, name), os.path.join(out, name))
            except OSError as e:
                raise InputError(f"--out {out}: cannot write {name} ({e.strerror})") from None
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@dataclass(frozen=True)
class Figure:
    """One figure of the page: its data (pure, tested), its drawing, its CSV
    tables ({file name: (header, rows)}) and its caption, both from the data."""
    name: str
    progress: str
    data: Callable[[], dict]
    plot: Callable
    size: tuple[float, float]
    tables: Callable[[dict], dict]
    caption: Callable[[dict], str]


def _stability_tables(d):
    rows = [(p, l, m, u) for p in ("neg", "pos") for l, U in d[p]["U"].items() for m, u in zip(d[p]["m"], U)]
    return {"stability_chart.csv": (["panel", "l", "m", "U_boundary_mps"], rows)}


def _rate_tables(d):
    ls = list(d["rate"])
    rows = [(t, *(d["rate"][l][j] for l in ls)) for j, t in enumerate(d["tau"])]
    return {"rate_of_convergence.csv": (["tau_s"] + [f"rate_l{l:g}_per_s" for l in ls], rows)}


def _bifurcation_tables(d):
    rows = []
    for l, r in d["l"].items():
        a = r["accurate"]
        for j, k in enumerate(d["kappa"]):
            rows.append((l, k, r["paper"]["window_amplitude"][j], a["peak_relative_speed"][j],
                         a["window_amplitude"][j], a["headway_shift"][j], a["predicted_peak"][j],
                         a["predicted_shift"][j]))
    header = ["l", "kappa", "paper_amplitude_mps", "peak_mps", "final_amplitude_mps", "headway_shift_m",
              "predicted_peak_mps", "predicted_shift_m"]
    return {"bifurcation_diagram.csv": (header, rows)}


def _sims_tables(d):
    pair = [(n, p["tau"], t, v, h) for n, p in d["pair"].items() for t, v, h in zip(p["time"], p["v3"], p["h3"])]
    return {"simulations.csv": (["time_s", "relative_speed_3_mps", "headway_3_m"], zip(d["time"], d["v3"], d["h3"])),
            "simulations_pair.csv": (["case", "tau_s", "time_s", "relative_speed_3_mps", "headway_3_m"], pair)}


def _timespace_tables(d):
    rows = [(n, t, i, r["position"][k, i], r["speed"][k, i]) for n, r in d.items()
            for k, t in enumerate(r["time"]) for i in range(r["position"].shape[1])]
    return {"timespace.csv": (["case", "time_s", "vehicle", "position_m", "speed_mps"], rows)}


def _regime_tables(d):
    rows = [(a, t, d["gain_tau"][j, i], int(d["region"][j, i])) for j, t in enumerate(d["tau"][::8])
            for i, a in enumerate(d["alpha"][::8])]
    return {"regime_map.csv": (["alpha", "tau_s", "gain_tau", "region"], rows)}


def _laws_tables(d):
    rows = [(law, r["keys"][0], x, r["keys"][1], y, "" if math.isnan(r["regime"][i, j]) else int(r["regime"][i, j]))
            for law, r in d.items() for i, x in enumerate(r["x"]) for j, y in enumerate(r["y"])]
    return {"laws.csv": (["law", "x_key", "x", "y_key", "y", "region"], rows)}


def _ring_tables(d):
    j = d["jam"]
    rows = [(c["index"], c["min_speed_mps"], c["max_speed_mps"], c["stops"], j.get("wave_speed_mps"))
            for c in j.get("cars", [])]
    return {"ring.csv": (["car", "min_speed_mps", "max_speed_mps", "stops", "wave_speed_mps"], rows)}


def _sec8_orbits_tables(d):
    branches = [(case, p["parameter"], p["relative_speed_amplitude_mps"], p.get("period_s"), p.get("stable"),
                 p.get("max_multiplier"), p.get("special") or "")
                for case in ("follower", "ring") for p in d[case]["orbits"]["points"]]
    f = d["follower"]
    runs = [("follower", "bifurcation", k, a, st) for k, a, st in zip(f["kappa"], f["amplitude"], f["status"])]
    runs += [("ring", kick, k, a, st) for kick, rs in d["ring"]["runs"].items()
             for k, (a, st) in zip(d["ring"]["kappa"], rs)]
    return {"bifurcation_orbits.csv": (["case", "kappa", "relative_speed_amplitude_mps", "period_s", "stable",
                                        "max_multiplier", "special"], branches),
            "bifurcation_orbits_runs.csv": (["case", "kick", "kappa", "relative_speed_amplitude_mps", "status"], runs)}


def _sec8_orbits_caption(d) -> str:
    f, r = d["follower"], d["ring"]
    fold = next((p for p in r["orbits"].get("special_points", []) if p["kind"] == "fold"), None)
    return ("Sec. 8 redone with continued branches (ccfm orbits: collocation, Floquet multipliers below; stable "
            "orbits solid, unstable dashed). With the paper's m = 2, l = 1 no cycle exists (the diagram above); left, "
            "the same follower with l = 0, where the relative speed has a supercritical cycle at kappa_cr = "
            f"{f['orbits']['hopf']['kappa_cr']:.4g} (the headway drifting while it lasts), beside bifurcation's runs "
            f"at the orbits' kappas: equal to {f['agreement']:.1e} relative. Right, three cars on a ring under the "
            "delayed optimal velocity (examples/delayed_ovm_ring.toml): the wave born at kappa_cr = "
            f"{r['orbits']['hopf']['kappa_cr']:.4g} is unstable (|mu| > 1), the disturbance that triggers a jam, "
            + (f"and folds back stable at kappa = {fold['parameter']:.5g}. " if fold else ". ")
            + "Between the two the steady flow and the stop-and-go wave are both stable: a small kick (o) dies out, a "
            "large one (x) settles on the stable wave (equal to "
            f"{r['agreement']:.1e} relative where it does) or, near the fold where the unstable wave closes in on the "
            "stable one, dies out too; past the fold every run dies out.")


def _lag_tables(d):
    rows = [(T, t, *(d["boundary"][T][k][j] for k in ("non_oscillatory", "string_stable", "critical")))
            for T in d["lags"] for j, t in enumerate(d["tau"])]
    return {"lag_charts.csv": (["actuator_lag_s", "tau_s", "non_oscillatory_alpha_max", "string_stable_alpha_max",
                                "stable_alpha_max"], rows)}


FIGURES = [
    Figure("stability_chart", "stability charts", F.stability_chart_data, F.plot_stability_chart, (8.0, 3.4),
           _stability_tables,
           lambda d: "Stability charts (Sec. 5): the region U^m / b^l < pi/(2c) with c = alpha tau = 1 and b = 2 m, "
                     "for l = 0, 0.5, 1, 1.5; (a) m < 0, stable above each curve, (b) m in [0.8, 2], stable below. "
                     "With b > 1 the stable region grows with l, as the paper concludes."),
    Figure("rate_of_convergence", "rate of convergence", F.rate_data, F.plot_rate, (6.0, 3.8), _rate_tables,
           lambda d: "Rate of convergence -Re(rightmost root) against the reaction delay (Sec. 7), alpha = 0.7, "
                     "U = 10 m/s, b = 20 m, m = 2. It peaks at tau* = 1/(e beta*), which is also the non-oscillatory "
                     "boundary; tau*/3 and 3 tau* (the paper's Sec. 9 pair) are marked for l = 1."),
    Figure("bifurcation_diagram", "bifurcation diagrams (66 simulations)", F.bifurcation_data, F.plot_bifurcation,
           (11.0, 3.8), _bifurcation_tables,
           lambda d: "The bifurcation diagram of Sec. 8 (one follower, alpha = 0.7, b = 20 m, m = 2, U = 10 m/s, "
                     "tau = 0.45 s). Left, the paper's procedure: Euler with Ts = 0.01 s and the amplitude read after "
                     f"{d['paper_time']:g} s, which shows a transient as if it were a limit cycle. Middle and right, "
                     "the accurate simulator: the oscillation peaks (o) and dies out (x: final amplitude 0) at a wider "
                     "headway; the lines are the continuum-of-equilibria predictions, linear in kappa - kappa_cr. The "
                     "accurate sweeps are also in ccfm bifurcation's own format, "
                     + ", ".join(f"bifurcation_l{l:g}.csv" for l in d["l"]) + "."),
    Figure("bifurcation_orbits", "Sec. 8 with continued branches", F.sec8_orbits_data, F.plot_sec8_orbits,
           (12.0, 6.5), _sec8_orbits_tables, _sec8_orbits_caption),
    Figure("simulations", "simulations of Sec. 9", F.sims_data, F.plot_sims, (9.0, 6.0), _sims_tables,
           lambda d: "Sec. 9. Black: the paper's four-vehicle platoon (vehicle 3 at its critical delay pi/7 s), "
                     f"initially {F.PAPER_INITIAL}. Blue and orange: all delays tau*/3 (non-oscillatory) or 3 tau* "
                     f"(oscillatory, slower) for vehicle 3's beta* = 3.5 1/s. Top, the first {F.SIMS_ZOOM:g} s of "
                     "all three; bottom, the paper platoon's whole run: vehicle 3's oscillation dies out (log scale) "
                     f"and its headway settles near {d['summary']['vehicles'][2]['final_headway']:.1f} m instead of "
                     "20 m (a continuum of equilibria: the final headway depends on the transient)."),
    Figure("timespace", "time-space diagram", F.timespace_data, F.plot_timespace, (10.0, 4.0), _timespace_tables,
           lambda d: "Beyond the paper: 40 vehicles (m = l = 0, tau = 0.5 s) behind a leader whose speed dips by "
                     "2 m/s. Left, g tau = 0.58 > 1/2 (peak gain 1.054 per vehicle): the dip grows vehicle after "
                     "vehicle, to about 4 m/s at the tail, with no collision in the plotted window. Right, "
                     "g tau = 0.3: it dies out. Both panels share the time axis and one colour scale over the speeds "
                     "that occur; a run that stopped (collision) would be marked with its time, vehicle and cause."),
    Figure("regime_map", "regime map", F.regime_map_data, F.plot_regime_map, (6.0, 4.4), _regime_tables,
           lambda d: "Beyond the paper: the four regimes over (alpha, tau) for U = 10 m/s, b = 20 m, m = 2, l = 1: "
                     "non-oscillatory (g tau <= 1/e), oscillatory but string stable (<= 1/2), string unstable "
                     "(< pi/2), unstable."),
    Figure("robust_spread", "uncertain drivers (36000 samples)", F.robust_spread_data, F.plot_robust_spread,
           (7.0, 4.0), lambda d: {"robust_spread.csv": (
               ["spread", "p_locally_unstable", "ci_low", "ci_high", "p_string_unstable", "ci_low", "ci_high",
                "stability_guaranteed"],
               [(s, a["estimate"], a["ci_low"], a["ci_high"], b["estimate"], b["ci_low"], b["ci_high"], g)
                for s, a, b, g in zip(d["spread"], d["locally_unstable"], d["string_unstable"],
                                      d["guaranteed_stable"])])},
           lambda d: "Beyond the paper: the paper's platoon (vehicle 3 at tau = 0.35 s so that it is stable) with "
                     "every driver's alpha and tau uniform within +-s of its value (`ccfm robust`, 4000 samples "
                     "per point, 95% Wilson intervals). Stability is guaranteed over the ranges up to s = "
                     + f"{max([s for s, g in zip(d['spread'], d['guaranteed_stable']) if g] or [0]):.0%}"
                     + "; at +-20% the probability of local instability is "
                     + f"{d['locally_unstable'][d['spread'].index(0.2)]['estimate']:.3f}"
                     + ", and string instability is certain at every spread (the nominal platoon is already "
                     "string unstable)."),
    Figure("laws", "five car-following laws", F.laws_data, F.plot_laws, (15.0, 6.0), _laws_tables,
           lambda d: "Beyond the paper: the same 20 drivers (tau = 0.3 s) behind the same 2 m/s dip from 20 m/s "
                     "under each built-in law ([model] law, docs/laws.md): GHR (m = 2, l = 1), linear ACC, OVM, FVDM "
                     "and IDM. Top, the time-space diagrams on one speed scale; bottom, each law's regimes over its "
                     "two main keys at the steady flow at 20 m/s (ccfm sweep, the others fixed; region 0-3 as in "
                     "the legend), the drivers above marked o. ACC and IDM hold a spacing policy; GHR's spacings "
                     "are a continuum."),
    Figure("ring", "the Sugiyama ring", F.ring_data, F.plot_ring, (12.0, 4.0), _ring_tables,
           lambda d: "Beyond the paper: examples/sugiyama.toml, 22 FVDM cars on a 230 m ring (docs/ring.md), a 1 m/s "
                     "kick to car 1, 1500 s. Left, the last two minutes round the ring, coloured by speed; right, car "
                     "1's speed (dotted: the 0.5 m/s that counts as a stop). The uniform flow is linearly unstable "
                     "(mode "
                     f"k = {d['linear']['critical_mode']} first); the jams travel at "
                     + (f"{d['jam']['wave_speed_mps'] * 3.6:.1f} km/h" if d["jam"].get("wave_speed_mps") is not None
                        else "-")
                     + " in the road frame, against Sugiyama et al.'s reported jam of about 20 km/h backwards: the "
                     "law is the literature's, its parameters ccfm's, chosen to that number and to a run without "
                     "plausibility flags, not fitted to the experiment's trajectories."),
    Figure("lag_charts", "stability charts with actuator lag", F.lag_charts_data, F.plot_lag_charts, (12.0, 3.6),
           _lag_tables,
           lambda d: "Beyond the paper: the regime map for actuator lags T = "
                     + ", ".join(f"{T:g}" for T in d["lags"]) + " s (the car reaches the commanded acceleration "
                     "through T a' = a_cmd - a). Boundaries from the lagged loop T l^2 + l + g e^{-l tau}: "
                     "stable below the crossing omega tau + atan(T omega) = pi/2, string stable iff g (tau + T) <= "
                     "1/2, non-oscillatory up to the merge of the two real roots (docs/actuator-lag.md). Share of "
                     "the chart stable / string stable / non-oscillatory: "
                     + "; ".join(f"T = {T:g}: {a['stable']:.0%} / {a['string_stable']:.0%} / "
                                 f"{a['non_oscillatory']:.0%}" for T, a in d["area"].items()) + "."),
]


def _make_all(out: str, progress: bool) -> dict:
    t0 = time.time()
    made, data = [], {}
    for n, fig in enumerate(FIGURES, start=1):
        _say(progress, f"{n}/{len(FIGURES)} {fig.progress}")
        d = data[fig.name] = fig.data()
        F.write_figure(out, fig.name, fig.plot, d, size=fig.size)
        for file, (header, rows) in fig.tables(d).items():
            F.write_csv(os.path.join(out, file), header, rows)
        made.append((fig.name, fig.caption(d)))
    for l, r in data["bifurcation_diagram"]["l"].items():  # each accurate sweep as `ccfm bifurcation` writes it
        F._atomic(os.path.join(out, f"bifurcation_l{l:g}.csv"),
                  lambda tmp, t=r["accurate_csv"]: open(tmp, "w").write(t))
    d2, d3, d4 = data["rate_of_convergence"], data["bifurcation_diagram"], data["simulations"]
    claims = _claims(d2, d3, d4) + [_lag_claim(data["lag_charts"])]
    explorer = _copy_explorer(out)
    _write_index(out, made, claims, explorer, _docs_site())
    _say(progress, f"done in {time.time() - t0:.1f} s: {os.path.join(out, 'index.html')}")
    return {"figures": [m[0] for m in made], "claims": claims}


def _claims(d2, d3, d4) -> list[tuple[str, str, str]]:
    paper = ccfm.analyze(ccfm.default())
    v3 = paper["vehicles"][2]
    at045 = ccfm.analyze(ccfm.default({"vehicle.3.tau": 0.45}))["vehicles"][2]
    h = ccfm.hopf(ccfm.default())
    l1 = d2["rate"][1.0]
    j = int(np.argmax(l1))
    # m = 0: where Re c1 changes sign (bisection on l).
    lo, hi = 0.9, 1.2
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        c = ccfm.hopf(ccfm.build(m=0.0, l=mid, vehicles=[{"alpha": 0.7, "tau": 0.3, "headway": 20.0}]))["c1"]["re"]
        lo, hi = (mid, hi) if c > 0 else (lo, mid)
    acc = d3["l"][1.0]["accurate"]
    pap = d3["l"][1.0]["paper"]
    # "An increase in l decreases the rate": compare the curves at a small delay and at 0.2 s.
    tau = d2["tau"]
    at = lambda t: {l: float(np.interp(t, tau, r)) for l, r in d2["rate"].items()}
    small, mid = at(0.02), at(0.2)
    peaks = {l: float(tau[int(np.argmax(r))]) for l, r in d2["rate"].items()}
    fmt_rates = lambda r: ", ".join(f"{v:.2f}" for v in r.values())
    return [
        ("An increase in l decreases the rate of convergence (Sec. 7)",
         f"Only left of each curve's peak (tau* = {', '.join(f'{p:.3f}' for p in peaks.values())} s for l = "
         f"{', '.join(f'{l:g}' for l in peaks)}): at tau = 0.02 s the rates are {fmt_rates(small)} 1/s, "
         f"decreasing in l, but at tau = 0.2 s they are {fmt_rates(mid)} 1/s, increasing in l."),
        ("Local stability iff beta* tau < pi/2 (Sec. 5)",
         "Confirmed: the rightmost Lambert-W root crosses exactly there (checked against an argument-principle root "
         f"count). The paper's tau3 = 0.45 s is past it (kappa_cr = {at045['kappa_cr']:.4f}); the critical delay is "
         f"pi/7 = {v3['tau_cr']:.4f} s."),
        ("Non-oscillatory iff beta* tau <= 1/e (Sec. 6)",
         "Confirmed: the rightmost root is real exactly up to 1/e; there the fundamental solution of "
         "y' = -beta* y(t - tau) is nonnegative, so a vehicle's speed follows its predecessor's through a "
         "nonnegative kernel and its relative speed changes sign only when the speed ahead reverses (behind a "
         "monotone leader, never: tested by simulation). The paper's leader reverses once (10 to 0 m/s at t = 0, "
         "then recovers), so at tau*/3 the four relative speeds change sign "
         f"{_counts(d4['pair']['tau1'])} times (vehicles 1-4), "
         f"and at 3 tau* {_counts(d4['pair']['tau2'])}. (An earlier ccfm RK4 stepped across the "
         "jump's images t = k tau and showed a second, 5e-5 m/s sign change for vehicle 3: a numerical artefact.)"),
        ("Fastest convergence at tau* = 1/(e beta*) (Sec. 7)",
         f"Confirmed: the rate curve for l = 1 peaks at tau = {d2['tau'][j]:.4f} s (tau* = {d2['tau_star']:.4f} s) "
         f"with rate {l1[j]:.3f} 1/s = 1/tau*. The rate is sigma itself, not its reciprocal as the paper writes."),
        ("Small-delay system (Sec. 4)",
         "Its eigenvalues -beta*/(1 - beta* tau) are right, but B has +beta_j tau_j/(1 - beta_i tau_i) below the "
         "diagonal (the paper prints a minus) and the diagonal of B^-1 A_s is negative."),
        ("Transversality Re dlambda/dkappa > 0 at kappa_cr (Sec. 5)",
         f"Confirmed: {h['alpha_prime']:.4f} 1/s for vehicle 3 of the paper's platoon (closed form = finite "
         "difference of the root)."),
        ("A Hopf bifurcation into stable limit cycles, 'phantom jams' (Sec. 8, m = 2, l = 1)",
         "ccfm reconstructs the paper's procedure (Euler with Ts = 0.01 s, amplitude over the final 10 s of a "
         "100 s run: `ccfm bifurcation --paper`), and it shows what the paper drew. But it is not so: every spacing "
         "with equal speeds is an equilibrium. The oscillation's mean relative speed m A^2/(2U) "
         "widens the headway until the pair is stable again (classification "
         f"'{h['classification']}'): no limit cycle. At kappa = 1.05 the accurate run peaks at "
         f"{acc['peak_relative_speed'][-1]:.3f} m/s and ends with amplitude {acc['window_amplitude'][-1]:.1e} m/s; "
         f"the paper's procedure reads {pap['window_amplitude'][-1]:.3f} m/s after {d3['paper_time']:g} s."),
        ("Limit cycles in the four-vehicle simulation (Sec. 9)",
         f"Transient, from the start ccfm assumes (the paper does not state one: {F.PAPER_INITIAL}): vehicle 3's "
         f"oscillation dies out and its headway settles near {d4['summary']['vehicles'][2]['final_headway']:.1f} m."),
        ("No monotonicity of the amplitude in l (Sec. 8, Fig. of l = 0.95, 1, 1.05)", _amplitude_in_l(d3)),
        ("Type of the bifurcation (Sec. 8)",
         "Where a cycle exists: l = 0 is supercritical "
         f"(K = {ccfm.hopf(ccfm.default({'l': 0}))['amplitude_coefficient']:.3g} "
         f"m/s per sqrt(kappa - kappa_cr) for the paper's platoon); m = 0 changes from subcritical to supercritical at "
         f"l = {lo:.4f}. Both agree with direct simulation to about 1%."),
    ]


def _lag_claim(d) -> tuple[str, str]:
    """What an actuator lag does to the paper's three conditions, for vehicle 3 of its platoon."""
    v = ccfm.analyze(ccfm.default())["vehicles"][2]
    g = v["beta_star"]  # kappa = 1
    rows = []
    for T in d["lags"][1:]:
        th = ccfm.loop_thresholds(v["tau"], T)
        lv = ccfm.analyze(ccfm.default({"vehicle.3.actuator_lag": T}))["vehicles"][2]
        rows.append(f"T = {T:g} s: kappa_cr {lv['kappa_cr']:.3f}, string stable up to g = {th['string_stable']:.3f}, "
                    f"non-oscillatory up to {th['non_oscillatory']:.3f} 1/s")
    a0, a1 = d["area"][d["lags"][0]], d["area"][d["lags"][-1]]
    return ("Beyond the paper: the three conditions under actuator lag (the paper's open question of unmodeled "
            "vehicle dynamics)",
            "Each condition is stricter with a lag T (T a' = a_cmd - a): stability needs g below omega0 sqrt(1 + T^2 "
            "omega0^2) with omega0 tau + atan(T omega0) = pi/2; string stability needs g (tau + T) <= 1/2 (necessary "
            "at low frequency and sufficient, proved in docs/actuator-lag.md); non-oscillation needs g below the merge "
            "of the two real roots. For the paper's vehicle 3 (beta* = "
            f"{g:.2f} 1/s, tau = {v['tau']:.4f} s; without lag kappa_cr = {v['kappa_cr']:.3f}, string stable up to "
            f"{0.5 / v['tau']:.3f}, non-oscillatory up to {1 / (np.e * v['tau']):.3f} 1/s): " + "; ".join(rows)
            + f". Over the chart's (alpha, tau) the stable share falls from {a0['stable']:.0%} to {a1['stable']:.0%}, "
            f"string stable from {a0['string_stable']:.0%} to {a1['string_stable']:.0%}, non-oscillatory from "
            f"{a0['non_oscillatory']:.0%} to {a1['non_oscillatory']:.0%} at T = {d['lags'][-1]:g} s. Every number "
            "comes from the spectrum engine or closed forms tested against it.")


def _counts(p: dict) -> str:
    return ", ".join(str(c) for c in p["sign_changes"])


def _amplitude_in_l(d3) -> str:
    """What ccfm finds for the paper's claim that the amplitude is not monotone in l."""
    ls = sorted(d3["l"])
    k = d3["kappa"]
    peaks = np.array([d3["l"][l]["accurate"]["peak_relative_speed"] for l in ls])
    paper = np.array([d3["l"][l]["paper"]["window_amplitude"] for l in ls])
    kcr = [d3["l"][l]["hopf"]["kappa_cr"] for l in ls]
    slopes = [d3["l"][l]["hopf"]["peak_amplitude_slope"] for l in ls]
    falls = bool(np.all(np.diff(peaks, axis=0) < 0))
    paper_mono = bool(np.all(np.diff(paper, axis=0) <= 0) or np.all(np.diff(paper, axis=0) >= 0))
    lst = lambda xs, f="{:.3g}": ", ".join(f.format(x) for x in xs)
    return (f"With the paper's procedure ccfm reproduces it: at kappa = {k[-1]:g} the amplitude read after "
            f"{d3['paper_time']:g} s is {lst(paper[:, -1])} m/s for l = {lst(ls, '{:g}')}"
            f"{'' if not paper_mono else ' (here monotone)'}. But no limit cycle exists for m = 2, and the "
            f"oscillation's peak {'falls' if falls else 'does not fall'} monotonically with l at every kappa in "
            f"[{k[0]:g}, {k[-1]:g}] (at {k[-1]:g}: {lst(peaks[:, -1])} m/s). The reason: "
            f"kappa_cr = {lst(kcr, '{:.4g}')} "
            f"grows with l (beta* = alpha U^m / b^l with b = 20 m), so the same kappa lies nearer to kappa_cr, or "
            f"below it; per unit of kappa - kappa_cr the predicted peak also falls ({lst(slopes)} m/s).")


def _copy_explorer(out: str) -> bool:
    """The explorer (built with the package when emscripten was there) beside the
    figures, as explorer.html and its core ccfm_core.js: one folder opens from disk."""
    src = os.path.join(os.path.dirname(os.path.abspath(__file__)), "explorer")
    if not os.path.exists(os.path.join(src, "ccfm_core.js")):
        return False
    shutil.copyfile(os.path.join(src, "index.html"), os.path.join(out, "explorer.html"))
    shutil.copyfile(os.path.join(src, "ccfm_core.js"), os.path.join(out, "ccfm_core.js"))
    return True


def _docs_site() -> str | None:
    """The documentation site's front page when it was built in this package's
    build tree (build/python/ccfm -> build/docs/html), as a file:// URI: the
    results folder may be anywhere, so the link is absolute."""
    here = os.path.dirname(os.path.abspath(__file__))
    index = os.path.normpath(os.path.join(here, "..", "..", "docs", "html", "index.html"))
    return pathlib.Path(index).as_uri() if os.path.exists(index) else None


def _write_index(out: str, made, claims, explorer: bool = False, docs: str | None = None) -> None:
    e = html.escape
    figs = "\n".join(
        f'<figure id="{n}"><img src="{n}.png" alt="{e(n)}"><figcaption>{e(c)} '
        f'[<a href="{n}.svg">SVG</a>, <a href="{n}.csv">data (CSV)</a>]</figcaption></figure>' for n, c in made)
    rows = "\n".join(f"<tr><td>{e(a)}</td><td>{e(b)}</td></tr>" for a, b in claims)
    explorer_link = ('<p id="explorer"><a href="explorer.html">The explorer</a>: the model in this page\'s folder, '
                     'live: move alpha, tau, the lag, m, l, U, b, N and the leader\'s disturbance and watch the '
                     'regime map, the roots and a simulation follow.</p>' if explorer else
                     '<p id="explorer">The explorer was not built (it needs emscripten: bash scripts/setup.sh --tests '
                     'builds it).</p>')
    docs_link = (f'<p id="docs"><a href="{e(docs)}">The documentation</a>: tutorials, every command\'s options '
                 'and outputs, the mathematics and the references.</p>' if docs else
                 '<p id="docs">The documentation site was not built here (bash scripts/setup.sh --tests, then '
                 'cmake --build build --target docs, builds it into build/docs/html).</p>')
    page = f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>ccfm: the paper, reproduced and corrected</title>
<style>body{{font-family:sans-serif;max-width:960px;margin:2em auto}}figure{{margin:2em 0}}
img{{max-width:100%;height:auto}}table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:.4em;vertical-align:top}}</style>
</head><body>
<h1>The paper, reproduced and corrected</h1>
<p>Made by <code>ccfm reproduce</code> (ccfm {e(ccfm.__version__)}). Each figure has its data beside it.</p>
{explorer_link}
{docs_link}
<h2>The paper says / ccfm finds</h2>
<table><tr><th>the paper says</th><th>ccfm finds</th></tr>
{rows}
</table>
{figs}
<script>
window.addEventListener("load", function () {{
  var imgs = Array.prototype.slice.call(document.images);
  var ok = imgs.length > 0 && imgs.every(function (i) {{ return i.complete && i.naturalWidth > 0; }});
  document.body.setAttribute("data-images-ok", ok ? "true" : "false");
}});
</script>
</body></html>
"""
    F._atomic(os.path.join(out, "index.html"), lambda tmp: open(tmp, "w").write(page))
