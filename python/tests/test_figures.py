"""The numbers behind each figure (not the pixels)."""
import math

import numpy as np
import pytest

import ccfm
from ccfm import figures as F


def test_stability_chart_boundary_satisfies_the_condition_with_equality():
    d = F.stability_chart_data()
    for panel in ("neg", "pos"):
        m = d[panel]["m"]
        for l, U in d[panel]["U"].items():
            np.testing.assert_allclose(U ** m / d["b"] ** l, math.pi / 2, rtol=1e-12)
    # b > 1: the region grows with l (the boundary rises for m > 0, falls for m < 0).
    ls = sorted(d["l"])
    for a, b in zip(ls, ls[1:]):
        assert np.all(d["pos"]["U"][b] > d["pos"]["U"][a])
        assert np.all(d["neg"]["U"][b] < d["neg"]["U"][a])


def test_rate_curve_peaks_at_tau_star():
    d = F.rate_data(n=6000)
    r = d["rate"][1.0]
    j = int(np.argmax(r))
    assert d["tau"][j] == pytest.approx(d["tau_star"], abs=d["tau"][1] - d["tau"][0])
    assert r[j] == pytest.approx(1 / d["tau_star"], rel=5e-3)  # square-root cusp at tau*
    # A larger l lowers beta*, hence the rate at a given small delay.
    assert np.all(d["rate"][1.2][:50] < d["rate"][0.8][:50])


def test_bifurcation_euler_and_accurate_differ_where_they_should():
    d = F.bifurcation_data(ls=(1.0,), kappas=np.array([1.02, 1.04]))
    r = d["l"][1.0]
    assert np.all(r["paper"]["window_amplitude"] > 0.1)            # the paper's "limit cycle"
    assert np.all(r["accurate"]["window_amplitude"] < 1e-6)        # gone after 3000 s
    np.testing.assert_allclose(r["accurate"]["peak_relative_speed"], r["accurate"]["predicted_peak"], rtol=0.15)


def test_sims_pair_is_monotone_vs_oscillatory():
    d = F.sims_data(duration=60.0)
    p1, p2 = d["pair"]["tau1"], d["pair"]["tau2"]
    assert p1["tau"] == pytest.approx(1 / (3 * math.e * 3.5))
    changes = lambda v: int(np.sum(v[1:] * v[:-1] < 0))
    assert changes(p2["v3"]) > changes(p1["v3"]) + 3
    assert p1["settling"] < p2["settling"]
    assert abs(d["h3"][-1] - 30.0) < 1.0  # the note: vehicle 3 settles near 30 m


def test_timespace_dip_grows_only_when_string_unstable():
    d = F.timespace_data(n=20, duration=90.0)
    deficit = lambda r, i: 10.0 - r["speed"][:, i].min()
    u, s = d["string_unstable"], d["string_stable"]
    assert u["stop"] is None and s["stop"] is None  # both are traffic, not a breakdown
    assert deficit(u, 20) > 1.2 * deficit(u, 0)
    assert all(deficit(u, i + 1) > deficit(u, i) for i in range(5, 20))  # grows vehicle after vehicle
    assert deficit(s, 20) <= deficit(s, 0) + 1e-9


def test_regime_map_regions_follow_the_thresholds():
    d = F.regime_map_data(n=60)
    gt, reg = d["gain_tau"], d["region"]
    assert np.all(reg[gt < 1 / math.e * (1 - 1e-9)] == 0)
    assert np.all(reg[(gt > 1 / math.e * 1.001) & (gt < 0.499)] == 1)
    assert np.all(reg[(gt > 0.501) & (gt < math.pi / 2 * 0.999)] == 2)
    assert np.all(reg[gt > math.pi / 2 * 1.001] == 3)


def test_rate_decreases_with_l_only_left_of_the_peaks():
    # The claims table's row, from the closed form directly (not from the figure's data).
    def rate(l, tau):
        return ccfm.convergence_rate(0.7 * 10.0 ** 2 / 20.0 ** l, tau)
    small = [rate(l, 0.02) for l in (0.8, 1.0, 1.2)]
    mid = [rate(l, 0.2) for l in (0.8, 1.0, 1.2)]
    assert small[0] > small[1] > small[2]
    assert mid[0] < mid[1] < mid[2]
    assert mid == pytest.approx([0.74, 2.82, 4.85], abs=0.01)


