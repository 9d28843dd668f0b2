#!/usr/bin/python3
"""Steady flow rules mu(J), phi(J) from several steady DEM runs (SM Fig. 1, docs/physics.md §7, §10).

usage: plot_steady.py FILE.h5 [FILE.h5 ...] PREFIX [--from FRACTION] [--frictionless-max X]
                      [--frictional-min Y] [--no-paper] [--write-ini FILE] [--bootstrap N]
                      [--A-from fraction|phi] [--A-fit-J-max J]
       plot_steady.py --selftest DIR   (the fits and the bootstrap file on synthetic laws)

For each run the series are averaged over strains >= steady_from * strain_end (/parameters;
--from overrides the fraction); error bars are standard errors of 5 block means. The viscous
number is J = eta0 gdot a / P: the imposed /parameters J (J_f for a transient file) for walls
runs, eta0 rate a / <P_mean> = rate / (6 pi <P_mean>) for Lees-Edwards runs (eta0 = 1/(6 pi),
a = the small radius = 1: docs/physics.md §2). The area fraction of the flow rule phi(J) is
phi_bulk (the slab bulk_margin away from the wall lines, where the wall roughness does not order
the packing; = phi for Lees-Edwards) when the file has it, else phi over the gap (older files).
Runs are sorted into branches by P_hat (walls: P_ext / P_rep; LE: <P_mean> / P_rep, with
P_rep = f_rep / (6 pi a), the file's /observables P_rep when present): frictionless when
P_hat <= --frictionless-max (default 1), frictional when P_hat >= --frictional-min (default 10),
intermediate otherwise.

Fits per branch with >= 3 runs (numpy only): phi = phi_J - k J^beta and mu = mu_J + k_mu J^beta_mu,
by a grid over the offset phi_J (mu_J) with a linear least-squares fit of log|phi_J - phi| =
log k + beta log J at each grid value, keeping the one with the smallest squared error in phi
(mu), then refining the grid around it. The frictional branch is then refitted through the
model's Wyart-Cates mixture at its runs' f = exp(-A / P_hat) (law_mixed, fit_mixed: 0.94 at
P_hat = 100), the frictionless law held; --pure-branches keeps the f = 1 fit (docs/physics.md
§7). A of f(P_hat) = exp(-A / P_hat) is fitted to the measured fractions of frictional contacts
of the intermediate runs (least squares of -ln f = A / P_hat over those with 0.01 < f < 0.99; all
runs when none is intermediate), and, for intermediate runs, also from phi by solving
phi = phi_st(J, f) for f with the branch fits (paper values where a branch has no fit). The
intermediate runs (a P_hat scan at fixed J) get no law of their own. A is also adjusted to their
phi_bulk as a whole (fit_A_from_phi: the frictional law refitted through the mixture at every
trial A, the frictionless law held; over the runs with J <= --A-fit-J-max, and per J of the
scan), as the paper adjusts A "to the steady rheology" (SM2). --A-from picks the A the
frictional law is fitted through and --write-ini writes: fraction (default) or phi
(docs/physics.md §7 "A adjusted to the steady rheology").

Writes PREFIX.png (a: mu(J), b: phi(J) (phi_bulk; phi over the gap as small grey symbols where
it differs), c: frictional fraction vs P_hat) and PREFIX_fit.txt (per-run table with phi_kind =
phi_bulk | phi telling which area fraction the fit used, phi_gap, and "key = value" fit lines,
with the paper's values for comparison; parameter uncertainties are bootstrap standard
deviations over the runs, --bootstrap N resamples; PREFIX_bootstrap.txt holds the resamples'
fitted laws, one line each, for propagating the fits through the model). --write-ini FILE
writes the fits as a [model] INI (phi0 k0 beta0 mu_J0 mu_k0 mu_alpha0 from the frictionless
branch, phi1 ... mu_alpha1 from the frictional one, A), with the source runs in its header:
`shearjam model CONFIG --set flowrules=FILE` (or flowrules = FILE in CONFIG's [model]) runs the
model on them.
"""
import math
import os
import sys

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402

BRANCH_STYLE = {"frictionless": ("o", "#1f77b4"), "frictional": ("s", "#d62728"),
                "intermediate": ("^", "#7f7f7f")}
PAPER_FITS = {"frictionless": ("phi0", "k0", "beta0"), "frictional": ("phi1", "k1", "beta1")}


def block_mean(v, nblocks=5):
    """Mean and standard error from nblocks contiguous block means (nan error if < 2 blocks)."""
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return float("nan"), float("nan")
    nb = min(nblocks, len(v))
    if nb < 2:
        return float(v.mean()), float("nan")
    means = np.array([b.mean() for b in np.array_split(v, nb)])
    return float(v.mean()), float(means.std(ddof=1) / math.sqrt(nb))


def steady_point(path, frac=None, fl_max=1.0, fr_min=10.0):
    """Steady averages of one run as a dict, or (None, reason)."""
    with S.Run(path) as run:
        st = run.series("strain")
        if st is None or len(st) < 2:
            return None, "no /observables/strain"
        p = run.params
        f = float(p.get("steady_from", 0.5)) if frac is None else frac
        g_end = float(p.get("strain_end", st.value.max()))
        sel = st.value >= f * g_end
        if sel.sum() < 2:
            sel = st.value >= 0.5 * st.value.max()
        out = dict(file=os.path.basename(path), geometry=run.geometry, mode=run.mode,
                   source=run.source, n_avg=int(sel.sum()), strain_from=float(f * g_end))

        def avg(name):
            s = run.series(name)
            if s is None or len(s) != len(st):
                return float("nan"), float("nan")
            return block_mean(s.value[sel])

        # the flow rule is a bulk property: phi_bulk when written (sim/measure.c), else phi
        out["phi_gap"], out["phi_gap_err"] = avg("phi")
        if run.series("phi_bulk") is not None:
            out["phi"], out["phi_err"] = avg("phi_bulk")
            out["phi_kind"] = "phi_bulk"
        else:
            out["phi"], out["phi_err"] = out["phi_gap"], out["phi_gap_err"]
            out["phi_kind"] = "phi"
        Pm, Pm_err = avg("P_mean")
        tau, tau_err = avg("tau")
        out["mu"], out["mu_err"] = avg("mu")
        if not np.isfinite(out["mu"]) and np.isfinite(tau) and Pm > 0:
            out["mu"], out["mu_err"] = tau / Pm, abs(tau / Pm) * math.hypot(
                tau_err / tau if tau else 0, Pm_err / Pm)
        out["frictional_fraction"], out["ff_err"] = avg("frictional_fraction")
        out["P_mean"] = Pm
        if run.geometry == "walls":
            key = "J" if run.mode == "steady" else "J_f"
            out["J"] = float(p.get(key, float("nan")))
            out["J_err"] = 0.0
            out["P_hat"] = run.P_hat
        else:
            rate = float(p.get("rate", float("nan")))
            out["J"] = S.J_from_gdot(rate, Pm) if Pm > 0 else float("nan")
            out["J_err"] = out["J"] * Pm_err / Pm if Pm > 0 else float("nan")
            out["P_hat"] = Pm / run.P_rep
        ph = out["P_hat"]
        out["branch"] = ("frictionless" if ph <= fl_max else
                         "frictional" if ph >= fr_min else "intermediate")
        if run.mode != "steady":
            out["note"] = "mode %s: averaged over its final strains" % run.mode
        return out, ""


