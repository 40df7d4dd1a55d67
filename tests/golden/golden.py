#!/usr/bin/python3
"""Golden outputs: every subcommand's machine output on the embedded default and
every example, against the values committed in this directory.

    golden.py CCFM_BINARY SOURCE_DIR           compare (exit 1 on a difference)
    golden.py CCFM_BINARY SOURCE_DIR --update  rewrite the goldens

Numbers agree to 1e-12 relative, or 1e-12 absolute for values at round-off level
(a final amplitude of 1e-14 m/s carries no digits). Wall times and the version
are not compared. A change of behaviour is committed with new goldens and the
reason in the commit message."""
import csv
import io
import json
import math
import os
import subprocess
import sys
import tempfile

REL, ABS = 1e-12, 1e-12
IGNORED = {"wall_time_s", "version"}
EXAMPLES = ("paper_platoon.toml", "single_follower.toml", "long_platoon.toml", "actuator_lag.toml")
CASES = [("default", [])] + [(n[:-5], [f"examples/{n}"]) for n in EXAMPLES]
KAPPA = "0.99:1.01:3"


def run(binary, src, args):
    p = subprocess.run([binary, *args], cwd=src, capture_output=True, text=True)
    if p.returncode != 0:
        raise SystemExit(f"{' '.join(args)}: exit {p.returncode}\n{p.stderr}")
    return p.stdout


def outputs(binary, src):
    """{file name: text} for every golden."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, scenario in CASES:
            for cmd in ("analyze", "hopf", "design"):
                out[f"{name}.{cmd}.json"] = run(binary, src, [cmd, *scenario, "--json"])
            d = os.path.join(tmp, name + "-sim")
            run(binary, src, ["simulate", *scenario, "--out", d, "-q"])
            out[f"{name}.summary.json"] = open(os.path.join(d, "summary.json")).read()
            d = os.path.join(tmp, name + "-bif")
            run(binary, src, ["bifurcation", *scenario, "--kappa", KAPPA, "--out", d, "-q", "--threads", "1"])
            out[f"{name}.bifurcation.csv"] = open(os.path.join(d, "bifurcation.csv")).read()
            out[f"{name}.bifurcation.json"] = open(os.path.join(d, "bifurcation.json")).read()
    return out


def close(a, b):
    if isinstance(a, bool) or isinstance(b, bool):
        return a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return abs(a - b) <= max(REL * max(abs(a), abs(b)), ABS)
    return a == b


def diff(a, b, path="$"):
    """The first few differences between two parsed documents."""
    if isinstance(a, dict) and isinstance(b, dict):
        out = [f"{path}: keys {sorted(set(a) ^ set(b))} in one only"] if set(a) != set(b) else []
        for k in sorted(set(a) & set(b)):
            if k not in IGNORED:
                out += diff(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items, golden {len(b)}"]
        return [d for x, y, i in zip(a, b, range(len(a))) for d in diff(x, y, f"{path}[{i}]")]
    return [] if close(a, b) else [f"{path}: {a!r}, golden {b!r}"]


def parse(name, text):
    if name.endswith(".json"):
        return json.loads(text)

    def num(cell):
        try:
            return float(cell)
        except ValueError:
            return cell
    return [[num(c) for c in row] for row in csv.reader(io.StringIO(text))]


def main():
    binary, src = sys.argv[1], sys.argv[2]
    here = os.path.dirname(os.path.abspath(__file__))
    got = outputs(os.path.abspath(binary), src)
    if "--update" in sys.argv:
        for name, text in got.items():
            with open(os.path.join(here, name), "w") as f:
                f.write(text)
        print(f"wrote {len(got)} goldens to {here}")
        return 0
    bad = 0
    for name, text in sorted(got.items()):
        path = os.path.join(here, name)
        if not os.path.exists(path):
            print(f"{name}: no golden (run with --update and commit it)")
            bad += 1
            continue
        d = diff(parse(name, text), parse(name, open(path).read()))
        if d:
            bad += 1
            print(f"{name}: {len(d)} differences, first: " + "; ".join(d[:5]))
    print(f"{len(got) - bad} of {len(got)} outputs match their goldens")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
