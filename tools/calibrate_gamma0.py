#!/usr/bin/python3
"""Calibrate the model's dilatancy strain scale gamma0 on DEM transients (docs/physics.md §9).

usage: calibrate_gamma0.py DEM.h5 [DEM.h5 ...] PREFIX [--model-config FILE] [--flowrules FILE]
                           [--bin build/shearjam] [--lo 0.005] [--hi 2]
                           [--gmax G] [--absolute] [--phi-init-dem]
       calibrate_gamma0.py --selftest DIR

Each DEM.h5 is a walls `mode = transient` run (J_i -> J_f at P_hat). Its top-wall trajectory after
the step, d(gamma) = (H(gamma) - H(0)) / H(0) with H the gap between the wall centre lines, is
compared with the model's for the same H(0), P_hat, J_i, J_f (a `shearjam model` transient per
trial gamma0, on --model-config with --flowrules when given). The Reynolds law sets the *strain
scale* of the dilation through gamma0, while its *amplitude* is set by the flow rules
(phi_st(J_i) -> phi_st(J_f)); so gamma0 is fitted to the *shape* of d(gamma): the cost is the
mean of (d_DEM - A d_model)^2 / d_DEM(gamma_end)^2 over the DEM output strains, with A the
least-squares factor at each trial gamma0 (log-spaced gamma0 grid then golden section,
h5schema.minimise_log), per run and for all runs together. A at the fitted gamma0 is reported
as the amplitude ratio DEM / model, the flow-rule check. The uncertainty is the range of gamma0
whose cost is at most twice the minimum (per run; its ends found by bisection in log gamma0, or
the search bound where the cost stays below), and the spread of the per-run values (together).

Variants, for the question of which strain range sets P_b(0+) (docs/physics.md §9):
  --gmax G        fit over the DEM output strains 0 < gamma <= G only;
  --absolute      fit d(gamma) itself (A = 1), not its shape: the amplitude error of the flow
                  rules then enters gamma0, and with a small G the fit targets the initial
                  dilation rate, which is what sets the model's 0+ pressure;
  --phi-init-dem  start each model transient at the DEM's phi_bulk at the step (key phi_init)
                  instead of the flow rule's phi at J_i.
--selftest DIR writes a synthetic walls transient whose top wall follows the model at a known
gamma0 and checks that the calibration returns it, inside its interval (tests/test_tools.c).

Writes PREFIX.png (d(gamma) DEM and model at the joint gamma0, and the normalised shapes) and
PREFIX.txt (table). Exits 2 with one line on stderr for an unusable file.
"""
import argparse
import math
import os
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
        pb = run.series("phi_bulk")
        return dict(file=os.path.basename(path), H0=H0, P_hat=float(p["P_hat"]), J_i=float(p["J_i"]),
                    J_f=float(p["J_f"]), g=np.asarray(g.value, float),
                    d=(np.asarray(w.value, float) - H0) / H0,
                    phi0=float(pb.value[0]) if pb is not None else math.nan)


def window(case, gmax):
    """The case restricted to the output strains 0 < gamma <= gmax (all when gmax is None)."""
    if gmax is None:
        return case
    keep = case["g"] <= gmax * (1 + 1e-9)
    if np.count_nonzero(keep) < 3:
        raise ValueError("fewer than 3 output strains below gmax = %g" % gmax)
    return dict(case, g=case["g"][keep], d=case["d"][keep])


def model_trajectory(a, case, gamma0, tmp, phi_init=None, extra=()):
    """The model transient of a DEM case (dem_trajectory) at gamma0 (and further --set pairs
    extra): its strains and dilation (H - H0)/H0; the file stays in tmp as m.h5."""
    sets = ["--set", "H=%.10g" % case["H0"], "--set", "P_hat=%.10g" % case["P_hat"],
            "--set", "J_i=%.10g" % case["J_i"], "--set", "J_f=%.10g" % case["J_f"],
            "--set", "gamma0=%.10g" % gamma0, "--set", "strain_end=%.10g" % float(case["g"][-1]),
            "--set", "out_dgamma=%.10g" % max(float(case["g"][-1]) / 200, 1e-4),
            "--set", "progress=0"]
    if a.flowrules:
        sets += ["--set", "flowrules=" + a.flowrules]
    if phi_init is not None:
        sets += ["--set", "phi_init=%.8f" % phi_init]
    out = S.run_model(a.bin, a.model_config, sets + list(extra), os.path.join(tmp, "m.h5"))
    with S.Run(out) as run:
        g = np.asarray(run.series("strain").value, float)
        w = np.asarray(run.series("wall_position").value, float)
    return g, (w - w[0]) / w[0]