def fit_offset_power(J, y, sign=+1, span=None):
    """Fit y = y_J - sign * k * J^beta (sign +1: phi decreasing with J; -1: mu increasing).

    Grid over the offset y_J beyond the data (log-spaced distance from the extreme value, then a
    refined linear grid around the best), linear least squares of log(sign (y_J - y)) in log J.
    Returns dict(y_J, k, beta, rms) or None (fewer than 3 distinct J, or no admissible fit;
    a mu law, sign -1, is admissible with mu_J >= 0 only, as the model's key range).
    """
    J = np.asarray(J, float)
    y = np.asarray(y, float)
    ok = np.isfinite(J) & np.isfinite(y) & (J > 0)
    J, y = J[ok], y[ok]
    if len(np.unique(J)) < 3:
        return None
    x = np.log(J)
    A = np.c_[np.ones_like(x), x]
    ext = y.max() if sign > 0 else y.min()
    span = span or max(0.3, 3 * float(np.ptp(y)))

    def evaluate(yJ):
        d = sign * (yJ - y)
        # a mu law (sign -1) needs mu_J >= 0: the model refuses a negative one
        if np.any(d <= 0) or (sign < 0 and yJ < 0):
            return np.inf, None
        coef, *_ = np.linalg.lstsq(A, np.log(d), rcond=None)
        k, beta = math.exp(coef[0]), coef[1]
        pred = yJ - sign * k * J ** beta
        return float(np.sum((pred - y) ** 2)), (k, beta)

    offsets = np.logspace(-6, math.log10(span), 500)
    cands = ext + sign * offsets
    sse = np.array([evaluate(c)[0] for c in cands])
    i = int(np.argmin(sse))
    lo = cands[max(i - 1, 0)]
    hi = cands[min(i + 1, len(cands) - 1)]
    fine = np.linspace(min(lo, hi), max(lo, hi), 400)
    fine = fine[sign * (fine - ext) > 0]
    best = (sse[i], cands[i])
    for c in fine:
        e = evaluate(c)[0]
        if e < best[0]:
            best = (e, c)
    e, par = evaluate(best[1])
    if par is None or not np.isfinite(e):
        return None
    return dict(y_J=float(best[1]), k=float(par[0]), beta=float(par[1]),
                rms=math.sqrt(e / len(y)), n=len(y), J_min=float(J.min()), J_max=float(J.max()))


def law_mixed(J, f, base, fit, sign=+1):
    """The model's steady law at frictional fraction f (continuum/flowrules.c, Wyart–Cates):
    each of the offset, prefactor and exponent is f times the frictional branch's plus (1 - f)
    times the frictionless one's, y = y_J - sign k J^beta. base, fit: (y_J, k, beta) of the
    frictionless and frictional branches."""
    J, f = np.asarray(J, float), np.asarray(f, float)
    yJ = f * fit[0] + (1 - f) * base[0]
    k = f * fit[1] + (1 - f) * base[1]
    beta = f * fit[2] + (1 - f) * base[2]
    return yJ - sign * k * J ** beta


def fit_mixed(J, y, f, base, sign=+1):
    """Fit the frictional branch's (y_J, k, beta) of law_mixed to runs at frictional fractions f
    (< 1: the P_hat = 100 runs are 94 % frictional), the frictionless branch's base held: at
    a given beta the law is linear in (y_J, k), solved by least squares, and the squared error
    in y is minimised over beta (h5schema.minimise_log on 0.02-2). With f = 1 it is
    fit_offset_power's law, fitted by least squares in y itself rather than in log(y_J - y).
    Returns dict(y_J, k, beta, rms, n, J_min, J_max) or None (fewer than 3 distinct J, or no fit
    with k > 0 and, for a mu law, mu_J >= 0)."""
    J, y, f = (np.asarray(v, float) for v in (J, y, f))
    ok = np.isfinite(J) & np.isfinite(y) & np.isfinite(f) & (J > 0) & (f > 0)
    J, y, f = J[ok], y[ok], f[ok]
    if len(np.unique(J)) < 3:
        return None

    def evaluate(b1):
        be = f * b1 + (1 - f) * base[2]
        x = J ** be
        # y - (1-f) y_J0 + sign (1-f) k0 x = f y_J1 - sign f k1 x
        rhs = y - (1 - f) * base[0] + sign * (1 - f) * base[1] * x
        M = np.c_[f, -sign * f * x]
        coef, *_ = np.linalg.lstsq(M, rhs, rcond=None)
        if coef[1] <= 0 or (sign < 0 and coef[0] < 0):  # k > 0; a mu law needs mu_J >= 0
            return np.inf, None
        pred = law_mixed(J, f, base, (coef[0], coef[1], b1), sign)
        return float(np.sum((pred - y) ** 2)), (float(coef[0]), float(coef[1]))

    b1, e, _, _ = S.minimise_log(lambda b: evaluate(b)[0], 0.02, 2.0, n_grid=60, iters=40)
    par = evaluate(b1)[1]
    if par is None or not np.isfinite(e):
        return None
    return dict(y_J=par[0], k=par[1], beta=float(b1), rms=math.sqrt(e / len(y)), n=len(y),
                J_min=float(J.min()), J_max=float(J.max()))


