#!/usr/bin/python3
"""Paper Fig. 3 from Darcy-Reynolds model sweeps (`shearjam model ... --sweep H|Jf`, layout in
continuum/model.h), with DEM points when DEM run files are given.

usage: fig3.py [--sweep-H FILE] [--sweep-Jf FILE] [--dem FILE ...] [--dem-dir DIR]
               [--out PREFIX] [--dem-window W] [--profiles-H H1,H2,...] [--dpi D]

--dem-dir DIR adds the Fig 3a DEM runs of a figures directory: DIR/fig3a/*.h5 and, above
H/a = 800, the frictionless preparations DIR/fig3a_prep/H<H>_mu0.h5, whose own step on the
preparation's springs is the mu_p = 0 point there (h5schema.fig3a_dem_paths).

Writes (each only when its sweep is given)
  PREFIX_fig3a.png   P_p^b(0+)/P_rep versus H/a, frictional (solid) and frictionless (dashed)
                     branches, log-log, with an (H/a)^2 guide and the limits P_ext and
                     P_ext J_f/J_i; DEM points of matching (P_hat, J_i, J_f): mean and standard
                     deviation over the seeds of each (H, mu_p), mu_p = 0 runs as squares. A
                     seed whose preparation ended unsteady (at its cap) is left out of the mean
                     where another seed ended steady, and drawn alone (grey cross); a set-up
                     with no steady seed is kept, its point crossed (split_unsteady). The CSV
                     also flags a set-up whose preparation's relaxation strain gamma_D (on the
                     sweep's frictionless branch) exceeds its cap (fill_decided); there a seed
                     unsteady at its cap whose P_b/P_ext over its last strain is within
                     PB1_KEEP of 1 counts as steady (kept_by_last_strain), and is flagged.
  PREFIX_fig3b.png   0+ profiles P_p/P_rep(y/H) of the frictional branch for several H, each
                     curve coloured by the local frictional fraction f(P_hat) (the frictionless
                     layer under the top wall stands out); DEM profiles (mu_p > 0, same P_hat,
                     J_i, J_f) as symbols: each run's profile at the output where its P_b(0+)
                     estimator peaks, averaged over the seeds (fig3.dem_profile). The H shown:
                     --profiles-H, else up to 4 of the DEM's H values.
  PREFIX_fig3c.png   P_p^b(0+)/P_rep versus J_f, one colour per H (frictional solid, frictionless
                     dashed), and the constant-volume prediction of the flow rules (green; it
                     diverges where the suspension shear-jams); DEM points by H (matching P_hat,
                     J_i; mean and standard deviation over seeds).
Beside each PNG, PREFIX_fig3X.csv holds the numbers it draws (h5schema.write_figure_csv; one row
a point, '#' lines say what and from which files; docs/physics.md §10 "Figure data"):
  fig3a.csv  series (model | dem | dem_left_out), branch, mu_p, H_over_a, Pb0_over_Prep, sd,
             n_seeds, note (the flag of an unsteady or fill-decided preparation; the
             left-out seed's file)
  fig3b.csv  series (model | dem), H_over_a, y_over_H, P_over_Prep, frictional_fraction (the
             model's f(P_hat); nan for the DEM), n_seeds
  fig3c.csv  series (model | constant_volume | dem), branch, H_over_a (nan for the constant
             volume), J_f, Pb0_over_Prep (inf where the flow rules jam), sd, n_seeds
DEM P_p^b(0+) is the estimator of docs/physics.md §9 (plot_model.dem_pb0, tools/pb_early.py): the
peak of a 5-output running mean of P_bottom over 0 < strain <= W (default 0.5), reached once the
frictional contact network has formed. A DEM run file has /observables/{strain,P_bottom,...} and
/parameters with H, P_hat, J_i, J_f, f_rep. Stresses over P_rep = f_rep / (6 pi a), a = the small
radius (an /observables or /sweep P_rep attribute when present: h5schema.p_rep).
"""
import argparse
import math
import os
import sys

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402

import h5py  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402
import plot_model as PM  # noqa: E402

BRANCHES = ("frictional", "frictionless")


