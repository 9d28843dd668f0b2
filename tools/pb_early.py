#!/usr/bin/python3
"""The DEM's response to the step J_i -> J_f at small strain, and its P_b(0+) estimator.

usage: pb_early.py DEM.h5 [DEM.h5 ...] PREFIX [--window 0.5] [--smooth 5]
       pb_early.py --selftest OUTDIR

The model's P_b(0+) is instantaneous: the layer is frictional as soon as P_p/P_rep is large. In
the DEM the jump at the step (the first output, strain 1e-4) is only the viscous response of a
still frictionless contact network; P_b then grows while the fraction of frictional contacts
builds up (over strains ~0.01-0.1) and peaks once the network has responded, before the dilation
relaxes it. The estimator used here is that peak: the maximum of P_b(gamma) (a running mean over
--smooth outputs) over 0 < gamma <= --window, reported with its strain, beside the jump at the
first output and the frictional fraction at the peak. A run that ended inside the window with its
peak on its last usable output (h5schema.pb_peak_at_end: P_b may still have been rising) is
flagged "at_end", its peak a lower bound. Runs of the same set-up (H, mu_p, P_hat)
with different seeds are summarised as mean and standard deviation.

Writes PREFIX.png (P_b/P_rep and the frictional fraction against strain, log axis, one colour per
run, the estimator marked) and PREFIX.txt (table). Exits 2 with one line for an unusable file.
"""
import os
import sys

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402


def early(path, window, smooth):
    with S.Run(path) as run:
        if run.geometry != "walls" or run.mode != "transient":
            raise ValueError("not a walls transient run")
        g = run.series("strain")
        pb = run.series("P_bottom")
        fr = run.series("frictional_fraction")
        if g is None or pb is None or len(g) < 3:
            raise ValueError("no main-phase P_bottom series")
        gv, pv = np.asarray(g.value, float), np.asarray(pb.value, float) / run.P_rep
        fv = np.asarray(fr.value, float) if fr is not None else np.full(len(gv), np.nan)
        peak, i = S.pb_peak(gv, pv, window, smooth)
        if i is None:
            raise ValueError("no output in 0 < strain <= %g" % window)
        at_end = S.pb_peak_at_end(gv, pv, window, smooth)
        first = int(np.flatnonzero(gv > 0)[0])
        return dict(file=os.path.basename(path), H0=float(run.series("wall_position").value[0]),
                    H=float(run.params["H"]), mu_p=float(run.params["mu_p"]),
                    P_hat=float(run.params["P_hat"]), g=gv, pb=pv, fr=fv, peak=peak,
                    g_peak=float(gv[i]), f_peak=float(fv[i]), jump=float(pv[first]),
                    g_jump=float(gv[first]), at_end=at_end)


def selftest(outdir):
    """The estimator on synthetic P_b(gamma): a rise to 1000 at strain 0.03 and a decay, on the
    runs' output strains (log-spaced to 0.0316, then every 0.01), with 2 % seeded noise. The
    expected peak is written out here loop by loop: the largest mean of 5 consecutive outputs.
    Run to 0.6, and cut at 0.08 (after the peak), the estimator must return that mean, centred
    at 0.02-0.045, not flagged at the end; cut at 0.02 (still rising) it must flag the peak at the
    end and return the mean of the last 5 outputs, not one padded with zeros."""
    rng = np.random.default_rng(3)
    g = np.concatenate([[0.0], np.round(np.logspace(-4, -1.5, 21), 5),
                        0.0316 + 0.01 * np.arange(1, 57)])
    true = 1000.0 * np.where(g < 0.03, (g / 0.03) ** 0.5, np.exp(-(g - 0.03) / 0.2))
    pb = true * (1 + 0.02 * rng.standard_normal(len(g)))
    fails = []
    for end, want_end in ((0.6, False), (0.08, False), (0.02, True)):
        gm, pm = g[g <= end + 1e-12], pb[g <= end + 1e-12]
        best, centre = -1.0, None
        for c in range(2, len(gm) - 2):
            if gm[c] > 0:
                mean5 = sum(pm[c - 2:c + 3]) / 5.0
                if mean5 > best:
                    best, centre = mean5, c
        peak, i = S.pb_peak(gm, pm)
        at = S.pb_peak_at_end(gm, pm)
        line = "cut at %g: peak %.2f at strain %.4g (expected %.2f at %.4g), at_end %s" % (
            end, peak, gm[i], best, gm[centre], at)
        print(line)
        if at is not want_end:
            fails.append(line + " (at_end should be %s)" % want_end)
        if i != centre or abs(peak - best) > 1e-9 * best:
            fails.append(line + " (not the largest complete 5-output mean)")
        if not want_end and not 0.02 <= gm[i] <= 0.045:
            fails.append(line + " (the peak of P_b is at 0.03)")
        if want_end and i != len(gm) - 3:
            fails.append(line + " (a still rising run: the last complete mean)")
    os.makedirs(outdir, exist_ok=True)
    with open(os.path.join(outdir, "pb_early_selftest.txt"), "w") as fh:
        fh.write("\n".join(fails) + "\n")
    for f in fails:
        print("FAIL: " + f, file=sys.stderr)
    return 1 if fails else 0