def fit_A_from_fraction(P_hat, ff):
    """A of f = exp(-A / P_hat): least squares of -ln f = A / P_hat (0.01 < f < 0.99)."""
    P_hat, ff = np.asarray(P_hat, float), np.asarray(ff, float)
    ok = np.isfinite(P_hat) & np.isfinite(ff) & (ff > 0.01) & (ff < 0.99) & (P_hat > 0)
    if ok.sum() < 1:
        return None, 0
    x, z = 1.0 / P_hat[ok], -np.log(ff[ok])
    return float(np.dot(x, z) / np.dot(x, x)), int(ok.sum())


def fit_A_from_phi(trans, fr_runs, base, J_max=math.inf, lo=1.0, hi=60.0):
    """A of f = exp(-A / P_hat) adjusted to the steady rheology, as the paper adjusts it (SM2):
    the A whose mixture law (law_mixed), with the frictional branch refitted through the mixture
    at the frictional runs' own f = exp(-A / P_hat) (fit_mixed, the frictionless law base
    held), has the least squared error in phi over the runs across the transition trans with
    J <= J_max. The frictional runs fr_runs are dicts with J, P_hat, phi. Returns dict(A, rms, n)
    or None (fewer than 2 such runs, or no frictional fit)."""
    sel = [q for q in trans if q["J"] <= J_max and np.isfinite(q["phi"]) and q["P_hat"] > 0]
    if len(sel) < 2 or len(fr_runs) < 3:
        return None
    Jt, Pt, yt = (np.array([q[k] for q in sel], float) for k in ("J", "P_hat", "phi"))
    Jf, Pf, yf = (np.array([q[k] for q in fr_runs], float) for k in ("J", "P_hat", "phi"))

    def cost(A):
        m = fit_mixed(Jf, yf, np.exp(-A / Pf), base, +1)
        if m is None:
            return np.inf
        r = law_mixed(Jt, np.exp(-A / Pt), base, (m["y_J"], m["k"], m["beta"]), +1) - yt
        return float(np.sum(r * r))

    A, e, _, _ = S.minimise_log(cost, lo, hi, n_grid=30, iters=30)
    if not np.isfinite(e):
        return None
    return dict(A=float(A), rms=math.sqrt(e / len(sel)), n=len(sel))


def bootstrap_A_from_phi(trans, fr_runs, base, J_max, n, seed=1):
    """Standard deviation of fit_A_from_phi's A over n resamples (with replacement) of the runs
    across the transition (the branches held); nan with fewer than 2 fitted resamples."""
    rng = np.random.default_rng(seed)
    sel = [q for q in trans if q["J"] <= J_max]
    As = []
    for _ in range(n):
        fit = fit_A_from_phi([sel[i] for i in rng.integers(0, len(sel), len(sel))], fr_runs, base)
        if fit:
            As.append(fit["A"])
    return float(np.std(As, ddof=1)) if len(As) >= 2 else math.nan


def A_from_phi(points, branch_fits, wc):
    """For intermediate runs: f solving phi = phi_st(J, f) with the branch parameters, then
    A = -P_hat ln f. Returns a list of (file, f, A)."""
    fl = branch_fits.get("frictionless")
    fr = branch_fits.get("frictional")
    p0 = (fl["y_J"], fl["k"], fl["beta"]) if fl else (wc["phi0"], wc["k0"], wc["beta0"])
    p1 = (fr["y_J"], fr["k"], fr["beta"]) if fr else (wc["phi1"], wc["k1"], wc["beta1"])
    fgrid = np.linspace(1e-4, 1 - 1e-4, 4000)
    out = []
    for q in points:
        if q["branch"] != "intermediate" or not (np.isfinite(q["phi"]) and q["J"] > 0):
            continue
        res = np.abs(law_mixed(q["J"], fgrid, p0, p1) - q["phi"])
        i = int(np.argmin(res))
        if res[i] < 2e-3:
            out.append((q["file"], float(fgrid[i]), float(-q["P_hat"] * math.log(fgrid[i]))))
    return out


def bootstrap_fits(qs, n, seed=1, f=None, bases=None):
    """The phi and mu fits of fit_offset_power on n resamples of the runs (with replacement): a
    list of dict(phi=fit or None, mu=fit or None), one per resample, both fits on the same one.
    With f (the runs' frictional fractions) and bases (per resample, dict(phi=, mu=) of the
    frictionless branch's fits, e.g. its own bootstrap_fits) the fits are fit_mixed's on
    resample r's base; a resample without a base gets no fit."""
    rng = np.random.default_rng(seed)
    J = np.array([q["J"] for q in qs])
    y = {key: np.array([q[key] for q in qs]) for key in ("phi", "mu")}
    out = []
    for r in range(n):
        i = rng.integers(0, len(qs), len(qs))
        if f is None:
            out.append(dict(phi=fit_offset_power(J[i], y["phi"][i], +1),
                            mu=fit_offset_power(J[i], y["mu"][i], -1)))
            continue
        fi = np.asarray(f, float)[i]
        got = {}
        for key, sign in (("phi", +1), ("mu", -1)):
            b = bases[r].get(key) if r < len(bases) and bases[r] else None
            got[key] = fit_mixed(J[i], y[key][i], fi, (b["y_J"], b["k"], b["beta"]), sign) \
                if b else None
        out.append(got)
    return out


def bootstrap_sd(samples, key):
    """Standard deviations of (y_J, k, beta) of the `key` fits among bootstrap_fits' resamples;
    None when fewer than 3 of them give a fit."""
    got = [(f["y_J"], f["k"], f["beta"]) for f in (s[key] for s in samples) if f]
    if len(got) < 3:
        return None
    return tuple(float(v) for v in np.std(np.array(got), axis=0, ddof=1))


BRANCH_KEYS = (("frictionless", ("phi0", "k0", "beta0"), ("mu_J0", "mu_k0", "mu_alpha0")),
               ("frictional", ("phi1", "k1", "beta1"), ("mu_J1", "mu_k1", "mu_alpha1")))


