"""
6. A parameter study, on all cores and on a cluster
===================================================

``sweep`` runs the analysis (and with ``simulate`` a simulation) at every point
of the product grid of any keys: the regime map of a design space, a delay
study, a study of a ring's size. Points run on every core; under MPI the same
command spreads them over the ranks of a cluster and writes the same files.
"""

# %%
# The regime map of one follower
# ------------------------------
# One GHR follower (m = 2, l = 1) at 10 m/s and 20 m, its sensitivity and delay
# varied over a 40 x 40 grid: 1600 analyses on every core (``threads=0``).
import math
import os
import shutil
import subprocess
import tempfile

import matplotlib.pyplot as plt
import numpy as np

import ccfm

s = ccfm.build(m=2.0, l=1.0, leader={"speed": 10.0}, vehicles=[{"alpha": 0.5, "tau": 0.4, "headway": 20.0}])
grid = {"vehicle.1.alpha": "0.05:1.0:40", "vehicle.1.tau": "0.05:1.0:40"}
c = ccfm.sweep(s, grid, threads=0)
alpha, tau = c["vehicle.1.alpha"], c["vehicle.1.tau"]
print(len(alpha), "points;", int(np.sum(c["locally_stable"])), "locally stable")

# %%
# Every point is checked against the closed forms: with g tau = alpha U^2 tau / b,
# locally stable below pi/2, string stable up to 1/2, non-oscillatory up to 1/e.
# A serial run gives the same columns: the points are independent, and the
# order of the results is the grid's, whatever the thread count.
g_tau = alpha * 10.0**2 / 20.0 * tau
assert np.array_equal(np.asarray(c["locally_stable"]), g_tau < math.pi / 2)
assert np.array_equal(np.asarray(c["string_stable"]), g_tau <= 0.5)
assert np.array_equal(np.asarray(c["non_oscillatory"]), g_tau <= 1 / math.e)
serial = ccfm.sweep(s, grid, threads=1)
assert np.array_equal(serial["convergence_rate"], c["convergence_rate"])

regime = np.where(~np.asarray(c["locally_stable"]), 3,
                  np.where(np.asarray(c["non_oscillatory"]), 0, np.where(np.asarray(c["string_stable"]), 1, 2)))
fig, ax = plt.subplots(figsize=(6, 4.5))
shape = (40, 40)  # the last key (tau) varies fastest
mesh = ax.pcolormesh(alpha.reshape(shape)[:, 0], tau.reshape(shape)[0], regime.reshape(shape).T,
                     cmap=plt.get_cmap("RdYlGn_r", 4), vmin=-0.5, vmax=3.5, shading="nearest")
a_line = np.linspace(0.05, 1.0, 200)
for c_, name, at in ((1 / math.e, "1/e", 0.12), (0.5, "1/2", 0.3), (math.pi / 2, "pi/2", 0.8)):
    ax.plot(a_line, c_ * 20.0 / (a_line * 100.0), "k-", lw=0.8)
    ax.annotate(f"g tau = {name}", (at, c_ * 20.0 / (at * 100.0)), fontsize=8, ha="left", va="bottom")
ax.set(xlabel="alpha (model units)", ylabel="tau (s)", ylim=(0.05, 1.0))
bar = fig.colorbar(mesh, ticks=[0, 1, 2, 3])
bar.ax.set_yticklabels(["non-oscillatory", "string stable", "string unstable", "unstable"], fontsize=8)
fig.tight_layout()

# %%
# On a cluster
# ------------
# The same command runs under MPI (Open MPI, Debian's ``libopenmpi-dev``): every
# rank takes small chunks of points from a counter on rank 0, computes them on
# its threads, and rank 0 writes files byte-identical to a single process's. A
# SLURM batch script for a 200 x 200 simulated study on four nodes:
#
# .. code-block:: bash
#
#    #!/bin/bash
#    #SBATCH --nodes=4 --ntasks-per-node=1 --cpus-per-task=32 --time=02:00:00
#    srun ccfm sweep study.toml --vary 'vehicle.*.alpha=0.05:1:200' --vary 'vehicle.*.tau=0.05:1:200' \
#         --simulate --threads "$SLURM_CPUS_PER_TASK" --out "$SLURM_SUBMIT_DIR/study" -q
#
# Here, on one machine, two ranks against one process, simulating every point,
# and the two ``sweep.csv`` compared byte for byte (skipped where Open MPI or
# the ``ccfm`` binary is not at hand: ``CCFM_BINARY`` names it).
binary = os.environ.get("CCFM_BINARY", "build/ccfm")
mpirun = shutil.which("mpirun")
if mpirun and os.path.exists(binary):
    with tempfile.TemporaryDirectory() as tmp:
        study = os.path.join(tmp, "study.toml")
        with open(study, "w") as f:
            f.write(s.to_toml())
        args = ["sweep", study, "--vary", "vehicle.1.alpha=0.1:0.9:9", "--vary", "vehicle.1.tau=0.1:0.6:6",
                "--simulate", "-q"]
        subprocess.run([binary, *args, "--out", os.path.join(tmp, "one")], check=True, stdout=subprocess.DEVNULL)
        subprocess.run([mpirun, "-n", "2", "--oversubscribe", "--allow-run-as-root", binary, *args,
                        "--threads", "1", "--out", os.path.join(tmp, "two")], check=True, stdout=subprocess.DEVNULL)
        one, two = (open(os.path.join(tmp, d, "sweep.csv"), "rb").read() for d in ("one", "two"))
        print(f"one process and two MPI ranks: {len(one.splitlines()) - 1} points, identical: {one == two}")
        assert one == two
else:
    print("Open MPI or the ccfm binary is not here: the MPI run is skipped")