def main(argv):
    import argparse
    if argv[:1] == ["--selftest"]:
        if len(argv) != 2:
            print("usage: pb_early.py --selftest OUTDIR", file=sys.stderr)
            return 2
        return selftest(argv[1])
    ap = argparse.ArgumentParser(description="early DEM response and the P_b(0+) estimator")
    ap.add_argument("files", nargs="+", help="DEM.h5 [DEM.h5 ...] PREFIX")
    ap.add_argument("--window", type=float, default=0.5, help="strain window of the peak")
    ap.add_argument("--smooth", type=int, default=5, help="running mean over this many outputs")
    a = ap.parse_args(argv)
    if len(a.files) < 2 or a.files[-1].endswith(".h5"):
        ap.error("need DEM.h5 files and an output PREFIX")
    rows = []
    for f in a.files[:-1]:
        st = S.run_status(f) if os.path.exists(f) else "missing"
        if st != "complete":  # a run still going (or stopped): the figures use finished runs
            print("pb_early: skipping %s (status: %s)" % (f, st), file=sys.stderr)
            continue
        try:
            rows.append(early(f, a.window, a.smooth))
        except (OSError, ValueError, KeyError) as e:
            print("pb_early: %s: %s" % (f, e), file=sys.stderr)
            return 2
    prefix = a.files[-1]
    os.makedirs(os.path.dirname(prefix) or ".", exist_ok=True)
    rows.sort(key=lambda r: r["H0"])
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    # one colour per nominal H (the seeds share it), mu_p = 0 dashed; one legend entry each
    hs = sorted({r["H"] for r in rows})
    cmap = plt.get_cmap("viridis")
    col = {h: cmap(k / max(len(hs) - 1, 1)) for k, h in enumerate(hs)}
    seen = set()
    for r in rows:
        m = r["g"] > 0
        key = (r["H"], r["mu_p"] == 0)
        ls = "--" if r["mu_p"] == 0 else "-"
        ax1.plot(r["g"][m], r["pb"][m], ls, lw=1, color=col[r["H"]],
                 label=None if key in seen else "H/a = %g%s" % (
                     r["H"], ", $\\mu_p$ = 0" if r["mu_p"] == 0 else ""))
        seen.add(key)
        ax1.plot([r["g_peak"]], [r["peak"]], "o", color=col[r["H"]], mfc="none", ms=8)
        ax2.plot(r["g"][m], r["fr"][m], ls, lw=1, color=col[r["H"]])
    ax1.axvline(a.window, color="0.6", lw=0.8, ls=":")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        ax.set_xlabel(r"strain $\gamma$ after the step")
        ax.grid(alpha=0.3)
    ax1.set_yscale("log")
    ax1.set_ylabel(r"$P_p^b / P_{rep}$")
    ax1.set_title("a) bottom pressure; o = the P_b(0+) estimator (peak, gamma <= %g)" % a.window,
                  loc="left", fontsize=9)
    ax1.legend(fontsize=7)
    ax2.set_ylabel("fraction of frictional contacts")
    ax2.set_title("b) the contact network's response", loc="left", fontsize=9)
    fig.tight_layout()
    fig.savefig(prefix + ".png", dpi=120)
    plt.close(fig)
    lines = ["# P_b(0+) estimator (tools/pb_early.py): peak of the %d-output running mean of "
             "P_b over 0 < strain <= %g" % (a.smooth, a.window),
             "# file H0 P_hat jump_at_first_output strain_first peak strain_peak "
             "frictional_fraction_at_peak at_end"]
    for r in rows:
        lines.append("%s %.6g %.4g %.4g %.3g %.4g %.3g %.3f %s" % (
            r["file"], r["H0"], r["P_hat"], r["jump"], r["g_jump"], r["peak"], r["g_peak"],
            r["f_peak"], "at_end" if r["at_end"] else "-"))
    # runs of the same set-up (H, mu_p, P_hat) and different seeds: mean and spread
    groups = S.seed_groups(rows, lambda r: (r["H"], r["mu_p"], r["P_hat"]), lambda r: r["peak"])
    lines.append("# per set-up (seeds): H mu_p P_hat n_runs peak_mean peak_sd jump_mean strain_peak_mean")
    for (H, mu, P), g in sorted(groups.items()):
        rs = g["runs"]
        lines.append("group %.6g %.3g %.4g %d %.4g %.3g %.4g %.3g"
                     % (H, mu, P, g["n"], g["mean"], g["sd"],
                        np.mean([r["jump"] for r in rs]), np.mean([r["g_peak"] for r in rs])))
    with open(prefix + ".txt", "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
