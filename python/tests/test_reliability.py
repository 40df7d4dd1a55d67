"""Reproducers of the Python defects an adversarial test found: interrupts that
waited for the run, the GIL held through long analyses, unvalidated numbers,
TOML injection through dict keys, and a crash on an empty speed table."""
import math
import os
import signal
import threading
import time
import warnings

import numpy as np
import pytest

import ccfm

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "tests", "data")


def test_keyboard_interrupt_stops_a_long_simulation_promptly():
    # About 7 s of work (on this 2-core VM); SIGINT after 0.5 s must surface within a second or so.
    s = ccfm.default({"simulation.duration": 200000})
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        ccfm.simulate(s)
    elapsed = time.monotonic() - t0
    timer.join()
    assert elapsed < 2.0, elapsed


def test_long_analyses_release_the_gil():
    s = ccfm.from_dict({"m": 0, "l": 0, "leader": {"speed": 10},
                        "vehicle": [{"alpha": 1.0 + 1e-6 * k, "tau": 0.5, "headway": 20} for k in range(3000)]})
    ticks = [0]
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0.005)

    th = threading.Thread(target=ticker)
    th.start()
    t0 = time.monotonic()
    ccfm.analyze(s)
    elapsed = time.monotonic() - t0
    stop.set()
    th.join()
    if elapsed > 0.2:  # only then is there time for the ticker to show anything
        assert ticks[0] >= 0.3 * elapsed / 0.005, (ticks[0], elapsed)


@pytest.mark.parametrize("call", [
    lambda: ccfm.regime(math.nan),
    lambda: ccfm.regime(-1.0),
    lambda: ccfm.convergence_rate_fb(math.nan, 1.0),
    lambda: ccfm.convergence_rate(1.0, -1.0),
    lambda: ccfm.peak_gain(-1.0, 1.0),
    lambda: ccfm.peak_gain(10.0, 1.0),  # unstable: no peak gain
    lambda: ccfm.characteristic_roots(math.inf, 1.0, [0]),
    lambda: ccfm.bifurcation(ccfm.default(), [1.0], perturbation=math.nan),
    lambda: ccfm.bifurcation(ccfm.default(), [1.0], perturbation=0.0),
])
def test_numbers_from_python_are_validated(call):
    with pytest.raises(ccfm.InputError):
        call()


def test_dict_keys_cannot_inject_toml():
    d = {"m = 1.5\nkappa": 2, "leader": {"speed": 10},
         "vehicle": [{"alpha": 0.7, "tau": 0.45, "headway": 20}]}
    with pytest.raises(ccfm.InputError, match="unknown key"):
        ccfm.from_dict(d)
    with pytest.raises(ccfm.InputError, match="unknown key"):
        ccfm.from_dict({"leader": {"speed = 3\nx": 1}, "vehicle": [{"alpha": 0.7, "tau": 0.45, "headway": 20}]})


def test_empty_speed_table_is_an_error_not_a_crash():
    for f in ["/", os.path.join(DATA, "tables", "header_only.csv"), "/dev/zero"]:
        with pytest.raises(ccfm.InputError):
            ccfm.from_dict({"leader": {"profile": "table", "file": f, "speed": 1},
                            "vehicle": [{"alpha": 0.7, "tau": 0.1, "headway": 20}]})


def test_a_stopped_run_warns_or_raises():
    s = ccfm.load(os.path.join(DATA, "collision.toml"))
    with pytest.warns(RuntimeWarning, match="collision"):
        traj = ccfm.simulate(s)
    assert traj.status == "collision"
    assert traj.summary["stop"]["vehicle"] == 1
    with pytest.raises(ccfm.SimulationStopped, match="headway reached zero"):
        ccfm.simulate(s, check=True)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert ccfm.simulate(ccfm.default({"simulation.duration": 5})).status == "completed"


def test_runs_too_large_for_the_machine_are_refused():
    with pytest.raises(ccfm.InputError, match="--force"):
        ccfm.simulate(ccfm.default({"simulation.step": 1e-8, "simulation.duration": 1000}))


EXAMPLES = os.path.join(os.path.dirname(__file__), "..", "..", "examples")


