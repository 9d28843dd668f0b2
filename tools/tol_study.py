#!/usr/bin/python3
"""The PCG stopping-tolerance study (docs/numerics.md "Stopping test"): the same runs with the
reference CHOLMOD solve, the relative pcg_tol = 1e-10 and the force-scaled pcg_force_tol at
several values; the observables against CHOLMOD and the solver cost, as a Markdown table.

  tools/tol_study.py OUTDIR [--bin build/shearjam] [--strain 0.3] [--jobs 2] [--quick]
                     [--norm max|2]

--norm: pcg_force_norm of the pcg_force_tol runs (max: every body's residual below the bound;
2: the 2-norm over all of them, the default until 2026-12-17).

Cases: Lees-Edwards N = 2000 frictionless and frictional (configs/le_*.ini) and the walls
transient of configs/demo.ini. Two measures per observable:
  early  max |x - x_ref| / mean |x_ref| over the first `early` strain (0.05), where the runs are
         still deterministic copies of one another (chaos separates them later)
  mean   the mean over the second half of the run against CHOLMOD's, in units of the reference's
         standard error (the noise of a time average; blocks of 0.02 strain)
Runs are single-threaded (OMP_NUM_THREADS=1), `--jobs` at a time. Writes OUTDIR/tol_study.md."""
import argparse
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import h5py
import numpy as np

# case: (config, observables, extra --set): the walls case with a short preparation, so that its
# runs start from (nearly) one state and stay comparable step by step early on
CASES = {
    "le_frictionless": ("configs/le_frictionless.ini", ["tau", "P_mean"], []),
    "le_frictional": ("configs/le_frictional.ini", ["tau", "P_mean", "frictional_fraction"], []),
    "walls_transient": ("configs/demo.ini", ["P_bottom", "wall_position", "tau"],
                        ["prep_strain_min=0.02", "prep_strain_max=0.02", "prep_window=0.01"]),
}
SOLVES = [("cholmod", ["solver=cholmod"]),
          ("pcg_tol=1e-10", ["solver=pcg", "pcg_tol=1e-10", "pcg_force_tol=0"])]
FORCE_TOLS = [1e-8, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2]


def run(bin_, out, cfg, sets, strain):
    args = [bin_, "run", cfg, "--set", "progress=0", "--set", "output=" + out,
            "--set", "strain_end=%g" % strain]
    for s in sets:
        args += ["--set", s]
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    t0 = time.time()
    r = subprocess.run(args, env=env, capture_output=True, text=True)
    if r.returncode:
        sys.exit("tol_study: %s failed (%d): %s" % (" ".join(args), r.returncode, r.stderr))
    return time.time() - t0


def series(path, name):
    with h5py.File(path, "r") as f:
        g = f["/observables"]
        return g["strain/value"][()], g[name + "/value"][()]


def block_sem(g, x, lo, hi, width=0.02):
    sel = (g > lo) & (g <= hi)
    gs, xs = g[sel], x[sel]
    if len(xs) < 4:
        return np.nan
    nb = max(2, int((hi - lo) / width))
    edges = np.linspace(lo, hi, nb + 1)
    means = [xs[(gs > a) & (gs <= b)].mean() for a, b in zip(edges[:-1], edges[1:])
             if ((gs > a) & (gs <= b)).any()]
    return np.std(means, ddof=1) / np.sqrt(len(means)) if len(means) > 1 else np.nan


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("outdir")
    ap.add_argument("--bin", default="build/shearjam")
    ap.add_argument("--strain", type=float, default=0.3)
    ap.add_argument("--early", type=float, default=0.05)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="two force tolerances, strain 0.1")
    ap.add_argument("--norm", choices=["max", "2"], default="max")
    a = ap.parse_args()
    os.makedirs(a.outdir, exist_ok=True)
    ftols = FORCE_TOLS if not a.quick else [1e-6, 1e-4]
    strain = a.strain if not a.quick else 0.1
    solves = SOLVES + [("pcg_force_tol=%g %s" % (t, a.norm),
                        ["solver=pcg", "pcg_force_tol=%g" % t, "pcg_force_norm=" + a.norm])
                       for t in ftols]
    jobs = []
    for case, (cfg, _, extra) in CASES.items():
        for label, sets in solves:
            out = os.path.join(a.outdir, "%s_%s.h5" % (case, label.replace("=", "")
                                                       .replace(" ", "_")))
            jobs.append((case, label, out, cfg, sets + extra))
    with ThreadPoolExecutor(a.jobs) as ex:
        walls = list(ex.map(lambda j: run(a.bin, j[2], j[3], j[4], strain), jobs))
    rows = ["| case | solve | iterations / solve | solve ms (median) | wall s | observable: "
            "early max rel. diff, mean (diff / SEM) |", "|---|---|---|---|---|---|"]
    ref = {}
    for (case, label, out, cfg, sets), wall in zip(jobs, walls):
        names = CASES[case][1]
        if label == "cholmod":
            ref[case] = out
        g, it = series(out, "solver_iterations")
        _, sec = series(out, "solve_seconds")
        cells = []
        for nm in names:
            gr, xr = series(ref[case], nm)
            gx, x = series(out, nm)
            n = min(len(xr), len(x))
            early = (gr[:n] <= a.early + 1e-12)
            scale = np.mean(np.abs(xr[:n][early])) or 1.0
            e = np.max(np.abs(x[:n][early] - xr[:n][early])) / scale
            lo, hi = 0.5 * strain, strain
            mr = xr[(gr > lo) & (gr <= hi)].mean()
            mx = x[(gx > lo) & (gx <= hi)].mean()
            sem = block_sem(gr, xr, lo, hi)
            cells.append("%s %.1e, %+.2f" % (nm, e, (mx - mr) / sem if sem > 0 else np.nan))
        rows.append("| %s | %s | %.1f | %.2f | %.1f | %s |" % (
            case, label, np.mean(it[1:]) if len(it) > 1 else np.nan, 1e3 * np.median(sec), wall,
            "; ".join(cells)))
    text = "\n".join(rows) + "\n"
    with open(os.path.join(a.outdir, "tol_study.md"), "w") as f:
        f.write("Strain %g, early window %g, pcg_force_norm %s, %s\n\n" % (
            strain, a.early, a.norm, time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())))
        f.write(text)
    print(text, end="")


if __name__ == "__main__":
    main()