def write_bootstrap(path, samples):
    """One line per resample with every fitted law of both branches: the model's flow-rule keys
    (header line), for propagating the fits' uncertainty through the model (tools/report.py).
    Resample r of one branch is paired with resample r of the other (independent runs); a line
    is written only where all of its fits exist. Returns the number of lines."""
    cols, rows = [], None
    for b, kphi, kmu in BRANCH_KEYS:
        if b not in samples:
            continue
        cols += list(kphi) + list(kmu)
        per = [None if not (s["phi"] and s["mu"]) else
               [s["phi"]["y_J"], s["phi"]["k"], s["phi"]["beta"],
                s["mu"]["y_J"], s["mu"]["k"], s["mu"]["beta"]] for s in samples[b]]
        rows = per if rows is None else [None if r is None or q is None else r + q
                                         for r, q in zip(rows, per)]
    rows = [r for r in rows or [] if r is not None]
    with open(path, "w") as fh:
        fh.write("# bootstrap resamples of the flow-rule fits (tools/plot_steady.py): "
                 "phi = phi_J - k J^beta, mu = mu_J + mu_k J^mu_alpha\n")
        fh.write(" ".join(cols) + "\n")
        for r in rows:
            fh.write(" ".join("%.6g" % v for v in r) + "\n")
    return len(rows)


def write_ini(path, fits_phi, fits_mu, A, errs, files, argv, note=""):
    """The fitted flow rules as a [model] INI that `shearjam model` reads (model.flowrules =
    PATH); keys of a branch without a fit are left out (the model keeps its defaults). A:
    (value or None, bootstrap sd or nan, the header's line on where it comes from)."""
    import datetime
    keys = []
    for b, (kphi, kk, kb, mj, mk, ma) in (
            ("frictionless", ("phi0", "k0", "beta0", "mu_J0", "mu_k0", "mu_alpha0")),
            ("frictional", ("phi1", "k1", "beta1", "mu_J1", "mu_k1", "mu_alpha1"))):
        if b in fits_phi:
            f = fits_phi[b]
            e = errs.get((b, "phi")) or (math.nan,) * 3
            keys += [(kphi, f["y_J"], e[0]), (kk, f["k"], e[1]), (kb, f["beta"], e[2])]
        if b in fits_mu:
            f = fits_mu[b]
            e = errs.get((b, "mu")) or (math.nan,) * 3
            # the model's mu law needs mu_k >= 0 and mu_alpha > 0 (continuum/flowrules.h)
            keys += [(mj, f["y_J"], e[0]), (mk, f["k"], e[1]), (ma, f["beta"], e[2])]
    if A[0] is not None:
        keys.append(("A", A[0], A[1]))
    with open(path, "w") as fh:
        fh.write("; Flow rules fitted to steady DEM runs by tools/plot_steady.py on %s\n"
                 % datetime.date.today().isoformat())
        # the runs are listed below; one option a line keeps the lines short (inih reads at most
        # 200 characters a line)
        opts = [x for x in argv if not x.endswith(".h5")]
        fh.write("; command: tools/plot_steady.py RUNS... PREFIX OPTIONS, with\n")
        for x in opts:
            fh.write(";   %s\n" % x[:180])
        fh.write("; phi = phi_J - k J^beta (phi_bulk), mu = mu_J + mu_k J^mu_alpha per branch;\n"
                 "; %s;\n"
                 "; the '+-' comments are bootstrap standard deviations over the runs.\n" % A[2])
        if note:
            fh.write("; %s\n" % note)
        fh.write("; source runs (%d):\n" % len(files))
        for fpath in files:
            fh.write(";   %s\n" % fpath)
        fh.write("[model]\n")
        for k, v, e in keys:
            fh.write("%s = %.6g%s\n" % (k, v, "" if not np.isfinite(e) else "   ; +- %.2g" % e))
    return keys