def read_sweep(path):
    """A sweep file as a dict: kind ("H" | "J_f"), attrs of /sweep, params, P_rep, H [nH],
    J_f [nJ], and per branch: Pb [nH, nJ], Pcv [nJ] or None, cases {k: dict(H, J_f, y, P, phi,
    frac)}."""
    with h5py.File(path, "r") as f:
        sw = f["sweep"]
        at = PM.attrs(sw)
        params = PM.attrs(f["parameters"]) if "parameters" in f else {}
        H = np.asarray(sw["H"][()], float)
        J = np.asarray(sw["J_f"][()], float)
        out = dict(path=path, kind=str(at.get("kind", "H")), attrs=at, params=params, H=H, J_f=J,
                   P_rep=S.p_rep(params, at))
        for b in BRANCHES:
            if b not in sw:
                continue
            g = sw[b]
            Pb = np.asarray(g["P_bottom_0plus"][()], float).reshape(len(H), len(J))
            Pcv = np.asarray(g["P_constant_volume"][()], float) if "P_constant_volume" in g \
                else None
            cases = {}
            for k in g:
                if not k.isdigit():
                    continue
                c = g[k]
                ca = PM.attrs(c)
                cases[int(k)] = dict(H=float(ca.get("H", np.nan)), J_f=float(ca.get("J_f", np.nan)),
                                     y=c["y_centre"][()], P=c["P"][()],
                                     phi=c["phi"][()] if "phi" in c else None,
                                     frac=c["frictional_fraction"][()]
                                     if "frictional_fraction" in c else None)
            out[b] = dict(Pb=Pb, Pcv=Pcv, cases=cases)
    return out


def _close(a, b, rel=1e-6):
    return np.isfinite(a) and np.isfinite(b) and abs(a - b) <= rel * max(abs(a), abs(b))


def layer_halves(yc, gap, phi, P, margin):
    """The lower and upper half of a walls layer from its profiles (n_bins slabs between the
    wall centre lines, centres yc): the mean phi and P over the slabs that lie wholly in the bulk
    (more than margin from each wall line, as phi_bulk; the middle half of a gap under 4 margins)
    below and above gap / 2. Returns (phi_lo, phi_up, P_lo, P_up), NaN for a half with no slab."""
    m = margin if gap > 4 * margin else gap / 4
    yc, phi, P = (np.asarray(v, float) for v in (yc, phi, P))
    hw = 0.5 * (yc[1] - yc[0]) if len(yc) > 1 else 0.0  # half a slab
    yc = yc - (yc[0] - hw)  # heights above the bottom wall line, where the first slab starts
    bulk = (yc - hw > m - 1e-9) & (yc + hw < gap - m + 1e-9)
    out = []
    for v in (phi, P):
        for half in (bulk & (yc < gap / 2), bulk & (yc > gap / 2)):
            out.append(float(v[half].mean()) if half.any() else np.nan)
    return out[0], out[1], out[2], out[3]


def prep_state(run):
    """The preparation of a transient DEM run (/observables/prep): dict(steady: its 'steady'
    attribute or None, strain: the strain reached, phi: mean phi_bulk and pb: mean P_b/P_ext over
    the last prep_window of strain, pb1: mean P_b/P_ext over the last strain (NaN for a
    preparation shorter than 2 strains, whose last strain holds its approach), fill: the fill
    fraction, and over the last window the layer's halves (layer_halves of the mean profiles; NaN
    without profiles): phi_lo, phi_up, p_lo, p_up (P over P_ext); cap (prep_strain_max), H, J_i,
    size_ratio (for relax_strain)) or None without one."""
    halves = (np.nan,) * 4
    p = run["params"]
    with h5py.File(run["path"], "r") as f:
        g = f.get("observables/prep")
        if g is None or any(k not in g for k in ("strain", "phi_bulk", "P_bottom")):
            return None
        st = np.asarray(g["strain/value"][()], float)
        ph = np.asarray(g["phi_bulk/value"][()], float)
        pb = np.asarray(g["P_bottom/value"][()], float)
        steady = g.attrs.get("steady")
        if not len(st):
            return None
        w = st > st[-1] - float(p.get("prep_window", 0.25)) - 1e-12
        if all("profiles/%s" % k in g for k in ("y_centre", "phi", "P")) and \
                "wall_position" in g:
            pr = {k: np.asarray(g["profiles/%s/value" % k][()], float)[w]
                  for k in ("y_centre", "phi", "P")}
            gap = float(np.asarray(g["wall_position/value"][()], float)[w].mean())
            halves = layer_halves(pr["y_centre"].mean(0), gap, pr["phi"].mean(0),
                                  pr["P"].mean(0), float(p.get("bulk_margin", 6.0)))
    p_ext = float(p.get("P_hat", np.nan)) * run["P_rep"]
    return dict(steady=None if steady is None else int(steady), strain=float(st[-1]),
                phi=float(ph[w].mean()), pb=float(pb[w].mean() / p_ext),
                fill=float(p.get("phi", np.nan)), phi_lo=halves[0], phi_up=halves[1],
                p_lo=halves[2] / p_ext, p_up=halves[3] / p_ext,
                pb1=float(pb[st > st[-1] - 1.0 - 1e-12].mean() / p_ext) if st[-1] >= 2.0 - 1e-9
                else np.nan,
                cap=float(p.get("prep_strain_max", np.nan)),
                **{k: float(p.get(k, np.nan)) for k in ("H", "J_i", "size_ratio")})


