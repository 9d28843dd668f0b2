#!/usr/bin/python3
"""One region of a walls layer through a step, beside Lees-Edwards boxes at the same rate.

usage: layer_region.py RUN.h5 [--from F] [--to T] [--strains S,S,...] [--slabs N]
                       [--box BOX.h5 ...]
       layer_region.py --selftest OUTDIR

The region is the layer's profile bins whose centres lie between F and T of the wall gap
(default 0.05-0.6: the part of a thick Fig 3c layer below its drained top, docs/physics.md §9
"The constant-volume limit in the DEM"). At the output nearest each strain of --strains (those
the run reached) it prints the region's mean phi, P/P_rep and frictional fraction, how P varies
across it (the least-squares slope of the bins' P, in P_rep per 100 a, and max - min), its
sigma_xy / P, and the bottom wall's P_b; then, for each box (a Lees-Edwards run, e.g.
tools/cv_jobs.sh's), its P/P_rep and frictional fraction at the same strain, and the first strain
where its P passes 50 P_rep (h5schema.CV_JAM, as in the report). A box sheared at another rate
than the layer's step (J_f at P_ext) is flagged. The particle frames that hold velocities give the shear-rate
profile: the mean v_x of --slabs equal slabs across the region, the rate between neighbouring
slabs over the nominal rate (top-wall speed / gap); min and max are printed per frame.
Exit 2 with one line for an unusable file or argument.
"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402

DEFAULT_STRAINS = (0.0, 0.001, 0.003, 0.01, 0.03, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0)


class Unusable(Exception):
    pass


def region_series(r, lo, hi):
    """The region's rows of an open walls transient run r (h5schema.Run): dict of arrays over
    outputs (strain, phi, P, slope, spread, ff, mu, P_b, gap) with P in P_rep, slope in P_rep per
    100 a, and the step's shear rate."""
    if r.geometry != "walls" or r.mode != "transient":
        raise Unusable("%s: not a walls transient run" % r.path)
    need = ("y_centre", "P", "phi", "frictional_fraction", "sigma_xy")
    prof = {n: r.profile(n) for n in need}
    g, pb, wall = r.series("strain"), r.series("P_bottom"), r.series("wall_position")
    if any(p is None for p in prof.values()) or g is None or pb is None or wall is None:
        raise Unusable("%s: no layer profiles (/observables/profiles)" % r.path)
    y = prof["y_centre"].value
    gap = np.asarray(wall.value, float).ravel()
    Pr = r.P_rep
    rows = dict(strain=np.asarray(g.value, float).ravel(), P_b=pb.value.ravel() / Pr, gap=gap)
    keys = ("phi", "P", "slope", "spread", "ff", "mu")
    out = {k: np.full(len(y), np.nan) for k in keys}
    for i in range(len(y)):
        m = (y[i] >= lo * gap[i]) & (y[i] <= hi * gap[i])
        if m.sum() < 2:
            raise Unusable("%s: fewer than 2 profile bins between %g and %g of the gap"
                           % (r.path, lo, hi))
        P = prof["P"].value[i, m] / Pr
        out["phi"][i] = prof["phi"].value[i, m].mean()
        out["P"][i] = P.mean()
        out["slope"][i] = 100.0 * np.polyfit(y[i, m], P, 1)[0]
        out["spread"][i] = P.max() - P.min()
        out["ff"][i] = prof["frictional_fraction"].value[i, m].mean()
        out["mu"][i] = np.mean(prof["sigma_xy"].value[i, m]) / max(P.mean() * Pr, 1e-300)
    rows.update(out)
    # the step's rate: J_f at the imposed pressure (docs/physics.md §2)
    rate = S.gdot_from_J(float(r.params["J_f"]), r.P_ext)
    return rows, rate


