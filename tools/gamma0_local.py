#!/usr/bin/python3
"""The strain scale gamma0 of the Reynolds dilation law, measured inside a layer from its profiles.

usage: gamma0_local.py RUN.h5 [RUN.h5 ...] PREFIX [--flowrules INI] [--cells N] [--margin M]
                       [--windows 0.005,0.03,0.1,0.3,1] [--boot B] [--write-law INI]
       gamma0_local.py --selftest OUTDIR

The model's dilation law (docs/physics.md §9) relaxes phi towards phi_st(J, P_hat) along the
particle motion: D phi / D gamma = -(phi - phi_st) / gamma0. With the particle mass balance it
reads, for a slab of the layer that holds a fixed particle content and has thickness l,

    d ln l / d gamma = (phi - phi_st) / (phi gamma0),

so gamma0 can be read off any run with phi(y) and P_p(y) profiles, without fitting a model to
the whole trajectory: calibrate_gamma0.py fits one gamma0 to H(gamma) of the whole layer, this
tool asks what gamma0 the layer's own bulk obeys, where, and when.

Each output's profile is turned into Lagrangian slabs: the cumulative particle content
C(y) = int_0^y phi dy' (exact for the DEM's bin averages; trapezoids on the model's nodes) is
cut at N + 1 content levels, equally spaced between the contents below y = M and below H - M at
the first output (M = --margin, in a, keeps the wall layers out; N = --cells, by default as
many as 12 slabs of at least 8 a). A slab's phi is its content over its thickness, its P_p the
mean of the P profile over it, J = eta0 gdot a / P_p with the run's gdot = d gamma / dt, and
phi_st the Wyart-Cates rules of --flowrules (default: the run's own /parameters when it is a
model file, else configs/flowrules_fit.ini; the frictionless branch alone for mu_p = 0 or
frictionless = 1). Over a strain window [g_a, g_b] the estimate is

    gamma0 = int <(phi - phi_st)/phi> d gamma / <ln l(g_b) - ln l(g_a)>,

the averages over slabs; its error is the standard deviation over --boot resamples of the slabs.
A window's ends are the outputs nearest g_a and g_b; it is reported only where these lie within a
quarter of its width of them (no extrapolation), with the strains they are at.

Also measured, from the same slabs: the drag the layer obeys (`darcy` rows: the pressure drop
across the bulk over 6 eta0/a int phi v dy, 1 for the paper's R = 6a), the 0+ windows
(g_b <= 0.1) slab by slab, pooled by the slab's own J (`slabs` rows: a local law
gives one value per J bin whichever run and depth the slabs come from), and a law with a floor,
gamma0(J) = g_min + (g_ref - g_min) (J / 1e-3)^alpha, fitted to the frictional slabs pooled in
quarter-decade J bins (`law` row; --write-law INI writes it, with drag_R, as keys `shearjam
model` reads). The law is fitted to slabs, not to windows: a window's estimate pools slabs whose
J spans an order of magnitude under one median J, which biases a fitted exponent (0.36 for a
model run on 0.4; 0.39 from its slabs).

The first 0+ window is also split by quarter of the layer's height (`depth` rows: D and E
summed over each quarter's slabs), where a gamma0 that is the same at every depth shows as one
D/E from the bottom to the top.

Writes PREFIX.txt (one row per run and window, then those rows) and prints it. A layer too thin
for the margins is skipped with a note. Exits 2 with one line for a file without the profiles, a
bad option, or no usable layer.
"""
import argparse
import datetime
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_FLOWRULES = os.path.join(HERE, os.pardir, "configs", "flowrules_fit.ini")
WINDOWS = (0.005, 0.03, 0.1, 0.3, 1.0)
WINDOW_SLACK = 0.25  # a window's ends are the outputs nearest them, within this part of its width
LAW_GMAX = 0.1       # the 0+ windows: those ending by this strain
LAW_PHAT_MIN = 10.0  # and slabs with a median P_hat of at least this: the shear-jammed state,
#                      f = exp(-A/P_hat) > 1/2 for A ~ 6 (below, the mixture of the branches, the
#                      least certain part of the flow rules, decides)
SLAB_MIN = 8.0  # a: the thinnest slab of the automatic --cells, several particle diameters