def amplitude(case, gm, dm):
    """The least-squares factor A of d_DEM ~ A d_model at the DEM's strains."""
    dmi = np.interp(case["g"], gm, dm)
    den = float(np.dot(dmi, dmi))
    return float(np.dot(case["d"], dmi)) / den if den > 0 else math.nan


def shape_cost(case, gm, dm, absolute=False):
    """Mean squared difference of the DEM's d(gamma) and the model's times A at the DEM's
    strains, over the DEM's d at the last strain squared: A is the least-squares factor (the
    shape fit) or 1 (absolute)."""
    dmi = np.interp(case["g"], gm, dm)
    A = 1.0 if absolute else amplitude(case, gm, dm)
    if not math.isfinite(A) or abs(case["d"][-1]) <= 0:
        return math.inf
    return float(np.mean((case["d"] - A * dmi) ** 2)) / case["d"][-1] ** 2


def interval(cost, x0, c0, grid, cs, lo, hi, iters=30):
    """The range of x around the minimum x0 (cost c0) where cost(x) <= 2 c0: each end bisected
    in log x between x0 and the nearest grid point beyond it whose cost exceeds the level; the
    search bound where none does."""
    level = 2 * max(c0, 1e-12)
    ends = []
    for side in (-1, 1):
        beyond = [x for x, c in zip(grid, cs) if (x - x0) * side > 0 and c > level]
        if not beyond:
            ends.append(lo if side < 0 else hi)
            continue
        outer = min(beyond, key=lambda x: abs(math.log(x / x0)))
        ends.append(S.bisect_log(lambda x: cost(x) <= level, x0, outer, iters))
    return ends[0], ends[1]


def read_table(path):
    """Per-run rows {file: (gamma0, lo, hi, rms, H0)} and the joint gamma0 (nan without one) of a
    PREFIX.txt; tools/report.py reads the tables through it."""
    rows, joint = {}, math.nan
    with open(path) as fh:
        for ln in fh:
            w = ln.split()
            if not w or w[0].startswith("#"):
                continue
            if w[0] == "gamma0_joint" and len(w) > 2:
                joint = float(w[2])
            elif w[0].endswith(".h5") and len(w) >= 10:
                rows[w[0]] = tuple(float(v) for v in w[6:10]) + (float(w[1]),)
    return rows, joint