def test_long_platoon_example_does_what_its_comment_says():
    # "the dip grows down the platoon, to about 5 m/s at the tail, and no headway
    # reaches zero (the closest is about 15 m)"; "with alpha = 1.5 ... collides".
    s = ccfm.load(os.path.join(EXAMPLES, "long_platoon.toml"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a stopped run would warn
        tr = ccfm.simulate(s)
    dip = 10.0 - tr.speed.min(axis=0)
    assert dip[0] == pytest.approx(2.0, rel=1e-6)
    assert 4.0 < dip[-1] < 6.5
    assert all(dip[i + 10] > dip[i] for i in range(10, 91, 10))  # grows down the platoon (sampled every 0.5 s)
    assert 12.0 < min(v["min_headway"] for v in tr.summary["vehicles"]) < 18.0
    assert ccfm.analyze(s)["vehicles"][0]["beta_tau"] == pytest.approx(0.55)
    with pytest.raises(ccfm.SimulationStopped, match="headway reached zero"):
        text = open(os.path.join(EXAMPLES, "long_platoon.toml")).read().replace("alpha = 1.1", "alpha = 1.5")
        ccfm.simulate(ccfm.from_toml(text), check=True)


# ---- issue 35: the same guarantees on every surface

def test_a_step_count_that_does_not_fit_is_an_error_even_with_force():
    s = ccfm.default({"simulation.step": 1e-20, "simulation.duration": 400})
    for force in (False, True):
        with pytest.raises(ccfm.InputError, match=r"simulation.step = 1e-20: gives 4e\+22 steps"):
            ccfm.simulate(s, force=force)


@pytest.mark.parametrize("kwargs, message", [
    ({"vary": {}}, "name at least one key"),
    ({"vary": {"kappa": "0.5:1.5:3"}, "log": "kappa"}, "must be a list of varied keys"),
    ({"vary": {"kappa": "0.5:1.5:3"}, "log": ["l"]}, "'l' is not a varied key"),
    ({"vary": {"kappa": {"a": 1}}}, "must be a list of values"),
    ({"vary": {"kappa": [None]}}, "must be a number"),
    ({"vary": {"kapa": [1, 2]}}, r"--vary kapa: no point of the grid can take this key.*did you mean \"kappa\""),
    ({"vary": {"vehicle.99.tau": [1]}}, "index 99 must be in"),
])
def test_sweep_refuses_what_no_point_could_use(kwargs, message):
    with pytest.raises(ccfm.InputError, match=message):
        ccfm.sweep(ccfm.default(), **kwargs)


def test_sweep_csv_into_a_directory_is_refused_and_leaves_nothing(tmp_path):
    d = tmp_path / "csvdir"
    d.mkdir()
    with pytest.raises(ccfm.InputError, match="is a directory"):
        ccfm.sweep(ccfm.default(), {"kappa": [0.5, 1.0]}, csv=str(d))
    assert sorted(os.listdir(tmp_path)) == ["csvdir"]
    assert os.listdir(d) == []


def test_sweep_csv_is_written_through_a_fresh_temporary_not_a_planted_link(tmp_path):
    victim = tmp_path / "victim"
    victim.write_text("keep")
    target = tmp_path / "out.csv"
    # The names the writer once used, and the new prefix without its random letters.
    os.symlink(victim, tmp_path / "out.csv.tmp")
    os.symlink(victim, tmp_path / f".out.csv.tmp.{os.getpid()}.")
    ccfm.sweep(ccfm.default(), {"kappa": [0.5, 1.0]}, csv=str(target))
    assert victim.read_text() == "keep"
    assert target.read_text().startswith("kappa,status")
    assert not target.is_symlink()
    assert oct(target.stat().st_mode & 0o777) == oct(0o666 & ~_umask())


def _umask():
    m = os.umask(0)
    os.umask(m)
    return m


UNCERTAIN = os.path.join(os.path.dirname(__file__), "..", "..", "examples", "uncertain_platoon.toml")


@pytest.mark.parametrize("call", [
    lambda: ccfm.sweep(ccfm.default(), {"simulation.duration": [1e9, 20]}, simulate=True),
    lambda: ccfm.sweep(ccfm.default(), {"simulation.step": [1e-9, 0.01]}, simulate=True),
    lambda: ccfm.robust(ccfm.load(UNCERTAIN, {"simulation.duration": 1e9}), samples=200, simulate=True),
    lambda: ccfm.bifurcation(ccfm.default({"simulation.duration": 1e9}), [0.9, 1.1]),
    lambda: ccfm.simulate_ensemble(ccfm.default({"simulation.duration": 1e9}), kappa=[0.5, 0.6]),
])
def test_studies_too_long_for_the_machine_are_refused(call):
    with pytest.raises(ccfm.InputError, match=r"would take about [0-9.e+]+ h .*force=True"):
        call()


def test_an_ensemble_sampled_too_finely_is_refused_for_its_memory():
    with pytest.raises(ccfm.InputError, match=r"needs about .* of memory.*force=True"):
        ccfm.simulate_ensemble(ccfm.default({"simulation.duration": 100}), kappa=[0.5, 0.6], sample_every=1e-9)


def test_robust_counts_are_checked_with_their_names():
    s = ccfm.load(UNCERTAIN)
    with pytest.raises(ccfm.InputError, match=r"samples = -1: must be an integer in \[2, 100000000\]"):
        ccfm.robust(s, samples=-1)
    with pytest.raises(ccfm.InputError, match=r"seed = -1: must be an integer in \[0, 9223372036854775807\]"):
        ccfm.robust(s, seed=-1)
    doc, _ = ccfm.robust(s, samples=50, seed=7)
    # The provenance records the samples and seed the run used.
    assert "samples = 50" in doc["provenance"]["scenario"] and "seed = 7" in doc["provenance"]["scenario"]


def _interrupted_after(seconds, call):
    timer = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t0 = time.monotonic()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
    return time.monotonic() - t0


# Each call is seconds of work on this 2-core VM (40 runs of the default were 0.4-0.55 s, which
# finished before the signal: 200 are about 2.5 s); SIGINT after 0.5 s must surface within ~1 s.
@pytest.mark.parametrize("call", [
    lambda: ccfm.sweep(ccfm.default({"simulation.duration": 2000}), {"kappa": "0.5:0.9:200"}, simulate=True),
    lambda: ccfm.simulate_ensemble(ccfm.default({"simulation.duration": 2000}), kappa=np.linspace(0.5, 0.9, 200)),
    lambda: ccfm.robust(ccfm.load(UNCERTAIN, {"simulation.duration": 2000}), samples=2000, simulate=True),
    lambda: ccfm.bifurcation(ccfm.default({"simulation.duration": 2000}), np.linspace(0.9, 1.1, 200)),
], ids=["sweep", "simulate_ensemble", "robust", "bifurcation"])
def test_keyboard_interrupt_stops_every_long_study_promptly(call):
    assert _interrupted_after(0.5, call) < 2.0


def test_the_simulation_estimate_covers_the_recorded_trajectory():
    # In a fresh process (its peak RSS is this run's): 1000 followers, 20 s sampled every 0.01 s
    # is 2.0e6 rows of 24 bytes (the estimate's figure); growing the vectors as the run went
    # held up to three times that.
    code = ("import resource, ccfm\n"
            "s = ccfm.from_dict({'leader': {'speed': 10}, 'vehicle': [{'alpha': 1.0, 'tau': 0.5, 'headway': 20,"
            " 'count': 1000}], 'simulation': {'duration': 20, 'sample_every': 0.01}})\n"
            "before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
            "t = ccfm.simulate(s)\n"
            "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before)\n")
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env=dict(os.environ))
    grown_kib = int(out.stdout.split()[-1])
    rows = (int(20 / 0.01) + 2) * 1001
    estimate_kib = 24 * rows / 1024
    # 1.25: the metrics, the history and allocator slack besides the three arrays.
    assert grown_kib <= 1.25 * estimate_kib, (grown_kib, estimate_kib)


@pytest.mark.parametrize("text, message", [
    ("", "not a trajectory.csv \\(empty"),
    ("time_s,vehicle,position_m,speed_mps,acceleration_mps2,headway_m,relative_speed_mps\n", "header without rows"),
    ("a,b\n1,2\n", "its header is 'a,b'"),
])
def test_open_trajectory_refuses_what_is_no_trajectory(tmp_path, text, message):
    p = tmp_path / "trajectory.csv"
    p.write_text(text)
    with pytest.raises(ccfm.InputError, match=message):
        ccfm.open_trajectory(str(p))


def test_from_dict_keeps_characters_beyond_the_bmp():
    # A table leader's file name with an emoji: written whole (JSON's surrogate pairs once made it a syntax error).
    with pytest.raises(ccfm.InputError, match="no_such_\U0001F600.csv"):
        ccfm.from_dict({"leader": {"speed": 10, "profile": "table", "file": "no_such_\U0001F600.csv"},
                        "vehicle": [{"alpha": 1, "tau": 0.5, "headway": 20}]})
    with pytest.raises(ccfm.InputError, match="lone surrogate"):
        ccfm.from_dict({"leader": {"speed": 10, "profile": "table", "file": "bad\ud800.csv"},
                        "vehicle": [{"alpha": 1, "tau": 0.5, "headway": 20}]})
    s = ccfm.from_dict({"m": 2, "leader": {"speed": 10}, "vehicle": [{"alpha": 1, "tau": 0.5, "headway": 20}]},
                       {"leader.speed": 12})
    assert ccfm.to_dict(s)["leader"]["speed"] == 12


def _long_pair(rows):
    t = np.arange(rows) * 0.1
    vl = 15 + 2 * np.sin(2 * np.pi * t / 20)
    xl = 30 + np.concatenate([[0], np.cumsum(vl[:-1] * 0.1)])
    return {"time_s": t, "leader_position_m": xl, "leader_speed_mps": vl,
            "follower_position_m": xl - 30 - 0.5 * np.sin(t / 7), "follower_speed_mps": vl - 0.07 * np.cos(t / 7)}


def test_keyboard_interrupt_stops_a_long_calibration_promptly():
    # 20000 rows: about 10 s of fitting on one core; SIGINT after 0.5 s must surface within ~1 s.
    assert _interrupted_after(0.5, lambda: ccfm.calibrate(_long_pair(20000), threads=1)) < 2.0


def test_a_calibration_too_large_for_the_machine_is_refused():
    # 1000 followers of 10^4 rows: the intervals' dense Jacobian alone is 10^7 x 4000 doubles (320 GB).
    pair = _long_pair(10000)
    with pytest.raises(ccfm.InputError, match=r"calibrating 1000 followers (would take|needs) about .*force=True"):
        ccfm.calibrate([pair] * 1000)


def test_a_step_count_that_does_not_fit_is_invalid_in_studies_too():
    out = ccfm.simulate_ensemble(ccfm.default({"simulation.step": 1e-20, "simulation.duration": 400}),
                                 kappa=[0.5, 0.6], force=True)
    assert list(out["status"]) == ["invalid", "invalid"]
    assert all("more than a step counter holds" in e for e in out["error"])
    cols = ccfm.sweep(ccfm.default({"simulation.duration": 1}), {"simulation.step": [1e-20, 0.01]}, simulate=True)
    assert list(cols["status"]) == ["invalid", "completed"]


def test_a_table_leader_keeps_its_speed_when_resolved_again(tmp_path):
    s = ccfm.load(os.path.join(DATA, "brake6.toml"))
    assert ccfm.to_dict(s)["leader"]["speed"] == 12.0  # written with the table (it was dropped)
    dip = s.with_overrides({"leader.profile": "dip", "leader.depth": 1.0, "leader.time": 5.0, "leader.duration": 2.0})
    assert ccfm.to_dict(dip)["leader"]["speed"] == 12.0
    other = tmp_path / "other.csv"
    other.write_text("time_s,speed_mps\n0,20\n10,15\n")
    # Another table: its own last speed, not the one written with the first.
    assert ccfm.to_dict(s.with_overrides({"leader.file": str(other)}))["leader"]["speed"] == 15.0
    with pytest.raises(ccfm.InputError, match="must equal the table's last speed 15"):
        s.with_overrides({"leader.file": str(other), "leader.speed": 12.0})


def test_calibrate_names_what_is_left_once_a_lag_was_fitted():
    # A delayed constant-time-headway car (a = k1 (s - s0 - h v) + k2 dv, tau = 0.3 s) behind a
    # leader that dips from 24 to 18 m/s and back, 90 s at 10 Hz. The GHR law has no spacing
    # policy: its fit leaves smooth residuals. Without a fitted lag the warning suggests one;
    # with one fitted it no longer does, and names what else the residuals may mean.
    dt, n, lag = 0.1, 900, 3
    t = np.arange(n) * dt
    vl = 24 - 6 * np.exp(-((t - 40) / 8) ** 2)
    xl = np.concatenate([[0.0], np.cumsum(vl[:-1] * dt)]) + 40
    k1, k2, s0, h = 0.05, 0.2, 5.0, 2.0
    x, v = np.empty(n), np.empty(n)
    x[: lag + 1], v[: lag + 1] = xl[: lag + 1] - (s0 + h * 24), 24
    for k in range(lag, n - 1):
        j = k - lag
        a = k1 * (xl[j] - x[j] - s0 - h * v[j]) + k2 * (vl[j] - v[j])
        v[k + 1] = v[k] + a * dt
        x[k + 1] = x[k] + v[k] * dt
    pair = {"time_s": t, "leader_position_m": xl, "leader_speed_mps": vl,
            "follower_position_m": x, "follower_speed_mps": v}
    plain = " ".join(w for f in ccfm.calibrate(pair, threads=1)[0]["vehicles"] for w in f["warnings"])
    assert "an actuator lag? --fit alpha,tau,actuator_lag" in plain, plain
    doc, _ = ccfm.calibrate(pair, fit=("alpha", "tau", "actuator_lag"), threads=1)
    lagged = " ".join(w for f in doc["vehicles"] for w in f["warnings"])
    assert "a fitted actuator lag did not remove them" in lagged and "spacing policy" in lagged, lagged
    assert "an actuator lag?" not in lagged