def selftest(outdir, n=200):
    """Both branches' laws (the paper's phi laws, mu laws of README "Measured") sampled at the SM1
    grid's J, 3 seeded "runs" each with noise 1e-3 in phi and 1 % in mu; the frictional "runs"
    are 94 % frictional, the model's mixture (law_mixed) at f = 0.94, as at P_hat = 100. The
    frictionless point fits, and the frictional ones through the mixture on the frictionless
    fit, must return the laws' parameters within 3 bootstrap standard deviations; fit_mixed at
    f = 1 must be fit_offset_power's fit. The bootstrap file (write_bootstrap, in DIR) must hold
    one line a resample with every fit, its columns the model's keys, each line pairing
    resample r of both branches. Returns 0 when all hold (tests/test_tools.c)."""
    rng = np.random.default_rng(7)
    truth = {"frictionless": ((0.843, 0.55, 0.50), (0.080, 4.2, 0.45)),
             "frictional": ((0.809, 0.68, 0.44), (0.22, 4.9, 0.47))}
    grid = {"frictionless": (1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2),
            "frictional": (1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 2e-3, 5e-3, 1e-2)}
    f_fr = 0.94
    samples, bad, point = {}, 0, {}
    for b in ("frictionless", "frictional"):
        (pj, pk, pb), (mj, mk, mb) = truth[b]
        f = 0.0 if b == "frictionless" else f_fr
        t0 = truth["frictionless"]
        qs = [dict(J=J, phi=float(law_mixed(J, f, t0[0], (pj, pk, pb), +1))
                   + 1e-3 * rng.standard_normal(),
                   mu=float(law_mixed(J, f, t0[1], (mj, mk, mb), -1))
                   * (1 + 0.01 * rng.standard_normal()))
              for J in grid[b] for _ in range(3)]
        Js = [q["J"] for q in qs]
        if b == "frictionless":
            samples[b] = bootstrap_fits(qs, n)
        else:
            samples[b] = bootstrap_fits(qs, n, f=np.full(len(qs), f_fr),
                                        bases=samples["frictionless"])
        for key, sign, want in (("phi", +1, (pj, pk, pb)), ("mu", -1, (mj, mk, mb))):
            ys = [q[key] for q in qs]
            if b == "frictionless":
                fit = fit_offset_power(Js, ys, sign)
                point[key] = fit
            else:
                base = point[key]
                fit = fit_mixed(Js, ys, np.full(len(qs), f_fr),
                                (base["y_J"], base["k"], base["beta"]), sign)
            sd = bootstrap_sd(samples[b], key)
            ok = fit is not None and sd is not None and all(
                abs(g - w) <= 3 * e for g, w, e in zip((fit["y_J"], fit["k"], fit["beta"]), want,
                                                       sd))
            got = "none" if fit is None else "%.4g %.4g %.4g" % (fit["y_J"], fit["k"], fit["beta"])
            print("selftest %s %s%s: fit %s, true %s, bootstrap sd %s: %s"
                  % (b, key, " (mixture at f = %g)" % f_fr if f else "", got, "%g %g %g" % want,
                     "none" if sd is None else "%.2g %.2g %.2g" % sd, "ok" if ok else "FAILED"))
            bad += not ok
            if b == "frictional":  # at f = 1 the mixture is the branch's own law
                po = fit_offset_power(Js, ys, sign)
                m1 = fit_mixed(Js, ys, np.ones(len(qs)), (0.0, 0.0, 0.0), sign)
                # the same law; fit_mixed minimises the error in y itself, so its rms is at
                # most fit_offset_power's (which fits log(y_J - y)) and the parameters are close
                same = po is not None and m1 is not None and \
                    m1["rms"] <= po["rms"] * (1 + 1e-6) and all(
                        abs(po[x] - m1[x]) <= 0.02 * abs(po[x]) for x in ("y_J", "k", "beta"))
                print("selftest fit_mixed at f = 1 against fit_offset_power (%s): rms %.4g / %.4g,"
                      " %s / %s: %s" % (key, m1["rms"] if m1 else math.nan, po["rms"] if po else
                                        math.nan, "%.4g %.4g %.4g" % tuple(m1[x] for x in (
                                            "y_J", "k", "beta")) if m1 else "none",
                                        "%.4g %.4g %.4g" % tuple(po[x] for x in (
                                            "y_J", "k", "beta")) if po else "none",
                                        "ok" if same else "FAILED"))
                bad += not same
    # A adjusted to phi across the transition: "runs" of the mixture at A = 10 (noise 1e-3 in
    # phi), a P_hat scan at J = 3e-4 and 1e-3 and the frictional runs at P_hat = 100, with the
    # frictionless law known; fit_A_from_phi must return A within 10 % and the noise as its rms
    A_true, t0, t1 = 10.0, truth["frictionless"][0], truth["frictional"][0]

    def run_at(J, P):
        return dict(J=J, P_hat=P, phi=float(law_mixed(J, math.exp(-A_true / P), t0, t1, +1))
                    + 1e-3 * rng.standard_normal())
    scan = [run_at(J, P) for J in (3e-4, 1e-3) for P in (3, 4.5, 7, 10, 15, 30)]
    frs = [run_at(J, 100.0) for J in grid["frictional"] for _ in range(3)]
    fitA = fit_A_from_phi(scan, frs, t0)
    ok = fitA is not None and abs(fitA["A"] - A_true) <= 0.1 * A_true and fitA["rms"] < 2e-3
    print("selftest A adjusted to phi across the transition: %s (true %g): %s"
          % ("none" if fitA is None else "%.3f, rms %.2g" % (fitA["A"], fitA["rms"]), A_true,
             "ok" if ok else "FAILED"))
    bad += not ok
    # a mu law is admissible with mu_J >= 0 only (the model's key range): three exact points of
    # mu = -0.2 + 2.3 J^0.23 (an unconstrained fit returns -0.2) must give mu_J >= 0, by either
    # fit, while the same points shifted up by 0.5 (mu_J = 0.3) come back exactly
    Jn = np.array([1e-3, 1e-2, 1e-1])
    neg = -0.2 + 2.3 * Jn ** 0.23
    got = [fit_offset_power(Jn, neg, -1), fit_mixed(Jn, neg, np.ones(3), (0.0, 0.0, 0.0), -1)]
    pos = [fit_offset_power(Jn, neg + 0.5, -1),
           fit_mixed(Jn, neg + 0.5, np.ones(3), (0.0, 0.0, 0.0), -1)]
    ok_neg = all(g is None or g["y_J"] >= 0 for g in got) and all(
        q is not None and abs(q["y_J"] - 0.3) < 2e-3 for q in pos)
    print("selftest mu_J >= 0: %s; unconstrained points give %s: %s"
          % (", ".join("none" if g is None else "%.3g" % g["y_J"] for g in got),
             ", ".join("none" if q is None else "%.4g" % q["y_J"] for q in pos),
             "ok" if ok_neg else "FAILED"))
    bad += not ok_neg
    path = os.path.join(outdir, "steady_selftest_bootstrap.txt")
    nrow = write_bootstrap(path, samples)
    with open(path) as fh:
        lines = [ln.split() for ln in fh if not ln.startswith("#")]
    cols = [k for _, kphi, kmu in BRANCH_KEYS for k in kphi + kmu]
    full = [r for r in range(n) if all(samples[b][r]["phi"] and samples[b][r]["mu"]
                                       for b in samples)]
    ok = lines[0] == cols and nrow == len(lines) - 1 == len(full) and nrow >= 0.9 * n
    for row, r in zip(lines[1:], full):
        want = [samples[b][r][key][x] for b, _, _ in BRANCH_KEYS for key in ("phi", "mu")
                for x in ("y_J", "k", "beta")]
        ok = ok and all(abs(float(v) - w) <= 1e-5 * max(abs(w), 1e-3) for v, w in zip(row, want))
    print("selftest bootstrap file: %d lines of %d resamples, columns %s: %s"
          % (nrow, n, " ".join(lines[0]), "ok" if ok else "FAILED"))
    return 1 if bad or not ok else 0


