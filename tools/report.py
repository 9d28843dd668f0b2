#!/usr/bin/python3
"""The figures' report: out/figures/report.md from the runs `make figures` made (docs/physics.md §10).

usage: report.py DIR [--flowrules FILE] [--bin build/shearjam] [--model-config FILE]
                 [--fig3-config FILE] [--fig3c-config FILE] [--dem-window W] [--out FILE]
                 [--band N]

Reads only what is in DIR (a missing part is reported as not run) and writes DIR/report.md:
  - a summary under the header: one line per result the sections below compute, against the
    targets of docs/physics.md §10 (the flow-rule fit and gamma0 beside the paper's, Fig 3a's
    model-DEM differences at H >= 50, those of its mu_p = 0 points, its slope at the largest H,
    the gamma0 the Fig 3a peaks ask for, Fig 3c's points within 20 %, the transients' dilation
    at gamma = 0.1 and 1, the run time and the job lines still to run);
  - the flow-rule fit (DIR/flowrules_fit.ini when the paper tier made it, else --flowrules, default
    configs/flowrules_fit.ini) beside the paper's SM2 values, with the fit's uncertainties, and
    (for the paper tier's own fit) the fitted laws against the runs' means per branch and J
    (DIR/sm1_steady_fit.txt, tools/plot_steady.py), so a misfit of the law's form shows;
  - gamma0: the calibration table DIR/cal/gamma0.txt (tools/calibrate_gamma0.py) when present, and
    the value the model sweeps ran with;
  - Fig 3a: DEM P_b(0+)/P_rep per H (mean, standard deviation and number of seeds; mu_p > 0 and
    mu_p = 0 apart) with the state of the runs' preparations (fill, how many ended steady, the
    last window's phi_bulk and P_b/P_ext), beside the model's frictional and frictionless
    branches (DIR/model_fig3.h5, which start at the flow rule's phi at J_i) and the model started
    at the DEM's prepared phi_bulk (the same model, phi_init = the seeds' mean; run here with
    --bin), the relative differences (model - DEM) / DEM, the slope d ln P_b / d ln H between the
    two largest DEM H, the targets (|difference| <= 20 % at H >= 50, slope >= 1.8), and the
    sweep's starting phi beside the SM1 runs' phi_bulk at J_i and the preparations' (H >= 50);
    with the paper tier's own fit, both model columns get a band: the 16th-84th percentiles of
    the model re-run on --band N bootstrap resamples of the fit (DIR/sm1_steady_bootstrap.txt,
    tools/plot_steady.py; gamma0 and A held), and the count of H where the DEM's mean +- sd
    meets it; the model's 0+ J at mid-depth against the lowest SM1 frictional J; runs whose
    peak is on their last usable output (h5schema.pb_peak_at_end) are named;
  - the Fig 3a preparations across the layer (H >= 100): phi and P/P_ext of the bulk's lower and
    upper half over each preparation's last window (fig3.layer_halves), and the model from each
    half's phi beside the one from phi_bulk;
  - gamma0 from the Fig 3a peaks: per H, the gamma0 at which the model from the DEM's phi_bulk
    gives the DEM's mean P_b(0+) (bisection, gamma0_for), beside the trajectories' per-run gamma0;
  - gamma0 and the drag inside the DEM layers (DIR/g0local.txt, DIR/g0local_law.ini,
    tools/gamma0_local.py): the Darcy ratio, the bulk gamma0 of the 0+ windows per Fig 3a H, the
    slabs pooled in J, the fitted gamma0(J), and the Fig 3a model from the DEM's phi_bulk on each
    H's own gamma0 and on the law, with the measured drag, at 0+ and at the DEM's peak strain;
  - Fig 3b: DEM and model 0+ profiles P_p/P_rep at y/H = 0.25, 0.5, 0.75 (fig3.dem_profile);
  - Fig 3c: DEM P_b(0+)/P_rep per (H, J_f) beside the model (DIR/model_fig3c.h5), the model
    started at the DEM's phi_bulk at the step (and the same on the gamma0(J) law and drag of
    DIR/g0local_law.ini when present), and the constant-volume value;
  - Fig 3c's constant-volume limit in the DEM (the paper tier's DIR/cv, tools/cv_jobs.sh):
    Lees-Edwards boxes at fixed phi sheared at the Fig 3c steps' rates, flowing or jammed, beside
    the model's constant-volume state at that phi and rate, and J_max(phi) of both;
  - the transition on the steps' fixed springs (DIR/sm1_kn, SPRINGS=step tools/sm1_jobs.sh) by
    disp_max beside SM1's runs, A on them (DIR/flowrules_kn.ini), and the model's J_max, Fig 3c
    and Fig 3a from the DEM's phi_bulk on those rules beside SM1's;
  - Fig 2 / gamma0 transients (DIR/fig2*.h5, DIR/cal/*.h5): top-wall dilation
    (H(gamma) - H(0)) / H(0) at gamma = 0.1 and 1, DEM against a model transient at the same H(0),
    P_hat, J_i, J_f with the sweeps' gamma0 and flow rules;
  - contact stiffness: the ladder of tools/kn_jobs.sh (DIR/kn: P_b(0+), its strain, the overlap
    there and, for the gamma0 runs, gamma0 per rung from DIR/kn/gamma0*.txt), Fig 3a's steps on
    the preparations' springs (DIR/fig3a_prep) beside those on the step springs (DIR/fig3a), and
    gamma0 from DIR/cal_prep/gamma0.txt beside DIR/cal/gamma0.txt;
  - run times: every GNU parallel job log under DIR (tools/jobs.sh), per run and in all.
The DEM P_b(0+) is the estimator of tools/pb_early.py (h5schema.pb_peak). Exits 2 with one line
when DIR does not exist.
"""
import argparse
import datetime
import glob
import itertools
import math
import os
import platform
import subprocess
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402
import fig3 as F3  # noqa: E402
import plot_model as PM  # noqa: E402
import plot_steady as PS  # noqa: E402

PAPER = dict(S.WC_PAPER)
MODEL_RUNS = itertools.count()  # names of the model runs' files in the temporary directory
FLOW_KEYS = (("frictionless", (("phi0", "φ0"), ("k0", "k0"), ("beta0", "β0"))),
             ("frictional", (("phi1", "φ1"), ("k1", "k1"), ("beta1", "β1"))))


def fmt(v, d=3):
    if v is None or not np.isfinite(v):
        return "—"
    return "%.*g" % (d, v)


def fmt_h(h):
    """A layer thickness H/a as a label, every digit of the job lists' values (1600: fmt gives
    1.6e+03)."""
    return "—" if h is None or not np.isfinite(h) else "%g" % h


def rel(model, dem):
    return (model - dem) / dem if np.isfinite(model) and np.isfinite(dem) and dem != 0 else np.nan


def pct(v):
    return "—" if not np.isfinite(v) else "%+.0f %%" % (round(100 * v) + 0.0)  # no "-0 %"


def step_text(sweep):
    """The sweep's step, as the sections name it: "P̂ = …, J_i = … → J_f = …"."""
    a = sweep["attrs"]
    return "P̂ = %s, J_i = %s → J_f = %s" % (fmt(a.get("P_hat")), fmt(a.get("J_i")),
                                           fmt(a.get("J_f")))


def mean_cell(g):
    """One seed group (fig3.group_dems) as a table cell: "mean ± sd (n)"."""
    return "%s ± %s (%d)" % (fmt(g["mean"]), fmt(g["sd"], 2), g["n"])