def shear_profiles(r, lo, hi, n_slabs=5):
    """Per particle frame with velocities: (strain, min and max of the local rate / nominal rate
    across n_slabs slabs of the region)."""
    p = r.particles()
    if p is None or "velocity" not in p or "value" not in p["velocity"]:
        return []
    out = []
    for k in range(r.n_frames()):
        fr = r.frame(k)
        v = p["velocity/value"][k]
        kind, y = fr["kind"], fr["position"][:, 1]
        gap = fr["height"]
        top = v[kind == 2, 0]
        bottom = v[kind == 1, 0]
        if not len(top) or not gap > 0:
            continue
        nominal = (top.mean() - (bottom.mean() if len(bottom) else 0.0)) / gap
        if not nominal > 0:
            continue
        edges = np.linspace(lo * gap, hi * gap, n_slabs + 1)
        mob = kind == 0
        idx = np.digitize(y[mob], edges) - 1
        vx = v[mob, 0]
        mean = np.array([vx[idx == j].mean() if np.any(idx == j) else np.nan
                         for j in range(n_slabs)])
        centres = 0.5 * (edges[1:] + edges[:-1])
        local = np.diff(mean) / np.diff(centres) / nominal
        s, _ = r.strain_at(fr["step"], fr["time"])
        out.append((s, float(np.nanmin(local)), float(np.nanmax(local))))
    return out


def box_series(path):
    """A Lees-Edwards run: (strain, P/P_rep, ff, rate, phi, N)."""
    with S.Run(path) as r:
        if r.geometry != "lees_edwards":
            raise Unusable("%s: not a Lees-Edwards run" % path)
        g, P, ff = r.series("strain"), r.series("P_mean"), r.series("frictional_fraction")
        if g is None or P is None or ff is None or len(g) == 0:
            raise Unusable("%s: no strain, P_mean or frictional_fraction series" % path)
        return (np.asarray(g.value, float).ravel(), P.value.ravel() / r.P_rep,
                ff.value.ravel(), float(r.params["rate"]), float(r.params["phi"]),
                int(r.params["n_particles"]))


def nearest(strain, s):
    """Index of the output nearest strain s (None when s lies past the run's end by > 5 %)."""
    if s > strain[-1] * 1.05 + 1e-12:
        return None
    return int(np.argmin(np.abs(strain - s)))


def report(run, lo, hi, strains, boxes, n_slabs, out=sys.stdout):
    with S.Run(run) as r:
        rows, rate = region_series(r, lo, hi)
        frames = shear_profiles(r, lo, hi, n_slabs)
    bx = [(b, box_series(b)) for b in boxes]
    print("%s: region %.3g-%.3g of the gap, nominal rate %.6g" % (run, lo, hi, rate), file=out)
    for b, (g, P, ff, brate, phi, N) in bx:
        note = "" if abs(brate / rate - 1) < 0.01 else "  (rate differs from the layer's)"
        hit = np.nonzero(P > S.CV_JAM)[0]
        jam = "%.4g" % g[hit[0]] if len(hit) else "none"
        print("box %s: N = %d, phi = %.4f, rate %.6g%s; P passes %g P_rep at strain %s"
              % (b, N, phi, brate, note, S.CV_JAM, jam), file=out)
    head = ["strain", "phi", "P/P_rep", "slope /100a", "max-min", "ff", "sxy/P", "P_b/P_rep"]
    for k in range(len(bx)):
        head += ["box%d P/P_rep" % (k + 1), "box%d ff" % (k + 1)]
    print("| " + " | ".join(head) + " |", file=out)
    print("|" + "---|" * len(head), file=out)
    for s in strains:
        i = nearest(rows["strain"], s)
        if i is None:
            continue
        cells = ["%.4g" % rows["strain"][i], "%.4f" % rows["phi"][i], "%.3g" % rows["P"][i],
                 "%+.2f" % rows["slope"][i], "%.3g" % rows["spread"][i], "%.2f" % rows["ff"][i],
                 "%.2f" % rows["mu"][i], "%.3g" % rows["P_b"][i]]
        for _, (g, P, ff, *_rest) in bx:
            j = nearest(g, rows["strain"][i])
            cells += ["—", "—"] if j is None else ["%.3g" % P[j], "%.2f" % ff[j]]
        print("| " + " | ".join(cells) + " |", file=out)
    for s, a, b in frames:
        print("frame at strain %.4g: local shear rate / nominal across %d slabs: %.3f-%.3f"
              % (s, n_slabs, a, b), file=out)
    return rows, frames


