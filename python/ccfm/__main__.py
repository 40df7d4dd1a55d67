"""python3 -m ccfm reproduce [--out DIR]: the paper's figures, reproduced and corrected."""
import argparse
import signal
import sys

from .reproduce import reproduce


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python3 -m ccfm", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("reproduce", help="make every figure and results/index.html")
    r.add_argument("--out", default="results", help="output directory (default: results)")
    r.add_argument("--quiet", "-q", action="store_true", help="no progress on stderr")
    ps = sub.add_parser("plot-sweep", help="draw DIR/sweep.json (from ccfm sweep) into DIR/sweep.png and .svg")
    ps.add_argument("dir")
    pr = sub.add_parser("plot-robust", help="draw DIR/robust.json and samples.csv (from ccfm robust) into robust.png")
    pr.add_argument("dir")
    pm = sub.add_parser("plot-simulation", help="draw DIR/trajectory.csv or .nc and summary.json (from ccfm "
                        "simulate) into DIR/simulation.png and .svg")
    pm.add_argument("dir")
    for name in ("analyze", "hopf"):
        pa = sub.add_parser(f"plot-{name}", help=f"draw DIR/{name}.json (from ccfm {name} --out) into DIR/{name}.png")
        pa.add_argument("dir")
    po = sub.add_parser("plot-orbits", help="draw DIR/orbits.json (from ccfm orbits) into DIR/orbits.png and .svg, "
                        "with DIR/bifurcation.csv's simulated points when there")
    po.add_argument("dir")
    pc = sub.add_parser("plot-calibration",
                        help="draw DIR/calibration.json and fit.csv (from ccfm calibrate) into calibration.png")
    pc.add_argument("dir")
    args = p.parse_args(argv)
    from . import InputError

    def on_signal(signum, frame):  # SIGTERM cleans up like SIGINT: nothing half written
        # Remembered as well as raised: an exception raised where Python ignores
        # it (a finaliser) must not let the run finish and write its files.
        from . import reproduce as R
        R.STOP_REQUESTED.append(signum)
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    try:
        if args.command == "plot-sweep":
            return _plot_sweep(args.dir)
        if args.command == "plot-robust":
            return _plot_robust(args.dir)
        if args.command == "plot-calibration":
            return _plot_calibration(args.dir)
        if args.command == "plot-orbits":
            return _plot_orbits(args.dir)
        if args.command == "plot-simulation":
            return _plot_simulation(args.dir)
        if args.command in ("plot-analyze", "plot-hopf"):
            return _plot_report(args.dir, args.command[5:])
        reproduce(args.out, progress=not args.quiet)
    except InputError as e:  # a clear message, not a traceback, for the user
        print(f"ccfm: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ccfm: reproduce interrupted; nothing written", file=sys.stderr)
        return 130
    except OSError as e:  # a full disk, a quota: one line, and the results folder as it was
        where = f"{e.filename}: " if e.filename else ""
        print(f"ccfm: error: {where}{e.strerror or e} (nothing was written to the results folder)", file=sys.stderr)
        return 2
    return 0


def _plot_sweep(d: str) -> int:
    import json
    import os
    from . import figures as F
    from . import InputError
    try:
        doc = json.load(open(os.path.join(d, "sweep.json")))
    except OSError as e:
        raise InputError(f"{d}: cannot read sweep.json ({e.strerror})") from None
    data = F.sweep_data(doc)
    size = (9.0, 5.0) if len(data["keys"]) == 2 else (6.5, 5.0) if data["simulate"] else (6.5, 3.6)
    F.write_figure(d, "sweep", F.plot_sweep, data, size=size)
    print(f"wrote {os.path.join(d, 'sweep.png')}", file=sys.stderr)
    return 0


def _plot_robust(d: str) -> int:
    import csv
    import json
    import os
    import numpy as np
    from . import figures as F
    doc = json.load(open(os.path.join(d, "robust.json")))
    with open(os.path.join(d, "samples.csv")) as f:
        rows = list(csv.reader(f))
    samples = {h: np.array([r[k] for r in rows[1:]], dtype=object) if h == "status" else
               np.array([float(r[k]) if r[k] else np.nan for r in rows[1:]]) for k, h in enumerate(rows[0])}
    simulated = doc["probability"]["collision"] is not None
    F.write_figure(d, "robust", lambda data, fig: F.plot_robust(doc, samples, fig), None,
                   size=(13.0, 7.0) if simulated else (12.0, 3.8))
    print(f"wrote {os.path.join(d, 'robust.png')}", file=sys.stderr)
    return 0


def _plot_calibration(d: str) -> int:
    import json
    import os
    import numpy as np
    from . import figures as F
    doc = json.load(open(os.path.join(d, "calibration.json")))
    fit = np.genfromtxt(os.path.join(d, "fit.csv"), delimiter=",", names=True)
    rows = min(len(doc["vehicles"]), 12)
    F.write_figure(d, "calibration", lambda data, fig: F.plot_calibration(doc, fit, fig), None,
                   size=(11.0, 2.6 * rows + 0.6))
    print(f"wrote {os.path.join(d, 'calibration.png')}", file=sys.stderr)
    return 0


def _plot_orbits(d: str) -> int:
    import json
    import os
    import numpy as np
    from . import figures as F
    doc = json.load(open(os.path.join(d, "orbits.json")))
    simulated = None
    path = os.path.join(d, "bifurcation.csv")
    if os.path.exists(path):  # a bifurcation run's points in the same folder: drawn beside the branch
        t = np.genfromtxt(path, delimiter=",", names=True)
        simulated = {"kappa": np.atleast_1d(t["kappa"]), "amplitude": np.atleast_1d(t["window_amplitude_mps"])}
    F.write_figure(d, "orbits", lambda data, fig: F.plot_orbits(doc, fig, simulated), None, size=(11.0, 4.0))
    print(f"wrote {os.path.join(d, 'orbits.png')}", file=sys.stderr)
    return 0


def _plot_simulation(d: str) -> int:
    import json
    import os
    from . import figures as F
    path = next((os.path.join(d, f) for f in ("trajectory.nc", "trajectory.csv") if os.path.exists(os.path.join(d, f))),
                None)
    if path is None:
        from . import InputError
        raise InputError(f"{d}: no trajectory.csv or trajectory.nc to draw")
    summary = json.load(open(os.path.join(d, "summary.json")))
    F.write_figure(d, "simulation", lambda data, fig: F.plot_simulation(F.simulation_from_file(path, summary), fig),
                   None, size=(12.0, 7.0))
    print(f"wrote {os.path.join(d, 'simulation.png')}", file=sys.stderr)
    return 0


def _plot_report(d: str, name: str) -> int:
    import json
    import os
    from . import figures as F
    doc = json.load(open(os.path.join(d, f"{name}.json")))
    draw = F.plot_analyze if name == "analyze" else F.plot_hopf
    F.write_figure(d, name, lambda data, fig: draw(doc, fig), None, size=(11.0, 4.2))
    print(f"wrote {os.path.join(d, name + '.png')}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