def test_sims_nonoscillatory_case_changes_sign_once_per_vehicle():
    # Non-oscillatory: one reversal of the leader, one sign change per vehicle; 3 tau* rings.
    d = F.sims_data(duration=30.0)
    assert d["pair"]["tau1"]["sign_changes"] == [1, 1, 1, 1]
    assert min(d["pair"]["tau2"]["sign_changes"]) >= 4
    assert F.sign_changes([0.0, 0.0, -1.0, 0.0, 2.0, 1.0, -0.5]) == 2


def test_amplitude_in_l_row_says_what_the_runs_show():
    from ccfm import reproduce as R
    d = F.bifurcation_data(kappas=np.array([1.0, 1.05]))
    peaks = np.array([d["l"][l]["accurate"]["peak_relative_speed"] for l in sorted(d["l"])])
    kcr = [d["l"][l]["hopf"]["kappa_cr"] for l in sorted(d["l"])]
    # kappa_cr grows with l (b = 20 m > 1), and with it the peak at a fixed kappa falls.
    assert kcr == sorted(kcr) and kcr[0] < 1.0 < kcr[2]
    assert np.all(np.diff(peaks, axis=0) < 0)
    row = R._amplitude_in_l(d)
    assert "falls monotonically" in row and f"{kcr[1]:.4g}" in row


def test_sims_figure_has_distinct_titles_one_colour_per_case_and_a_zoom():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    d = F.sims_data(duration=120.0)
    fig = plt.figure(figsize=(9, 6))
    F.plot_sims(d, fig)
    axes = fig.axes
    titles = [a.get_title() for a in axes]
    assert len(set(titles)) == len(titles) == 4
    colour = {}
    for a in axes[:2]:
        assert a.get_xlim()[1] <= F.SIMS_ZOOM * 1.1  # the zoom on the first seconds
        for line in a.get_lines():
            colour.setdefault(line.get_label(), set()).add(matplotlib.colors.to_hex(line.get_color()))
    assert len(colour) == 3 and all(len(c) == 1 for c in colour.values())
    assert len({next(iter(c)) for c in colour.values()}) == 3
    plt.close(fig)


def test_thresholds_and_gains_come_from_the_library():
    import ccfm
    assert ccfm.NON_OSCILLATORY_THRESHOLD == pytest.approx(1 / math.e, rel=1e-15)
    assert ccfm.STRING_STABLE_THRESHOLD == 0.5
    assert ccfm.HOPF_THRESHOLD == pytest.approx(math.pi / 2, rel=1e-15)
    assert ccfm.beta_star(0.7, 10.0, 20.0, 2.0, 1.0) == pytest.approx(0.7 * 100 / 20, rel=1e-15)
    assert ccfm.beta_star(1.3, 7.0, 9.0, -0.5, 1.7) == pytest.approx(1.3 * 7 ** -0.5 / 9 ** 1.7, rel=1e-14)
    assert ccfm.fastest_delay(3.5) == pytest.approx(1 / (math.e * 3.5), rel=1e-15)
    # The codes follow the words, threshold by threshold.
    words = ["stable, non-oscillatory", "stable, oscillatory, string stable", "stable, oscillatory, string unstable",
             "on the Hopf boundary", "unstable"]
    for gt in (0.1, 1 / math.e, 0.45, 0.5, 1.0, math.pi / 2, 2.0):
        assert words[ccfm.regime_code(gt)] == ccfm.regime(gt)
    with pytest.raises(ccfm.InputError):
        ccfm.beta_star(0.0, 10.0, 20.0, 2.0, 1.0)


