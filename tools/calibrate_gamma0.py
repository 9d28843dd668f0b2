#!/usr/bin/python3
"""Calibrate the model's dilatancy strain scale gamma0 on DEM transients (docs/physics.md §9).

usage: calibrate_gamma0.py DEM.h5 [DEM.h5 ...] PREFIX [--model-config FILE] [--flowrules FILE]
                           [--bin build/shearjam] [--lo 0.005] [--hi 2]

Each DEM.h5 is a walls `mode = transient` run (J_i -> J_f at P_hat). Its top-wall trajectory after
the step, d(gamma) = (H(gamma) - H(0)) / H(0) with H the gap between the wall centre lines, is
compared with the model's for the same H(0), P_hat, J_i, J_f (a `shearjam model` transient per
trial gamma0, on --model-config with --flowrules when given). The Reynolds law sets the *strain
scale* of the dilation through gamma0, while its *amplitude* is set by the flow rules
(phi_st(J_i) -> phi_st(J_f)); so gamma0 is fitted to the shape d(gamma) / d(gamma_end) (least
squares over the DEM output strains; log-spaced gamma0 grid then golden section,
h5schema.minimise_log), per run and for all runs together, and the amplitude ratio
d_DEM(gamma_end) / d_model(gamma_end) is reported beside it as the flow-rule check. The uncertainty is the range of gamma0 whose cost is at most
twice the minimum (per run), and the spread of the per-run values (together).

Writes PREFIX.png (d(gamma) DEM and model at the joint gamma0, and the normalised shapes) and
PREFIX.txt (table). Exits 2 with one line on stderr for an unusable file.
"""
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402


def dem_trajectory(path):
    with S.Run(path) as run:
        p = run.params
        if run.geometry != "walls" or run.mode != "transient":
            raise ValueError("not a walls transient run")
        g = run.series("strain")
        w = run.series("wall_position")
        if g is None or w is None or len(g) < 3:
            raise ValueError("no main-phase wall_position series")
        H0 = float(w.value[0])
        return dict(file=os.path.basename(path), H0=H0, P_hat=float(p["P_hat"]), J_i=float(p["J_i"]),
                    J_f=float(p["J_f"]), g=np.asarray(g.value, float),
                    d=(np.asarray(w.value, float) - H0) / H0)


def model_trajectory(a, case, gamma0, tmp):
    out = os.path.join(tmp, "m.h5")
    cmd = [a.bin, "model", a.model_config, "--set", "H=%.10g" % case["H0"],
           "--set", "P_hat=%.10g" % case["P_hat"], "--set", "J_i=%.10g" % case["J_i"],
           "--set", "J_f=%.10g" % case["J_f"], "--set", "gamma0=%.10g" % gamma0,
           "--set", "strain_end=%.10g" % float(case["g"][-1]), "--set", "out_dgamma=%.10g"
           % max(float(case["g"][-1]) / 200, 1e-4), "--set", "progress=0", "--set", "output=" + out]
    if a.flowrules:
        cmd += ["--set", "flowrules=" + a.flowrules]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError("model failed: %s" % (r.stderr.strip().splitlines() or ["?"])[-1])
    with S.Run(out) as run:
        g = np.asarray(run.series("strain").value, float)
        w = np.asarray(run.series("wall_position").value, float)
    return g, (w - w[0]) / w[0]


def shape_cost(case, gm, dm):
    dmi = np.interp(case["g"], gm, dm)
    if abs(dmi[-1]) <= 0 or abs(case["d"][-1]) <= 0:
        return math.inf
    return float(np.mean((case["d"] / case["d"][-1] - dmi / dmi[-1]) ** 2))