def selftest(outdir):
    """A synthetic layer whose lower region has a known uniform P and a shear band of twice the
    nominal rate above it, and a box: the tool must return both."""
    import h5py
    os.makedirs(outdir, exist_ok=True)
    run = S.make_synthetic(os.path.join(outdir, "region_run.h5"), "walls_transient", H=60,
                           n_bins=20, snap_dgamma=0.5)
    box = S.make_synthetic(os.path.join(outdir, "region_box.h5"), "le_steady", rate=0.2)
    with h5py.File(run, "r+") as f:
        o = f["observables"]
        Pr = S.p_rep(S.attrs_dict(f["parameters"]))
        y = o["profiles/y_centre/value"][()]
        gap = o["wall_position/value"][()].ravel()[:, None]
        # P: 7 P_rep below 0.6 of the gap, falling linearly to 1 P_rep at the top
        P = np.where(y <= 0.6 * gap, 7.0, 7.0 - 6.0 * (y - 0.6 * gap) / (0.4 * gap)) * Pr
        o["profiles/P/value"][...] = P
        o["profiles/phi/value"][...] = 0.8
        v = f["particles/all/velocity/value"]
        pos = f["particles/all/position/value"][()]
        kind = f["particles/all/kind"][()]
        wt = f["particles/all/box/wall_top/value"][()].ravel()
        vel = v[()]
        for k in range(vel.shape[0]):
            yk = pos[k, :, 1] / wt[k]
            # twice the nominal rate in 0.3-0.5 of the gap, half of it elsewhere in the region
            u = np.where(yk < 0.3, 0.5 * yk, np.where(yk < 0.5, 0.15 + 2 * (yk - 0.3),
                                                       0.55 + (yk - 0.5) * 0.45 / 0.5))
            u = np.where(kind == 2, 1.0, np.where(kind == 1, 0.0, u))
            vel[k, :, 0] = u * wt[k]
        v[...] = vel
    log = open(os.path.join(outdir, "region_selftest.txt"), "w")
    rows, frames = report(run, 0.05, 0.6, DEFAULT_STRAINS, [box], 5, out=log)
    log.close()
    bad = []
    if not np.allclose(rows["phi"], 0.8):
        bad.append("phi")
    if not np.allclose(rows["P"], 7.0, rtol=1e-9) or not np.allclose(rows["slope"], 0, atol=1e-9):
        bad.append("uniform P")
    with S.Run(run) as r:
        hi_rows, _ = region_series(r, 0.65, 0.95)
    if not np.allclose(hi_rows["slope"], -600.0 / (0.4 * hi_rows["gap"]), rtol=1e-6):
        bad.append("slope above the region")
    if not frames or not all(abs(a - 0.5) < 0.1 and abs(b - 2.0) < 0.3 for _, a, b in frames):
        bad.append("shear-rate profile %s" % frames)
    print("selftest: uniform P %.4g P_rep, slope above %.4g P_rep / 100 a, rate range %s: %s"
          % (rows["P"][0], hi_rows["slope"][0],
             ", ".join("%.2f-%.2f" % (a, b) for _, a, b in frames), "ok" if not bad else
             "FAILED " + ", ".join(bad)))
    return 1 if bad else 0


def main(argv):
    if len(argv) == 2 and argv[0] == "--selftest":
        return selftest(argv[1])
    lo, hi, strains, boxes, n_slabs, run = 0.05, 0.6, DEFAULT_STRAINS, [], 5, None
    it = iter(argv)
    try:
        for a in it:
            if a == "--from":
                lo = float(next(it))
            elif a == "--to":
                hi = float(next(it))
            elif a == "--strains":
                strains = [float(x) for x in next(it).split(",")]
            elif a == "--slabs":
                n_slabs = int(next(it))
            elif a == "--box":
                boxes.append(next(it))
            elif a.startswith("-") or run is not None:
                raise Unusable("unknown argument %s" % a)
            else:
                run = a
    except StopIteration:
        print("layer_region.py: %s needs a value" % a, file=sys.stderr)
        return 2
    except (Unusable, ValueError) as e:
        print("layer_region.py: %s" % e, file=sys.stderr)
        return 2
    if run is None or not 0 <= lo < hi <= 1 or n_slabs < 2:
        print("usage: layer_region.py RUN.h5 [--from F] [--to T] [--strains S,...] [--slabs N] "
              "[--box BOX.h5 ...]  (0 <= F < T <= 1, N >= 2)", file=sys.stderr)
        return 2
    for p in [run] + boxes:
        if not os.path.isfile(p):
            print("layer_region.py: %s: no such file" % p, file=sys.stderr)
            return 2
    try:
        report(run, lo, hi, strains, boxes, n_slabs)
    except (Unusable, OSError, KeyError) as e:
        print("layer_region.py: %s" % e, file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