def step_start(run):
    """P_b/P_ext at the last output of run's own preparation phase (/observables/prep): the state
    its step starts from (for a step from a prepared packing, the end of its re-preparation on the
    step springs; docs/physics.md §8 "The re-preparation's end"); NaN without one."""
    with h5py.File(run["path"], "r") as f:
        g = f.get("observables/prep/P_bottom/value")
        pb = np.asarray(g[()], float) if g is not None else np.zeros(0)
    p_ext = float(run["params"].get("P_hat", np.nan)) * run["P_rep"]
    return float(pb[-1] / p_ext) if len(pb) else np.nan


def start_slope(groups):
    """How the seeds' P_b(0+) follows the state their steps start from: the least-squares slope
    of ln(pb0) on ln(step_start), both centred on each group's mean (groups: group_dems output;
    runs with finite positive values, groups of at least 2 such runs). Returns (slope, R^2, runs,
    groups); NaNs with fewer than 3 runs."""
    xs, ys, ng = [], [], 0
    for g in groups.values():
        v = [(math.log(r["start_pb"]), math.log(r["pb0"] / r["P_rep"])) for r in g["runs"]
             if np.isfinite(r.get("start_pb", np.nan)) and r.get("start_pb", 0) > 0
             and np.isfinite(r["pb0"]) and r["pb0"] > 0]
        if len(v) < 2:
            continue
        a = np.array(v)
        xs += list(a[:, 0] - a[:, 0].mean())
        ys += list(a[:, 1] - a[:, 1].mean())
        ng += 1
    x, y = np.array(xs), np.array(ys)
    if len(x) < 3 or not (x ** 2).sum() > 0:
        return np.nan, np.nan, len(x), ng
    b = float((x * y).sum() / (x ** 2).sum())
    r2 = 1.0 - float(((y - b * x) ** 2).sum() / (y ** 2).sum()) if (y ** 2).sum() > 0 else np.nan
    return b, r2, len(x), ng


def packing_spread(runs):
    """Where a set of P_b(0+) values of one set-up (runs: read_dems output, one H) spreads: the
    runs grouped by packing (their prep_from, the preparation file they started from; a run of
    its own preparation is its own packing), several steps of one packing differing in the
    instant of its re-preparation they start from (tools/fig3a_jobs.sh STARTS). One-way random
    effects on v = pb0 / P_rep: s_w^2, the pooled variance of a packing's steps about their mean;
    s_p^2 = max(0, (MS_b - s_w^2) / n0), the part of the variance the packings add (MS_b the
    between-packing mean square, n0 = (N - sum n_i^2 / N) / (k - 1)); share = s_p^2 / (s_p^2 +
    s_w^2); F = MS_b / s_w^2; se = sqrt(s_p^2 / k + s_w^2 / N), the standard error of the mean
    over all N steps of the k packings (docs/physics.md §8 "Where the seeds' spread comes from").
    Returns dict(packings: [dict(key, runs, n, mean, sd)] by key, k, N, mean, sd (all steps,
    ddof 1), s_w, s_p, share, F, df (k - 1, N - k), se); NaN where the counts do not allow."""
    nan = float("nan")
    ok = [r for r in runs if np.isfinite(r["pb0"] / r["P_rep"])]
    groups = S.seed_groups(ok, lambda r: r.get("prep_from") or r["path"],
                           lambda r: r["pb0"] / r["P_rep"])
    packs = [dict(groups[key], key=key) for key in sorted(groups)]
    allv = np.array([r["pb0"] / r["P_rep"] for g in groups.values() for r in g["runs"]])
    k, n = len(packs), len(allv)
    out = dict(packings=packs, k=k, N=n, mean=float(allv.mean()) if n else nan,
               sd=float(allv.std(ddof=1)) if n > 1 else nan, s_w=nan, s_p=nan, share=nan,
               F=nan, df=(k - 1, n - k), se=nan)
    if n - k < 1:
        return out
    ss_w = sum((p["n"] - 1) * p["sd"] ** 2 for p in packs if p["n"] > 1)
    sw2 = ss_w / (n - k)
    out["s_w"] = math.sqrt(sw2)
    if k < 2:
        out["se"] = math.sqrt(sw2 / n)
        return out
    ms_b = sum(p["n"] * (p["mean"] - out["mean"]) ** 2 for p in packs) / (k - 1)
    n0 = (n - sum(p["n"] ** 2 for p in packs) / n) / (k - 1)
    sp2 = max(0.0, (ms_b - sw2) / n0)
    out.update(s_p=math.sqrt(sp2), share=sp2 / (sp2 + sw2) if sp2 + sw2 > 0 else nan,
               F=ms_b / sw2 if sw2 > 0 else nan, se=math.sqrt(sp2 / k + sw2 / n))
    return out