def main(argv):
    import argparse
    if argv[:1] == ["--selftest"]:
        if len(argv) != 2:
            print("usage: plot_steady.py --selftest DIR", file=sys.stderr)
            return 2
        return selftest(argv[1])
    ap = argparse.ArgumentParser(description="Steady flow rules mu(J), phi(J) (SM Fig. 1).")
    ap.add_argument("files", nargs="+", help="FILE.h5 [FILE.h5 ...] PREFIX")
    ap.add_argument("--from", dest="frac", type=float, default=None,
                    help="average over strains >= FRACTION * strain_end (default: steady_from)")
    ap.add_argument("--frictionless-max", type=float, default=1.0)
    ap.add_argument("--frictional-min", type=float, default=10.0)
    ap.add_argument("--no-paper", action="store_true", help="omit the paper's fit lines")
    ap.add_argument("--write-ini", metavar="FILE", default=None,
                    help="write the fitted flow rules as a [model] INI (model.flowrules = FILE)")
    ap.add_argument("--bootstrap", type=int, default=200,
                    help="resamples for the fit uncertainties (0: none)")
    ap.add_argument("--pure-branches", action="store_true",
                    help="fit the frictional branch's law as if its runs were all frictional "
                         "(f = 1) instead of through the model's mixture at f = exp(-A/P_hat)")
    ap.add_argument("--A-from", choices=("fraction", "phi"), default="fraction",
                    help="A of f = exp(-A/P_hat): from the runs' fractions of frictional contacts "
                         "(default) or adjusted to their phi_bulk across the transition")
    ap.add_argument("--A-fit-J-max", type=float, default=math.inf, metavar="J",
                    help="--A-from phi: the runs across the transition with J <= J only")
    ap.add_argument("--fit-J-max", action="append", default=[], metavar="BRANCH=J",
                    help="fit BRANCH (frictionless|frictional) only on runs with J <= J (e.g. where "
                         "the overlaps stay small); the others are still plotted")
    a = ap.parse_args(argv)
    if len(a.files) < 2:
        ap.error("need at least one FILE.h5 and a PREFIX")
    files, prefix = a.files[:-1], a.files[-1]
    if prefix.endswith(".h5"):
        ap.error("the last argument is the output PREFIX, not an .h5 file")
    d = os.path.dirname(prefix)
    if d:
        os.makedirs(d, exist_ok=True)
    points = []
    wc = None
    for fpath in files:
        q, why = steady_point(fpath, a.frac, a.frictionless_max, a.frictional_min)
        if q is None:
            print("%s: skipped (%s)" % (fpath, why), file=sys.stderr)
            continue
        if wc is None:
            with S.Run(fpath) as run:
                wc = S.wc_params(run.params)
        points.append(q)
    if not points:
        print("no usable runs", file=sys.stderr)
        return 1
    wc = wc or dict(S.WC_PAPER)
    branches = {}
    for q in points:
        branches.setdefault(q["branch"], []).append(q)
    jmax = {}
    for spec in a.fit_J_max:
        b, _, v = spec.partition("=")
        if b not in ("frictionless", "frictional") or not v:
            ap.error("--fit-J-max expects frictionless=J or frictional=J, got %r" % spec)
        jmax[b] = float(v)
    fits_phi, fits_mu = {}, {}
    fit_sets = {b: [q for q in qs if q["J"] <= jmax.get(b, math.inf)] for b, qs in branches.items()}
    for b, qs in fit_sets.items():
        if b == "intermediate":  # a scan in P_hat at fixed J: no law of J alone
            continue
        J = [q["J"] for q in qs]
        fp = fit_offset_power(J, [q["phi"] for q in qs], +1)
        fm = fit_offset_power(J, [q["mu"] for q in qs], -1)
        if fp:
            fits_phi[b] = fp
        if fm:
            fits_mu[b] = fm
    # A across the transition: the intermediate runs (P_hat between the branches), as the paper
    # fits f(P_hat) at fixed J; all runs when there are none
    trans = branches.get("intermediate") or points
    A_ff, nA = fit_A_from_fraction([q["P_hat"] for q in trans],
                                   [q["frictional_fraction"] for q in trans])
    # or A adjusted to phi_bulk there (SM2: "adjusted to the steady rheology"), the frictional
    # law refitted through the mixture at each trial A; per J of the scan too, for the table
    A_phi_fit, A_phi_J, A_phi_err = None, {}, math.nan
    fl_phi, fr_qs = fits_phi.get("frictionless"), fit_sets.get("frictional", [])
    if fl_phi and branches.get("intermediate"):
        base_phi = (fl_phi["y_J"], fl_phi["k"], fl_phi["beta"])
        A_phi_fit = fit_A_from_phi(trans, fr_qs, base_phi, a.A_fit_J_max)
        for J in sorted({q["J"] for q in trans}):
            A_phi_J[J] = fit_A_from_phi([q for q in trans if q["J"] == J], fr_qs, base_phi)
        if A_phi_fit and a.A_from == "phi" and a.bootstrap > 0:
            # 40 resamples at most: each refits the frictional branch at every trial A
            A_phi_err = bootstrap_A_from_phi(trans, fr_qs, base_phi, a.A_fit_J_max,
                                             min(a.bootstrap, 40))
    if a.A_from == "phi" and A_phi_fit is None:
        print("plot_steady.py: --A-from phi: no fit (no frictionless law, fewer than 2 runs across"
              " the transition with J <= %g, or no frictional fit): A from the fractions"
              % a.A_fit_J_max, file=sys.stderr)
    if a.A_from == "phi" and A_phi_fit:
        A_model = A_phi_fit["A"]
        A_desc = ("A adjusted to phi_bulk of %d run(s) across the transition with J <= %g (rms"
                  " %.2g; from the fractions of frictional contacts: %s)"
                  % (A_phi_fit["n"], a.A_fit_J_max, A_phi_fit["rms"],
                     "%.3g" % A_ff if A_ff is not None else "none"))
    else:
        A_model, A_phi_err = A_ff, math.nan
        A_desc = "A from the frictional fractions of %d run(s) with 0.01 < f < 0.99" % nA
    # the frictional runs are not all frictional (f = exp(-A/P_hat) = 0.94 at P_hat = 100 for
    # A = 6.2): their law is fitted through the model's mixture at their f, the frictionless law
    # held, so that the model at the runs' (J, P_hat) gives the runs back (and at f -> 1, deep
    # in a shear-jammed layer, the frictional law itself)
    mixed, fr = {}, None
    if not a.pure_branches and A_model is not None and "frictional" in fit_sets:
        qs = fit_sets["frictional"]
        fr = np.exp(-A_model / np.array([q["P_hat"] for q in qs]))  # the runs' f, as in the model
        for key, sign, fits in (("phi", +1, fits_phi), ("mu", -1, fits_mu)):
            base = fits.get("frictionless")
            if base and "frictional" in fits:
                m = fit_mixed([q["J"] for q in qs], [q[key] for q in qs], fr,
                              (base["y_J"], base["k"], base["beta"]), sign)
                if m:
                    fits["frictional"] = m
                    mixed[key] = (float(fr.min()), float(fr.max()))
    errs, samples = {}, {}
    if a.bootstrap > 0:
        for b in sorted(fit_sets, key=lambda b: b != "frictionless"):  # frictionless first
            qs = fit_sets[b]
            if b not in fits_phi and b not in fits_mu:
                continue
            if b == "frictional" and mixed and "frictionless" in samples:
                samples[b] = bootstrap_fits(qs, a.bootstrap, f=fr, bases=samples["frictionless"])
            else:
                samples[b] = bootstrap_fits(qs, a.bootstrap)
            if b in fits_phi:
                errs[(b, "phi")] = bootstrap_sd(samples[b], "phi")
            if b in fits_mu:
                errs[(b, "mu")] = bootstrap_sd(samples[b], "mu")
    A_phi = A_from_phi(points, fits_phi, wc)

    # ---- figure ------------------------------------------------------------------------------
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    ax_mu, ax_phi, ax_f = axes
    Jall = np.array([q["J"] for q in points])
    Jpos = Jall[np.isfinite(Jall) & (Jall > 0)]
    Jl = np.logspace(math.log10(Jpos.min()) - 0.3, math.log10(Jpos.max()) + 0.3, 200) \
        if len(Jpos) else np.logspace(-4, 0, 200)
    gap_labelled = False
    for b in ("frictionless", "frictional", "intermediate"):
        qs = branches.get(b, [])
        if not qs:
            continue
        mk, c = BRANCH_STYLE[b]
        J = np.array([q["J"] for q in qs])
        Je = np.array([q["J_err"] for q in qs])
        lab = {"frictionless": r"frictionless ($\hat P \leq %g$)" % a.frictionless_max,
               "frictional": r"frictional ($\hat P \geq %g$)" % a.frictional_min,
               "intermediate": r"intermediate ($%g < \hat P < %g$)"
               % (a.frictionless_max, a.frictional_min)}[b]
        ax_mu.errorbar(J, [q["mu"] for q in qs], yerr=[q["mu_err"] for q in qs], xerr=Je,
                       fmt=mk, color=c, mfc="none", ms=6, capsize=2, label=lab)
        ax_phi.errorbar(J, [q["phi"] for q in qs], yerr=[q["phi_err"] for q in qs], xerr=Je,
                        fmt=mk, color=c, mfc="none", ms=6, capsize=2, label=lab)
        gap = [(q["J"], q["phi_gap"]) for q in qs
               if q["phi_kind"] == "phi_bulk" and q["geometry"] == "walls"]
        if gap:
            ax_phi.plot(*zip(*gap), mk, color="0.55", ms=3.5, mfc="none", mew=0.8,
                        label=None if gap_labelled else r"$\phi$ over the gap (not fitted)")
            gap_labelled = True
        ax_f.errorbar([q["P_hat"] for q in qs], [q["frictional_fraction"] for q in qs],
                      yerr=[q["ff_err"] for q in qs], fmt=mk, color=c, mfc="none", ms=6,
                      capsize=2, label=b)
        for key, ax, sign, fits in (("phi", ax_phi, +1, fits_phi), ("mu", ax_mu, -1, fits_mu)):
            if b not in fits:
                continue
            fp = fits[b]
            law = (fp["y_J"], fp["k"], fp["beta"])
            form = r"$%.3f %s %.2f J^{%.2f}$" % (law[0], "-" if sign > 0 else "+", law[1], law[2])
            if b == "frictional" and key in mixed:
                # the runs' state: the mixture at their f; the branch's own law (f = 1) dotted
                bf = fits["frictionless"]
                fb = float(np.mean(mixed[key]))
                ax.plot(Jl, law_mixed(Jl, fb, (bf["y_J"], bf["k"], bf["beta"]), law, sign), "-",
                        color=c, lw=1.4, label="fit at the runs' f = %.2f" % fb)
                ax.plot(Jl, law[0] - sign * law[1] * Jl ** law[2], ":", color=c, lw=1.2,
                        label="its f = 1 law: " + form)
            else:
                ax.plot(Jl, law[0] - sign * law[1] * Jl ** law[2], "-", color=c, lw=1.4,
                        label="fit: " + form)
        if not a.no_paper and b in PAPER_FITS:
            kp = PAPER_FITS[b]
            ax_phi.plot(Jl, S.WC_PAPER[kp[0]] - S.WC_PAPER[kp[1]] * Jl ** S.WC_PAPER[kp[2]],
                        "--", color=c, lw=0.8, alpha=0.7,
                        label=r"paper (SM2): $%.3f - %.2f J^{%.2f}$"
                        % tuple(S.WC_PAPER[k] for k in kp))
    for ax in (ax_mu, ax_phi):
        ax.set_xscale("log")
        ax.set_xlabel(r"viscous number $J = \eta_0\dot\gamma a / P$")
        ax.grid(alpha=0.25)
        ax.legend(fontsize=7, loc="best")
    ax_mu.set_ylabel(r"suspension friction coefficient $\mu = \tau / P_p$")
    ax_mu.set_title("a) steady $\\mu(J)$", loc="left", fontsize=10)
    kinds = set(q["phi_kind"] for q in points)
    ax_phi.set_ylabel(r"steady area fraction $\phi_{bulk}$" if kinds == {"phi_bulk"} else
                      r"steady area fraction $\phi$ (gap)" if kinds == {"phi"} else
                      r"steady $\phi_{bulk}$ ($\phi$ over the gap where not written)")
    ax_phi.set_title("b) steady $\\phi(J)$", loc="left", fontsize=10)
    Ph = np.array([q["P_hat"] for q in points])
    Ph = Ph[np.isfinite(Ph) & (Ph > 0)]
    if len(Ph):
        Pl = np.logspace(math.log10(Ph.min()) - 0.5, math.log10(Ph.max()) + 0.5, 200)
        if A_ff is not None:
            ax_f.plot(Pl, np.exp(-A_ff / Pl), "-", color="k", lw=1.2,
                      label=r"fit $e^{-A/\hat P}$, $A$ = %.2f" % A_ff)
        if A_phi_fit:
            ax_f.plot(Pl, np.exp(-A_phi_fit["A"] / Pl), "-.", color="k", lw=1.2,
                      label=r"$A$ = %.2f adjusted to $\phi_{bulk}$ (J $\leq$ %g)%s"
                      % (A_phi_fit["A"], a.A_fit_J_max, ": the model's" if A_model ==
                         A_phi_fit["A"] else ""))
        if not a.no_paper:
            ax_f.plot(Pl, np.exp(-S.WC_PAPER["A"] / Pl), "--", color="k", lw=0.8, alpha=0.6,
                      label=r"paper $A$ = %.1f" % S.WC_PAPER["A"])
        ax_f.set_xscale("log")
    ax_f.set_ylim(-0.03, 1.03)
    ax_f.set_xlabel(r"$\hat P = P / P_{rep}$")
    ax_f.set_ylabel("fraction of frictional contacts $f$")
    ax_f.set_title("c) order parameter $f(\\hat P)$", loc="left", fontsize=10)
    ax_f.grid(alpha=0.25)
    ax_f.legend(fontsize=7, loc="best")
    fig.suptitle("steady-state rheology from %d run(s) (averages over the last strains; "
                 "error bars: block standard errors)" % len(points), fontsize=10)
    fig.tight_layout()
    fig.savefig(prefix + ".png", dpi=120)
    plt.close(fig)

    # ---- text --------------------------------------------------------------------------------
    lines = ["# shearjam steady flow rules (tools/plot_steady.py)",
             "# J = eta0 gdot a / P (walls: imposed; Lees-Edwards: rate / (6 pi <P_mean>)),",
             "# P_hat = P / P_rep; averages over strain >= strain_from; errors: 5-block SEM",
             "# phi: the area fraction fitted (phi_kind: phi_bulk, or phi over the gap for files "
             "without phi_bulk); phi_gap: phi over the gap",
             "# file geometry branch P_hat J J_err phi phi_err mu mu_err frictional_fraction "
             "ff_err n_avg strain_from phi_kind phi_gap phi_gap_err"]
    for q in sorted(points, key=lambda q: (q["branch"], q["J"])):
        lines.append("%s %s %s %.6g %.6g %.3g %.6f %.2g %.6f %.2g %.6f %.2g %d %.4g %s %.6f %.2g"
                     % (q["file"], q["geometry"], q["branch"], q["P_hat"], q["J"], q["J_err"],
                        q["phi"], q["phi_err"], q["mu"], q["mu_err"], q["frictional_fraction"],
                        q["ff_err"], q["n_avg"], q["strain_from"], q["phi_kind"], q["phi_gap"],
                        q["phi_gap_err"]))
    lines.append("# fits: phi = phi_J - k J^beta (phi: phi_bulk where written) ; "
                 "mu = mu_J + k_mu J^beta_mu (branches with >= 3 runs)")
    for b in ("frictionless", "frictional", "intermediate"):
        n = len(branches.get(b, []))
        lines.append("%s.n_runs = %d   # fitted: %d (J <= %g)" % (b, n, len(fit_sets.get(b, [])),
                                                                jmax.get(b, math.inf)))
        if b == "frictional" and mixed:
            lines.append("frictional.fit = mixture at f = exp(-A/P_hat) = %.4f-%.4f of the runs "
                         "(frictionless law held; --pure-branches: f = 1)" % mixed.get(
                             "phi", mixed.get("mu")))
        if b in fits_phi:
            fp = fits_phi[b]
            lines += ["%s.phi_J = %.5f" % (b, fp["y_J"]), "%s.k = %.4f" % (b, fp["k"]),
                      "%s.beta = %.4f" % (b, fp["beta"]), "%s.phi_rms = %.3g" % (b, fp["rms"]),
                      "%s.phi_fit_bootstrap_sd = %s" % (b, "%.2g %.2g %.2g" % errs[(b, "phi")]
                                                         if errs.get((b, "phi")) else "nan"),
                      "%s.J_range = %.3g %.3g" % (b, fp["J_min"], fp["J_max"])]
        if b in fits_mu:
            fm = fits_mu[b]
            lines += ["%s.mu_J = %.5f" % (b, fm["y_J"]), "%s.k_mu = %.4f" % (b, fm["k"]),
                      "%s.beta_mu = %.4f" % (b, fm["beta"]), "%s.mu_rms = %.3g" % (b, fm["rms"]),
                      "%s.mu_fit_bootstrap_sd = %s" % (b, "%.2g %.2g %.2g" % errs[(b, "mu")]
                                                        if errs.get((b, "mu")) else "nan")]
        if b in PAPER_FITS:
            kp = PAPER_FITS[b]
            lines.append("%s.paper = phi_J %.3f k %.2f beta %.2f" % ((b,) + tuple(
                S.WC_PAPER[k] for k in kp)))
    lines.append("A_from_frictional_fraction = %s   # runs used: %d"
                 % ("%.4f" % A_ff if A_ff is not None else "nan", nA))
    for fname, fv, Av in A_phi:
        lines.append("A_from_phi[%s] = %.4f   # f = %.4f" % (fname, Av, fv))
    if A_phi_fit:
        lines.append("A_fit_phi = %.4f   # adjusted to phi_bulk of %d run(s) across the transition"
                     " with J <= %g, rms %.3g%s" % (A_phi_fit["A"], A_phi_fit["n"],
                                                     a.A_fit_J_max, A_phi_fit["rms"],
                                                     ", bootstrap sd %.2g" % A_phi_err
                                                     if np.isfinite(A_phi_err) else ""))
    for J, fit in A_phi_J.items():
        lines.append("A_fit_phi_J[%g] = %s" % (J, "%.4f   # %d run(s), rms %.3g"
                                               % (fit["A"], fit["n"], fit["rms"]) if fit else "nan"))
    lines.append("A_model = %s   # the A of the mixture above and of --write-ini (--A-from %s)"
                 % ("%.4f" % A_model if A_model is not None else "nan", a.A_from))
    lines.append("A_paper = %.1f" % S.WC_PAPER["A"])
    for q in points:
        if "note" in q:
            lines.append("# note %s: %s" % (q["file"], q["note"]))
    with open(prefix + "_fit.txt", "w") as fh:
        fh.write("\n".join(lines) + "\n")
    print(prefix + ".png")
    print(prefix + "_fit.txt")
    if samples:
        write_bootstrap(prefix + "_bootstrap.txt", samples)
        print(prefix + "_bootstrap.txt")
    if a.write_ini:
        write_ini(a.write_ini, fits_phi, fits_mu, (A_model, A_phi_err, A_desc), errs, files, argv,
                  "the frictional law is fitted through the model's mixture at the runs' f = "
                  "%.3f-%.3f (f = exp(-A/P_hat))" % mixed.get("phi", mixed.get("mu"))
                  if mixed else "")
        print(a.write_ini)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