def test_lag_chart_regions_agree_with_the_analysis():
    # The chart's regions (closed-form boundaries) against ccfm.analyze of a
    # one-vehicle scenario at sample points (the C++ regime, from the engine).
    d = F.lag_charts_data(n=40)
    names = {"stable, non-oscillatory": 0, "stable, oscillatory, string stable": 1,
             "stable, oscillatory, string unstable": 2, "unstable": 3}
    rng = np.random.default_rng(3)
    for T in d["lags"]:
        for _ in range(12):
            j, i = int(rng.integers(0, 40)), int(rng.integers(0, 40))
            a, t = float(d["alpha"][i]), float(d["tau"][j])
            s = ccfm.build(vehicles=[{"alpha": a, "tau": t, "headway": 20.0, "actuator_lag": T}])
            v = ccfm.analyze(s)["vehicles"][0]
            assert names[v["regime"]] == d["region"][T][j, i], (T, a, t, v["regime"])
    # Lag shrinks every region.
    areas = [d["area"][T] for T in d["lags"]]
    for k in ("stable", "string_stable", "non_oscillatory"):
        assert all(x[k] > y[k] for x, y in zip(areas, areas[1:])), k


def test_loop_thresholds_put_the_engines_root_on_the_axis():
    for tau, T in ((0.3, 0.1), (1.0, 0.5)):
        th = ccfm.loop_thresholds(tau, T)
        z = ccfm.rightmost_root(th["critical"], tau, T)
        assert abs(z.real) < 1e-9 and z.imag == pytest.approx(th["omega0"], rel=1e-9)
        assert ccfm.rightmost_root(th["non_oscillatory"] * 0.999, tau, T).imag == 0.0
    with pytest.raises(ccfm.InputError):
        ccfm.loop_thresholds(0.5, -1.0)


def test_sweep_plot_curves_agree_with_the_grid(tmp_path):
    # The closed-form (alpha, tau) curves drawn over a sweep classify each grid
    # point as the sweep's own analysis did.
    s = ccfm.default({"vehicle.*.actuator_lag": 0.05})
    specs = {"vehicle.*.alpha": "0.1:0.9:9", "vehicle.*.tau": "0.1:0.8:8"}
    import json
    doc, _ = ccfm._ccfm.sweep_report(s, [f"{k}={v}" for k, v in specs.items()], [], False, 0)
    d = F.sweep_data(json.loads(doc))
    assert d["curves"] is not None
    per_alpha = ccfm.beta_star(1.0, 10.0, 20.0, 2.0, 1.0)  # every follower: b = 20 m, U = 10 m/s
    for i, a in enumerate(d["values"][0]):
        for j, t in enumerate(d["values"][1]):
            th = {k: v / per_alpha for k, v in ccfm.loop_thresholds(t, 0.05).items() if k != "omega0"}
            expect = 3 if a >= th["critical"] else 2 if a > th["string_stable"] else \
                1 if a > th["non_oscillatory"] else 0
            assert d["regime"][i, j] == expect, (a, t)
    # The drawn curve is that threshold, sampled.
    c = d["curves"]
    k = len(c["tau"]) // 2
    assert c["critical"][k] == pytest.approx(ccfm.loop_thresholds(float(c["tau"][k]), 0.05)["critical"] / per_alpha)
    import matplotlib
    matplotlib.use("Agg")
    F.write_figure(str(tmp_path), "sweep", F.plot_sweep, d, size=(9, 5))
    assert (tmp_path / "sweep.png").stat().st_size > 1000


def test_bifurcation_figure_says_what_its_lines_are_and_shows_the_final_amplitudes():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    k = np.linspace(1.0, 1.05, 6)
    cols = {"window_amplitude": np.full(6, 1e-13), "peak_relative_speed": np.linspace(0, 0.5, 6),
            "headway_shift": np.linspace(0, 0.1, 6)}
    d = {"kappa": k, "paper_time": 100.0, "accurate_time": 3000.0, "l": {
        0.95: {"paper": cols, "accurate": cols,
               "hopf": {"kappa_cr": 1.2, "peak_amplitude_slope": 3.0, "headway_shift_slope": 1.0}},
        1.0: {"paper": cols, "accurate": cols,
              "hopf": {"kappa_cr": 1.0, "peak_amplitude_slope": 3.0, "headway_shift_slope": 1.0}}}}
    fig = plt.figure()
    F.plot_bifurcation(d, fig)
    ax2 = fig.axes[1]
    assert "solid lines: prediction" in ax2.get_title() and "dotted: kappa_cr" in ax2.get_title()
    labels = [t.get_text() for t in ax2.get_legend().get_texts()]
    assert any("l = 0.95" in t and "beyond the grid: no prediction" in t for t in labels), labels
    assert any(t.startswith("l = 1 ") and "no prediction" not in t for t in labels), labels
    solid = [ln for ln in ax2.get_lines() if ln.get_linestyle() == "-" and ln.get_marker() in ("None", "", None)]
    assert len(solid) == 1  # only l = 1's prediction: l = 0.95's kappa_cr lies beyond the grid
    crosses = [ln for ln in ax2.get_lines() if ln.get_marker() == "x"]
    dots = [ln for ln in ax2.get_lines() if ln.get_marker() == "o"]
    assert crosses and all(c.get_zorder() > o.get_zorder() for c in crosses for o in dots)
    plt.close(fig)