def sweep_branch(sw):
    """The frictionless branch (k0, beta0) of the model sweep sw's flow rules, or None."""
    p = (sw or {}).get("params", {})
    try:
        kb = float(p["k0"]), float(p["beta0"])
    except (KeyError, TypeError, ValueError):
        return None
    return kb if all(np.isfinite(kb)) else None


def relax_strain(q, branch):
    """The strain gamma_D = 4 (R/a) k beta J_i^(1+beta) (H/a)^2 / pi^2 over which the slowest
    Darcy mode of a preparation q (prep_state: its H, J_i, size_ratio) decays by e, on the
    frictionless branch (k, beta) with the mixture's drag radius R = 3 (1 + 1/size_ratio) a
    (docs/physics.md §8 "How long a thick layer takes to relax"); NaN without the numbers."""
    if q is None or branch is None:
        return np.nan
    k, beta = branch
    R = 3.0 * (1.0 + 1.0 / q.get("size_ratio", np.nan))
    return 4.0 * R * k * beta * q.get("J_i", np.nan) ** (1.0 + beta) * q.get("H", np.nan) ** 2 \
        / math.pi ** 2


def fill_decided(r, branch):
    """Whether the preparation of run r cannot relax its fill within its strain cap (its
    relax_strain above prep_strain_max): its phi_bulk is then the fill's, relaxed in part, and a
    seed may meet the steady test on the scatter of one window (docs/physics.md §8)."""
    q = r.get("prep")
    return bool(q is not None and relax_strain(q, branch) > q.get("cap", np.nan))


def read_dems(paths, window):
    """DEM runs: list of dicts (read_run output) with 'pb0' (the estimator), 'i_peak' (the
    output index where it peaks), 'prep' (prep_state: of the run's system.init file when it
    started from a preparation run's HDF5 file, 'prep_from' naming it, else its own),
    'prep_steady' (True / False / None) and 'start_pb' (step_start) added; unreadable files are
    skipped with a warning."""
    runs = []
    for p in paths or []:
        try:
            st = S.run_status(p)
        except OSError as e:
            print("fig3.py: skipping %s: %s" % (p, e), file=sys.stderr)
            continue
        if st != "complete":  # a run still going (or stopped): only finished runs are points
            print("fig3.py: skipping %s (status: %s)" % (p, st), file=sys.stderr)
            continue
        try:
            r = PM.read_run(p)
        except (OSError, KeyError) as e:
            print("fig3.py: skipping %s: %s" % (p, e), file=sys.stderr)
            continue
        r["pb0"] = PM.dem_pb0(r, window)
        q = None
        init = S.as_str(r["params"].get("init", ""))
        if init.endswith(".h5") and os.path.isfile(init):
            # a step from a prepared packing (tools/fig3a_jobs.sh STAGE=main): its own
            # re-preparation (tools/layer.sh layer_reprep) is no steady-state test; the
            # preparation is the init file's
            try:
                q = prep_state(PM.read_run(init))
            except (OSError, KeyError) as e:
                print("fig3.py: %s: its init %s: %s" % (p, init, e), file=sys.stderr)
            if q is not None:
                r["prep"], r["prep_from"] = q, init
        if q is None:  # the run's own preparation's end (None: the run has none)
            r["prep"] = prep_state(r)
        r["start_pb"] = step_start(r)
        # the strain of that re-preparation on the step's springs (NaN: no prepared packing)
        r["reprep"] = float(r["params"].get("prep_strain_max", np.nan)) if q is not None \
            else np.nan
        st = r["prep"]["steady"] if r["prep"] is not None else None
        r["prep_steady"] = None if st is None else bool(st)
        g, pb = r["series"].get("strain"), r["series"].get("P_bottom")
        r["i_peak"] = S.pb_peak(g, pb, window)[1] if g is not None and pb is not None else None
        # the run ended before P_b had visibly peaked: its pb0 is a lower bound
        r["at_end"] = bool(S.pb_peak_at_end(g, pb, window)) if r["i_peak"] is not None else False
        runs.append(r)
    return runs


def group_dems(dems, keys=("H", "mu_p")):
    """Runs of one set-up (the same values of keys in /parameters; seeds differ) together:
    {key tuple: dict(runs, n, mean, sd)} of pb0 / P_rep (h5schema.seed_groups)."""
    return S.seed_groups(dems, lambda r: tuple(float(r["params"].get(x, np.nan)) for x in keys),
                         lambda r: r["pb0"] / r["P_rep"])