def table(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out


def flowrule_section(args, d, steady, summary=None):
    """The flow-rule fit beside the paper's; its one line appended to summary (a list) when
    given, as in the other sections that take one."""
    path = os.path.join(d, "flowrules_fit.ini")
    made_here = os.path.isfile(path)
    if not made_here:
        path = args.flowrules
    lines = ["## SM Fig 1: steady flow rules", ""]
    if not os.path.isfile(path):
        return lines + ["No flow-rule fit found (%s)." % path, ""]
    v = S.read_ini(path)
    lines.append("Fit file `%s` (%s), φ = φ_J − k J^β on φ_bulk, ± = bootstrap standard deviations"
                 " over the runs:" % (path, "fitted from this directory's SM1 runs" if made_here else
                                      "committed fit; this directory has no SM1 fit of its own"))
    lines.append("")
    rows = []
    for branch, keys in FLOW_KEYS:
        ours = ", ".join("%s ± %s" % (fmt(v.get(k, (np.nan,))[0]), fmt(v.get(k, (0, np.nan))[1], 2))
                         for k, _ in keys)
        paper = ", ".join(fmt(PAPER[k]) for k, _ in keys)
        rows.append(["%s: %s" % (branch, ", ".join(n for _, n in keys)), ours, paper])
    A, A_sd = v.get("A", (np.nan, np.nan))
    rows.append(["A (f = exp(−A/P̂))", fmt(A) + (" ± %s" % fmt(A_sd, 2) if np.isfinite(A_sd)
                                                  else ""), fmt(PAPER["A"])])
    lines += table(["", "ours", "paper (SM2)"], rows) + [""]
    if summary is not None:
        summary.append("SM Fig 1 (`%s`): %s." % (path, "; ".join(
            "%s %s (paper %s)" % (r[0], r[1], r[2]) for r in rows)))
    lines += A_lines(steady[2]) if made_here else []
    if made_here and os.path.abspath(args.flowrules) != os.path.abspath(path):
        lines += ["The model in this report runs on `%s`, not on this fit (tools/figures.sh uses"
                  " a directory's own fit once its whole SM1 grid is finished and both branches"
                  " are fitted)." % args.flowrules, ""]
    if made_here:
        lines += flowrule_residuals(steady, v) + transition_residuals(steady, v)
    return lines


def A_lines(path):
    """A of f = exp(-A/P_hat) three ways, from plot_steady.py's PREFIX_fit.txt at path: from the
    runs' fractions of frictional contacts, adjusted to their phi_bulk across the transition
    (the whole scan up to the fit's J limit, and per J of it), and which one the fit file's
    model uses."""
    if not os.path.isfile(path):
        return []
    got, per_J = {}, []
    with open(path) as fh:
        for line in fh:
            key, eq, rest = line.partition(" = ")
            if not eq:
                continue
            val, _, note = rest.partition("#")
            if key.startswith("A_fit_phi_J["):
                per_J.append([fmt(float(key[12:-1])), fmt(float(val)), note.strip() or "—"])
            elif key in ("A_from_frictional_fraction", "A_fit_phi", "A_model"):
                got[key] = (val.strip(), note.strip())
    if "A_model" not in got:
        return []
    ff, phi, model = (got.get(k, ("—", ""))[0] for k in (
        "A_from_frictional_fraction", "A_fit_phi", "A_model"))
    # "adjusted to phi_bulk of N run(s) across the transition with J <= X, rms R[, bootstrap sd]"
    how = got.get("A_fit_phi", ("", ""))[1].replace("adjusted to phi_bulk of ", "").replace(
        " across the transition", "")
    which = ("the one adjusted to φ_bulk" if model == phi else
             "the one from the fractions" if model == ff else "neither")
    out = ["A three ways (`%s`): from the runs' fractions of frictional contacts, %s; adjusted to"
           " their φ_bulk across the transition (the paper's \"adjusted to the steady rheology\":"
           " the frictional law refitted through the mixture at each trial A), %s%s. The model"
           " runs on %s, %s." % (path, ff, phi, " (%s)" % how if how else "", model, which), ""]
    if per_J:
        out += ["Adjusted to φ_bulk one J of the scan at a time:", ""]
        out += table(["J", "A", "runs, φ rms"], per_J) + [""]
    return out


def read_steady_table(path):
    """Per-run rows {branch, J, phi, mu} and the fit's J limit per branch of plot_steady.py's
    PREFIX_fit.txt, and the path: (rows, jmax, path); no rows without the file."""
    rows, jmax = [], {}
    if not os.path.isfile(path):
        return rows, jmax, path
    with open(path) as fh:
        head = None
        for line in fh:
            if line.startswith("# file "):
                head = line[2:].split()
            elif ".n_runs" in line and "(J <=" in line:
                jmax[line.split(".", 1)[0]] = float(line.split("(J <=", 1)[1].split(")")[0])
            elif head and line.strip() and not line.startswith("#") and "=" not in line:
                c = dict(zip(head, line.split()))
                rows.append(dict(branch=c["branch"], J=float(c["J"]), phi=float(c["phi"]),
                                 mu=float(c["mu"]), P_hat=float(c["P_hat"]),
                                 ff=float(c.get("frictional_fraction", "nan"))))
    return rows, jmax, path


def flowrule_residuals(steady, v):
    """The fitted laws against the runs' means per (branch, J) of read_steady_table: how well
    the form fits. The law is the model's at the runs' frictional fraction f = exp(−A/P̂)
    (plot_steady.law_mixed: 0.94 at P̂ = 100, the frictionless law at P̂ = 0.2)."""
    runs, jmax, path = steady
    keys = [k for _, kphi, kmu in PS.BRANCH_KEYS for k in kphi + kmu]
    if not all(k in v for k in keys + ["A"]):
        return []
    p0, m0, p1, m1 = (tuple(v[q][0] for q in keys[i:i + 3]) for i in (0, 3, 6, 9))
    out = []
    for branch, _, _ in PS.BRANCH_KEYS:
        for J in sorted({r["J"] for r in runs if r["branch"] == branch}):
            g = [r for r in runs if r["branch"] == branch and r["J"] == J]
            ph, mu = np.array([r["phi"] for r in g]), np.array([r["mu"] for r in g])
            f = float(np.exp(-v["A"][0] / np.mean([r["P_hat"] for r in g])))
            fp = float(PS.law_mixed(J, f, p0, p1, +1))
            fm = float(PS.law_mixed(J, f, m0, m1, -1))
            sd = "%.4f" % ph.std(ddof=1) if len(g) > 1 else "—"
            out.append([branch, fmt(J), "%d" % len(g), "%.4f ± %s" % (ph.mean(), sd),
                        "%.4f" % fp, "%+.4f" % (round(fp - ph.mean(), 4) + 0.0),  # no "-0.0000"
                        fmt(mu.mean()), fmt(fm),
                        pct(rel(fm, mu.mean())),
                        "yes" if J <= jmax.get(branch, np.inf) * (1 + 1e-9) else "no"])
    if not out:
        return []
    return (["The fitted laws against the runs (`%s`): mean φ_bulk (± standard deviation over"
             " the seeds) and μ per J, the model's law there (at the runs' f = exp(−A/P̂)) and"
             " law − runs:" % path, ""]
            + table(["branch", "J", "runs", "φ_bulk runs", "φ law", "law − runs", "μ runs",
                     "μ law", "law − runs", "in the fit"], out) + [""])


def mixture_law(v):
    """The model's steady phi law phi_st(J, P_hat) (Wyart-Cates mixture at f = exp(-A/P_hat),
    PS.law_mixed) of the fitted values v (S.read_ini of a flow-rule file), or None when v lacks a
    branch's phi keys or A."""
    keys = [k for _, kphi, _ in PS.BRANCH_KEYS for k in kphi]
    if not all(k in v for k in keys + ["A"]):
        return None
    p0, p1 = tuple(v[q][0] for q in keys[:3]), tuple(v[q][0] for q in keys[3:6])
    A = v["A"][0]
    return lambda J, P_hat: float(PS.law_mixed(J, float(np.exp(-A / P_hat)), p0, p1, +1))


def transition_residuals(steady, v):
    """The runs between the branches (plot_steady.py's "intermediate": the P_hat scan across the
    frictional transition at fixed J) against the model's Wyart-Cates mixture at f = exp(-A/P_hat),
    per (J, P_hat), with the measured fraction of frictional contacts beside f. Where the law lies
    below the runs' phi, the model's constant-volume limit J_max(phi) of Fig 3c is too low
    (docs/physics.md §9 "Fig 3c below the onset")."""
    runs, _, path = steady
    g = [r for r in runs if r["branch"] == "intermediate"]
    phi_st = mixture_law(v)
    if not g or phi_st is None:
        return []
    out = []
    for J, ph in sorted({(r["J"], r["P_hat"]) for r in g}):
        c = [r for r in g if r["J"] == J and r["P_hat"] == ph]
        phi = np.mean([r["phi"] for r in c])
        f = float(np.exp(-v["A"][0] / ph))
        law = phi_st(J, ph)
        sd = " ± %.4f" % np.std([r["phi"] for r in c], ddof=1) if len(c) > 1 else ""
        out.append([fmt(J), fmt(ph), "%d" % len(c), "%.4f%s" % (phi, sd), "%.4f" % law,
                    "%+.4f" % (round(law - phi, 4) + 0.0),
                    "%.3f" % np.mean([r["ff"] for r in c]), "%.3f" % f])
    return (["Across the frictional transition (`%s`, the runs between the branches): φ_bulk"
             " (± standard deviation over the seeds) against the model's mixture at"
             " f = exp(−A/P̂), and the runs' fraction of frictional contacts beside f. A law below"
             " the runs makes the model's constant-volume limit J_max(φ) (Fig 3c) too low:"
             % path, ""]
            + table(["J", "P̂", "runs", "φ_bulk runs", "φ law", "law − runs",
                     "frictional fraction runs", "f"], out) + [""])


def gamma0_section(d, sweep, summary=None):
    lines = ["## γ0 (Reynolds dilatancy strain scale)", ""]

    def quoted(head, path):
        """head, then the file's lines as a code block"""
        return [head, ""] + ["    " + ln.rstrip() for ln in open(path)] + [""]

    txt = os.path.join(d, "cal", "gamma0.txt")
    if os.path.isfile(txt):
        lines += quoted("From `%s` (tools/calibrate_gamma0.py, shape fit of the top-wall "
                        "trajectory):" % txt, txt)
    else:
        lines += ["No calibration in this directory (%s)." % txt, ""]
    jf = os.path.join(d, "cal_jf", "gamma0.txt")
    if os.path.isfile(jf):
        lines += quoted("Against the pressure at one H (`%s`: the H/a = 60 run stepped to other J_f,"
                        " whose P_b differs several-fold; docs/physics.md §9):" % jf, jf)
    if summary is not None and os.path.isfile(txt):
        import calibrate_gamma0 as C
        tr, joint = C.read_table(txt)
        per = [r[0] for r in tr.values() if np.isfinite(r[0])]  # (gamma0, lo, hi, rms, H0)
        summary.append("γ0 = %s jointly from %d top-wall transient(s) (per run %s)%s." % (
            fmt(joint), len(tr), "%.3f–%.3f" % (min(per), max(per)) if per else "—",
            "; the model runs on γ0 = %s" % fmt(float(sweep["attrs"].get("gamma0", np.nan)))
            if sweep is not None else ""))
    if sweep is not None:
        fl = S.as_str(sweep["params"].get("flowrules", ""))
        lines += ["The model curves below ran with γ0 = %s and %s."
                  % (fmt(float(sweep["attrs"].get("gamma0", np.nan))),
                     ("the flow rules of `%s`" % fl) if fl else "the paper's flow rules"), ""]
    return lines


def model_at(sweep, branch, h, j=0):
    """The model's P_b(0+)/P_rep of branch at H = h (log-log interpolation over the sweep's H)."""
    if sweep is None or branch not in sweep:
        return np.nan
    H = sweep["H"]
    y = sweep[branch]["Pb"][:, j] / sweep["P_rep"]
    if h < H.min() * (1 - 1e-9) or h > H.max() * (1 + 1e-9):
        return np.nan
    return float(np.exp(np.interp(np.log(h), np.log(H), np.log(y))))


def kn_cell(runs):
    """The normal spring stiffness (or stiffnesses) a group of DEM runs ran on."""
    ks = sorted({float(r["params"].get("kn", np.nan)) for r in runs})
    return ", ".join("%.6g" % k for k in ks) + (" (mixed!)" if len(ks) > 1 else "")


def prep_cell(runs):
    """One table cell for the preparations of a group of runs, their mean phi_bulk, and whether
    every run has a preparation that ended steady."""
    ps = [r["prep"] for r in runs if r.get("prep") is not None]
    if not ps:
        return "—", np.nan, False
    fills = sorted({round(q["fill"], 4) for q in ps})
    n_st = sum(1 for q in ps if q["steady"])
    known = sum(1 for q in ps if q["steady"] is not None)
    phi = float(np.mean([q["phi"] for q in ps]))
    pbs = [q["pb"] for q in ps]
    cell = "fill %s%s; %s; φ_bulk %.4f; P_b/P_ext %.2f–%.2f" % (
        ", ".join("%g" % x for x in fills), " (mixed!)" if len(fills) > 1 else "",
        "steady %d/%d" % (n_st, len(ps)) if known == len(ps) else
        "steady %d/%d, %d not recorded" % (n_st, known, len(ps) - known), phi, min(pbs), max(pbs))
    return cell, phi, n_st == len(runs)


def run_model(args, config, sets, tmp, read):
    """`shearjam model CONFIG` (args.bin) with the --set pairs sets into a file in tmp: read(path)
    of it, the file then removed; None (and one line on stderr) if the model fails."""
    try:
        out = S.run_model(args.bin, config, sets, os.path.join(tmp, "model_%d.h5" % next(MODEL_RUNS)))
    except S.ModelFailed as e:
        print("report.py: %s" % e, file=sys.stderr)
        return None
    try:
        return read(out)
    finally:
        os.remove(out)


class ModelAtPhi:
    """The model's P_b(0+)/P_rep started at a given phi (phi_init): the configuration and the
    gamma0 / flow rules of a sweep file, one H (and the sweep's J_f for kind J_f), run with the
    shearjam binary into a temporary directory; results cached by (H, phi)."""

    def __init__(self, args, sweep, config, kind, tmp, extra=()):
        self.ok = sweep is not None and os.path.isfile(config) and os.access(args.bin, os.X_OK)
        self.args, self.sweep, self.config, self.kind, self.tmp = args, sweep, config, kind, tmp
        self.extra = list(extra)  # further --set pairs after the sweep's (e.g. other fit values)
        self.cache = {}

    def sets(self):
        at, fl = self.sweep["attrs"], S.as_str(self.sweep["params"].get("flowrules", ""))
        out = ["--set", "gamma0=%.17g" % float(at.get("gamma0", np.nan))]
        return out + (["--set", "flowrules=" + fl] if fl else []) + self.extra

    def run(self, sweep_args):
        """The model with the sweep's settings and sweep_args: the sweep file's dict, or None."""
        return run_model(self.args, self.config, self.sets() + sweep_args, self.tmp,
                         F3.read_sweep)

    def __call__(self, h, phi, jf=None):
        if not self.ok or not np.isfinite(phi):
            return np.nan
        key = (round(h, 6), round(phi, 5))
        if key not in self.cache:
            sw = (["--sweep", "H", "--set", "sweep_H=%g" % h] if self.kind == "H" else
                  ["--sweep", "Jf", "--set", "sweep_H_J_f=%g" % h])
            self.cache[key] = self.run(sw + ["--set", "phi_init=%.6f" % phi])
        sw = self.cache[key]
        if sw is None:
            return np.nan
        if self.kind == "H":
            return model_at(sw, "frictional", h)
        return float(np.exp(np.interp(np.log(jf), np.log(sw["J_f"]),
                                      np.log(sw["frictional"]["Pb"][0] / sw["P_rep"]))))

    def constant_volume(self, h, phi, jf):
        """The constant-volume P/P_rep at J_f = jf of the flow rules held at phi (kind J_f; inf:
        no flowing state there, const_volume), from the same run as __call__."""
        if self.kind == "H" or not np.isfinite(self(h, phi, jf)):
            return np.nan
        sw = self.cache[(round(h, 6), round(phi, 5))]
        cv = sw["frictional"]["Pcv"]
        return const_volume(sw["J_f"], None if cv is None else cv / sw["P_rep"], jf)


def read_bootstrap(path, n):
    """The first n resamples of plot_steady.py's PREFIX_bootstrap.txt: a list of {key: value}
    (the model's flow-rule keys); [] without the file."""
    if n <= 0 or not os.path.isfile(path):
        return []
    with open(path) as fh:
        rows = [ln.split() for ln in fh if ln.strip() and not ln.startswith("#")]
    if not rows:
        return []
    return [dict(zip(rows[0], map(float, r))) for r in rows[1:n + 1]]


class FitBand:
    """The model's P_b(0+)/P_rep under the flow-rule fit's uncertainty: the model re-run on each
    bootstrap resample of the fits (read_bootstrap), γ0 and A held at the sweep's; the 16th and
    84th percentiles over the resamples."""

    def __init__(self, at_phi, rows):
        self.models = [ModelAtPhi(at_phi.args, at_phi.sweep, at_phi.config, at_phi.kind,
                                  at_phi.tmp, [x for k, v in r.items()
                                               for x in ("--set", "%s=%.9g" % (k, v))])
                       for r in rows] if at_phi is not None and at_phi.ok else []
        self.sweeps = None

    def __len__(self):
        return len(self.models)

    @staticmethod
    def percentiles(v):
        v = np.asarray([x for x in v if np.isfinite(x)], float)
        return tuple(np.percentile(v, (16, 84))) if len(v) >= 3 else (np.nan, np.nan)

    def from_rule(self, h, branch="frictional"):
        """The band of the sweep's column (the flow rule's φ at J_i), one full sweep a resample."""
        if self.sweeps is None:
            self.sweeps = [m.run(["--sweep", "H"]) for m in self.models]
        return self.percentiles([model_at(sw, branch, h) for sw in self.sweeps])

    def at_phi(self, h, phi):
        return self.percentiles([m(h, phi) for m in self.models])


def band_cell(band):
    return "—" if not np.isfinite(band[0]) else "%s–%s" % (fmt(band[0]), fmt(band[1]))


def overlaps(mean, sd, band):
    """Whether the DEM's mean ± sd (sd = 0 for one seed) meets the model's band."""
    sd = sd if np.isfinite(sd) else 0.0
    return bool(np.isfinite(band[0]) and mean + sd >= band[0] and mean - sd <= band[1])


def start_phi(sweep, branch="frictional"):
    """The model sweep's starting φ: the 0⁺ profile's mean (φ has not moved at 0⁺)."""
    cases = (sweep or {}).get(branch, {}).get("cases", {})
    phis = [np.mean(c["phi"]) for c in cases.values() if c.get("phi") is not None]
    return float(np.median(phis)) if phis else np.nan


def fig3a_section(dems, sweep, at_phi=None, sm1_runs=(), band=None, summary=None):
    lines = ["## Fig 3a: P_b(0⁺)/P_rep versus H/a", ""]
    if sweep is None:
        return lines + ["No model sweep (model_fig3.h5).", ""]
    a = sweep["attrs"]
    lines.append("%s. DEM: mean ± standard deviation over seeds (n);"
                 " difference = (model − DEM)/DEM. Model (flow rule): the sweep, which starts at"
                 " the fitted flow rule's φ at J_i; model (DEM φ): the same model started at the"
                 " seeds' mean prepared φ_bulk (key phi_init). k_n: the springs of the step"
                 " (section \"Contact stiffness\"). Preparation: the fill, how many"
                 " runs ended it steady (docs/physics.md §8), over its last window the mean"
                 " φ_bulk and the range of P_b/P_ext over the seeds, and the range of P_b/P_ext"
                 " where the steps start (at the step). A seed whose preparation"
                 " stopped unsteady at its cap is left out where another seed of its H ended"
                 " steady (named in the cell); where the fill decides (below) one whose"
                 " P_b/P_ext over its last strain is within %g of 1 counts as steady (named"
                 " too). Band: the 16th–84th percentiles of the model"
                 " re-run on %s bootstrap resamples of the flow-rule fit (γ0 and A held)."
                 " DEM μ_p = 0 above H/a = %g: the step of the preparation run, on its springs"
                 " (docs/physics.md §8)."
                 % (step_text(sweep), F3.PB1_KEEP, len(band) if band else "no",
                    S.MU0_STEP_HMAX))
    lines.append("")
    branch = F3.sweep_branch(sweep)
    kept, left = F3.split_unsteady(F3._matching(dems, sweep, ("P_hat", "J_i", "J_f")),
                                   branch=branch)
    groups = F3.group_dems(kept)
    Hs = sorted({k[0] for k in groups})
    rows, fr_pts, unsteady, filled = [], [], [], []
    inb, inbp = [], []
    diffs = []  # (H, seeds, DEM mean, model (flow rule) - DEM, model (DEM phi) - DEM) at H >= 50
    diffs0 = []  # (H, frictionless model - DEM mu_p = 0)
    for h in Hs:
        fr = [g for k, g in groups.items() if k[0] == h and k[1] > 0]
        fl = [g for k, g in groups.items() if k[0] == h and k[1] == 0]
        mf, ml = model_at(sweep, "frictional", h), model_at(sweep, "frictionless", h)
        row = [fmt_h(h)]
        if fr:
            g = fr[0]
            cell, phi, steady = prep_cell(g["runs"])
            lo = [r for r in left if F3._close(float(r["params"]["H"]), h, 1e-6)
                  and float(r["params"].get("mu_p", 0)) > 0]
            if lo:
                q = [r["prep"] for r in lo]
                cell += "; left out, unsteady: %s" % ", ".join(
                    "P_b(0⁺) %s (φ_bulk %.4f, P_b/P_ext %.2f)" % (fmt(r["pb0"] / r["P_rep"]),
                                                                  x["phi"], x["pb"])
                    for r, x in zip(lo, q))
            sp = [r["start_pb"] for r in g["runs"] if np.isfinite(r.get("start_pb", np.nan))]
            if sp:
                rp = sorted({r["reprep"] for r in g["runs"] if np.isfinite(r.get("reprep", np.nan))})
                cell += "; at the step%s P_b/P_ext %.2f–%.2f" % (
                    " (after %s strain of re-preparation)" % "/".join("%g" % x for x in rp)
                    if rp else "", min(sp), max(sp))
            kl = [r["prep"]["pb1"] for r in g["runs"] if F3.kept_by_last_strain(r, branch)]
            if kl:
                cell += "; kept, unsteady at its cap: P_b/P_ext over its last strain %s" \
                    % ", ".join("%.2f" % x for x in kl)
            mp = at_phi(h, phi) if at_phi is not None else np.nan
            bf = band.from_rule(h) if band else (np.nan, np.nan)
            bp = band.at_phi(h, phi) if band else (np.nan, np.nan)
            row += [mean_cell(g), kn_cell(g["runs"]),
                    cell, fmt(mf), band_cell(bf),
                    pct(rel(mf, g["mean"])), fmt(mp), band_cell(bp), pct(rel(mp, g["mean"]))]
            fr_pts.append((h, g["mean"], mf, mp, phi))
            fd = [r for r in g["runs"] + lo if F3.fill_decided(r, branch)]
            if fd:  # the seeds left out (lo) ran to their cap too
                filled.append((h, F3.relax_strain(fd[0]["prep"], branch), fd[0]["prep"]["cap"],
                               [r["prep"]["pb1"] for r in fd if r["prep_steady"] is False]))
            if not steady and any(not (r.get("prep") and r["prep"]["steady"])
                                  and not F3.kept_by_last_strain(r, branch) for r in g["runs"]):
                unsteady.append(fmt_h(h))
            if h >= 50:
                diffs.append((h, g["n"], g["mean"], rel(mf, g["mean"]), rel(mp, g["mean"])))
                if band:
                    inb.append(overlaps(g["mean"], g["sd"], bf))
                    inbp.append(overlaps(g["mean"], g["sd"], bp))
        else:
            row += ["—", "—", "—", fmt(mf), "—", "—", "—", "—", "—"]
        g = fl[0] if fl else None
        if g is None:
            row += ["—", fmt(ml), "—"]
        else:
            cell = mean_cell(g)
            # above H/a = 800 the point is the preparation run's step (h5schema.fig3a_dem_paths)
            soft = [r for r in g["runs"]
                    if os.path.basename(os.path.dirname(r["path"])) == "fig3a_prep"]
            if soft:
                cell += "; the preparation's step, k_n %s" % kn_cell(soft)
            row += [cell, fmt(ml), pct(rel(ml, g["mean"]))]
            diffs0.append((h, rel(ml, g["mean"])))
        rows.append(row)
    if not rows:
        return lines + ["No DEM runs matching the sweep.", ""]
    lines += table(["H/a", "DEM μ_p > 0", "k_n", "preparation", "model (flow rule)", "band",
                    "difference", "model (DEM φ)", "band", "difference", "DEM μ_p = 0",
                    "model frictionless", "difference"], rows)
    lines.append("")
    ok20, ok20p = ([abs(x[i]) <= 0.2 for x in diffs] for i in (3, 4))  # flow rule, DEM phi
    if summary is not None and diffs:
        def within(ok):
            return "%d of %d" % (sum(ok), len(ok))
        per = "; ".join("H/a %s %s / %s (DEM %s, %d seed%s)"
                        % (fmt_h(h), pct(dp), pct(dm), fmt(m), n, "" if n == 1 else "s")
                        for h, n, m, dm, dp in diffs)
        summary.append("Fig 3a (%s): the model within 20 %% of the DEM at H/a ≥ 50 from the DEM's"
                       " φ_bulk at %s H, from the flow rule's φ at %s (target: all); model − DEM,"
                       " DEM φ / flow rule: %s." % (step_text(sweep), within(ok20p), within(ok20),
                                                    per))
    if summary is not None and diffs0:
        fin = [v for _, v in diffs0 if np.isfinite(v)]
        summary.append("Fig 3a without friction (μ_p = 0): the frictionless model within 20 %% of the"
                       " DEM at %d of %d H beside the sweep (model − DEM: %s; —: no such H in the"
                       " sweep)." % (sum(abs(v) <= 0.2 for v in fin), len(fin), ", ".join(
                           "H/a %s %s" % (fmt_h(h), pct(v)) for h, v in diffs0)))
    if len(fr_pts) >= 2:
        (h1, d1, m1, p1, _), (h2, d2, m2, p2, phi2) = fr_pts[-2], fr_pts[-1]
        sd, sp = log_slope(d1, d2, h1, h2), log_slope(p1, p2, h1, h2)
        met = "met" if sd >= 1.8 else "missed"
        if summary is not None:
            summary.append("Fig 3a slope d ln P_b / d ln H between the two largest H, %s and %s:"
                           " DEM %.2f, model (DEM φ) %.2f (target ≥ 1.8 at the largest H: %s)."
                           % (fmt_h(h1), fmt_h(h2), sd, sp, met))
        lines.append("Slope d ln P_b / d ln H between H/a = %s and %s: DEM %.2f, model (flow rule)"
                     " %.2f, model (DEM φ) %.2f (target ≥ 1.8 at the largest H: %s)."
                     % (fmt_h(h1), fmt_h(h2), sd, log_slope(m1, m2, h1, h2), sp, met))
        lines += slope_gap_lines(sweep, h2, phi2)
    # thin layers (H/a <= 25) have a noisy plateau for a peak (docs/physics.md §8): from 50 a
    b, r2, nr, ng = F3.start_slope({k: g for k, g in groups.items() if k[1] > 0 and k[0] >= 50})
    if np.isfinite(b):
        lines.append("The state each step starts from (\"at the step\": P_b/P_ext at the last"
                     " output of its re-preparation on the step springs): within an H ≥ 50 the"
                     " seeds' ln P_b(0⁺) follows its ln with slope %.2f (R² %.2f; %d seeds of %d"
                     " H, each centred on its H's mean; 0: the start does not matter;"
                     " docs/physics.md §8 \"The re-preparation's end\")."
                     % (b, r2, nr, ng))
    if ok20:
        lines.append("Model within 20 %% of the DEM at %d of %d H ≥ 50 from the flow rule's φ, at"
                     " %d of %d from the DEM's φ_bulk (target: all)."
                     % (sum(ok20), len(ok20), sum(ok20p), len(ok20p)))
    if inb:
        lines.append("The DEM's mean ± sd meets the model's band at %d of %d H ≥ 50 from the flow"
                     " rule's φ, at %d of %d from the DEM's φ_bulk."
                     % (sum(inb), len(inb), sum(inbp), len(inbp)))
    lines += at_end_lines([r for g in groups.values() for r in g["runs"]])[:1]
    if unsteady:
        lines.append("Not every preparation ended steady at H/a = %s: those points are of layers"
                     " still compacting or dilating." % ", ".join(unsteady))
    if filled:
        lines.append("At H/a = %s the preparation cannot relax its fill within its cap: its"
                     " relaxation strain γ_D on the sweep's frictionless branch (docs/physics.md"
                     " §8 \"How long a thick layer takes to relax\") exceeds the cap, so φ_bulk"
                     " there is the fill's, relaxed in part, and a seed that meets the steady"
                     " test may meet it on the scatter of one window; for a seed that ran to"
                     " its cap P_b/P_ext over the last strain of preparation tells the layer's"
                     " state better than one window."
                     % "; ".join("%s (γ_D %.2g against a cap of %g; %s)"
                                 % (fmt_h(h), gd, cap, "P_b/P_ext over the last strain of the"
                                    " unsteady seeds %s" % ", ".join(
                                        "%.2f" % x if np.isfinite(x) else "—" for x in pbs)
                                    if pbs else "every seed met the test")
                                 for h, gd, cap, pbs in filled))
    # where the two model columns part: the starting φ of the sweep against the measured ones
    phis = [x["phi"] for k, g in groups.items() if k[0] >= 50 for r in g["runs"]
            for x in [r.get("prep")] if x and np.isfinite(x.get("phi", np.nan))]
    sm1 = [r["phi"] for r in sm1_runs
           if r["branch"] == "frictionless" and F3._close(r["J"], float(a.get("J_i")), 1e-6)]
    if np.isfinite(start_phi(sweep)):
        lines.append("Starting φ: the sweep (flow rule at J_i) %.4f; the SM1 runs at J_i%s; the"
                     " preparations' φ_bulk at H/a ≥ 50 %s."
                     % (start_phi(sweep),
                        (" (frictionless, %d) %.4f" % (len(sm1), np.mean(sm1))) if sm1
                        else ": none",
                        ("%.4f–%.4f (%d runs)" % (min(phis), max(phis), len(phis))) if phis
                        else "—"))
    # where the 0+ state sits on the frictional law: the local J at mid-depth against the J the
    # law was fitted on (deep layers reach below it)
    mid = []
    for c in sorted(sweep.get("frictional", {}).get("cases", {}).values(), key=lambda c: c["H"]):
        if c["H"] >= 50 and c.get("P") is not None and len(c["P"]):
            p = c["P"][len(c["P"]) // 2] / sweep["P_rep"]
            mid.append("%s at H/a = %s" % (fmt(float(a.get("J_f")) * float(a.get("P_hat")) / p),
                                          fmt_h(c["H"])))
    fr = sorted(r["J"] for r in sm1_runs if r["branch"] == "frictional")
    if mid:
        lines.append("The model's 0⁺ state at mid-depth, J = J_f P̂ P_rep/P_p: %s; the lowest"
                     " J of the SM1 frictional runs is %s (below it the frictional law is"
                     " extrapolated)." % (", ".join(mid), fmt(fr[0]) if fr else "— (none)"))
    lines.append("")
    return lines


def prep_halves_section(dems, sweep, at_phi=None, hmin=100.0):
    """The Fig 3a preparations across the layer (fig3.layer_halves): per H/a >= hmin of the
    frictional set (fig3a_frictional_groups), the mean over the seeds of phi and P/P_ext in the
    lower and upper half of the bulk over the preparation's last window, the seeds' range of
    phi_up - phi_lo, and the model's P_b(0+) started from each half's phi beside the one from
    the mean phi_bulk (at_phi): what a uniform start misses of a layer still relaxing."""
    lines = ["## The preparations across the layer", ""]
    if sweep is None:
        return lines + ["No model sweep (model_fig3.h5).", ""]
    groups = fig3a_frictional_groups(dems, sweep)
    rows = []
    for k in sorted(groups):
        h = k[0]
        if h < hmin:
            continue
        ps = [r["prep"] for r in groups[k]["runs"] if r.get("prep") is not None]
        ps = [q for q in ps if np.isfinite(q.get("phi_lo", np.nan))
              and np.isfinite(q.get("phi_up", np.nan))]
        if not ps:
            continue
        mean = {x: float(np.mean([q[x] for q in ps])) for x in
                ("phi", "phi_lo", "phi_up", "p_lo", "p_up")}
        dphi = [q["phi_up"] - q["phi_lo"] for q in ps]
        m = [at_phi(h, mean[x]) if at_phi is not None else np.nan
             for x in ("phi_lo", "phi", "phi_up")]
        rows.append([fmt_h(h), "%d" % len(ps), "%.4f" % mean["phi_lo"], "%.4f" % mean["phi_up"],
                     "%+.4f" % min(dphi) + ("" if len(dphi) == 1 else " … %+.4f" % max(dphi)),
                     "%.2f" % mean["p_lo"], "%.2f" % mean["p_up"], fmt(m[0]), fmt(m[1]),
                     fmt(m[2]), pct(rel(m[0], m[1])) + " / " + pct(rel(m[2], m[1]))])
    lines.append("The preparations the Fig 3a steps started from (%s; the seeds of the Fig 3a"
                 " table), over the last window of each preparation, at H/a ≥ %s: the layer's"
                 " bulk (the profiles' slabs wholly more than bulk_margin from each wall line, as"
                 " φ_bulk) split at mid-gap, φ and P_p/P_ext of each half (mean over the seeds),"
                 " and the seeds' range of φ_up − φ_lo. A layer that still compacts or dilates"
                 " by Darcy flow through the top wall lags in its lower half, and the slowest such"
                 " relaxation takes a strain ∝ (H/a)² (docs/physics.md §8). Model: P_b(0⁺)/P_rep"
                 " of the sweep's model started uniform at each half's φ and at the seeds' mean"
                 " φ_bulk; the last column is each half's difference from the φ_bulk start,"
                 " a bound on what the uniform start misses of the gradient."
                 % (step_text(sweep), fmt_h(hmin)))
    lines.append("")
    if not rows:
        return lines + ["No finished Fig 3a step at H/a ≥ %s with the preparation's profiles."
                        % fmt_h(hmin), ""]
    lines += table(["H/a", "seeds", "φ lower half", "φ upper half", "φ_up − φ_lo",
                    "P_p/P_ext lower", "P_p/P_ext upper", "model (lower φ)", "model (φ_bulk)",
                    "model (upper φ)", "against φ_bulk (lower / upper)"], rows) + [""]
    return lines


def log_slope(y1, y2, h1, h2):
    """d ln y / d ln H between (h1, y1) and (h2, y2); nan where a y is not finite."""
    return math.log(y2 / y1) / math.log(h2 / h1) if np.isfinite(y1) and np.isfinite(y2) \
        else np.nan


def slope_gap_lines(sweep, h, phi_i):
    """Why the slope at the largest H is below 2 (docs/physics.md §9, "How fast the slope reaches
    2"): in a thick layer the driving φ_i − φ_st(J) = (φ_i − φ1) + k1 J^β1 falls as P grows, so
    the local slope is about 2 / (1 + β1 x), x = k1 J^β1 / (φ_i − φ_st). One line: the DEM
    preparation's gap φ_i − φ1 at H beside the paper's model's, and that estimate at the model's
    mid-depth J at H; nothing without the fit's frictional law, φ_i or the model case at H."""
    p = sweep.get("params", {})
    try:
        phi1, k1, b1 = (float(p[k]) for k in ("phi1", "k1", "beta1"))
        J_i, J_f, P_hat = (float(sweep["attrs"][k]) for k in ("J_i", "J_f", "P_hat"))
    except (KeyError, TypeError, ValueError):
        return []
    case = [c for c in sweep.get("frictional", {}).get("cases", {}).values()
            if F3._close(c["H"], h, 1e-6) and c.get("P") is not None and len(c["P"])]
    if not case or not np.isfinite(phi_i):
        return []
    p_mid = case[0]["P"][len(case[0]["P"]) // 2] / sweep["P_rep"]
    J = J_f * P_hat / p_mid
    f = math.exp(-float(p.get("A", PAPER["A"])) / p_mid)
    kj = k1 * J ** b1
    x = kj / (phi_i - phi1 + kj)
    paper_gap = PAPER["phi0"] - PAPER["k0"] * J_i ** PAPER["beta0"] - PAPER["phi1"]
    line = ("Gap to frictional jamming at H/a = %s: the preparations' φ_bulk %.4f − φ1 %.4f = %.4f"
            " (the paper's model: φ0 − k0 J_i^β0 − φ1 = %.4f). " % (fmt_h(h), phi_i, phi1,
                                                                 phi_i - phi1, paper_gap))
    if f < 0.9:
        # the estimate needs a frictional bulk: at smaller P the mixture's f(P) moves φ_st too
        return [line + "The model's mid-depth state is not yet frictional there (f = %.2f at"
                       " P/P_rep = %s), so the thick-layer estimate of the slope does not apply"
                       " (docs/physics.md §9)." % (f, fmt(p_mid))]
    return [line + "At the model's mid-depth J = %s, k1 J^β1 = %.4f and the local slope"
                   " 2/(1 + β1 x), x = k1 J^β1/(φ_i − φ_st), is about %.2f: it nears 2 only once"
                   " k1 J^β1 ≪ φ_i − φ1 (docs/physics.md §9)." % (fmt(J), kj, 2 / (1 + b1 * x))]


def at_end_lines(runs):
    """A line naming the runs whose P_b(0+) peak is on their last usable output (fig3.py
    at_end: the run ended inside the estimator's window while P_b may still have been rising),
    or nothing."""
    late = [r for r in runs if r.get("at_end")]
    if not late:
        return []
    g = [float(r["series"]["strain"][-1]) for r in late]
    return ["Peak on the last usable output of its run, so a lower bound (the run ended at the"
            " strain given): %s." % ", ".join("%s (%.3g)" % (os.path.basename(r["path"]), x)
                                              for r, x in zip(late, g)), ""]


def gamma0_for(model, h, phi, target, lo=0.01, hi=3.0, iters=22):
    """The γ0 at which model (a ModelAtPhi, with gamma0 appended to its extra --set pairs, so it
    overrides the sweep's) started at phi gives P_b(0+)/P_rep = target at H = h: bisection in
    log γ0, the model's P_b(0+) falling as γ0 grows. nan where target lies outside the model's
    values at lo and hi, or without a model."""
    if model is None or not model.ok or not (np.isfinite(phi) and np.isfinite(target)):
        return np.nan

    def f(g):
        m = ModelAtPhi(model.args, model.sweep, model.config, model.kind, model.tmp,
                       model.extra + ["--set", "gamma0=%.9g" % g])
        return m(h, phi)

    fa, fb = f(lo), f(hi)
    if not (np.isfinite(fa) and np.isfinite(fb)) or not fb <= target <= fa:
        return np.nan
    return S.bisect_log(lambda g: f(g) > target, lo, hi, iters)


def fig3a_frictional_groups(dems, sweep):
    """The Fig 3a runs of the sweep's set-up with mu_p > 0, unsteady seeds left out where a
    steady one exists (fig3.split_unsteady), grouped by H (fig3.group_dems)."""
    kept, _ = F3.split_unsteady(F3._matching(dems, sweep, ("P_hat", "J_i", "J_f")),
                                branch=F3.sweep_branch(sweep))
    return F3.group_dems([r for r in kept if float(r["params"].get("mu_p", 0)) > 0])


def denser_prep_section(dems_ji, dems, sweep, at_phi, at_law):
    """Fig 3a from a denser preparation, beyond the paper (DIR/fig3a_ji: tools/fig3a_jobs.sh
    JI=1e-4): the same step from layers prepared at a lower J_i, hence a larger φ_i − φ1
    (docs/physics.md §9, "How fast the slope reaches 2"). Per H the DEM mean at that J_i beside
    the sweep's J_i (the Fig 3a runs), each with its preparations' φ_bulk and the model started
    there (at_phi; at_law: on the γ0(J) law and drag, when measured), the ratio of the two J_i,
    and the slope between the two largest H of the denser set."""
    lines = ["## A denser preparation: Fig 3a from a lower J_i (beyond the paper)", ""]
    if sweep is None:
        return lines + ["No model sweep (model_fig3.h5).", ""]
    ji = [r for r in F3._matching(dems_ji, sweep, ("P_hat", "J_f"))
          if float(r["params"].get("mu_p", 0)) > 0]
    if not ji:
        return lines + ["No finished run in fig3a_ji (tools/fig3a_jobs.sh JI=…).", ""]
    kept, _ = F3.split_unsteady(ji, ("H", "mu_p", "J_i"), F3.sweep_branch(sweep))
    g_ji = F3.group_dems(kept, ("H", "mu_p", "J_i"))
    g_ref = fig3a_frictional_groups(dems, sweep)
    lines.append("The Fig 3a step (P̂ = %s, J_f = %s) from layers prepared at a lower J_i: a denser"
                 " φ_i, further above φ1. DEM: mean ± sd over seeds (n), with the preparations'"
                 " mean φ_bulk; model: started at that φ_bulk (γ0 %s of the sweep%s)."
                 % (fmt(sweep["attrs"].get("P_hat")), fmt(sweep["attrs"].get("J_f")),
                    fmt(sweep["attrs"].get("gamma0")),
                    "; on the law: the γ0(J) law and drag measured in the layers" if at_law else
                    ""))
    lines.append("")
    law = at_law is not None and at_law.ok
    head = ["H/a", "J_i", "DEM", "φ_bulk", "model", "difference"] + \
        (["model on the law", "difference"] if law else [])
    rows, pts = [], []
    for k in sorted(g_ji):
        h, _, j = k
        ref = [g for kk, g in g_ref.items() if F3._close(kk[0], h, 1e-6)]
        sets = [(fmt(sweep["attrs"].get("J_i")), ref[0])] if ref else []
        sets.append((fmt(j), g_ji[k]))
        vals = []
        for jlab, g in sets:
            _, phi, _ = prep_cell(g["runs"])
            m = at_phi(h, phi) if at_phi is not None else np.nan
            ml = at_law(h, phi) if law else np.nan
            vals.append((g["mean"], m, ml))
            rows.append([fmt_h(h), jlab, mean_cell(g),
                         "%.4f" % phi if np.isfinite(phi) else "—", fmt(m), pct(rel(m, g["mean"]))]
                        + ([fmt(ml), pct(rel(ml, g["mean"]))] if law else []))
        if len(vals) == 2:
            (d0, m0, l0), (d1, m1, l1) = vals
            rows.append([fmt_h(h), "ratio", "%.2f" % (d1 / d0), "", "%.2f" % (m1 / m0), ""]
                        + (["%.2f" % (l1 / l0), ""] if law else []))
        pts.append((h, vals[-1]))
    lines += table(head, rows) + [""]
    if len(pts) >= 2:
        (h1, (d1, m1, l1)), (h2, (d2, m2, l2)) = pts[-2], pts[-1]
        lines.append("Slope d ln P_b / d ln H of the denser preparations between H/a = %s and %s:"
                     " DEM %.2f, model %.2f%s."
                     % (fmt_h(h1), fmt_h(h2), log_slope(d1, d2, h1, h2), log_slope(m1, m2, h1, h2),
                        ", model on the law %.2f" % log_slope(l1, l2, h1, h2) if law else ""))
        lines.append("")
    return lines


def starts_section(dems_sta, dems, sweep, at_phi=None):
    """The seeds' spread (DIR/fig3a_starts: tools/fig3a_jobs.sh STARTS): each packing of the Fig
    3a table at an H stepped from several instants of its re-preparation (its Fig 3a line, after
    layer_reprep, is one of them). Per packing its steps' P_b(0+) mean ± sd and range, and the
    starts; per H the steps together (fig3.packing_spread: the variance within a packing and what
    the packings add, the standard error of the mean of all steps) beside the Fig 3a point of
    the same H (one step per packing) and the model from the packings' mean φ_bulk (at_phi)."""
    lines = ["## The seeds' spread: one packing stepped from several instants", ""]
    if sweep is None:
        return lines + ["No model sweep (model_fig3.h5).", ""]
    sta = [r for r in F3._matching(dems_sta, sweep, ("P_hat", "J_i", "J_f"))
           if float(r["params"].get("mu_p", 0)) > 0 and r.get("prep_from")]
    if not sta:
        return lines + ["No finished run in fig3a_starts (tools/fig3a_jobs.sh STARTS=…).", ""]
    g_ref = fig3a_frictional_groups(dems, sweep)
    lines.append("The Fig 3a step (%s) of one prepared packing started from several instants of"
                 " its re-preparation at J_i on the step's springs (the strains listed; the Fig 3a"
                 " table's step of that packing is one of them): the packing, its φ_bulk and its"
                 " springs are the same, only the state the step starts from differs (P_b/P_ext at"
                 " the step). Within a packing: s_w, the pooled sd of its steps; between"
                 " packings: s_p, what the packings add to it (one-way random effects), their"
                 " share of the variance and F = MS_between / s_w² with its degrees of freedom;"
                 " standard error of the mean of all steps √(s_p²/k + s_w²/N) (docs/physics.md"
                 " §8 \"Where the seeds' spread comes from\")." % step_text(sweep))
    lines.append("")
    head = ["H/a", "packing", "re-preparation strains", "P_b(0⁺)/P_rep", "range",
            "at the step P_b/P_ext", "φ_bulk"]
    rows, summ = [], []
    for h in sorted({float(r["params"]["H"]) for r in sta}):
        here = [r for r in sta if F3._close(float(r["params"]["H"]), h, 1e-6)]
        keys = {r["prep_from"] for r in here}
        ref = [g for kk, g in g_ref.items() if F3._close(kk[0], h, 1e-6)]
        line3a = [r for r in ref[0]["runs"] if r.get("prep_from") in keys] if ref else []
        sp = F3.packing_spread(here + line3a)
        for pk in sp["packings"]:
            rs = sorted(pk["runs"], key=lambda r: r.get("reprep", np.nan))
            v = [r["pb0"] / r["P_rep"] for r in rs]
            st = [r["start_pb"] for r in rs if np.isfinite(r.get("start_pb", np.nan))]
            q = rs[0].get("prep")
            rows.append([fmt_h(h), os.path.basename(pk["key"]),
                         ", ".join("%g" % r.get("reprep", np.nan) for r in rs),
                         "%s ± %s (%d)" % (fmt(pk["mean"]), fmt(pk["sd"], 2), pk["n"]),
                         "%s–%s" % (fmt(min(v)), fmt(max(v))),
                         "%.2f–%.2f" % (min(st), max(st)) if st else "—",
                         "%.4f" % q["phi"] if q is not None else "—"])
        _, phi, _ = prep_cell([pk["runs"][0] for pk in sp["packings"]])
        m = at_phi(h, phi) if at_phi is not None and np.isfinite(phi) else np.nan
        summ.append((h, sp, ref[0] if ref else None, phi, m))
    lines += table(head, rows) + [""]
    head = ["H/a", "steps (packings)", "mean ± sd", "standard error", "s_w", "s_p",
            "packings' share", "F (df)", "Fig 3a point", "model (DEM φ)", "difference"]
    rows = []
    for h, sp, g, phi, m in summ:
        rel_w = sp["s_w"] / sp["mean"] if sp["mean"] else np.nan
        pt = "%s; standard error %s" % (mean_cell(g), fmt(g["sd"] / math.sqrt(g["n"]))) \
            if g is not None and g["n"] > 1 else (mean_cell(g) if g is not None else "—")
        rows.append([fmt_h(h), "%d (%d)" % (sp["N"], sp["k"]),
                     "%s ± %s" % (fmt(sp["mean"]), fmt(sp["sd"], 2)), fmt(sp["se"]),
                     "%s (%s of the mean)" % (fmt(sp["s_w"], 2), pct(rel_w).lstrip("+")),
                     fmt(sp["s_p"], 2),
                     "%.0f %%" % (100 * sp["share"]) if np.isfinite(sp["share"]) else "—",
                     "%.2f (%d, %d)" % ((sp["F"],) + sp["df"]) if np.isfinite(sp["F"]) else "—",
                     pt, "%s (φ_bulk %.4f)" % (fmt(m), phi) if np.isfinite(phi) else "—",
                     pct(rel(m, sp["mean"]))])
    lines += table(head, rows) + [""]
    return lines


def _prep_init(run):
    """The file a run's preparation started from (its system.init), '' for a random fill."""
    path = run.get("prep_from")
    if not path:
        return ""
    try:
        with h5py.File(path, "r") as f:
            return S.as_str(f["parameters"].attrs.get("init", ""))
    except (OSError, KeyError):
        return ""


def restacked_section(dems_st, dems, sweep, at_phi=None):
    """Fig 3a steps from restacked preparations (DIR/fig3a_stack: tools/fig3a_jobs.sh STACK, a
    steady thinner layer stacked to the wall gap H, docs/physics.md §8) beside the steps from
    fresh preparations (random fill) at the same H: the DEM mean ± sd and the seeds, the
    preparations' φ_bulk, P_b/P_ext and the strain their criterion took, the model started at
    that φ_bulk (at_phi) and the difference in units of its standard error."""
    lines = ["## Restacked preparations against fresh ones", ""]
    if sweep is None:
        return lines + ["No model sweep (model_fig3.h5).", ""]
    g_st = fig3a_frictional_groups(dems_st, sweep)
    if not g_st:
        return lines + ["No finished run in fig3a_stack (tools/fig3a_jobs.sh STACK=…).", ""]
    g_ref = fig3a_frictional_groups(dems, sweep)
    lines.append("The Fig 3a step (%s) from two kinds of preparation of the"
                 " same thickness: a random fill sheared at J_i until steady, and a steady thinner"
                 " layer restacked to that thickness (system.init_height) and sheared at J_i until"
                 " steady by the same criterion. The two also differ in φ_bulk: each nears the"
                 " steady φ_bulk only as fast as fluid crosses the layer, the fresh fill from"
                 " above, the restacked layer from below (docs/physics.md §8). The model column,"
                 " started at each set's own φ_bulk, separates what φ_bulk explains from the"
                 " rest." % step_text(sweep))
    lines.append("")
    head = ["H/a", "preparation", "DEM P_b(0⁺)/P_rep", "seeds", "φ_bulk", "P_b/P_ext",
            "steady", "strain to steady", "model (DEM φ)", "difference"]
    rows = []
    for k in sorted(g_st):
        h = k[0]
        ref = [g for kk, g in g_ref.items() if F3._close(kk[0], h, 1e-6)]
        srcs = sorted({os.path.basename(_prep_init(r)) for r in g_st[k]["runs"]} - {""})
        sets = ([("fresh", ref[0])] if ref else []) + \
            [("restacked from %s" % ", ".join(srcs) if srcs else "restacked", g_st[k])]
        for lab, g in sets:
            runs = sorted(g["runs"], key=lambda r: int(r["params"].get("seed", 0)))
            ps = [r["prep"] for r in runs if r.get("prep") is not None]
            phi = "%.4f" % np.mean([q["phi"] for q in ps]) if ps else "—"
            pb = "%.2f–%.2f" % (min(q["pb"] for q in ps), max(q["pb"] for q in ps)) if ps else "—"
            n_st = sum(1 for q in ps if q["steady"])
            gam = ", ".join("%.2f" % q["strain"] for q in ps) if ps else "—"
            m = at_phi(h, float(phi)) if at_phi is not None and ps else np.nan
            rows.append([fmt_h(h), lab, mean_cell(g),
                         ", ".join(fmt(r["pb0"] / r["P_rep"]) for r in runs), phi, pb,
                         "%d/%d" % (n_st, len(ps)), gam, fmt(m), pct(rel(m, g["mean"]))])
        if ref and ref[0]["n"] >= 2 and g_st[k]["n"] >= 2:
            a, b = ref[0], g_st[k]
            se = math.sqrt(a["sd"] ** 2 / a["n"] + b["sd"] ** 2 / b["n"])
            rows.append([fmt_h(h), "restacked / fresh", "%.3f" % (b["mean"] / a["mean"]),
                         "difference %s standard errors" % ("%.1f" % ((b["mean"] - a["mean"]) / se)
                                                            if se > 0 else "—"),
                         "", "", "", "", "", ""])
    lines += table(head, rows) + [""]
    return lines


def gamma0_peak_section(dems, sweep, at_phi, d, summary=None):
    """γ0 read off the P_b(0+) peaks (the model from each H's DEM φ_bulk brought on to the DEM's
    mean, and on to mean ∓ sd for the range) beside the per-run γ0 of the top-wall trajectories
    (DIR/cal/gamma0.txt)."""
    lines = ["## γ0 from the P_b(0⁺) peaks against γ0 from the trajectories", ""]
    if sweep is None or at_phi is None or not at_phi.ok:
        return lines + ["No model sweep or shearjam binary.", ""]
    groups = fig3a_frictional_groups(dems, sweep)
    rows = []
    for k, g in sorted(groups.items()):
        h = k[0]
        _, phi, _ = prep_cell(g["runs"])
        sd = g["sd"] if np.isfinite(g["sd"]) else 0.0
        g0 = gamma0_for(at_phi, h, phi, g["mean"])
        rng = [gamma0_for(at_phi, h, phi, g["mean"] + x) for x in (sd, -sd)] if sd > 0 \
            else [np.nan, np.nan]
        rows.append([fmt_h(h), mean_cell(g),
                     "%.4f" % phi if np.isfinite(phi) else "—",
                     "%.3f" % g0 if np.isfinite(g0) else "—",
                     ("%.3f–%.3f" % tuple(rng)) if all(np.isfinite(rng)) else "—"])
    lines.append("Fig 3a (%s): the γ0 at which the model, started at the"
                 " seeds' mean φ_bulk with the sweep's flow rules, gives the DEM's mean P_b(0⁺)"
                 " (range: the DEM's mean + sd and − sd; bisection on `shearjam model --sweep H"
                 " --set phi_init=… --set gamma0=…`):" % step_text(sweep))
    lines.append("")
    lines += table(["H/a", "DEM P_b(0⁺)/P_rep", "DEM φ_bulk", "γ0 (peak)", "range"], rows) + [""]
    got = [(r[0], r[3]) for r in rows if r[3] != "—"]
    if summary is not None and got:
        summary.append("The γ0 at which the model from the DEM's φ_bulk meets the DEM's Fig 3a"
                       " P_b(0⁺): %s (the model runs on %s)." % (", ".join(
                           "%s at H/a = %s" % (g, h) for h, g in got),
                           fmt(float(sweep["attrs"].get("gamma0", np.nan)))))
    cal = os.path.join(d, "cal", "gamma0.txt")
    if os.path.isfile(cal):
        import calibrate_gamma0 as C
        tr, joint = C.read_table(cal)
        pts = sorted((r[4], r[0], r[1], r[2]) for r in tr.values())
        lines.append("The top-wall trajectories (`%s`, P̂ = 0.75 → J_f = 0.1, shape fit), per run:"
                     " %s; jointly %s." % (cal, "; ".join("H(0)/a %.0f: %.3f (%.3f–%.3f)" % p
                                                            for p in pts), fmt(joint)))
        lines.append("")
    return lines


def _g0_cell(vals):
    v = [x for x in vals if np.isfinite(x)]
    if not v:
        return "—"
    return "%.3f ± %s (%d)" % (np.mean(v), fmt(np.std(v), 2) if len(v) > 1 else "—", len(v))


def local_gamma0_section(d, dems, sweep, at_phi, args, tmp):
    """γ0 and the drag measured inside the DEM layers (DIR/g0local.txt and DIR/g0local_law.ini,
    tools/gamma0_local.py): the Darcy ratio, γ0 of the 0+ windows per Fig 3a H, the slabs
    pooled in J, the fitted γ0(J), and the Fig 3a model from the DEM's φ_bulk on each H's own γ0
    and on the law, with the measured drag, at 0+ and at the DEM's peak strain, beside the model
    on the calibrated γ0 (at_phi: the Fig 3a ModelAtPhi; args: report.py's options)."""
    import gamma0_local as GL
    lines = ["## γ0 and the drag inside the DEM layers", ""]
    path = os.path.join(d, "g0local.txt")
    if not os.path.isfile(path):
        return lines + ["No %s (tools/gamma0_local.py; figures.sh writes it)." % path, ""]
    rows, darcy, law, bins, depth = GL.read_table(path)

    def window_is(r, k):
        """Whether a table row (g_a, g_b, ...) is window k of GL.WINDOWS: its ends are the
        outputs nearest the window's, within GL.WINDOW_SLACK of its width."""
        ga, gb = GL.WINDOWS[k], GL.WINDOWS[k + 1]
        return max(abs(r[0] - ga), abs(r[1] - gb)) <= GL.WINDOW_SLACK * (gb - ga)
    lines.append("`tools/gamma0_local.py` (docs/physics.md §9) cuts each run's φ(y) profile into"
                 " Lagrangian slabs of fixed particle content, at least %g a clear of both walls"
                 " (rounded up to whole profile bins, whose wall bins hold the layered wall"
                 " zone), and"
                 " reads γ0 off the dilation law slab by slab: γ0 = ∫⟨(φ − φ_st)/φ⟩ dγ /"
                 " ⟨ln ℓ(γ_b)/ℓ(γ_a)⟩ over a strain window, φ_st the flow rules at the slab's"
                 " own J and P̂. On the model's own transients it returns the model's γ0 to"
                 " 0.3 %% (`--selftest`). The 0⁺ windows are γ ≈ 0.0056–0.032 (where the DEM's"
                 " P_b peaks) and 0.032–0.1." % 6.0)
    lines.append("")
    fr = {f: r for f, r in darcy.items() if "_mu0" not in f and np.isfinite(r)}
    thick = [r for f, r in fr.items() if S.file_H(f) >= 50]
    R = 6 * np.median(list(fr.values())) if fr else np.nan
    if fr:
        lines.append("**Drag.** The DEM layers obey Darcy's law with R = %.3f a: the median over"
                     " %d frictional runs of the pressure drop across the bulk over"
                     " 6η0/a ∫φ v dy is %.4f (%.3f–%.3f over the %d runs with H/a ≥ 50). The"
                     " bidisperse mixture's mean Stokes drag per particle area gives"
                     " 6a (1 + 1.4/1.4²)/2 = 5.143 a (0.857 of 6a); the paper's model, and ours"
                     " by default, use R = 6a (key drag_R). Only κ/γ0 enters the 0⁺ problem, so"
                     " a γ0 calibrated on the model with R = 6a stands for γ0 × 6a/R of the DEM."
                     % (R, len(fr), np.median(list(fr.values())),
                        min(thick) if thick else np.nan, max(thick) if thick else np.nan,
                        len(thick)))
        lines.append("")
    # Fig 3a: per H, the seeds' 0+ window estimates
    keep = {os.path.basename(r["path"]) for r in dems}
    per_h = {}
    for f, rs in rows.items():
        b = os.path.basename(f)
        if os.path.basename(os.path.dirname(f)) != "fig3a" or b not in keep or "_mu0" in b:
            continue
        per_h.setdefault(S.file_H(f), []).append(rs)
    lp = os.path.join(d, "g0local_law.ini")
    lsets = law_sets(d) if law else []
    at_law = ModelAtPhi(args, sweep, args.fig3_config, "H", tmp, lsets) \
        if lsets and sweep is not None else None
    groups = fig3a_frictional_groups(dems, sweep) if sweep is not None else {}
    trows, ok, okp, oko = [], [], [], []
    for h in sorted(per_h):
        w1 = [r[2] for rs in per_h[h] for r in rs if window_is(r, 0)]
        w2 = [r[2] for rs in per_h[h] for r in rs if window_is(r, 1)]
        J = [r[5] for rs in per_h[h] for r in rs if window_is(r, 0)]
        g = next((g for k, g in groups.items() if abs(k[0] - h) < 1e-6), None)
        dem = g["mean"] if g else np.nan
        _, phi, _ = prep_cell(g["runs"]) if g else ("", np.nan, False)
        m0 = at_phi(h, phi) if at_phi is not None else np.nan
        m1 = at_law(h, phi) if at_law is not None else np.nan
        # the model on this H's own gamma0 (first window, seeds' mean) and the measured drag
        own = [x for x in w1 if np.isfinite(x)]
        m2 = ModelAtPhi(args, sweep, args.fig3_config, "H", tmp,
                        ["--set", "gamma0=%.6g" % np.mean(own), "--set", "drag_R=%.6g" % R])(
                            h, phi) if own and np.isfinite(R) and sweep is not None else np.nan
        # and the same model's transient at the seeds' mean strain of the DEM's peak
        gpk = [r["series"]["strain"][r["i_peak"]] for r in (g["runs"] if g else [])
               if r.get("i_peak") is not None]
        m3 = model_pb_at_strain(args, args.fig3_config, at_phi.sets() + [
            "--set", "gamma0=%.6g" % np.mean(own), "--set", "drag_R=%.6g" % R], h, phi,
            float(np.mean(gpk)), tmp) if own and gpk and np.isfinite(R) and at_phi is not None \
            else np.nan
        m4 = model_pb_at_strain(args, args.fig3_config, at_phi.sets() + lsets, h, phi,
                                float(np.mean(gpk)), tmp) \
            if lsets and gpk and at_phi is not None else np.nan
        if h >= 50 and np.isfinite(dem):
            ok.append(abs(m1 / dem - 1) <= 0.2 if np.isfinite(m1) else False)
            okp.append(abs(m4 / dem - 1) <= 0.2 if np.isfinite(m4) else False)
            oko.append(abs(m3 / dem - 1) <= 0.2 if np.isfinite(m3) else False)
        trows.append([fmt_h(h), _g0_cell(w1), _g0_cell(w2), "%.2g" % np.median(J) if J else "—",
                      fmt(dem), "%s (%s)" % (fmt(m0), pct(rel(m0, dem))),
                      "%s (%s)" % (fmt(m2), pct(rel(m2, dem))),
                      "%s (%s) at γ %.3f" % (fmt(m3), pct(rel(m3, dem)), np.mean(gpk))
                      if gpk else "—",
                      "%s (%s)" % (fmt(m1), pct(rel(m1, dem))),
                      "%s (%s)" % (fmt(m4), pct(rel(m4, dem)))])
    if trows:
        lines.append("**Fig 3a (P̂ = 0.2), per H.** γ0 inside the layer over the two 0⁺ windows"
                     " (mean ± sd over seeds), the slabs' median J over the first; the DEM's mean"
                     " P_b(0⁺)/P_rep; the model from the seeds' φ_bulk (0⁺, with the difference"
                     " to the DEM) on the calibrated γ0 and R = 6a (as in Fig 3a), on this H's"
                     " own γ0 (first window) and the measured R, the same model's transient at"
                     " the seeds' mean strain of the DEM's peak, and on the measured γ0(J) below"
                     " and R, at 0⁺ and at the DEM's peak:")
        lines.append("")
        lines += table(["H/a", "γ0, γ 0.0056–0.032", "γ0, γ 0.032–0.1", "J", "DEM P_b(0⁺)",
                        "model, γ0 calibrated, R = 6a", "model, own γ0 and R",
                        "the same at the DEM's peak", "model, γ0(J) and R",
                        "the same at the DEM's peak"], trows)
        lines.append("")
        lines.append("On each H's own γ0 and the measured drag, the model at the DEM's peak strain"
                     " is within 20 %% of the DEM at %d of %d H ≥ 50." % (sum(oko), len(oko)))
        lines.append("")
    drows = []
    for h in sorted(per_h):
        parts = {}
        for f, rs in depth.items():
            b = os.path.basename(f)
            if os.path.basename(os.path.dirname(f)) == "fig3a" and b in keep and \
                    "_mu0" not in b and abs(S.file_H(f) - h) < 1e-6:
                for q, D, E, Jm, dm in rs:
                    parts.setdefault(q, []).append((D, E, Jm, dm))
        if parts:
            drows.append([fmt_h(h)] + ["%.3f (J %.1e, %.4f)" % (
                sum(x[0] for x in parts[q]) / sum(x[1] for x in parts[q]),
                np.median([x[2] for x in parts[q]]), np.mean([x[3] for x in parts[q]]))
                if q in parts and sum(x[1] for x in parts[q]) > 0 else "—" for q in range(4)])
    if drows:
        lines.append("**By depth.** The first 0⁺ window of the Fig 3a seeds pooled by quarter of"
                     " the layer (bottom first): γ0 = ΣD/ΣE of the quarter's slabs, with their"
                     " median J and mean (φ − φ_st)/φ. A γ0 that is one function of J would rise"
                     " from the bottom (the lowest J) to the top:")
        lines.append("")
        lines += table(["H/a", "bottom quarter", "second", "third", "top quarter"], drows)
        lines.append("")
    if bins:
        lines.append("**Slab by slab.** The 0⁺ windows of every frictional run (Fig 3a, 3c, the"
                     " γ0 transients), each slab with its own median J (P̂ ≥ %g), pooled in J:"
                     " a local law gives one γ0 per J bin whichever H and depth the slabs come"
                     " from." % GL.LAW_PHAT_MIN)
        lines.append("")
        lines += table(["J", "slabs", "runs", "γ0"],
                       [["%.0e–%.0e" % (b[0], b[1]), str(b[2]), str(b[3]), "%.3f" % b[4]]
                        for b in bins])
        lines.append("")
    if law:
        lines.append("**γ0(J).** A law with a floor fitted to the slabs above (%d of them, P̂ ≥ %g)"
                     " pooled in %d quarter-decade bins of J %.2g–%.2g: γ0 = %.3f ± %.3f +"
                     " (%.3f ± %.3f − %.3f) × (J/%g)^(%.3f ± %.3f), rms log"
                     " residual %.2f (`%s`). With it and R = %.3f a the model from the DEM's"
                     " φ_bulk lands within 20 %% of the DEM at %d of %d H ≥ 50 at 0⁺, at %d of"
                     " %d at the DEM's peak strain (table above)."
                     % (int(law["n_slabs"]), GL.LAW_PHAT_MIN, int(law["n"]), law["J_lo"],
                        law["J_hi"], law["g_min"], law["g_min_sd"], law["g_ref"],
                        law["g_ref_sd"], law["g_min"], law["J_ref"], law["alpha"],
                        law["alpha_sd"], law["rms"], lp,
                        R, sum(ok), len(ok), sum(okp), len(okp)))
        lines.append("")
    return lines


def model_pb_at_strain(args, config, sets, h, phi, strain, tmp):
    """P_b/P_rep of the model's transient (config, --set pairs sets) at H = h from phi_init = phi
    at the given strain (linear in the outputs, 40 of them up to it); nan if it fails."""
    if not (np.isfinite(phi) and strain > 0):
        return np.nan

    def pb_at(path):
        with S.Run(path) as run:
            g, pb = run.series("strain"), run.series("P_bottom")
            return float(np.interp(strain, g.value, pb.value)) / run.P_rep

    v = run_model(args, config, sets + [
        "--set", "H=%g" % h, "--set", "phi_init=%.6f" % phi, "--set", "strain_end=%.6g" % strain,
        "--set", "out_dgamma=%.6g" % (strain / 40), "--set", "progress=0"], tmp, pb_at)
    return np.nan if v is None else v


def fig3b_section(dems, sweep, fracs=(0.25, 0.5, 0.75)):
    lines = ["## Fig 3b: 0⁺ profiles", ""]
    if sweep is None or "frictional" not in sweep:
        return lines + ["No model sweep.", ""]
    groups = F3.group_dems(F3.split_unsteady(
        [r for r in F3._matching(dems, sweep, ("P_hat", "J_i", "J_f"))
         if float(r["params"].get("mu_p", 0)) > 0], branch=F3.sweep_branch(sweep))[0])
    rows = []
    for k, g in sorted(groups.items()):
        prof = F3.dem_profile(g["runs"])
        case = [c for c in sweep["frictional"]["cases"].values() if F3._close(c["H"], k[0], 1e-6)]
        if prof is None:
            continue
        row = [fmt_h(k[0]), str(g["n"])]
        for x in fracs:
            dv = float(np.interp(x, *prof))
            mv = np.nan
            if case:
                c = case[0]
                mv = float(np.interp(x, c["y"] / c["y"][-1], c["P"] / sweep["P_rep"]))
            row.append("%s / %s" % (fmt(dv), fmt(mv)))
        rows.append(row)
    if not rows:
        return lines + ["No DEM profiles matching the sweep.", ""]
    lines.append("P_p/P_rep, DEM (profile at the estimator's peak output, mean over seeds) / model:")
    lines.append("")
    lines += table(["H/a", "seeds"] + ["y/H = %g" % x for x in fracs], rows) + [""]
    return lines


def const_volume(J, cv, jf):
    """The model's constant-volume P/P_rep at J_f = jf (log-log between the sweep's J_f where it
    has one); inf past the last J_f with one (no flowing state at that volume fraction), nan
    without any."""
    if cv is None:
        return np.nan
    ok = np.isfinite(cv) & (cv > 0)
    if not ok.any():
        return np.nan
    if jf > J[ok].max() * (1 + 1e-9):
        return np.inf
    return float(np.exp(np.interp(np.log(jf), np.log(J[ok]), np.log(cv[ok]))))


def fig3c_groups(dems, sweep):
    """The frictional Fig 3c runs matching the sweep's P_hat and J_i grouped by (H, J_f)
    (fig3.group_dems), and a function of a group: the mean phi_bulk of the preparations its
    runs started from (nan without one)."""
    groups = F3.group_dems([r for r in F3._matching(dems, sweep, ("P_hat", "J_i"))
                            if float(r["params"].get("mu_p", 0)) > 0], keys=("H", "J_f"))

    def prep_phi(g):
        ps = [r["prep"] for r in g["runs"] if r.get("prep") is not None]
        return float(np.mean([q["phi"] for q in ps])) if ps else np.nan
    return groups, prep_phi


def fig3c_section(dems, sweep, at_phi=None, at_law=None, summary=None):
    lines = ["## Fig 3c: P_b(0⁺)/P_rep versus J_f", ""]
    if sweep is None:
        return lines + ["No model sweep (model_fig3c.h5).", ""]
    groups, prep_phi = fig3c_groups(dems, sweep)
    if not groups:
        return lines + ["No DEM runs matching P̂ = %s, J_i = %s."
                        % (fmt(sweep["attrs"].get("P_hat")), fmt(sweep["attrs"].get("J_i"))), ""]
    rows, diffs = [], []  # diffs: (H, J_f, model (DEM phi) - DEM)
    J = sweep["J_f"]
    cv = sweep["frictional"]["Pcv"] / sweep["P_rep"] if sweep["frictional"]["Pcv"] is not None \
        else None
    for (h, jf), g in sorted(groups.items()):
        iH = [i for i, x in enumerate(sweep["H"]) if F3._close(x, h, 1e-6)]
        m = np.nan
        if iH:
            m = float(np.exp(np.interp(np.log(jf), np.log(J),
                                       np.log(sweep["frictional"]["Pb"][iH[0]] / sweep["P_rep"]))))
        c = const_volume(J, cv, jf)
        phi = prep_phi(g)
        mp = at_phi(h, phi, jf) if at_phi is not None and iH else np.nan
        cp = at_phi.constant_volume(h, phi, jf) if at_phi is not None and iH else np.nan
        ml = at_law(h, phi, jf) if at_law is not None and iH else np.nan
        if np.isfinite(rel(mp, g["mean"])):
            diffs.append((h, jf, rel(mp, g["mean"])))
        rows.append([fmt_h(h), fmt(jf), mean_cell(g),
                     kn_cell(g["runs"]),
                     "%.4f" % phi if np.isfinite(phi) else "—", fmt(m), pct(rel(m, g["mean"])),
                     fmt(mp), pct(rel(mp, g["mean"]))] +
                    (["%s (%s)" % (fmt(ml), pct(rel(ml, g["mean"])))] if at_law is not None
                     else []) + ["jammed" if c == np.inf else fmt(c),
                                 "jammed" if cp == np.inf else fmt(cp)])
    lines.append("P̂ = %s, J_i = %s; the model at the DEM's nominal H (— where the sweep has no "
                 "such H): from the flow rule's φ at J_i (the sweep) and from the DEM's φ_bulk at"
                 " the step (the mean over the last window of the preparation the run started"
                 " from); k_n: the springs of the step;"
                 " constant volume: the sweep's flow rules held at their φ at J_i, and at the"
                 " DEM's φ_bulk (jammed: no flowing state there; below J_max(φ), the largest J_f"
                 " with one, a thick layer's P_b(0⁺) tends to it, docs/physics.md §9 \"Which"
                 " solution at 0⁺\").%s"
                 % (fmt(sweep["attrs"].get("P_hat")), fmt(sweep["attrs"].get("J_i")),
                    " Law: the model from the DEM's φ_bulk on the γ0(J) law and drag measured in"
                    " the DEM layers (section \"γ0 and the drag inside the DEM layers\"), at 0⁺."
                    if at_law is not None else ""))
    preps = sorted(glob.glob(os.path.join(os.path.dirname(dems[0]["path"]), "prep_*.h5"))) \
        if dems else []
    pr = []
    for path in preps:
        try:
            run = PM.read_run(path)
            q = F3.prep_state(run)
        except (OSError, KeyError) as e:
            print("report.py: %s: %s" % (path, e), file=sys.stderr)
            continue
        if q is not None:
            pr.append([os.path.basename(path), fmt(float(run["params"].get("H", np.nan))),
                       "%g" % q["fill"], "yes" if q["steady"] else "no", "%.2f" % q["strain"],
                       "%.4f" % q["phi"], "%.2f" % q["pb"]])
    lines.append("")
    lines += table(["H/a", "J_f", "DEM", "k_n", "DEM φ_bulk", "model (flow rule)", "difference",
                    "model (DEM φ)", "difference"] + (["law (DEM φ)"] if at_law is not None
                                                      else []) +
                    ["constant volume (flow rule)", "constant volume (DEM φ)"], rows) + [""]
    lines += at_end_lines([r for g in groups.values() for r in g["runs"]])
    if summary is not None and diffs:
        out = ", ".join("(%s, %s) %s" % (fmt_h(h), fmt(j), pct(v)) for h, j, v in diffs
                        if abs(v) > 0.2)
        summary.append("Fig 3c (P̂ = %s, J_i = %s): the model from the DEM's φ_bulk within 20 %% of"
                       " the DEM at %d of %d (H/a, J_f) points at H/a = %s%s." % (
                           fmt(sweep["attrs"].get("P_hat")), fmt(sweep["attrs"].get("J_i")),
                           sum(abs(v) <= 0.2 for _, _, v in diffs), len(diffs),
                           ", ".join(fmt_h(h) for h in sorted({x[0] for x in diffs})),
                           "; beyond it at " + out if out else ""))
    if pr:
        lines.append("The shared preparations (their last window):")
        lines.append("")
        lines += table(["file", "H/a", "fill", "steady", "strain", "φ_bulk", "P_b/P_ext"], pr)
        lines.append("")
    return lines


def law_sets(d):
    """--set pairs of the gamma0(J) law and drag measured in the DEM layers
    (DIR/g0local_law.ini, tools/gamma0_local.py), [] without the file."""
    lp = os.path.join(d, "g0local_law.ini")
    if not os.path.isfile(lp):
        return []
    vals = S.read_ini(lp)
    return sum((["--set", "%s=%.10g" % (k, vals[k][0])] for k in
                ("gamma0", "gamma0_J_exp", "gamma0_J_ref", "gamma0_min", "drag_R") if k in vals), [])


def transient_section(args, d, sweep, summary=None):
    files = sorted(glob.glob(os.path.join(d, "fig2*.h5"))) + \
        sorted(glob.glob(os.path.join(d, "cal", "*.h5")))
    lines = ["## Fig 2 and the γ0 transients: top-wall dilation", ""]
    if not files:
        return lines + ["No P̂ = 0.75 transients (fig2*.h5, cal/*.h5).", ""]
    import calibrate_gamma0 as C
    g0 = float(sweep["attrs"].get("gamma0", np.nan)) if sweep else np.nan
    fl = S.as_str(sweep["params"].get("flowrules", "")) if sweep else ""
    ns = argparse.Namespace(bin=args.bin, model_config=args.model_config, flowrules=fl or None)
    law = law_sets(d)
    head = ["run", "H(0)/a"]
    for gg in ("0.1", "1"):
        head += ["DEM γ=%s" % gg, "model γ=%s" % gg] + (["law γ=%s" % gg] if law else [])
    head += ["DEM P_b(0⁺)", "model P_b(0⁺)"] + (["law P_b(0⁺)"] if law else [])
    rows, diffs = [], []  # diffs: (file, H(0), [model - DEM of the dilation at 0.1, 1 or NaN])
    with tempfile.TemporaryDirectory() as tmp:
        for f in files:
            try:
                c = C.dem_trajectory(f)
                models = []  # (strains, dilation, P_b(0+)) on gamma0 = g0, then on the law
                for g, extra in ([(g0, [])] if np.isfinite(g0) else []) + \
                        ([(g0, law)] if law and np.isfinite(g0) else []):
                    gm, dm = C.model_trajectory(ns, c, g, tmp, extra=extra)
                    # the same model transient's instantaneous 0+ value (model_trajectory's file)
                    mr = PM.read_run(os.path.join(tmp, "m.h5"))
                    models.append((gm, dm, PM.dem_pb0(mr) / mr["P_rep"]))
                run = PM.read_run(f)
            except (OSError, KeyError, ValueError, RuntimeError) as e:
                rows.append([os.path.basename(f), "unusable: %s" % e] + [""] * (len(head) - 2))
                continue
            row = [os.path.basename(f), fmt(c["H0"], 4)]
            dd = []
            for gg in (0.1, 1.0):
                if c["g"][-1] < gg * (1 - 1e-6):
                    row += ["—"] * (1 + max(1, len(models)))
                    dd.append(np.nan)
                    continue
                dv = float(np.interp(gg, c["g"], c["d"]))
                mv = [float(np.interp(gg, gm, dm)) for gm, dm, _ in models]
                row += ["%.4f" % dv] + (["%.4f" % v for v in mv] or ["—"])
                dd.append(rel(mv[0], dv) if mv else np.nan)  # on gamma0 = g0, models' first
            diffs.append((os.path.basename(f), c["H0"], dd, float(c["g"][-1])))
            pb = PM.dem_pb0(run, args.dem_window) / run["P_rep"]
            row += [fmt(pb)] + ([fmt(mb) for _, _, mb in models] or ["—"])
            rows.append(row)
    lines.append("(H(γ) − H(0))/H(0), DEM / model (a model transient at the DEM's H(0), P̂, J_i, "
                 "J_f, γ0 = %s, flow rules `%s`%s); P_b(0⁺)/P_rep: DEM estimator / the same model "
                 "transient:" % (fmt(g0), fl or "paper",
                                 "; and the same on the γ0(J) law and drag measured in the DEM"
                                 " layers, `%s`" % " ".join(law[1::2]) if law else ""))
    lines.append("")
    lines += table(head, rows) + [""]
    if summary is not None and diffs:
        summary.append("Top-wall dilation (H(γ) − H(0))/H(0) of the P̂ = 0.75 transients, model"
                       " (γ0 = %s) − DEM at γ = 0.1 / 1: %s." % (fmt(g0), "; ".join(
                           "%s (H(0)/a %s, to γ = %s) %s / %s" % (n, fmt(h0, 3), fmt(ge), pct(a),
                                                                 pct(b))
                           for n, h0, (a, b), ge in diffs)))
    return lines


def gamma0_table(path):
    """Per-run gamma0 of a tools/calibrate_gamma0.py table: {file name: gamma0}, and the joint
    value (nan without one); ({}, nan) when the file is missing."""
    if not os.path.isfile(path):
        return {}, np.nan
    import calibrate_gamma0 as C
    rows, joint = C.read_table(path)
    return {f: r[0] for f, r in rows.items()}, joint


def overlap_at_peak(r):
    """The largest contact overlap (in a) of a DEM run at the output where its P_b(0+)
    estimator peaks; nan without the series."""
    i = r.get("i_peak")
    if i is None:
        return np.nan
    try:
        with h5py.File(r["path"], "r") as f:
            v = f.get("observables/max_overlap/value")
            return float(v[i]) if v is not None and i < v.shape[0] else np.nan
    except OSError:
        return np.nan


def stiffness_section(d, window, branch=None):
    """The contact-stiffness check of the transients: the ladder of tools/kn_jobs.sh (DIR/kn),
    and per H the steps on the preparations' own springs (DIR/fig3a_prep, DIR/cal_prep: the
    soft reference) beside the steps on the step springs (DIR/fig3a, DIR/cal); unsteady seeds
    are left out as in Fig 3a (fig3.split_unsteady on the sweep's frictionless branch)."""
    lines = ["## Contact stiffness", ""]
    lad = F3.read_dems(sorted(glob.glob(os.path.join(d, "kn", "*.h5"))), window)
    g0s = {}
    for t in glob.glob(os.path.join(d, "kn", "gamma0*.txt")):
        g0s.update(gamma0_table(t)[0])
    if lad:
        lines.append("The ladder (tools/kn_jobs.sh): one prepared packing per case, stepped on"
                     " springs k_n = K·4^k (k_t = k_n/4). P_b(0⁺)/P_rep is the estimator (its"
                     " strain beside it), the overlap the largest one at that output, in a;"
                     " change: against the rung below; γ0: the shape fit of that run alone"
                     " (tools/calibrate_gamma0.py):")
        lines.append("")
        rows = []
        key = lambda r: (os.path.basename(r["path"]).split("_H")[0], float(r["params"]["H"]))
        groups = {}
        for r in lad:
            groups.setdefault(key(r), []).append(r)
        for (kind, h), rs in sorted(groups.items()):
            prev = np.nan
            for r in sorted(rs, key=lambda x: float(x["params"]["kn"])):
                pb = r["pb0"] / r["P_rep"]
                gi = r["series"]["strain"][r["i_peak"]] if r.get("i_peak") is not None else np.nan
                g0 = g0s.get(os.path.basename(r["path"]), np.nan)
                rows.append([kind, fmt_h(h), "%.4g" % float(r["params"]["kn"]), fmt(pb),
                             "%.3f" % gi, "%.2g" % overlap_at_peak(r), pct(rel(pb, prev)),
                             fmt(g0)])
                prev = pb
        lines += table(["case", "H/a", "k_n", "P_b(0⁺)/P_rep", "at strain", "overlap",
                        "change", "γ0"], rows) + [""]
    else:
        lines += ["No stiffness ladder (kn/*.h5: tools/kn_jobs.sh).", ""]
    # a preparation whose step stops before the window's first tenth (the frictional ones above
    # H/a = 800: tools/layer.sh layer_prep_end) has no soft point
    soft = [r for r in F3.read_dems(sorted(glob.glob(os.path.join(d, "fig3a_prep", "*.h5"))),
                                    window)
            if len(r["series"].get("strain", [])) and r["series"]["strain"][-1] >= 0.1 * window]
    stiff = F3.read_dems(sorted(glob.glob(os.path.join(d, "fig3a", "*.h5"))), window)
    if soft and stiff:
        gs = F3.group_dems(F3.split_unsteady(soft, branch=branch)[0])
        gk = F3.group_dems(F3.split_unsteady(stiff, branch=branch)[0])
        rows = []
        for k in sorted(set(gs) & set(gk)):
            a, b = gs[k], gk[k]
            ov = lambda g: float(np.nanmean([overlap_at_peak(r) for r in g["runs"]]))
            rows.append([fmt_h(k[0]), "%g" % k[1], kn_cell(a["runs"]),
                         "%s ± %s (%d)" % (fmt(a["mean"]), fmt(a["sd"], 2), a["n"]),
                         "%.2g" % ov(a), kn_cell(b["runs"]),
                         "%s ± %s (%d)" % (fmt(b["mean"]), fmt(b["sd"], 2), b["n"]),
                         "%.2g" % ov(b), "%.2f" % (b["mean"] / a["mean"])])
        lines.append("Fig 3a, P_b(0⁺)/P_rep of the same prepared packings stepped on the"
                     " preparation's springs (fig3a_prep) and on the step's (fig3a); overlap:"
                     " the mean over the seeds of the largest overlap at the estimator's peak"
                     " (a preparation whose step ends before γ = %g has none):" % (0.1 * window))
        lines.append("")
        lines += table(["H/a", "μ_p", "k_n prep", "P_b(0⁺) prep", "overlap", "k_n step",
                        "P_b(0⁺) step", "overlap", "step / prep"], rows) + [""]
    cs, cj = gamma0_table(os.path.join(d, "cal_prep", "gamma0.txt"))
    ks, kj = gamma0_table(os.path.join(d, "cal", "gamma0.txt"))
    if cs or ks:
        rows = [[f, fmt(cs.get(f, np.nan)), fmt(ks.get(f, np.nan))]
                for f in sorted(set(cs) | set(ks))]
        rows.append(["joint", fmt(cj), fmt(kj)])
        lines.append("γ0 of the calibration runs on the preparations' springs (cal_prep) and on"
                     " the step's (cal):")
        lines.append("")
        lines += table(["run", "γ0 prep springs", "γ0 step springs"], rows) + [""]
    return lines


def pending_lines(d):
    """[(list file, counts)] of DIR's job lists (jobs_prep.txt, jobs.txt): what
    `tools/jobs.sh status` says a runner would do with each line, {skip, rerun, resume, run,
    running: count}; [] without a list or when the status fails."""
    out = []
    for name in ("jobs_prep.txt", "jobs.txt"):
        lst = os.path.join(d, name)
        if not os.path.isfile(lst):
            continue
        try:
            st = subprocess.run(["sh", os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                                    "jobs.sh"), "status", lst],
                                capture_output=True, text=True, timeout=600)
        except (OSError, subprocess.SubprocessError):
            return []
        if st.returncode != 0:
            return []
        counts = {}
        for ln in st.stdout.splitlines():
            w = ln.split()
            if len(w) == 2 and w[0].isdigit() and w[1] in ("skip", "rerun", "resume", "run",
                                                           "running"):
                counts[w[1]] = int(w[0])
        out.append((name, counts))
    return out


def times_section(d, summary=None):
    """Per-run wall times from the .done markers of tools/run_job.sh (a run skipped on a re-run
    keeps its first time; a run continued from its checkpoint counts its earlier attempts up to
    that checkpoint) and the span of the GNU parallel job logs of tools/jobs.sh; with summary,
    its line: the total and the job lines still to run (pending_lines)."""
    lines = ["## Run times", ""]
    rows, total = [], 0.0
    for mk in sorted(glob.glob(os.path.join(d, "**", "*.done"), recursive=True)):
        try:
            sec = float(open(mk).read().split()[0])
        except (OSError, ValueError, IndexError):
            continue
        rows.append([os.path.relpath(mk[:-5], d), "%.0f" % sec])
        total += sec
    if summary is not None:
        pend = "; ".join("%s %d of %d lines (%d not started, %d from a checkpoint, %d running, %d"
                         " to run again)" % (n, sum(c.values()) - c.get("skip", 0),
                                             sum(c.values()), c.get("run", 0), c.get("resume", 0),
                                             c.get("running", 0), c.get("rerun", 0))
                         for n, c in pending_lines(d))
        summary.append("Run time: %d finished runs, %.0f s (%.1f h) of runs in all%s."
                       % (len(rows), total, total / 3600.0,
                          "; still to run (tools/jobs.sh status): " + pend if pend else ""))
    if not rows:
        return lines + ["No finished runs (tools/run_job.sh writes NAME.done).", ""]
    t0, t1 = math.inf, -math.inf
    logs = sorted(glob.glob(os.path.join(d, "**", "*.joblog"), recursive=True))
    for lg in logs:
        for ln in open(lg):
            p = ln.rstrip("\n").split("\t")
            try:
                start, rt = float(p[2]), float(p[3])
            except (ValueError, IndexError):
                continue
            t0, t1 = min(t0, start), max(t1, start + rt)
    span = ("; the last invocation of the job logs (%s) spans %.0f s from its first start to its "
            "last end" % (", ".join(os.path.relpath(x, d) for x in logs), t1 - t0)) \
        if np.isfinite(t0) else ""
    lines.append("%d runs, %.0f s of runs in all (each run's time from its .done marker, with"
                 " the earlier attempts of a run continued from its checkpoint)%s."
                 % (len(rows), total, span))
    lines.append("")
    lines += table(["run", "seconds"], rows) + [""]
    return lines


def read_cv_runs(d, P_hat, sub="cv"):
    """The finished Lees-Edwards runs of the constant-volume check (DIR/SUB/*.h5, tools/cv_jobs.sh;
    SUB = cv_step: the stiff boxes of STAGE=step): dicts of phi, N, seed, kn, disp_max, J_f (the
    Fig 3c step whose rate the box runs at: rate / (P_hat f_rep)), the steady means P (P/P_rep),
    ff, J (eta0 gdot a / P of the steady P), and jam: the first strain with P/P_rep >
    h5schema.CV_JAM (None: the box flowed to its end strain)."""
    out = []
    for path in sorted(glob.glob(os.path.join(d, sub, "*.h5"))):
        try:
            if S.run_status(path) != "complete":
                continue
            with S.Run(path) as r:
                st = r.f["observables/steady"].attrs
                g, P = r.series("strain"), r.series("P_mean")
                rate = float(r.params["rate"])
                Pr = r.P_rep
                g, P = np.asarray(g.value, float).ravel(), np.asarray(P.value, float).ravel() / Pr
                hit = np.nonzero(P > S.CV_JAM)[0]
                out.append(dict(path=path, phi=float(r.params["phi"]),
                                N=int(r.params["n_particles"]), seed=int(r.params["seed"]),
                                kn=float(r.params["kn"]), strain=float(g[-1]),
                                disp_max=float(r.params.get("disp_max", "nan")),
                                J_f=rate / (P_hat * r.f_rep), P=float(st["P_mean"]) / Pr,
                                ff=float(st["frictional_fraction"]),
                                J=S.J_from_gdot(rate, float(st["P_mean"])),
                                jam=float(g[hit[0]]) if len(hit) else None))
        except (OSError, KeyError, ValueError) as e:
            print("report.py: %s: %s" % (path, e), file=sys.stderr)
    return out


def model_cv(at_phi, phi, jfs):
    """The model's constant-volume P/P_rep at phi for each J_f of jfs (inf: no flowing state;
    at_phi's flow rules, one run of `shearjam model --sweep Jf` at H/a = 25: P_cv does not
    depend on H), or None when the model cannot run."""
    if at_phi is None or not at_phi.ok:
        return None
    sw = at_phi.run(["--sweep", "Jf", "--set", "sweep_H_J_f=25", "--set", "phi_init=%.6f" % phi,
                     "--set", "sweep_J_f=" + ",".join("%.6g" % j for j in jfs)])
    if sw is None or sw["frictional"]["Pcv"] is None:
        return None
    cv = np.asarray(sw["frictional"]["Pcv"], float).ravel() / sw["P_rep"]
    return np.where(np.isfinite(cv) & (cv > 0), cv, np.inf)


def model_jmax(at_phi, phi, lo=1e-4, hi=1.0):
    """The model's J_max(phi), the largest J_f with a constant-volume state (the state exists
    below it and not above: a larger rate lowers phi_st at every P): bisection in log J_f between
    lo and hi to 0.1 %; nan when the model cannot run or J_max is outside [lo, hi]."""
    def flows(jf):
        cv = model_cv(at_phi, phi, [jf])
        return cv is not None and bool(np.isfinite(cv[0]))
    if not flows(lo) or flows(hi):
        return np.nan
    return S.bisect_log(flows, lo, hi, iters=14)


def jam_bracket(runs):
    """The J_max bracket of boxes at one phi: (the largest J_f where every seed flowed, the
    smallest above it where every seed jammed, its text); nan where there is none."""
    flows, jams = [], []
    for jf in sorted({r["J_f"] for r in runs}):
        nj = sum(r["jam"] is not None for r in runs if r["J_f"] == jf)
        (flows if nj == 0 else jams if nj == sum(r["J_f"] == jf for r in runs) else []).append(jf)
    lo = max(flows) if flows else np.nan
    hi = min([j for j in jams if not np.isfinite(lo) or j > lo], default=np.nan)
    text = ("%s – %s" % (fmt(lo), fmt(hi)) if np.isfinite(lo) and np.isfinite(hi) else
            "> %s (none jammed)" % fmt(lo) if np.isfinite(lo) else
            "< %s (none flowed)" % fmt(hi) if np.isfinite(hi) else "—")
    return lo, hi, text


def jam_cells(c):
    """The "jammed" and "jams at" cells of the seeds c of one box."""
    nj = sum(r["jam"] is not None for r in c)
    return ("%d of %d" % (nj, len(c)) if nj else "none",
            ", ".join("%.2g" % r["jam"] for r in c if r["jam"] is not None) or "—")


def jmax_cells(lo, hi, mj):
    """The "J_max model" and "DEM / model" cells: the model's J_max mj and the boxes' bracket
    (lo, hi) in its units."""
    return [fmt(mj, 3) if np.isfinite(mj) else "—",
            "%.2f – %.2f" % (lo / mj, hi / mj) if np.isfinite(lo / mj * hi) else "—"]


def jmax_memo(at_phi):
    """phi -> model_jmax(at_phi, phi), one bisection per phi however often it is asked (the
    boxes' tables and the fixed-spring section ask for the same phi)."""
    jmax = {}

    def jmax_at(phi):
        if phi not in jmax:
            jmax[phi] = model_jmax(at_phi, phi)
        return jmax[phi]
    return jmax_at


def cv_section(d, sweep, at_phi, jmax_at):
    """Fig 3c's constant-volume limit tested in the DEM: the Lees-Edwards boxes of tools/cv_jobs.sh
    (read_cv_runs) per (N, phi, J_f) against the model's constant-volume state at the same phi
    and rate (at_phi), the measured J_max(phi) bracket beside the model's (jmax_at: jmax_memo of
    at_phi; docs/physics.md §9 "The constant-volume limit in the DEM")."""
    lines = ["## Fig 3c's constant-volume limit in the DEM", ""]
    if sweep is None:
        return lines + ["No model sweep (model_fig3c.h5).", ""]
    P_hat = float(sweep["attrs"].get("P_hat", np.nan))
    runs = read_cv_runs(d, P_hat) if np.isfinite(P_hat) else []
    if not runs:
        return lines + ["No finished runs in `%s`." % os.path.join(d, "cv"), ""]
    # the law of the sweep's flow rules (the paper's when it names no file)
    fl = S.as_str(sweep["params"].get("flowrules", ""))
    law = mixture_law(S.read_ini(fl) if fl else {k: (x, np.nan) for k, x in PAPER.items()}) \
        if not fl or os.path.isfile(fl) else None
    rows, brackets = [], []
    for (n, phi) in sorted({(r["N"], r["phi"]) for r in runs}):
        at = [r for r in runs if r["N"] == n and r["phi"] == phi]
        jfs = sorted({r["J_f"] for r in at})
        cv = model_cv(at_phi, phi, jfs)
        for jf in jfs:
            c = [r for r in at if r["J_f"] == jf]
            nj = sum(r["jam"] is not None for r in c)
            P, J = float(np.mean([r["P"] for r in c])), float(np.mean([r["J"] for r in c]))
            m = cv[jfs.index(jf)] if cv is not None else np.nan
            rows.append(["%d" % n, "%.4f" % phi, fmt(jf), "%d" % len(c), *jam_cells(c),
                         fmt(P), "%.3f" % np.mean([r["ff"] for r in c]),
                         fmt(J) if nj == 0 else "—",
                         "%+.4f" % (round(law(J, P) - phi, 4) + 0.0) if law is not None and nj == 0
                         else "—",
                         "none (jammed)" if m == np.inf else
                         # the model's P_cv is floored at P_ext (continuum/model.h)
                         "≤ %s" % fmt(P_hat) if abs(m / P_hat - 1) < 1e-9 else fmt(m)])
        lo, hi, dem = jam_bracket(at)
        brackets.append(["%d" % n, "%.4f" % phi, dem, *jmax_cells(lo, hi, jmax_at(phi))])
    lines += ["A Lees–Edwards box at fixed φ sheared at the rate of a Fig 3c step to J_f from"
              " P_ext = %s P_rep (γ̇ = J_f P̂ f_rep; `%s`, tools/cv_jobs.sh, configs/cv_fig3c.ini):"
              " the steady state a thick layer tends to at 0⁺ once it cannot drain, which the"
              " model has below J_max(φ) and not above (docs/physics.md §9). A box is jammed"
              " once P/P_rep passes %g (the strain it does so: \"jams at\"; shorter runs at the"
              " rates of the layers' onset resolve it to 0.002; far above J_max it is mostly the"
              " time the box's soft springs take to load);"
              " P, frictional fraction and J = η0 γ̇ a/P are the steady means over the second"
              " half of the run, averaged over seeds; φ_st − φ: the fitted mixture law at the"
              " box's J and P̂ less its φ (0 if the law described the flowing box); model: its"
              " constant-volume P/P_rep at the box's φ and rate (%s; never below P_ext)."
              % (fmt(P_hat), os.path.join(d, "cv"), S.CV_JAM,
                 "`%s`" % fl if fl else "the paper's rules"), ""]
    lines += table(["N", "φ", "J_f", "seeds", "jammed", "jams at", "P/P_rep", "frictional fraction",
                    "J", "φ_st − φ", "model P/P_rep"], rows) + [""]
    lines += ["J_max(φ), the largest J_f with a flowing constant-volume state: the boxes' bracket"
              " (the largest J_f where every seed flowed, the smallest above it where every seed"
              " jammed) and the model's (bisection to 0.1 %), with the boxes' bracket in units of"
              " the model's. Compare the Fig 3c layers' onset in section \"Fig 3c\":", ""]
    lines += table(["N", "φ", "J_max DEM (boxes)", "J_max model", "DEM / model"], brackets) + [""]
    return lines + cv_step_section(d, P_hat, runs, jmax_at)


def cv_step_section(d, P_hat, soft, jmax_at):
    """The boxes on stiff springs stepped as the layers are (DIR/cv_step, STAGE=step
    tools/cv_jobs.sh): pre-sheared at J_f = 1e-3, then stepped to J_f, per (phi, J_f) beside the
    soft boxes at the same point, and their J_max bracket beside the soft boxes' and the model's
    (jmax_at: phi -> the model's J_max)."""
    runs = read_cv_runs(d, P_hat, "cv_step")
    if not runs:
        return []
    lines = ["Boxes on stiff springs stepped as the layers are (`%s`, `STAGE=step"
             " tools/cv_jobs.sh`): each generated box is sheared for one strain at J_f = 0.001 (the"
             " layers' J_i; on such springs a generated packing starts jammed) and stepped from its"
             " last frame to J_f, %s strain long, every run on one stiff k_n (the column; by"
             " default that of the H/a = 400 layer's step to J_f = 0.01, k_t = k_n/4); jammed, P"
             " and frictional fraction as above (means over the second half); soft boxes: the"
             " N = 1000 boxes above at the same φ and J_f. disp_max/a: the largest displacement"
             " per step, the steps' at that J_f on those springs (tools/layer.sh"
             " layer_disp_step): below J_f = 0.01 its transition rule, 2e-3 × 25 600/k_n; the"
             " pre-shear and J_f ≥ 0.01 the high-pressure rule, 2e-3 × 102 400/k_n, which is"
             " too coarse across the transition (section \"The transition on the steps'"
             " springs\", docs/physics.md §9 \"A time step for the transition\")."
             % (os.path.join(d, "cv_step"),
                " or ".join(fmt(x) for x in sorted({round(r["strain"], 6) for r in runs}))), ""]
    rows, brackets = [], []
    for phi in sorted({r["phi"] for r in runs}):
        at = [r for r in runs if r["phi"] == phi]
        ref = [r for r in soft if r["N"] == 1000 and r["phi"] == phi]
        for jf in sorted({r["J_f"] for r in at}):
            c = [r for r in at if r["J_f"] == jf]
            cs = [r for r in ref if r["J_f"] == jf]
            rows.append(["%.4f" % phi, fmt(jf), fmt(c[0]["kn"]),
                         " / ".join("%g" % x for x in sorted({r["disp_max"] for r in c})),
                         "%d" % len(c), *jam_cells(c),
                         fmt(float(np.mean([r["P"] for r in c]))),
                         "%.3f" % np.mean([r["ff"] for r in c]),
                         " / ".join(jam_cells(cs)) if cs else "—"])
        lo, hi, dem = jam_bracket(at)
        brackets.append(["%.4f" % phi, dem, jam_bracket(ref)[2] if ref else "—",
                         *jmax_cells(lo, hi, jmax_at(phi))])
    lines += table(["φ", "J_f", "k_n", "disp_max/a", "seeds", "jammed", "jams at", "P/P_rep",
                    "frictional fraction", "soft boxes: jammed / jams at"], rows) + [""]
    lines += ["Their J_max bracket beside the soft boxes' and the model's:", ""]
    lines += table(["φ", "J_max stepped boxes", "J_max soft boxes (N = 1000)", "J_max model",
                    "stepped / model"], brackets) + [""]
    return lines


def read_kn_runs(d):
    """The finished steady runs on fixed springs of DIR/sm1_kn (SPRINGS=step tools/sm1_jobs.sh):
    plot_steady.steady_point's dicts with kn and disp_max added."""
    out = []
    for path in sorted(glob.glob(os.path.join(d, "sm1_kn", "*.h5"))):
        try:
            if S.run_status(path) != "complete":
                continue
            q, why = PS.steady_point(path, None, 0.25, 100.0)
            if q is None:
                print("report.py: %s: %s" % (path, why), file=sys.stderr)
                continue
            with S.Run(path) as r:
                q["kn"] = float(r.params["kn"])
                q["disp_max"] = float(r.params["disp_max"])
            out.append(q)
        except (OSError, KeyError, ValueError) as e:
            print("report.py: %s: %s" % (path, e), file=sys.stderr)
    return out


def step_springs_section(args, d, steady, sweep, dems, tmp, sweep3a, dems3a, at_sm1, jmax_sm1):
    """The frictional transition on the steps' fixed springs (DIR/sm1_kn) and the model on the
    flow rules fitted with it (DIR/flowrules_kn.ini: SM1's two branches, A adjusted to the fixed
    springs' phi_bulk; tools/figures.sh): the runs beside SM1's at the same (J, P_hat) and both
    mixture laws there; A; the model's J_max at the stiff boxes' phi (DIR/cv_step) on both rule
    sets beside the boxes' bracket; Fig 3c (sweep, dems) and Fig 3a (sweep3a, dems3a) from the
    DEM's phi_bulk on both (docs/physics.md §9 "The transition on the steps' springs, and their
    time step"). at_sm1, jmax_sm1: the model on the sweep's rules at a phi (the Fig 3c
    section's ModelAtPhi) and its J_max (jmax_memo of it, shared with the boxes' tables)."""
    runs = read_kn_runs(d)
    if not runs:
        return []
    lines = ["## The transition on the steps' springs", ""]
    kn = sorted({r["kn"] for r in runs})
    path = os.path.join(d, "flowrules_kn.ini")
    v_kn = S.read_ini(path) if os.path.isfile(path) else {}
    fl = S.as_str(sweep["params"].get("flowrules", "")) if sweep is not None else ""
    v_sm1 = (S.read_ini(fl) if os.path.isfile(fl) else {}) if fl else \
        {k: (x, np.nan) for k, x in PAPER.items()}
    law_kn, law_sm1 = mixture_law(v_kn), mixture_law(v_sm1)
    sm1 = [r for r in steady[0] if r["branch"] != "frictionless"]
    def phi_cell(g):  # mean phi (± sd over the runs when more than one) (number of runs)
        x = [r["phi"] for r in g]
        return ("%.4f" % np.mean(x) + (" ± %.4f" % np.std(x, ddof=1) if len(x) > 1 else "")
                + " (%d)" % len(x)) if x else "—"

    rows = []
    dm_steps = S.layer_disp_max(max(kn))
    for J, ph, dm in sorted({(r["J"], r["P_hat"], r["disp_max"]) for r in runs},
                            key=lambda k: (k[0], k[1], -k[2])):
        c = [r for r in runs if r["J"] == J and r["P_hat"] == ph and r["disp_max"] == dm]
        cs = [r for r in sm1 if F3._close(r["J"], J, 1e-6) and F3._close(r["P_hat"], ph, 1e-6)]
        phi = float(np.mean([r["phi"] for r in c]))
        ps = float(np.mean([r["phi"] for r in cs])) if cs else np.nan
        rows.append([fmt(J), fmt(ph), fmt(dm) + ("" if F3._close(dm, dm_steps, 1e-6) else " *"),
                     phi_cell(c), phi_cell(cs),
                     "%+.4f" % (round(phi - ps, 4) + 0.0) if cs else "—",
                     "%.3f / %s" % (np.mean([r["frictional_fraction"] for r in c]),
                                    "%.3f" % np.mean([r["ff"] for r in cs]) if cs else "—"),
                     "%.3f / %s" % (np.mean([r["mu"] for r in c]),
                                    "%.3f" % np.mean([r["mu"] for r in cs]) if cs else "—")]
                    + ["%+.4f" % (round(law(J, ph) - phi, 4) + 0.0) if law is not None else "—"
                       for law in (law_kn, law_sm1)])
    lines += ["Walls runs across the frictional transition on one pair of springs, k_n = %s"
              " (k_t = k_n/4; `%s`, `SPRINGS=step tools/sm1_jobs.sh`): a layer steps on one k_n"
              " whatever its pressure, where SM1 scales k_n with P̂ (k_n = 40 P̂ above P̂ = 1)."
              " disp_max/a: the largest displacement per step, %s on these springs in the"
              " steps to J_f ≥ 0.01 (tools/layer.sh layer_disp_step, its high-pressure rule;"
              " before 2026-12-24 every step's); * a smaller one: the check of that time"
              " step on these springs (docs/physics.md §9 \"The transition on the steps'"
              " springs, and their time step\"), to be read against SM1's runs, whose contacts"
              " are resolved in time. Its converged rung, 3.125e-4, is the transition rule's"
              " on these springs, which the steps to J_f < 0.01 take."
              " φ_bulk (± sd over seeds, runs) beside SM1's runs at the same J and P̂ (the"
              " frictional branch at P̂ = 100); frictional fraction and μ, fixed springs / SM1;"
              " each mixture law at the run's J and P̂ less the fixed springs' φ_bulk: `%s`"
              " (SM1's branches, A adjusted to the fixed springs' runs below P̂ = 100 at the"
              " steps' disp_max) and SM1's,"
              " the model sweep's %s." % (", ".join(fmt(k) for k in kn), os.path.join(d, "sm1_kn"),
                                          fmt(dm_steps), path if v_kn else "none yet",
                                          "`%s`" % fl if fl else "(the paper's rules)"), ""]
    lines += table(["J", "P̂", "disp_max/a", "φ_bulk fixed springs", "φ_bulk SM1", "fixed − SM1",
                    "frictional fraction", "μ", "law (fixed springs) − runs",
                    "law (SM1) − runs"], rows) + [""]
    if not v_kn:
        return lines + ["No fit on them yet (`%s`): the model's rows need it." % path, ""]
    lines += A_lines(os.path.join(d, "sm1_kn_steady_fit.txt"))
    if sweep is None:
        return lines
    at_kn = ModelAtPhi(args, sweep, args.fig3c_config, "J_f", tmp, ["--set", "flowrules=" + path])
    P_hat = float(sweep["attrs"].get("P_hat", np.nan))
    boxes = read_cv_runs(d, P_hat, "cv_step") if np.isfinite(P_hat) else []
    if boxes:
        br = []
        for phi in sorted({r["phi"] for r in boxes}):
            lo, hi, dem = jam_bracket([r for r in boxes if r["phi"] == phi])
            m_sm1, m_kn = jmax_sm1(phi), model_jmax(at_kn, phi)
            br.append(["%.4f" % phi, fmt(boxes[0]["kn"]), dem] + jmax_cells(lo, hi, m_sm1)
                      + jmax_cells(lo, hi, m_kn))
        lines += ["J_max(φ), the largest Fig 3c J_f with a constant-volume state: the stiff"
                  " boxes' bracket (section \"Fig 3c's constant-volume limit in the DEM\"; each"
                  " box at its step's time step, below J_f = 0.01 finer than the scan's) beside"
                  " the model's on SM1's rules and on the fixed springs' rules:", ""]
        lines += table(["φ", "boxes' k_n", "J_max boxes", "model (SM1)", "boxes / model",
                        "model (fixed springs)", "boxes / model"], br) + [""]
    groups, prep_phi = fig3c_groups(dems, sweep)
    if groups:
        jfs = ",".join("%.6g" % j for j in sorted({jf for _, jf in groups}))
        at_sm1.extra += ["--set", "sweep_J_f=" + jfs]
        at_kn.extra += ["--set", "sweep_J_f=" + jfs]
        rows = []
        for (h, jf), g in sorted(groups.items()):
            phi = prep_phi(g)
            m_sm1, m_kn = at_sm1(h, phi, jf), at_kn(h, phi, jf)
            rows.append([fmt_h(h), fmt(jf), mean_cell(g), kn_cell(g["runs"]),
                         "%.4f" % phi if np.isfinite(phi) else "—",
                         fmt(m_sm1), pct(rel(m_sm1, g["mean"])), fmt(m_kn),
                         pct(rel(m_kn, g["mean"]))])
        lines += ["Fig 3c from the DEM's φ_bulk at the step (as the column \"model (DEM φ)\" of"
                  " section \"Fig 3c\", γ0 = %s) on SM1's rules and on the fixed springs' rules,"
                  " at the DEM's J_f; k_n: the springs the step ran on (the fixed springs' rules"
                  " hold for k_n = %s):" % (fmt(float(sweep["attrs"].get("gamma0", np.nan))),
                                           ", ".join(fmt(k) for k in kn)), ""]
        lines += table(["H/a", "J_f", "DEM", "k_n", "DEM φ_bulk", "model (SM1)", "difference",
                        "model (fixed springs)", "difference"], rows) + [""]
    groups = fig3a_frictional_groups(dems3a, sweep3a) if sweep3a is not None else {}
    if groups:
        a3_sm1 = ModelAtPhi(args, sweep3a, args.fig3_config, "H", tmp)
        a3_kn = ModelAtPhi(args, sweep3a, args.fig3_config, "H", tmp,
                           ["--set", "flowrules=" + path])
        rows, pts = [], []
        for (h, _), g in sorted(groups.items()):
            phi = prep_cell(g["runs"])[1]
            m_sm1, m_kn = a3_sm1(h, phi), a3_kn(h, phi)
            pts.append((h, g["mean"], m_sm1, m_kn))
            rows.append([fmt_h(h), mean_cell(g), kn_cell(g["runs"]),
                         "%.4f" % phi if np.isfinite(phi) else "—", fmt(m_sm1),
                         pct(rel(m_sm1, g["mean"])), fmt(m_kn), pct(rel(m_kn, g["mean"]))])
        lines += ["Fig 3a from the DEM's φ_bulk (as the column \"model (DEM φ)\" of section"
                  " \"Fig 3a\", γ0 = %s) on both rule sets. Its steps run on other springs than"
                  " the fixed springs' runs (k_n), and deep in the frictional state (P̂ ~ 10³ at"
                  " H/a = 400), where the two rule sets differ by A and by the frictional law"
                  " refitted through the mixture at A:"
                  % fmt(float(sweep3a["attrs"].get("gamma0", np.nan))), ""]
        lines += table(["H/a", "DEM", "k_n", "DEM φ_bulk", "model (SM1)", "difference",
                        "model (fixed springs)", "difference"], rows) + [""]
        if len(pts) > 1:
            (h1, *y1), (h2, *y2) = pts[-2], pts[-1]
            lines += ["Slope d ln P_b / d ln H between H/a = %s and %s: DEM %s, model (SM1) %s,"
                      " model (fixed springs) %s." % ((fmt_h(h1), fmt_h(h2)) + tuple(
                          "%.2f" % log_slope(a, b, h1, h2) for a, b in zip(y1, y2))), ""]
    return lines


def summary_section(items):
    """The summary under the report's header: the sections' lines (their summary argument)."""
    if not items:
        return []
    return ["## Summary", "",
            "What the sections below find, against the targets of docs/physics.md §10 (the model"
            " within 20 % of the DEM at every H/a ≥ 50 in Fig 3a, and d ln P_b / d ln H ≥ 1.8 at"
            " the largest H):", ""] + ["- " + x for x in items] + [""]


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--flowrules", default="configs/flowrules_fit.ini")
    ap.add_argument("--bin", default="build/shearjam")
    ap.add_argument("--model-config", default="configs/model_fig2.ini")
    ap.add_argument("--fig3-config", default="configs/model_fig3.ini")
    ap.add_argument("--fig3c-config", default="configs/model_fig3c.ini")
    ap.add_argument("--dem-window", type=float, default=0.5)
    ap.add_argument("--out", default=None)
    ap.add_argument("--band", type=int, default=40,
                    help="bootstrap resamples of the flow-rule fit for the model's band in Fig 3a"
                         " (DIR/sm1_steady_bootstrap.txt; 0: no band)")
    a = ap.parse_args(argv)
    d = a.dir.rstrip("/")
    if not os.path.isdir(d):
        print("report.py: %s: no such directory" % d, file=sys.stderr)
        return 2

    def sweep(name):
        p = os.path.join(d, name)
        return F3.read_sweep(p) if os.path.isfile(p) else None

    sH, sJ = sweep("model_fig3.h5"), sweep("model_fig3c.h5")
    # fig3a/*.h5 and, above H/a = 800, the frictionless preparations (h5schema.fig3a_dem_paths)
    dem3a = F3.read_dems(S.fig3a_dem_paths(d), a.dem_window)
    # fig3c/H*.h5: the J_f runs (prep_*.h5 are their shared preparations)
    dem3c = F3.read_dems(sorted(glob.glob(os.path.join(d, "fig3c", "H*.h5"))), a.dem_window)
    tier = ""
    jl = os.path.join(d, "jobs.txt")
    if os.path.isfile(jl):
        tier = open(jl).readline().strip("# \n")
    try:
        git = subprocess.run(["git", "describe", "--always", "--dirty"], capture_output=True,
                             text=True).stdout.strip()
    except OSError:
        git = "?"
    cpu = "?"
    if os.path.isfile("/proc/cpuinfo"):
        for ln in open("/proc/cpuinfo"):
            if ln.startswith("model name"):
                cpu = ln.split(":", 1)[1].strip()
                break
    lines = ["# shearjam figures report", "",
             "Written %s by tools/report.py from `%s` (%s); git %s; %s, %d cores (%s)."
             % (datetime.date.today().isoformat(), d, tier or "no job list", git, platform.node(),
                os.cpu_count() or 0, cpu), ""]
    steady = read_steady_table(os.path.join(d, "sm1_steady_fit.txt"))
    head, lines, summary = lines, [], []
    lines += flowrule_section(a, d, steady, summary)
    lines += gamma0_section(d, sH, summary)
    with tempfile.TemporaryDirectory() as tmp:
        at3a = ModelAtPhi(a, sH, a.fig3_config, "H", tmp)
        rows = read_bootstrap(os.path.join(d, "sm1_steady_bootstrap.txt"), a.band) \
            if os.path.isfile(os.path.join(d, "flowrules_fit.ini")) else []
        lines += fig3a_section(dem3a, sH, at3a, steady[0], FitBand(at3a, rows) if rows else None,
                               summary)
        lines += prep_halves_section(dem3a, sH, at3a)
        ls = law_sets(d)
        dem3a_ji = F3.read_dems(sorted(glob.glob(os.path.join(d, "fig3a_ji", "*.h5"))),
                                a.dem_window)
        if os.path.isdir(os.path.join(d, "fig3a_ji")):  # the paper tier's (not the quick tier's)
            lines += denser_prep_section(dem3a_ji, dem3a, sH, at3a,
                                         ModelAtPhi(a, sH, a.fig3_config, "H", tmp, ls)
                                         if ls else None)
        if os.path.isdir(os.path.join(d, "fig3a_starts")):  # the paper tier's
            lines += starts_section(
                F3.read_dems(sorted(glob.glob(os.path.join(d, "fig3a_starts", "*.h5"))),
                             a.dem_window), dem3a, sH, at3a)
        if os.path.isdir(os.path.join(d, "fig3a_stack")):  # the paper tier's
            lines += restacked_section(
                F3.read_dems(sorted(glob.glob(os.path.join(d, "fig3a_stack", "*.h5"))),
                             a.dem_window), dem3a, sH, at3a)
        lines += gamma0_peak_section(dem3a, sH, at3a, d, summary)
        lines += local_gamma0_section(d, dem3a, sH, at3a, a, tmp)
        lines += fig3b_section(dem3a, sH)
        at3c = ModelAtPhi(a, sJ, a.fig3c_config, "J_f", tmp)
        lines += fig3c_section(dem3c, sJ, at3c,
                               ModelAtPhi(a, sJ, a.fig3c_config, "J_f", tmp, ls) if ls else None,
                               summary)
        jmax3c = jmax_memo(at3c)  # shared by the boxes' tables and the fixed-spring section
        if os.path.isdir(os.path.join(d, "cv")):  # the paper tier's
            lines += cv_section(d, sJ, at3c, jmax3c)
        lines += step_springs_section(a, d, steady, sJ, dem3c, tmp, sH, dem3a, at3c, jmax3c)
    lines += transient_section(a, d, sH, summary)
    lines += stiffness_section(d, a.dem_window, F3.sweep_branch(sH))
    lines += times_section(d, summary)
    lines = head + summary_section(summary) + lines
    out = a.out or os.path.join(d, "report.md")
    with open(out, "w") as fh:
        fh.write("\n".join(lines))
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