def read_flowrules(path):
    """The Wyart-Cates keys of a flow-rule INI file (h5schema.read_ini), over WC_PAPER."""
    wc = dict(S.WC_PAPER)
    wc.update((k, v) for k, (v, _) in S.read_ini(path).items() if k in wc)
    return wc


def bin_width(yc, top):
    """The bin width of a bin-averaged profile row (the DEM, sim/measure.c: equal bins from 0 to
    top), or None for a node-valued one (the continuum model: its first centre is 0)."""
    return None if abs(yc[0]) < 1e-12 * max(top, 1.0) else top / len(yc)


def cumulative(yc, value, top):
    """Edges y and the running integral int_0^y value dy' of one profile row: bin averages
    summed bin by bin, node values by trapezoids (bin_width)."""
    yc, value = np.asarray(yc, float), np.asarray(value, float)
    bw = bin_width(yc, top)
    if bw is None:
        return yc, np.r_[0.0, np.cumsum(0.5 * (value[1:] + value[:-1]) * np.diff(yc))]
    return np.arange(len(yc) + 1) * bw, np.r_[0.0, np.cumsum(value * bw)]


class TooThin(ValueError):
    """A layer too thin for the margins and slabs: skipped, not an error."""


class Slabs:
    """The Lagrangian slabs of one run: per output row, the slab tops Y [n_rows, N + 1], phi and
    P_p of each slab [n_rows, N], and the strain and gdot of the row."""

    def __init__(self, path, n_cells, margin):
        with S.Run(path) as run:
            if run.geometry != "walls" or run.mode != "transient":
                raise ValueError("not a walls transient run")
            phi, P, yc = (run.profile(n) for n in ("phi", "P", "y_centre"))
            g, w = run.series("strain"), run.series("wall_position")
            if phi is None or P is None or yc is None or g is None or w is None:
                raise ValueError("no phi, P, y_centre profiles or strain, wall_position series")
            self.params, self.source, self.P_rep = run.params, run.source, run.P_rep
            self.P_hat = run.P_hat
        order = np.argsort(g.time)
        gt, gv = g.time[order], np.asarray(g.value, float)[order]
        keep = np.unique(gt, return_index=True)[1]
        gt, gv = gt[keep], gv[keep]
        gdot = np.gradient(gv, gt)
        H = np.interp(phi.time, w.time, np.asarray(w.value, float))
        self.time = np.asarray(phi.time, float)
        self.strain = np.interp(phi.time, gt, gv)
        self.gdot = np.interp(phi.time, gt, gdot)
        n = len(phi.time)
        y0, c0 = cumulative(yc.value[0], phi.value[0], H[0])
        # bin-averaged (DEM) profiles: the margin reaches a whole bin edge, so that no slab
        # takes in part of a wall bin, whose average holds the layered, depleted wall zone
        # (docs/physics.md §9); node-valued (model) profiles keep the margin as given
        bw = bin_width(yc.value[0], H[0])
        if bw is not None:
            margin = bw * np.ceil(margin / bw - 1e-9)
        self.margin = margin
        if not n_cells:
            n_cells = int(min(12, max(2, (H[0] - 2 * margin) // SLAB_MIN)))
        if H[0] <= 2 * margin + n_cells:
            raise TooThin("layer H = %.4g too thin for margin %g and %d slabs"
                             % (H[0], margin, n_cells))
        levels = np.linspace(np.interp(margin, y0, c0), np.interp(H[0] - margin, y0, c0),
                             n_cells + 1)
        self.Y = np.empty((n, n_cells + 1))
        self.phi = np.empty((n, n_cells))
        self.P = np.empty((n, n_cells))
        self.P_edge = np.empty((n, 2))
        for k in range(n):
            ye, ce = cumulative(yc.value[k], phi.value[k], H[k])
            _, pe = cumulative(yc.value[k], P.value[k], H[k])
            Y = np.interp(levels, ce, ye)
            ell = np.diff(Y)
            self.Y[k] = Y
            self.phi[k] = np.diff(levels) / ell
            self.P[k] = np.diff(np.interp(Y, ye, pe)) / ell
            self.P_edge[k] = np.interp(Y[[0, -1]], yc.value[k], P.value[k])

    def d(self, wc):
        """(phi - phi_st) / phi of every slab and row at its J and P_hat; on the frictionless
        branch alone for a run with mu_p = 0."""
        J = S.J_from_gdot(self.gdot[:, None], self.P)
        return (self.phi - S.wc_phi_st(J, self.P / self.P_rep, wc,
                                       frictionless=not frictional(self))) / self.phi


def window_slabs(sl, d, ga, gb):
    """The output rows of the window [ga, gb] and, per slab, D = int (phi - phi_st)/phi dg
    (trapezoids over the rows) and E = ln l(g_b)/l(g_a); None where the outputs nearest ga and gb
    lie further than WINDOW_SLACK of its width from them."""
    a = int(np.argmin(abs(sl.strain - ga)))
    b = int(np.argmin(abs(sl.strain - gb)))
    slack = WINDOW_SLACK * (gb - ga)
    if b <= a or abs(sl.strain[a] - ga) > slack or abs(sl.strain[b] - gb) > slack:
        return None
    rows = np.arange(a, b + 1)
    ell = np.diff(sl.Y, axis=1)
    E = np.log(ell[b] / ell[a])
    D = np.sum(0.5 * (d[rows[1:]] + d[rows[:-1]]) * np.diff(sl.strain[rows])[:, None], axis=0)
    return rows, D, E


def window_estimate(sl, d, ga, gb, boot, rng):
    """gamma0 over [ga, gb] (module docstring), its bootstrap sd over slabs, and the window's
    median slab P_hat, median J and mean phi - phi_st; None without outputs at both ends."""
    w = window_slabs(sl, d, ga, gb)
    if w is None:
        return None
    rows, D, E = w
    gs = sl.strain[rows]
    g0 = D.mean() / E.mean() if E.mean() != 0 else np.nan
    n = D.size
    bs = []
    for _ in range(boot):
        i = rng.integers(0, n, n)
        if E[i].mean() != 0:
            bs.append(D[i].mean() / E[i].mean())
    P = sl.P[rows] / sl.P_rep
    J = S.J_from_gdot(sl.gdot[rows][:, None], sl.P[rows])
    return dict(ga=float(gs[0]), gb=float(gs[-1]), gamma0=float(g0),
                sd=float(np.std(bs)) if bs else np.nan, P_hat=float(np.median(P)),
                J=float(np.median(J)), dphi=float(np.mean(d[rows] * sl.phi[rows])),
                rate=float(E.mean() / (gs[-1] - gs[0])))


def darcy_ratio(sl, ga, gb):
    """The drag the layer obeys, against the paper's R = 6a: the median over the outputs in
    [ga, gb] of (P_bottom slab edge - P_top slab edge) / (kappa_6 int phi v dy), kappa_6 = 6 eta0 / a
    (docs/physics.md §9), v the slab edges' speeds (central differences in time). 1 for the
    paper's model; R / 6a for a model run with drag_R = R; the DEM's own value for a DEM run."""
    kap6 = 6.0 * S.ETA0 / S.A_UNIT
    r = []
    for k in range(1, len(sl.time) - 1):
        if not ga <= sl.strain[k] <= gb:
            continue
        v = (sl.Y[k + 1] - sl.Y[k - 1]) / (sl.time[k + 1] - sl.time[k - 1])
        flux = kap6 * np.sum(sl.phi[k] * 0.5 * (v[1:] + v[:-1]) * np.diff(sl.Y[k]))
        if flux > 0:
            r.append((sl.P_edge[k, 0] - sl.P_edge[k, 1]) / flux)
    return float(np.median(r)) if r else np.nan


def fit_law(points, weights, J_ref=1e-3, n_floor=40):
    """gamma0(J) = g_min + (g_ref - g_min) (J / J_ref)^alpha over points [(J, gamma0), ...],
    least squares in log gamma0 weighted by weights: for each floor g_min on a grid over
    [0, 0.95 min gamma0) a linear fit of log(gamma0 - g_min) in log J, keeping the floor with the
    smallest residual. Returns g_ref, alpha, g_min and the rms log residual (the sd keys nan:
    law_from_slabs bootstraps them), or None with fewer than 4 points or a J range under a
    factor 3."""
    keep = [i for i, (j, g) in enumerate(points) if j > 0 and g > 0]
    p = np.array([points[i] for i in keep], dtype=float).reshape(-1, 2)
    w = np.asarray(weights, float)[keep]
    if len(p) < 4 or p[:, 0].max() < 3 * p[:, 0].min():
        return None
    x, y, g, sw = np.log(p[:, 0] / J_ref), np.log(p[:, 1]), p[:, 1], np.sqrt(w)
    A = np.vstack([np.ones(len(p)), x]).T * sw[:, None]
    best = None
    for gm in np.linspace(0.0, 0.95 * g.min(), n_floor):
        c = np.linalg.lstsq(A, np.log(g - gm) * sw, rcond=None)[0]
        cost = float(np.sum(w * (y - np.log(gm + np.exp(c[0] + c[1] * x))) ** 2) / np.sum(w))
        if best is None or cost < best[0]:
            best = (cost, gm + np.exp(c[0]), c[1], gm)
    cost, g_ref, alpha, g_min = best
    return dict(g_ref=float(g_ref), alpha=float(alpha), g_min=float(g_min), J_ref=J_ref,
                g_ref_sd=np.nan, alpha_sd=np.nan, g_min_sd=np.nan, rms=float(np.sqrt(cost)),
                n=len(p), J_lo=float(p[:, 0].min()), J_hi=float(p[:, 0].max()))


def analyse(path, wc_file, n_cells, margin, windows, boot, seed=1):
    """Slabs of one run, its window estimates and its Darcy ratio over the 0+ windows."""
    sl = Slabs(path, n_cells, margin)
    if wc_file:
        wc = read_flowrules(wc_file)
    elif sl.source == "model":
        wc = S.wc_params(sl.params)
    else:
        wc = read_flowrules(DEFAULT_FLOWRULES)
    d = sl.d(wc)
    rng = np.random.default_rng(seed)
    out = []
    for ga, gb in zip(windows[:-1], windows[1:]):
        est = window_estimate(sl, d, ga, gb, boot, rng)
        if est is not None:
            out.append(est)
    sl.darcy = darcy_ratio(sl, windows[0], LAW_GMAX)
    sl.d_cache = d
    return sl, out


def frictional(sl):
    """Whether a run (Slabs) is on the shear-thickening rules: mu_p > 0 and not frictionless."""
    return float(sl.params.get("mu_p", 0.5)) > 0.0 and \
        int(float(sl.params.get("frictionless", 0))) == 0


def slab_points(runs, windows):
    """The 0+ windows of every frictional run slab by slab: rows (J, D, E, run index) with
    D = int (phi - phi_st)/phi dg and E = ln l(g_b)/l(g_a) of the slab and J its median over the
    window, for slabs with a median P_hat of at least LAW_PHAT_MIN."""
    pts = []
    for k, (sl, _) in enumerate(runs):
        if not frictional(sl):
            continue
        for ga, gb in zip(windows[:-1], windows[1:]):
            if gb > LAW_GMAX * (1 + WINDOW_SLACK):
                break
            w = window_slabs(sl, sl.d_cache, ga, gb)
            if w is None:
                continue
            rows, D, E = w
            J = np.median(S.J_from_gdot(sl.gdot[rows][:, None], sl.P[rows]), axis=0)
            Ph = np.median(sl.P[rows], axis=0) / sl.P_rep
            pts += [(J[c], D[c], E[c], k) for c in range(len(E)) if Ph[c] >= LAW_PHAT_MIN]
    return np.array(pts, dtype=float).reshape(-1, 4)


def depth_rows(sl, windows, n_parts=4):
    """The first 0+ window of a run by relative height: for each of n_parts equal parts of the
    layer (bottom first, by the slab's centre at the window's start over the top slab edge),
    the sums of D and E of its slabs, their median J and mean (phi - phi_st)/phi; [] without the
    window. A local law with gamma0 constant in depth gives D/E alike in every part."""
    w = window_slabs(sl, sl.d_cache, windows[0], windows[1])
    if w is None:
        return []
    rows, D, E = w
    yc = 0.5 * (sl.Y[rows[0], 1:] + sl.Y[rows[0], :-1])
    rel = (yc - sl.Y[rows[0], 0]) / (sl.Y[rows[0], -1] - sl.Y[rows[0], 0])
    J = np.median(S.J_from_gdot(sl.gdot[rows][:, None], sl.P[rows]), axis=0)
    d = np.mean(sl.d_cache[rows], axis=0)
    out = []
    for q in range(n_parts):
        m = (rel >= q / n_parts) & (rel < (q + 1) / n_parts)
        if m.any():
            out.append((q, float(D[m].sum()), float(E[m].sum()), float(np.median(J[m])),
                        float(d[m].mean())))
    return out


def bin_slabs(p, edges):
    """Slab rows (slab_points) pooled in J bins: [(J_lo, J_hi, n_slabs, n_runs, gamma0, J_med)]
    with gamma0 = sum D / sum E, for bins of at least 3 slabs that dilate on the whole."""
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        m = (p[:, 0] >= lo) & (p[:, 0] < hi)
        if m.sum() >= 3 and p[m, 2].sum() > 0 and p[m, 1].sum() > 0:
            out.append((lo, hi, int(m.sum()), len(set(p[m, 3])), p[m, 1].sum() / p[m, 2].sum(),
                        float(np.median(p[m, 0]))))
    return out


SLAB_EDGES = (3e-6, 1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2)  # the report's table
LAW_EDGES = tuple(10.0 ** np.arange(-6.0, -0.99, 0.25))              # the law's fit: 1/4 decade


def law_from_slabs(p, boot=200, seed=1):
    """gamma0(J) fitted (fit_law, weights = slabs per bin) to the slabs pooled in quarter-decade
    J bins: each slab carries its own J, so a layer's spread of J does not blur the law (a
    window's estimate pools slabs of J over an order of magnitude under one median J). The sd
    are over boot resamples of the slabs."""
    def fit(q):
        bins = bin_slabs(q, LAW_EDGES)
        return fit_law([(x[5], x[4]) for x in bins], [x[2] for x in bins])

    law = fit(p)
    if law is None:
        return None
    rng = np.random.default_rng(seed)
    bs = []
    for _ in range(boot):
        r = fit(p[rng.integers(0, len(p), len(p))])
        if r is not None:
            bs.append((r["g_ref"], r["alpha"], r["g_min"]))
    if bs:
        sd = np.std(np.array(bs), axis=0)
        law.update(g_ref_sd=float(sd[0]), alpha_sd=float(sd[1]), g_min_sd=float(sd[2]))
    law["n_slabs"] = len(p)
    return law


def fmt_row(name, sl, e):
    p = sl.params
    return ("%-28s %7.4g %6.3g %6.3g %6.3g  %6.4g %6.4g  %9.4g %9.3g %9.2e %8.4f  %7.4f %7.4f"
            % (name, float(p.get("H", np.nan)), float(p.get("mu_p", np.nan)), sl.P_hat,
               float(p.get("J_f", np.nan)), e["ga"], e["gb"], e["P_hat"], e["J"] if e["J"] else 0,
               e["dphi"], e["rate"], e["gamma0"], e["sd"]))


HEADER = ("# file H mu_p P_hat J_f g_a g_b P_hat_med J_med <phi-phi_st> dlnl/dg gamma0 sd"
          "\n# gamma0 = int <(phi - phi_st)/phi> dg / <ln l(g_b)/l(g_a)> over Lagrangian slabs"
          " (tools/gamma0_local.py)")


def read_table(path):
    """PREFIX.txt back: ({file: [(g_a, g_b, gamma0, sd, P_hat_med, J_med, dphi), ...]},
    {file: darcy ratio}, the law dict or None, [(J_lo, J_hi, n_slabs, n_runs, gamma0), ...],
    {file: [(part, D, E, J_med, d_mean), ...]})."""
    rows, darcy, law, bins, depth = {}, {}, None, [], {}
    with open(path) as fh:
        for line in fh:
            if line.startswith("#") or not line.strip():
                continue
            t = line.split()
            if t[0] == "darcy":
                darcy[t[1]] = float(t[2])
            elif t[0] == "law":
                law = dict(zip(t[1::2], (float(x) for x in t[2::2])))
            elif t[0] == "slabs":
                bins.append((float(t[1]), float(t[2]), int(t[3]), int(t[4]), float(t[5])))
            elif t[0] == "depth":
                depth.setdefault(t[1], []).append((int(t[2]),) + tuple(float(x) for x in t[3:7]))
            else:
                rows.setdefault(t[0], []).append(tuple(float(t[i]) for i in (5, 6, 11, 12, 7, 8,
                                                                              9)))
    return rows, darcy, law, bins, depth


def write_law(path, law, darcy, files, options):
    """The measured law as model keys (an INI [model] section that `shearjam model` reads after
    the flow rules: --set flowrules=… first, then this file's keys with --set); files: the runs
    it was measured on, options: the command's options."""
    with open(path, "w") as fh:
        fh.write("; gamma0(J) = gamma0_min + (gamma0 - gamma0_min) (J / gamma0_J_ref)^gamma0_J_exp"
                 " and the drag R, measured in\n"
                 "; DEM runs by tools/gamma0_local.py (docs/physics.md §9) on %s\n"
                 "; options: %s\n"
                 "; %d J bins of %d slabs, J %.3g-%.3g, rms log residual %.3f\n"
                 "; drag_R = 6 a x the median Darcy ratio of the frictional runs (%.4f)\n"
                 "; runs read (%d; the law and the drag use the frictional ones):\n%s[model]\n"
                 % (datetime.date.today().isoformat(), " ".join(options), law["n"],
                    law["n_slabs"], law["J_lo"],
                    law["J_hi"], law["rms"], darcy, len(files),
                    "".join(";   %s\n" % f for f in files)))
        fh.write("gamma0 = %.4f   ; +- %.4f\n" % (law["g_ref"], law["g_ref_sd"]))
        fh.write("gamma0_J_exp = %.4f   ; +- %.4f\n" % (law["alpha"], law["alpha_sd"]))
        fh.write("gamma0_J_ref = %.4g\n" % law["J_ref"])
        fh.write("gamma0_min = %.4f   ; +- %.4f\n" % (law["g_min"], law["g_min_sd"]))
        fh.write("drag_R = %.4f\n" % (6.0 * darcy))


def _model_run(out, extra):
    return S.run_model(os.path.join(HERE, os.pardir, "build", "shearjam"),
                       os.path.join(HERE, os.pardir, "configs", "model_fig2.ini"),
                       ["--set", "strain_end=0.4", "--set", "out_dgamma=0.005",
                        "--set", "progress=0"] + extra, out)


def selftest(outdir):
    """On the continuum model's own transients (shearjam model, P_hat = 0.75, J_i = 1e-3 ->
    J_f = 0.1), whose solutions obey the dilation law and the drag exactly:
    - constant gamma0 (0.3 and 0.12, H/a = 100): every window where the slabs' phi - phi_st is at
      least 2e-3 returns gamma0 to 3 % (at least two windows), and the Darcy ratio is 1 to 1 %;
    - gamma0(J) = 0.06 + (0.2 - 0.06) (J / 1e-3)^0.4 with drag_R = 5.143 at H/a = 50 ... 800:
      the law fitted to their slabs returns the exponent to 0.03, gamma0 at J_ref to 3 % and the
      floor to 0.005, and every run's Darcy ratio is 5.143 / 6 to 1 %;
    - on a DEM-style file (bin-averaged profiles) the 6 a margin becomes the fewest whole bins
      that cover it.
    Returns 0 or 1."""
    os.makedirs(outdir, exist_ok=True)
    bad = 0
    try:
        for g0 in (0.3, 0.12):
            out = _model_run(os.path.join(outdir, "g0local_const.h5"),
                             ["--set", "H=100", "--set", "gamma0=%g" % g0])
            sl, est = analyse(out, None, 12, 6.0, WINDOWS, 50)
            good = [e for e in est if abs(e["dphi"]) >= 2e-3]
            ok = len(good) >= 2 and all(abs(e["gamma0"] / g0 - 1) <= 0.03 for e in good) \
                and abs(sl.darcy - 1) <= 0.01
            print("selftest gamma0 = %g: %s; Darcy ratio %.4f: %s"
                  % (g0, ", ".join("%.4g-%.4g %.4f" % (e["ga"], e["gb"], e["gamma0"]) for e in est),
                     sl.darcy, "ok" if ok else "FAILED"))
            bad += not ok
        runs = []
        for h in (50, 100, 200, 400, 800):
            out = _model_run(os.path.join(outdir, "g0local_law_H%d.h5" % h),
                             ["--set", "H=%d" % h, "--set", "gamma0=0.2", "--set",
                              "gamma0_J_exp=0.4", "--set", "gamma0_J_ref=1e-3", "--set",
                              "gamma0_min=0.06", "--set", "drag_R=5.143"])
            runs.append(analyse(out, None, 0, 6.0, WINDOWS, 0))
    except RuntimeError as exc:
        print("selftest: %s" % exc)
        return 1
    # DEM-style bin-averaged profiles: the margin is rounded up to whole bins
    syn = os.path.join(outdir, "g0local_dem.h5")
    S.make_synthetic(syn, "walls_transient", H=64.0, P_hat=0.2, J_i=1e-3, J_f=0.1,
                     particles=False)
    ss = Slabs(syn, 0, 6.0)
    with S.Run(syn) as run:
        bw = float(run.series("wall_position").value[0]) / run.profile("phi").value.shape[1]
    k = ss.margin / bw
    ok = ss.margin >= 6.0 and abs(k - round(k)) < 1e-9 and (round(k) - 1) * bw < 6.0
    print("selftest wall margin: %.4g a = %d bins of %.4g a: %s"
          % (ss.margin, round(k), bw, "ok" if ok else "FAILED"))
    bad += not ok
    law = law_from_slabs(slab_points(runs, WINDOWS), boot=0)
    dr = [sl.darcy for sl, _ in runs]
    ok = law is not None and abs(law["alpha"] - 0.4) <= 0.03 and \
        abs(law["g_ref"] / 0.2 - 1) <= 0.03 and abs(law["g_min"] - 0.06) <= 0.005 and \
        all(abs(r / (5.143 / 6) - 1) <= 0.01 for r in dr)
    print("selftest law: gamma0(1e-3) %.4f (0.2), exponent %.4f (0.4), floor %.4f (0.06) over %s"
          " J bins; Darcy ratios %s (%.4f): %s"
          % (law["g_ref"] if law else np.nan, law["alpha"] if law else np.nan,
             law["g_min"] if law else np.nan, law["n"] if law else 0,
             " ".join("%.4f" % r for r in dr), 5.143 / 6, "ok" if ok else "FAILED"))
    bad += not ok
    print("selftest: %s" % ("ok" if not bad else "FAILED"))
    return 1 if bad else 0


def main(argv):
    if len(argv) == 2 and argv[0] == "--selftest":
        return selftest(argv[1])
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--flowrules", default=None)
    ap.add_argument("--cells", type=int, default=0)
    ap.add_argument("--margin", type=float, default=6.0)
    ap.add_argument("--windows", default=",".join("%g" % w for w in WINDOWS))
    ap.add_argument("--boot", type=int, default=200)
    ap.add_argument("--write-law", default=None, metavar="INI")
    a = ap.parse_args(argv)
    if len(a.files) < 2:
        print("gamma0_local: need RUN.h5 ... PREFIX", file=sys.stderr)
        return 2
    try:
        windows = [float(x) for x in a.windows.split(",")]
    except ValueError:
        windows = []
    if len(windows) < 2 or any(b <= w for w, b in zip(windows[:-1], windows[1:])) or windows[0] < 0:
        print("gamma0_local: --windows must be increasing strains, at least two", file=sys.stderr)
        return 2
    if a.cells == 1 or a.cells < 0 or a.margin < 0:
        print("gamma0_local: --cells must be 0 (automatic) or >= 2, --margin >= 0",
              file=sys.stderr)
        return 2
    if a.flowrules and not os.path.isfile(a.flowrules):
        print("gamma0_local: cannot read --flowrules %s" % a.flowrules, file=sys.stderr)
        return 2
    *files, prefix = a.files
    lines, runs, skipped = [HEADER], [], []
    for path in files:
        try:
            sl, est = analyse(path, a.flowrules, a.cells, a.margin, windows, a.boot)
        except TooThin as exc:
            skipped.append("# skipped %s: %s" % (path, exc))
            print("gamma0_local: skipped %s: %s" % (path, exc), file=sys.stderr)
            continue
        except (OSError, KeyError, ValueError) as exc:
            print("gamma0_local: %s: %s" % (path, exc), file=sys.stderr)
            return 2
        name = os.path.relpath(path) if not os.path.isabs(path) else path
        lines += [fmt_row(name, sl, e) for e in est]
        runs.append((sl, est))
        sl.name = name
    if not runs:
        print("gamma0_local: no layer thick enough for --margin %g" % a.margin, file=sys.stderr)
        return 2
    lines += skipped
    lines.append("# darcy FILE ratio: (P at the bulk's bottom - at its top) / (6 eta0/a int phi v dy)"
                 " over 0 < strain <= %g; 1 for the paper's R = 6a" % LAW_GMAX)
    lines += ["darcy %s %.4f" % (sl.name, sl.darcy) for sl, _ in runs]
    pts = slab_points(runs, windows)
    law = law_from_slabs(pts, a.boot)
    lines.append("# law: gamma0(J) = g_min + (g_ref - g_min) (J / J_ref)^alpha over the slabs of"
                 " the 0+ windows (g_b <= %g, P_hat >= %g) of the frictional runs, pooled in"
                 " quarter-decade J bins (n: bins, n_slabs: slabs)" % (LAW_GMAX, LAW_PHAT_MIN))
    if law:
        lines.append("law " + " ".join("%s %.5g" % (k, law[k]) for k in
                                       ("g_ref", "g_ref_sd", "alpha", "alpha_sd", "g_min",
                                        "g_min_sd", "J_ref", "rms", "n", "n_slabs", "J_lo",
                                        "J_hi")))
    lines.append("# slabs J_lo J_hi n_slabs n_runs gamma0 J_med: the 0+ windows slab by slab,"
                 " pooled by the slab's J")
    lines += ["slabs %.3g %.3g %d %d %.4f %.3g" % b for b in bin_slabs(pts, SLAB_EDGES)]
    lines.append("# depth FILE part D E J_med d_mean: the first 0+ window by quarter of the layer"
                 " (part 0 at the bottom); gamma0 of a part = D / E")
    lines += ["depth %s %d %.5g %.5g %.3g %.4g" % ((sl.name,) + r) for sl, _ in runs
              if frictional(sl) for r in depth_rows(sl, windows)]
    fr = [sl.darcy for sl, _ in runs if frictional(sl) and np.isfinite(sl.darcy)]
    if a.write_law and not (law and fr):
        print("gamma0_local: --write-law: no law (fewer than 4 J bins of frictional slabs)",
              file=sys.stderr)
        return 2
    with open(prefix + ".txt", "w") as fh:
        fh.write("\n".join(lines) + "\n")
    if a.write_law:
        write_law(a.write_law, law, float(np.median(fr)), [sl.name for sl, _ in runs],
                  [x for x in argv if x not in files and x != prefix])
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