# A seed whose preparation ran to its cap where the fill decides (fill_decided) still counts as
# steady when P_b/P_ext over its last strain is within this of 1: twice the spread of that mean
# between packings prepared at one fill at H/a = 1600 (0.14; docs/physics.md §8 "The steady fill
# at H/a = 1600"). There the one-window steady test passes or fails on the window's scatter.
PB1_KEEP = 0.28


def kept_by_last_strain(r, branch):
    """Whether run r's preparation ended unsteady at its cap where the fill decides
    (fill_decided on the frictionless branch branch) and still ended within PB1_KEEP of P_ext over
    its last strain (prep_state's pb1; NaN, hence False, for a preparation under 2 strains)."""
    q = r.get("prep")
    return bool(r.get("prep_steady") is False and fill_decided(r, branch)
                and abs(q.get("pb1", np.nan) - 1.0) <= PB1_KEEP)


def counts_unsteady(r, branch=None):
    """Whether run r's preparation counts as unsteady: it ended at its cap unsteady
    (prep_steady False) and is not kept by its last strain (kept_by_last_strain; never without
    the sweep's branch). Runs without the record count as steady."""
    return r.get("prep_steady") is False and not kept_by_last_strain(r, branch)


def split_unsteady(dems, keys=("H", "mu_p"), branch=None):
    """Transient runs whose preparation counts as unsteady (counts_unsteady with the sweep's
    frictionless branch) where another seed of the same set-up counts as steady: (kept, left_out).
    A set-up with no steady seed is kept whole (its points are then flagged)."""
    key = lambda r: tuple(float(r["params"].get(x, np.nan)) for x in keys)
    has_steady = {key(r) for r in dems if not counts_unsteady(r, branch)}
    kept = [r for r in dems if not counts_unsteady(r, branch) or key(r) not in has_steady]
    out = [r for r in dems if counts_unsteady(r, branch) and key(r) in has_steady]
    return kept, out


def dem_profile(runs):
    """The DEM's 0+ profile of a set-up: for each run the layer profile P_p(y) at the output where
    the P_b(0+) estimator peaks, y over the top-wall position of that output; the runs' profiles
    (same bins) averaged. Returns (y/H, P/P_rep) or None."""
    ys, ps = [], []
    for r in runs:
        Y, P, i = r["profiles"].get("y_centre"), r["profiles"].get("P"), r.get("i_peak")
        wall = r["series"].get("wall_position")
        if Y is None or P is None or i is None or i >= len(P):
            continue
        top = wall[i] if wall is not None else Y[i].max()
        ys.append(Y[i] / top)
        ps.append(P[i] / r["P_rep"])
    if not ys or len({len(y) for y in ys}) != 1:
        return None
    return np.mean(ys, axis=0), np.mean(ps, axis=0)


def _matching(dems, sweep, keys):
    ref = dict(P_hat=float(sweep["attrs"].get("P_hat", np.nan)),
               J_i=float(sweep["attrs"].get("J_i", np.nan)),
               J_f=float(sweep["attrs"].get("J_f", np.nan)))
    out = []
    for r in dems:
        ok = all(_close(float(r["params"].get(k, np.nan)), ref[k], 1e-3) for k in keys)
        if not ok:
            print("fig3.py: %s does not match the sweep's %s; not drawn"
                  % (r["path"], ", ".join("%s=%g" % (k, ref[k]) for k in keys)), file=sys.stderr)
        else:
            out.append(r)
    return out


def _sweep_title(sw):
    a = sw["attrs"]
    s = r"model: $\hat P_{ext}$=%g, $J_i$=%g" % (a.get("P_hat", np.nan), a.get("J_i", np.nan))
    if sw["kind"] == "H":
        s += r", $J_f$=%g" % a.get("J_f", np.nan)
    return s + r", $\gamma_0$=%g" % a.get("gamma0", np.nan)


def _about(sw, dems, what):
    """The comment lines of a panel's CSV: what it is, the model sweep and the DEM files."""
    lines = [what, "stresses over P_rep = f_rep / (6 pi a), a = the small radius; "
             "DEM P_b(0+): the estimator of docs/physics.md §9",
             "model: %s (%s)" % (sw["path"], _sweep_title(sw).replace("$", "")
                                .replace("\\hat P_{ext}", "P_hat").replace("\\gamma_0", "gamma0"))]
    return lines + ["dem: %s" % r["path"] for r in dems]