def test_sugiyama_figure_is_the_example_and_jams_as_summary_says():
    import os
    example = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "sugiyama.toml")
    built = ccfm.build(**F.SUGIYAMA)
    assert built.to_toml() == ccfm.load(example).to_toml()
    d = F.ring_data(duration=300.0)
    assert d["stop"] is None and d["jam"]["jam"]
    # The jam's measured speed against the trajectory: the slowest car's place round
    # the ring moves at it (least squares over the window), backwards.
    t, x, u, L = d["time"], d["position"], d["speed"], d["length"]
    keep = t >= t.max() - 120.0
    slow = np.argmin(u[keep], axis=1)
    X = np.unwrap(np.mod(x[keep][np.arange(keep.sum()), slow], L) * 2 * np.pi / L) * L / (2 * np.pi)
    slope = np.polyfit(t[keep], X, 1)[0]
    # The summary samples every 0.1 s, this trajectory every 0.25 s: the same line to 2%.
    assert slope == pytest.approx(d["jam"]["wave_speed_mps"], rel=0.02)
    assert slope < 0
    assert d["linear"]["locally_stable"] is False


def test_sec8_branches_are_the_cycles_simulations_settle_on():
    import os
    example = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "delayed_ovm_ring.toml")
    assert ccfm.build(**F.DELAYED_OVM_RING).to_toml() == ccfm.load(example).to_toml()
    d = F.sec8_orbits_data()
    f, r = d["follower"], d["ring"]
    # Collocation (40 intervals of degree 4) against RK4 runs at tau/16 over 25
    # e-folds of their settling (follower) and 1500 s at 0.01 s (ring): measured
    # 1.5e-5 and 3e-6, the runs' sampling of the extremes and their settling.
    assert f["agreement"] < 1e-4 and r["agreement"] < 1e-4
    kc = f["orbits"]["hopf"]["kappa_cr"]
    # Below kappa_cr the follower's oscillation dies out; every orbit above is stable.
    assert all(a < 1e-6 for k, a in zip(f["kappa"], f["amplitude"]) if k < kc)
    assert all(p["stable"] for p in f["orbits"]["points"][1:])
    # The ring: unstable from the Hopf point to a fold, where a multiplier is 1.
    pts = r["orbits"]["points"][1:]
    fold = [p for p in r["orbits"]["special_points"] if p["kind"] == "fold"]
    mu = fold[0]["multiplier"] if fold else {}
    assert len(fold) == 1 and fold[0]["refined"] and abs(complex(mu["re"], mu["im"]) - 1) < 1e-6
    kf, kr = fold[0]["parameter"], r["orbits"]["hopf"]["kappa_cr"]
    assert not pts[0]["stable"] and pts[0]["max_multiplier"] > 1
    # Bistable between kappa_cr and the fold: the small kick dies out there, and
    # past the fold both kicks do.
    for k, (small, _), (large, _) in zip(r["kappa"], r["runs"]["small"], r["runs"]["large"]):
        if kr < k < kf:
            assert small < 1e-6, k
        if k > kf:
            assert small < 1e-6 and large < 1e-6, k
    # Somewhere inside the window the large kick settles on the stable wave.
    assert any(kr < k < kf and large > 1 for k, (large, _) in zip(r["kappa"], r["runs"]["large"]))