def selftest(outdir, gamma0=0.3):
    """A synthetic walls transient (h5schema.make_synthetic) whose top wall follows the model at
    gamma0, plus a seeded noise of 0.5 % of its final dilation: the shape fit over all strains,
    and the value fit over gamma <= 0.2, must both return gamma0 to 3 %, inside an interval that
    brackets it and is narrower than a factor 1.5. Returns 0 or 1."""
    import h5py
    os.makedirs(outdir, exist_ok=True)
    path = os.path.join(outdir, "cal_selftest.h5")
    S.make_synthetic(path, "walls_transient", H=60.0, P_hat=0.75, J_i=1e-3, J_f=0.1,
                     strain_end=1.0, particles=False)
    case = dem_trajectory(path)
    ns = argparse.Namespace(bin="build/shearjam", model_config="configs/model_fig2.ini",
                            flowrules=None)
    with tempfile.TemporaryDirectory() as tmp:
        gm, dm = model_trajectory(ns, case, gamma0, tmp)
    d = np.interp(case["g"], gm, dm)
    d[1:] += 0.005 * d[-1] * np.random.default_rng(7).standard_normal(len(d) - 1)
    with h5py.File(path, "r+") as f:
        f["observables/wall_position/value"][...] = case["H0"] * (1 + d)
    bad = 0
    for tag, extra in (("shape", []), ("value", ["--gmax", "0.2", "--absolute"])):
        prefix = os.path.join(outdir, "cal_selftest_" + tag)
        with open(os.devnull, "w") as null:
            old, sys.stdout = sys.stdout, null
            try:
                rc = main([path, prefix] + extra)
            finally:
                sys.stdout = old
        rows, joint = read_table(prefix + ".txt") if rc == 0 else ({}, math.nan)
        g0, lo, hi, rms = rows.get("cal_selftest.h5", (math.nan,) * 5)[:4]
        ok = rc == 0 and abs(g0 / gamma0 - 1) < 0.03 and abs(joint / gamma0 - 1) < 0.03 \
            and lo < gamma0 < hi and lo < g0 < hi and hi / lo < 1.5 and rms < 0.02
        print("selftest %s fit: gamma0 %.5g in [%.4g, %.4g], joint %.5g, rms %.2g (true %g): %s"
              % (tag, g0, lo, hi, joint, rms, gamma0, "ok" if ok else "FAILED"))
        bad += not ok
    return 1 if bad else 0


def main(argv):
    ap = argparse.ArgumentParser(description="calibrate gamma0 on DEM transients")
    ap.add_argument("files", nargs="+", help="DEM.h5 [DEM.h5 ...] PREFIX")
    ap.add_argument("--model-config", default="configs/model_fig2.ini")
    ap.add_argument("--flowrules", default=None)
    ap.add_argument("--bin", default="build/shearjam")
    ap.add_argument("--lo", type=float, default=0.005)
    ap.add_argument("--hi", type=float, default=2.0)
    ap.add_argument("--gmax", type=float, default=None)
    ap.add_argument("--absolute", action="store_true")
    ap.add_argument("--phi-init-dem", action="store_true")
    if argv[:1] == ["--selftest"]:
        if len(argv) != 2:
            ap.error("--selftest DIR")
        return selftest(argv[1])
    a = ap.parse_args(argv)
    if len(a.files) < 2 or a.files[-1].endswith(".h5"):
        ap.error("need DEM.h5 files and an output PREFIX")
    files, prefix = a.files[:-1], a.files[-1]
    cases = []
    for f in files:
        try:
            c = window(dem_trajectory(f), a.gmax)
            if a.phi_init_dem and not math.isfinite(c["phi0"]):
                raise ValueError("no phi_bulk series (--phi-init-dem)")
            cases.append(c)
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
                cache[key] = model_trajectory(a, cases[i], g0, tmp,
                                              cases[i]["phi0"] if a.phi_init_dem else None)
            return cache[key]

        for i, c in enumerate(cases):
            cost = lambda x, i=i, c=c: shape_cost(c, *traj(i, x), absolute=a.absolute)  # noqa: E731
            g0, cmin, grid, cs = S.minimise_log(cost, a.lo, a.hi)
            lo, hi = interval(cost, g0, cmin, grid, cs, a.lo, a.hi)
            gm, dm = traj(i, g0)
            amp = amplitude(c, gm, dm)
            rows.append(dict(c, gamma0=g0, lo=lo, hi=hi, rms=math.sqrt(cmin), amp=float(amp)))
        joint = S.minimise_log(lambda x: sum(shape_cost(c, *traj(i, x), absolute=a.absolute)
                                             for i, c in enumerate(cases)), a.lo, a.hi)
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
    lines = ["# gamma0 calibration (tools/calibrate_gamma0.py), model config %s%s; fit: %s of "
             "d(gamma) over %s%s"
             % (a.model_config, ", flow rules " + a.flowrules if a.flowrules else "",
                "the value" if a.absolute else "the shape",
                "gamma <= %g" % a.gmax if a.gmax is not None else "every output strain",
                ", model started at the DEM's phi_bulk" if a.phi_init_dem else ""),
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