def fig3a(sw, dems, prefix, dpi):
    fig, ax = plt.subplots(figsize=(5.6, 4.6))
    H, Pr = sw["H"], sw["P_rep"]
    rows = []  # the CSV beside the PNG: what is drawn
    for b, ls in zip(BRANCHES, ("-", "--")):
        if b in sw:
            ax.plot(H, sw[b]["Pb"][:, 0] / Pr, ls, color="#1f5fb4", lw=1.8,
                    label="model, %s" % b)
            rows += [("model", b, np.nan, h, v / Pr, np.nan, 0, "")
                     for h, v in zip(H, sw[b]["Pb"][:, 0])]
    P_hat = float(sw["attrs"].get("P_hat", np.nan))
    J_i, J_f = float(sw["attrs"].get("J_i", np.nan)), float(sw["attrs"].get("J_f", np.nan))
    ax.axhline(P_hat, color="0.5", lw=0.8, ls=":", label=r"$P_{ext}$")
    ax.axhline(P_hat * J_f / J_i, color="0.5", lw=0.8, ls="-.", label=r"$P_{ext} J_f/J_i$")
    if "frictional" in sw:
        y = sw["frictional"]["Pb"][:, 0] / Pr
        k = len(H) - 1
        Hg = np.array([H[0] if H[0] > 0 else 1.0, H[-1]])
        guide = y[k] * (Hg / H[k]) ** 2 * 0.5  # parallel to the curve's end, shifted down x2
        ax.plot(Hg, guide, "k-", lw=0.8)
        ax.text(np.sqrt(Hg[0] * Hg[1]), np.sqrt(guide[0] * guide[1]) * 0.5, r"$\propto (H/a)^2$",
                fontsize=9, ha="left", va="top")
    matching = _matching(dems, sw, ("P_hat", "J_i", "J_f"))
    branch = sweep_branch(sw)
    kept, left = split_unsteady(matching, branch=branch)
    groups = group_dems(kept)
    tests = (("preparation not steady", lambda r: counts_unsteady(r, branch)),
             ("preparation shorter than its relaxation strain (fill decides)",
              lambda r: fill_decided(r, branch)),
             ("unsteady at its cap, kept: P_b/P_ext over its last strain within %g of 1"
              % PB1_KEEP, lambda r: kept_by_last_strain(r, branch)))
    for k in sorted(groups):
        g = groups[k]
        note = [x for x, bad in tests if any(bad(r) for r in g["runs"])]
        rows.append(("dem", "frictional" if k[1] > 0 else "frictionless", k[1], k[0], g["mean"],
                     g["sd"], g["n"], "; ".join(note)))
    rows += [("dem_left_out", "frictional" if float(r["params"].get("mu_p", 0)) > 0
              else "frictionless", float(r["params"].get("mu_p", np.nan)),
              float(r["params"]["H"]), r["pb0"] / r["P_rep"], np.nan, 1,
              "unsteady preparation: %s" % r["path"]) for r in left]
    S.write_figure_csv(prefix + "_fig3a.csv", _about(sw, matching, "Fig 3a: P_b(0+)/P_rep "
                       "against H/a; dem rows: mean and sd (ddof 1) over the seeds of a set-up"),
                       ("series", "branch", "mu_p", "H_over_a", "Pb0_over_Prep", "sd",
                        "n_seeds", "note"), rows)
    for fric, mk, col, lab in ((True, "o", "#d62728", r"DEM $\mu_p$=%g"),
                               (False, "s", "#ff7f0e", r"DEM $\mu_p$=0 (frictionless)")):
        ks = sorted(k for k in groups if (k[1] > 0) == fric)
        if not ks:
            continue
        mus = sorted({k[1] for k in ks})
        ax.errorbar([k[0] for k in ks], [groups[k]["mean"] for k in ks],
                    yerr=[np.nan_to_num(groups[k]["sd"]) for k in ks], fmt=mk, color=col, ms=6,
                    mfc="none", mew=1.5, capsize=3,
                    label=(lab % mus[0]) if fric and len(mus) == 1 else lab.replace("=%g", ""))
    # points with a preparation that stopped at its strain cap before it was steady: set-ups
    # with no steady seed (crossed), and the single seeds left out of a steady set-up's mean
    bad = [k for k in groups if any(counts_unsteady(r, branch) for r in groups[k]["runs"])]
    if bad:
        ax.plot([k[0] for k in bad], [groups[k]["mean"] for k in bad], "x", color="k", ms=9,
                label="preparation not steady")
    if left:
        ax.plot([float(r["params"]["H"]) for r in left], [r["pb0"] / r["P_rep"] for r in left],
                "x", color="0.45", ms=6, label="seed with unsteady preparation (left out)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$H/a$")
    ax.set_ylabel(r"$P_p^b(\gamma=0^+)/P_{rep}$")
    ax.set_title("a) " + _sweep_title(sw), loc="left", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.25, which="both")
    fig.tight_layout()
    out = prefix + "_fig3a.png"
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def fig3b(sw, dems, prefix, dpi, Hsel=None):
    br = sw.get("frictional")
    if br is None or not br["cases"]:
        return None
    cases = sorted(br["cases"].values(), key=lambda c: c["H"])
    fric = [r for r in _matching(dems, sw, ("P_hat", "J_i", "J_f"))
            if float(r["params"].get("mu_p", 0)) > 0]
    dem_groups = group_dems(split_unsteady(fric, branch=sweep_branch(sw))[0])
    if not Hsel and dem_groups:  # the DEM's H values, at most 4 spread over the range
        hs = sorted({k[0] for k in dem_groups})
        Hsel = [hs[i] for i in np.unique(np.round(np.linspace(0, len(hs) - 1, min(4, len(hs))))
                                         .astype(int))]
    if Hsel:
        dem_groups = {k: g for k, g in dem_groups.items() if any(_close(k[0], h, 1e-6) for h in Hsel)}
        # the model case of each selected H, else the nearest one the sweep has (log distance)
        near = {min(cases, key=lambda c: abs(math.log(c["H"] / h)))["H"] for h in Hsel}
        cases = [c for c in cases if c["H"] in near]
    elif len(cases) > 6:
        idx = np.unique(np.round(np.linspace(0, len(cases) - 1, 6)).astype(int))
        cases = [cases[i] for i in idx]
    fig, ax = plt.subplots(figsize=(5.8, 4.6))
    norm = Normalize(0.0, 1.0)
    lc = None
    Pr = sw["P_rep"]
    rows = []
    for c in cases:
        x = c["y"] / c["y"][-1]
        y = np.log10(c["P"] / Pr)
        fr0 = c["frac"] if c["frac"] is not None else np.full_like(x, np.nan)
        rows += [("model", c["H"], xi, pi / Pr, fi, 0) for xi, pi, fi in zip(x, c["P"], fr0)]
        pts = np.c_[x, y][:, None, :]
        seg = np.concatenate([pts[:-1], pts[1:]], axis=1)
        fr = c["frac"] if c["frac"] is not None else np.zeros_like(x)
        lc = LineCollection(seg, cmap="coolwarm", norm=norm, linewidths=2.0)
        lc.set_array(0.5 * (fr[1:] + fr[:-1]))
        ax.add_collection(lc)
        ax.text(0.01, y[0], r" $H/a$=%g" % c["H"], fontsize=7, va="bottom")
    mks = "osD^v<>p"
    for j, (k, g) in enumerate(sorted(dem_groups.items())):
        prof = dem_profile(g["runs"])
        if prof is None:
            continue
        rows += [("dem", k[0], xi, pi, np.nan, g["n"]) for xi, pi in zip(*prof)]
        ax.plot(prof[0], np.log10(np.maximum(prof[1], 1e-30)), mks[j % len(mks)], ms=4,
                mfc="none", color="0.15",
                label="DEM $H/a$=%g (%d seed%s)" % (k[0], g["n"], "s" if g["n"] > 1 else ""))
    ax.set_xlim(0, 1)
    ys = [np.log10(c["P"] / Pr) for c in cases]
    ax.set_ylim(min(v.min() for v in ys) - 0.2, max(v.max() for v in ys) + 0.3)
    ax.set_xlabel(r"$y/(H+\delta H)$ (bottom wall at 0)")
    ax.set_ylabel(r"$\log_{10} P_p(\gamma=0^+)/P_{rep}$")
    ax.set_title("b) 0+ profiles, frictional branch; " + _sweep_title(sw), loc="left", fontsize=8)
    if lc is not None:
        cb = fig.colorbar(lc, ax=ax)
        cb.set_label(r"frictional fraction $f=e^{-A/\hat P}$")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.25)
    fig.tight_layout()
    S.write_figure_csv(prefix + "_fig3b.csv",
                       _about(sw, [r for g in dem_groups.values() for r in g["runs"]],
                              "Fig 3b: 0+ profiles P_p/P_rep against y over the top-wall "
                              "height; dem rows: the seeds' mean profile (fig3.dem_profile)"),
                       ("series", "H_over_a", "y_over_H", "P_over_Prep", "frictional_fraction",
                        "n_seeds"), rows)
    out = prefix + "_fig3b.png"
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def fig3c(sw, dems, prefix, dpi):
    fig, ax = plt.subplots(figsize=(5.8, 4.6))
    J, H, Pr = sw["J_f"], sw["H"], sw["P_rep"]
    cols = plt.cm.viridis(np.linspace(0.0, 0.9, max(len(H), 1)))
    rows = []
    for iH, h in enumerate(H):
        for b, ls in zip(BRANCHES, ("-", "--")):
            if b in sw:
                ax.plot(J, sw[b]["Pb"][iH] / Pr, ls, color=cols[iH], lw=1.6 if ls == "-" else 1.0,
                        label=(r"$H/a$=%g" % h) if b == "frictional" else None)
                rows += [("model", b, h, j, v / Pr, np.nan, 0) for j, v in zip(J, sw[b]["Pb"][iH])]
    if "frictional" in sw and sw["frictional"]["Pcv"] is not None:
        cv = sw["frictional"]["Pcv"] / Pr
        rows += [("constant_volume", "frictional", np.nan, j, v, np.nan, 0) for j, v in zip(J, cv)]
        fin = np.isfinite(cv)
        ax.plot(J[fin], cv[fin], "-", color="#2ca02c", lw=2.0, label="constant volume")
        if (~fin).any():
            ax.axvline(J[~fin][0], color="#2ca02c", lw=1.0, ls=":")
    matching = [r for r in _matching(dems, sw, ("P_hat", "J_i"))
                if float(r["params"].get("mu_p", 0)) > 0]
    groups = group_dems(matching, keys=("H", "J_f"))
    rows += [("dem", "frictional", k[0], k[1], groups[k]["mean"], groups[k]["sd"], groups[k]["n"])
             for k in sorted(groups)]
    S.write_figure_csv(prefix + "_fig3c.csv", _about(sw, matching, "Fig 3c: P_b(0+)/P_rep "
                       "against J_f; constant_volume: the flow rules' pressure at J_f and the "
                       "sweep's starting phi (inf: no flowing state)"),
                       ("series", "branch", "H_over_a", "J_f", "Pb0_over_Prep", "sd", "n_seeds"),
                       rows)
    for h in sorted({k[0] for k in groups}):
        ks = sorted(k for k in groups if k[0] == h)
        i = int(np.argmin(np.abs(np.log(H / h)))) if len(H) else 0
        col = cols[i] if len(H) and _close(H[i], h, 1e-6) else "k"
        ax.errorbar([k[1] for k in ks], [groups[k]["mean"] for k in ks],
                    yerr=[np.nan_to_num(groups[k]["sd"]) for k in ks], fmt="o", color=col,
                    mfc="none", mew=1.5, ms=6, capsize=3, label="DEM $H/a$=%g" % h)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$J_f = \eta_0\dot\gamma_f a/P_{ext}$")
    ax.set_ylabel(r"$P_p^b(\gamma=0^+)/P_{rep}$")
    ax.set_title("c) " + _sweep_title(sw) + " (dashed: frictionless)", loc="left", fontsize=8)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.25, which="both")
    fig.tight_layout()
    out = prefix + "_fig3c.png"
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sweep-H", dest="sweep_H", default=None)
    ap.add_argument("--sweep-Jf", dest="sweep_Jf", default=None)
    ap.add_argument("--dem", nargs="*", default=[])
    ap.add_argument("--dem-dir", dest="dem_dir", default=None,
                    help="a figures directory: its Fig 3a DEM runs (h5schema.fig3a_dem_paths) are"
                         " added to --dem")
    ap.add_argument("--out", default="out/fig3")
    ap.add_argument("--dem-window", type=float, default=0.5,
                    help="strain window of the DEM P_b(0+) estimator (peak of P_b, plot_model.dem_pb0)")
    ap.add_argument("--profiles-H", default=None, help="H/a of the Fig 3b curves, e.g. 25,100,400")
    ap.add_argument("--dpi", type=int, default=120)
    a = ap.parse_args(argv)
    if not a.sweep_H and not a.sweep_Jf:
        ap.error("give --sweep-H and/or --sweep-Jf")
    dems = read_dems(a.dem + (S.fig3a_dem_paths(a.dem_dir) if a.dem_dir else []), a.dem_window)
    Hsel = [float(x) for x in a.profiles_H.split(",")] if a.profiles_H else None
    outs = []
    try:
        if a.sweep_H:
            sw = read_sweep(a.sweep_H)
            outs += [fig3a(sw, dems, a.out, a.dpi), fig3b(sw, dems, a.out, a.dpi, Hsel)]
        if a.sweep_Jf:
            outs.append(fig3c(read_sweep(a.sweep_Jf), dems, a.out, a.dpi))
    except (OSError, KeyError) as e:
        print("fig3.py: %s" % e, file=sys.stderr)
        return 2
    for o in outs:
        if o:
            print(o)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
