"""`ccfm simulate --format netcdf` against the default CSV of the same run:
xarray opens both (through ccfm.open_trajectory) and they agree to the CSV's
printed digits (12 significant for positions and speeds, 10 otherwise); the
file carries units, provenance and status; switching formats leaves one file.
Usage: netcdf_matches_csv.py CCFM_BINARY SCRATCH_DIR"""
import os
import shutil
import subprocess
import sys

import numpy as np

import ccfm

binary, scratch = sys.argv[1], sys.argv[2]
shutil.rmtree(scratch, ignore_errors=True)
common = ["simulate", "-q", "--set", "simulation.duration=60", "--set", "simulation.sample_every=0.05"]
subprocess.run([binary, *common, "--out", f"{scratch}/csv"], check=True, stdout=subprocess.DEVNULL)
subprocess.run([binary, *common, "--format", "netcdf", "--out", f"{scratch}/nc"], check=True, stdout=subprocess.DEVNULL)
a = ccfm.open_trajectory(f"{scratch}/csv/trajectory.csv")
b = ccfm.open_trajectory(f"{scratch}/nc/trajectory.nc")
assert a.sizes == b.sizes, (a.sizes, b.sizes)
np.testing.assert_allclose(a.time.values, b.time.values, rtol=1e-10)
for name, digits in (("position", 12), ("speed", 12), ("acceleration", 10), ("headway", 12),
                     ("relative_speed", 10)):
    x, y = a[name].values, b[name].values
    assert np.array_equal(np.isnan(x), np.isnan(y)), name
    scale = np.nanmax(np.abs(y))
    err = np.nanmax(np.abs(x - y))
    # A printed value of d significant digits is within half a unit of its last digit.
    assert err <= scale * 10.0 ** (1 - digits), (name, err, scale)
    assert b[name].attrs["units"], name
assert b.attrs["status"] == "completed"
assert "simulation.output=netcdf" in b.attrs["overrides"]
assert b.attrs["scenario"].startswith("m = ")
# The figures read either file, and mark a run that stopped.
import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from ccfm import figures as F  # noqa: E402
for path in (f"{scratch}/csv/trajectory.csv", f"{scratch}/nc/trajectory.nc"):
    d = F.timespace_from_file(path, "run")
    np.testing.assert_allclose(d["run"]["speed"], b.speed.values, rtol=1e-11)
    assert d["run"]["stop"] is None
    fig = plt.figure()
    F.plot_timespace(d, fig)
    plt.close(fig)
collision = os.path.join(os.path.dirname(__file__), "..", "data", "collision.toml")
for fmt in ("csv", "netcdf"):
    r = subprocess.run([binary, "simulate", collision, "-q", "--format", fmt, "--out", f"{scratch}/stop-{fmt}"],
                       stdout=subprocess.DEVNULL)
    assert r.returncode == 3, r.returncode
    ext = "nc" if fmt == "netcdf" else "csv"
    stop = F.timespace_from_file(f"{scratch}/stop-{fmt}/trajectory.{ext}")
    stop = next(iter(stop.values()))["stop"]
    assert stop and stop["vehicle"] == 1 and stop["time"] > 0, stop
# The same directory, the other format: only this run's trajectory file remains.
subprocess.run([binary, *common, "--out", f"{scratch}/nc"], check=True, stdout=subprocess.DEVNULL)
assert sorted(os.listdir(f"{scratch}/nc")) == ["summary.json", "trajectory.csv"], os.listdir(f"{scratch}/nc")
shutil.rmtree(scratch, ignore_errors=True)
print("netcdf matches csv")