def main(argv):
    import argparse
    ap = argparse.ArgumentParser(description="calibrate gamma0 on DEM transients")
    ap.add_argument("files", nargs="+", help="DEM.h5 [DEM.h5 ...] PREFIX")
    ap.add_argument("--model-config", default="configs/model_fig2.ini")
    ap.add_argument("--flowrules", default=None)
    ap.add_argument("--bin", default="build/shearjam")
    ap.add_argument("--lo", type=float, default=0.005)
    ap.add_argument("--hi", type=float, default=2.0)
    a = ap.parse_args(argv)
    if len(a.files) < 2 or a.files[-1].endswith(".h5"):
        ap.error("need DEM.h5 files and an output PREFIX")
    files, prefix = a.files[:-1], a.files[-1]
    cases = []
    for f in files:
        try:
            cases.append(dem_trajectory(f))
        except (OSError, ValueError, KeyError) as e:
            print("calibrate_gamma0: %s: %s" % (f, e), file=sys.stderr)
            return 2
    os.makedirs(os.path.dirname(prefix) or ".", exist_ok=True)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cache = {}

        def traj(i, g0):
            key = (i, round(math.log(g0), 9))
            if key not in cache:
                cache[key] = model_trajectory(a, cases[i], g0, tmp)
            return cache[key]

        for i, c in enumerate(cases):
            g0, cmin, grid, cs = S.minimise_log(lambda x: shape_cost(c, *traj(i, x)), a.lo, a.hi)
            ok = grid[cs <= 2 * max(cmin, 1e-12)]
            gm, dm = traj(i, g0)
            amp = c["d"][-1] / np.interp(c["g"][-1], gm, dm)
            rows.append(dict(c, gamma0=g0, lo=float(ok.min()) if len(ok) else math.nan,
                             hi=float(ok.max()) if len(ok) else math.nan, rms=math.sqrt(cmin),
                             amp=float(amp)))
        joint = S.minimise_log(lambda x: sum(shape_cost(c, *traj(i, x)) for i, c in enumerate(cases)),
                               a.lo, a.hi)
        gj = joint[0]
        fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
        for i, c in enumerate(cases):
            gm, dm = traj(i, gj)
            l, = ax1.plot(c["g"], c["d"], "o", ms=3, mfc="none", label="DEM H/a = %.0f" % c["H0"])
            ax1.plot(gm, dm, "-", color=l.get_color(), lw=1, label="model")
            dmi = np.interp(c["g"], gm, dm)
            ax2.plot(c["g"], c["d"] / c["d"][-1], "o", ms=3, mfc="none", color=l.get_color())
            ax2.plot(c["g"], dmi / dmi[-1], "-", color=l.get_color(), lw=1)
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xlabel(r"strain $\gamma$ after the step")
        ax.grid(alpha=0.3)
    ax1.set_ylabel(r"$(H(\gamma) - H(0)) / H(0)$")
    ax1.set_title(r"a) top-wall trajectory, model at $\gamma_0$ = %.3g" % gj, loc="left", fontsize=10)
    ax1.legend(fontsize=7)
    ax2.set_ylabel("normalised by the last DEM strain")
    ax2.set_title("b) shapes (what gamma0 is fitted to)", loc="left", fontsize=10)
    fig.tight_layout()
    fig.savefig(prefix + ".png", dpi=120)
    plt.close(fig)
    g_each = np.array([r["gamma0"] for r in rows])
    lines = ["# gamma0 calibration (tools/calibrate_gamma0.py), model config %s%s"
             % (a.model_config, ", flow rules " + a.flowrules if a.flowrules else ""),
             "# file H0 P_hat J_i J_f gamma_end gamma0 gamma0_lo gamma0_hi shape_rms "
             "amplitude_DEM/model"]
    for r in rows:
        lines.append("%s %.6g %.4g %.4g %.4g %.4g %.4g %.4g %.4g %.3g %.3f"
                     % (r["file"], r["H0"], r["P_hat"], r["J_i"], r["J_f"], r["g"][-1], r["gamma0"],
                        r["lo"], r["hi"], r["rms"], r["amp"]))
    lines.append("gamma0_joint = %.4g   # all runs together, shape rms %.3g"
                 % (gj, math.sqrt(joint[1] / len(cases))))
    lines.append("gamma0_spread = %.3g   # standard deviation of the per-run values (%d runs)"
                 % (float(np.std(g_each, ddof=1)) if len(rows) > 1 else math.nan, len(rows)))
    with open(prefix + ".txt", "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
