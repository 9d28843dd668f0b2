#!/usr/bin/python3
"""Plots of one shearjam run (DEM or continuum model file): paper Fig. 2b-d, 3b, Movie 1 still.

usage: plot_run.py FILE.h5 PREFIX [--log] [--no-cv] [--strains G1,G2,...] [--dpi D]

Writes (each only when the data it needs exist):
  PREFIX_timeseries.png  top-wall position H + dH vs strain; tau/P_rep and P_p^b/P_rep vs strain
                         (log y, Fig. 2c) with P_ext/P_rep and the constant-volume flow-rule
                         prediction; phi (gap) and phi_bulk (the slab bulk_margin away from
                         the walls, when written); frictional fraction and mu. The preparation run at
                         J_i is drawn in grey at negative strain (linear axis only).
  PREFIX_spacetime.png   space-time map of P_p/P_rep (log colour scale; Fig. 2b DEM, 2d model):
                         x = strain, y = bin centre height, under the top-wall trajectory.
  PREFIX_profiles.png    P_p/P_rep(y) from dipoles (lines) and from force balance (symbols) at a
                         few strains, their relative difference, frictional fraction (DEM) or
                         phi (model) (Fig. 3b look).
  PREFIX_snapshot.png    last particle frame, discs coloured by frictional state, walls grey.
--log: logarithmic strain axis (gamma = 0+ details; strains <= 0 are dropped).
--no-cv: omit the constant-volume prediction (flow rules of /parameters, SM2, evaluated at the
  run's phi_bulk(gamma) (phi(gamma) for model files and files without phi_bulk) and the final
  shear rate; infinite in the shaded strain range, where phi is above every steady state at that
  rate: the 'forbidden' region of Fig. 1b).
--strains: strains of the profile curves (nearest outputs), default a log-spaced choice.
Stresses are shown over P_rep = f_rep / (6 pi a) (a = the small radius; the file's /observables
P_rep attribute when present: h5schema.p_rep, docs/physics.md §2).
"""
import math
import os
import sys

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402
import movie  # noqa: E402

C_TAU, C_PB, C_PM, C_CV, C_PREP = "#d62728", "#7b2f9e", "#1f77b4", "#2ca02c", "#9a9a9a"


def _label(run):
    """One-line description of the run for figure titles."""
    p = run.params
    bits = [os.path.basename(run.path), run.source.upper(), run.geometry]
    if run.geometry == "walls":
        bits.append(r"$H/a$=%g" % p.get("H", float("nan")))
        bits.append(r"$\hat P_{ext}$=%g" % run.P_hat)
    if run.mode == "transient":
        bits.append(r"$J_i$=%g$\to J_f$=%g" % (p.get("J_i", float("nan")),
                                               p.get("J_f", float("nan"))))
    elif run.geometry == "walls":
        bits.append(r"$J$=%g" % p.get("J", float("nan")))
    else:
        bits.append(r"$\dot\gamma$=%g $t_0^{-1}$, $\phi$=%g" % (p.get("rate", float("nan")),
                                                               p.get("phi", float("nan"))))
    return "   ".join(bits)


def nice_log_ticks(axis, lo, hi):
    """Label a log axis spanning less than two decades with 1-2-5 ticks in plain numbers
    (matplotlib would label only the powers of ten, often none)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator
    if not (lo > 0 and hi > lo) or hi / lo >= 100:
        return
    ticks = [m * 10.0 ** e for e in range(int(math.floor(math.log10(lo))) - 1,
                                          int(math.ceil(math.log10(hi))) + 1)
             for m in (1, 2, 5)]
    ticks = [t for t in ticks if lo <= t <= hi]
    if len(ticks) < 2:
        ticks = sorted(set(ticks + [float("%.2g" % lo), float("%.2g" % hi)]))
    axis.set_major_locator(FixedLocator(ticks))
    axis.set_major_formatter(FuncFormatter(lambda v, _: "%g" % v))
    axis.set_minor_locator(NullLocator())


def _xmask(strain, logx):
    return strain > 0 if logx else np.ones(len(strain), bool)


def _strain_axis(ax, logx, label=True):
    if logx:
        ax.set_xscale("log")
    if label:
        ax.set_xlabel(r"strain $\gamma$" + (" (log)" if logx else ""))


def constant_volume_prediction(run, strain, phi, n_max=300):
    """P_cv(gamma) (F_u/a) of the flow rules at fixed phi(gamma) and the final shear rate; inf
    where no steady state exists. None when it does not apply (not a walls transient run)."""
    if run.geometry != "walls" or run.mode != "transient" or not np.isfinite(run.P_ext):
        return None
    J_f = float(run.params.get("J_f", float("nan")))
    if not np.isfinite(J_f):
        return None
    gdot = S.gdot_from_J(J_f, run.P_ext)  # J = eta0 gdot a / P_ext (docs/physics.md §2)
    wc = S.wc_params(run.params)
    frictionless = bool(run.params.get("frictionless", 0)) and run.source == "model"
    idx = np.unique(np.linspace(0, len(strain) - 1, min(n_max, len(strain))).astype(int))
    P = np.array([S.wc_pressure_at_fixed_phi(phi[i], gdot, run.P_rep, wc, frictionless)
                  for i in idx])
    return strain[idx], P


def _spans(x, flag):
    """Contiguous x ranges where flag is true, as (x_start, x_end) pairs."""
    out = []
    i = 0
    n = len(x)
    while i < n:
        if flag[i]:
            j = i
            while j + 1 < n and flag[j + 1]:
                j += 1
            x1 = x[j + 1] if j + 1 < n else x[j]
            out.append((x[i], x1))
            i = j + 1
        else:
            i += 1
    return out


def plot_timeseries(run, prefix, logx=False, cv=True, dpi=120):
    st = run.series("strain")
    if st is None or len(st) == 0:
        return None
    g = st.value
    m = _xmask(g, logx)
    pr = run.series("strain", prep=True) if (run.has_prep() and not logx) else None
    gp_shift = None
    if pr is not None and len(pr):
        gp_shift = pr.value - pr.value[-1]  # preparation ends at gamma = 0 of the step

    def get(name):
        if name == "wall_position" and run.geometry != "walls":
            return None  # Lees-Edwards files store l_y there: no wall to plot
        s = run.series(name)
        return s.value if s is not None and len(s) == len(g) else None

    def getp(name):
        if gp_shift is None or (name == "wall_position" and run.geometry != "walls"):
            return None
        s = run.series(name, prep=True)
        return s.value if s is not None and len(s) == len(gp_shift) else None

    Prep = run.P_rep
    panels = []
    if get("wall_position") is not None:
        panels.append("wall")
    if any(get(n) is not None for n in ("tau", "P_bottom", "P_mean")):
        panels.append("stress")
    if get("phi") is not None:
        panels.append("phi")
    if get("frictional_fraction") is not None or get("mu") is not None:
        panels.append("fric")
    if not panels:
        return None
    nrow = (len(panels) + 1) // 2
    fig, axes = plt.subplots(nrow, 2 if len(panels) > 1 else 1,
                             figsize=(12 if len(panels) > 1 else 6.5, 4.0 * nrow + 0.6),
                             squeeze=False)
    axes = axes.ravel()
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    letters = "abcd"
    for i, (ax, kind) in enumerate(zip(axes, panels)):
        if kind == "wall":
            y = get("wall_position")
            ax.plot(g[m], y[m], "-", color="k", lw=1.5, label="DEM" if run.source == "dem"
                    else "model")
            yp = getp("wall_position")
            if yp is not None:
                ax.plot(gp_shift, yp, "-", color=C_PREP, lw=1.2,
                        label=r"preparation at $J_i$")
                ax.axvline(0, color="k", lw=0.5, ls=":")
            H = run.params.get("H")
            if H is not None:
                ax.axhline(float(H), color="k", lw=0.6, ls="--", label=r"$H$ (initial gap)")
            ax.set_ylabel(r"top-wall position $H+\delta H$ [$a$]")
            ax.set_title("%s) top-wall position" % letters[i], loc="left", fontsize=10)
        elif kind == "stress":
            walls = run.geometry == "walls"
            for name, c, lab, lw in (("tau", C_TAU, r"$\tau/P_{rep}$" + (" (wall)" if walls
                                                                         else ""), 1.6),
                                     ("P_bottom", C_PB, r"$P_p^b/P_{rep}$ (bottom wall)"
                                      if walls else r"$P_{bottom}/P_{rep}$ (LE: mean)", 1.6),
                                     ("P_mean", C_PM, r"$\langle P_p\rangle/P_{rep}$", 0.8)):
                v = get(name)
                if v is None:
                    continue
                ok = m & (v > 0)
                ax.plot(g[ok], v[ok] / Prep, "-", color=c, lw=lw, label=lab)
                vp = getp(name)
                if vp is not None:
                    okp = vp > 0
                    ax.plot(gp_shift[okp], vp[okp] / Prep, "-", color=c, lw=0.8, alpha=0.45)
            if np.isfinite(run.P_ext) and run.geometry == "walls":
                ax.axhline(run.P_ext / Prep, color="k", lw=0.8, ls="--",
                           label=r"$P_{ext}/P_{rep}$")
            ax.axhline(1.0, color="0.6", lw=0.6, ls=":")
            # the flow rules hold in the bulk: phi_bulk when written (phi for model files)
            phi = get("phi_bulk") if get("phi_bulk") is not None else get("phi")
            if cv and phi is not None:
                pred = constant_volume_prediction(run, g, phi)
                if pred is not None:
                    gc, Pc = pred
                    fin = np.isfinite(Pc) & _xmask(gc, logx)
                    if np.any(fin):
                        ax.plot(gc[fin], Pc[fin] / Prep, "-", color=C_CV, lw=1.4,
                                label=r"flow rules at $\phi%s(\gamma)$, $\dot\gamma_f$ "
                                      "(constant volume)"
                                % (r"_{bulk}" if get("phi_bulk") is not None else ""))
                    inf = ~np.isfinite(Pc) & ~np.isnan(Pc) & _xmask(gc, logx)
                    first = True
                    for a0, a1 in _spans(gc, inf):
                        ax.axvspan(a0, a1, color=C_CV, alpha=0.10, lw=0,
                                   label=r"constant volume: $P=\infty$" if first else None)
                        first = False
            ax.set_yscale("log")
            # y range from the run itself: the constant-volume curve diverges and may leave it
            data = [v[m & (v > 0)] / Prep for v in (get(n) for n in ("tau", "P_bottom"))
                    if v is not None and np.any(m & (v > 0))]
            if data:
                lo = min(float(np.min(d)) for d in data)
                hi = max(float(np.max(d)) for d in data)
                if np.isfinite(run.P_ext) and run.geometry == "walls":
                    lo = min(lo, run.P_ext / Prep)
                ax.set_ylim(lo / 3, hi * 5)
                nice_log_ticks(ax.yaxis, lo / 3, hi * 5)
            ax.set_ylabel(r"stress / $P_{rep}$")
            ax.set_title("%s) shear stress and bottom particle pressure" % letters[i],
                         loc="left", fontsize=10)
        elif kind == "phi":
            v = get("phi")
            walls = run.geometry == "walls" and run.source == "dem"
            ax.plot(g[m], v[m], "-", color="k", lw=1.4,
                    label=r"$\phi(\gamma)$" + (" (gap)" if walls else ""))
            vp = getp("phi")
            if vp is not None:
                ax.plot(gp_shift, vp, "-", color=C_PREP, lw=1.2, label="preparation")
                ax.axvline(0, color="k", lw=0.5, ls=":")
            vb = get("phi_bulk") if walls else None  # Lees-Edwards: phi_bulk = phi
            if vb is not None:
                bm = run.params.get("bulk_margin")
                ax.plot(g[m], vb[m], "-", color=C_PM, lw=1.4,
                        label=r"$\phi_{bulk}$" + (r" ($%g a$ from the walls)" % float(bm)
                                                   if bm is not None else ""))
                vbp = getp("phi_bulk")
                if vbp is not None:
                    ax.plot(gp_shift, vbp, "-", color=C_PM, lw=0.8, alpha=0.45)
            if run.geometry == "walls" and np.isfinite(run.P_hat):
                wc = S.wc_params(run.params)
                Js = [("J_i", "J_f")] if run.mode == "transient" else [("J",)]
                for key, ls in zip(Js[0], ("--", ":")):
                    J = run.params.get(key)
                    if J is None:
                        continue
                    ax.axhline(float(S.wc_phi_st(float(J), run.P_hat, wc)), color="0.4",
                               lw=0.8, ls=ls, label=r"$\phi_{st}(%s, \hat P_{ext})$ (flow rules)"
                               % key)
            ax.set_ylabel(r"area fraction $\phi$")
            ax.set_title("%s) area fraction" % letters[i], loc="left", fontsize=10)
        elif kind == "fric":
            ff = get("frictional_fraction")
            if ff is not None:
                ax.plot(g[m], ff[m], "-", color=C_TAU, lw=1.4, label="frictional fraction")
                ffp = getp("frictional_fraction")
                if ffp is not None:
                    ax.plot(gp_shift, ffp, "-", color=C_TAU, lw=0.8, alpha=0.45)
                ax.set_ylabel("fraction of frictional contacts", color=C_TAU)
                ax.set_ylim(-0.02, 1.02)
            mu = get("mu")
            if mu is not None:
                ax2 = ax.twinx() if ff is not None else ax
                ax2.plot(g[m], mu[m], "-", color=C_PM, lw=1.0, label=r"$\mu=\tau/P_p$")
                mup = getp("mu")
                if mup is not None:
                    ax2.plot(gp_shift, mup, "-", color=C_PM, lw=0.8, alpha=0.45)
                ax2.set_ylabel(r"$\mu = \tau/P_p$", color=C_PM)
                if ax2 is not ax:
                    _strain_axis(ax2, logx, label=False)
                    h1, l1 = ax.get_legend_handles_labels()
                    h2, l2 = ax2.get_legend_handles_labels()
                    # above the axes: two curves on two scales leave no safe spot inside
                    ax.legend(h1 + h2, l1 + l2, fontsize=8, loc="lower right",
                              bbox_to_anchor=(1.0, 1.0), ncol=2, frameon=False,
                              borderaxespad=0.1)
            ax.set_title("%s) frictional contacts, $\\mu$" % letters[i], loc="left",
                         fontsize=10)
        _strain_axis(ax, logx)
        if logx and np.any(g > 0):
            ax.set_xlim(g[g > 0].min(), g.max())
        if kind != "fric" or get("mu") is None or get("frictional_fraction") is None:
            ax.legend(fontsize=8, loc="best")
        ax.grid(alpha=0.25)
    fig.suptitle(_label(run), fontsize=10)
    fig.tight_layout()
    out = prefix + "_timeseries.png"
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def _edges_1d(c, log=False):
    """Cell edges around centres c (midpoints; geometric midpoints for a log axis)."""
    c = np.asarray(c, float)
    if len(c) == 1:
        return np.array([c[0] * 0.9, c[0] * 1.1]) if log else np.array([c[0] - 0.5, c[0] + 0.5])
    if log:
        lc = np.log(c)
        e = np.r_[lc[0] - 0.5 * (lc[1] - lc[0]), 0.5 * (lc[1:] + lc[:-1]),
                  lc[-1] + 0.5 * (lc[-1] - lc[-2])]
        return np.exp(e)
    return np.r_[c[0] - 0.5 * (c[1] - c[0]), 0.5 * (c[1:] + c[:-1]),
                 c[-1] + 0.5 * (c[-1] - c[-2])]


def plot_spacetime(run, prefix, logx=False, dpi=120):
    st = run.series("strain")
    yc = run.profile("y_centre")
    P = run.profile("P")
    if st is None or yc is None or P is None or len(st) < 2:
        return None
    n = min(len(st), len(yc), len(P))
    g, Y, Z = st.value[:n], yc.value[:n], P.value[:n] / run.P_rep
    wall = run.series("wall_position") if run.geometry == "walls" else None
    wall = wall.value[:n] if wall is not None and len(wall) >= n else None
    m = _xmask(g, logx)
    # one column per distinct strain (a repeated output strain would give a zero-width cell)
    keep = m & np.r_[True, np.diff(g) > 0]
    g, Y, Z = g[keep], Y[keep], Z[keep]
    wall_k = wall[keep] if wall is not None else None
    if len(g) < 2:
        return None
    nb = Y.shape[1]
    # bin edges per output row: midpoints, ends clipped to [0, wall] (bins lie below the wall)
    ye = np.empty((len(g), nb + 1))
    for k in range(len(g)):
        ye[k] = _edges_1d(Y[k])
        ye[k, 0] = max(ye[k, 0], 0.0)
        if wall_k is not None:
            ye[k, -1] = min(ye[k, -1], wall_k[k])
    ge = _edges_1d(g, log=logx)
    if not logx:
        ge[0] = max(ge[0], min(g[0], 0.0))
    # y edges at the strain edges: average of the neighbouring rows
    ye_e = np.vstack([ye[0], 0.5 * (ye[1:] + ye[:-1]), ye[-1]])
    X = np.repeat(ge[:, None], nb + 1, axis=1)
    Zm = np.ma.masked_invalid(np.where(Z > 0, Z, np.nan))
    vmax = float(np.nanmax(Zm)) if Zm.count() else 1.0
    vmin = float(np.nanpercentile(Zm.compressed(), 1)) if Zm.count() else 0.1
    if run.geometry == "walls" and np.isfinite(run.P_hat):
        vmin = min(vmin, 0.5 * run.P_hat)  # keep P_ext visibly 'cold'
    vmin = max(vmin, vmax * 1e-5)
    if not vmax > vmin:
        vmax = vmin * 10
    fig, ax = plt.subplots(figsize=(9, 5.2))
    pc = ax.pcolormesh(X, ye_e, Zm, norm=LogNorm(vmin=vmin, vmax=vmax), cmap="RdYlBu_r",
                       shading="flat", rasterized=True)
    cb = fig.colorbar(pc, ax=ax, pad=0.02)
    cb.set_label(r"particle pressure $P_p/P_{rep}$")
    nice_log_ticks(cb.ax.yaxis, vmin, vmax)
    # frictional onset P = P_rep and the paper's 'red' level 10 P_rep (Fig. 2b)
    zlo = float(Zm.min()) if Zm.count() else vmin
    levels = [lv for lv in (1.0, 10.0) if max(vmin, zlo) < lv < vmax]
    if levels and len(g) > 2 and nb > 1:
        colours = {1.0: "w", 10.0: "k"}
        ax.contour(np.repeat(g[:, None], nb, axis=1), Y, Z, levels=levels,
                   colors=[colours[lv] for lv in levels], linewidths=0.9, linestyles="--")
        for lv in levels:  # proxies: contour sets have no legend label of their own
            ax.plot([], [], "--", color=colours[lv], lw=0.9,
                    label=r"$P_p = %s P_{rep}$" % ("" if lv == 1.0 else "%g" % lv))
    if wall_k is not None:
        ax.plot(g, wall_k, "-", color="k", lw=2.0, label=r"top wall $H+\delta H$")
        ax.set_ylim(0, 1.04 * float(np.nanmax(wall_k)))
    else:
        ax.set_ylim(0, float(np.nanmax(ye_e)))
    if ax.get_legend_handles_labels()[0]:
        leg = ax.legend(loc="lower right", fontsize=8, framealpha=0.85)
        leg.get_frame().set_facecolor("0.85")
    _strain_axis(ax, logx)
    ax.set_xlim(ge[0], ge[-1])
    ax.set_ylabel(r"height $y$ [$a$]" + (" (from the bottom wall)" if run.geometry == "walls"
                                          else ""))
    what = "DEM (Fig. 2b)" if run.source == "dem" else "model (Fig. 2d)"
    ax.set_title("space-time map of $P_p/P_{rep}$, %s\n%s" % (what, _label(run)), fontsize=9)
    fig.tight_layout()
    out = prefix + "_spacetime.png"
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def _pick_rows(g, wanted=None, n=6):
    """Output rows closest to the wanted strains (default: log-spaced from the first positive
    strain to the last when the outputs span > 2 decades, else evenly spaced)."""
    pos = np.nonzero(g > 0)[0]
    if wanted:
        rows = [int(np.argmin(np.abs(g - w))) for w in wanted]
    elif len(pos) == 0:
        rows = [0]
    else:
        lo, hi = g[pos[0]], g.max()
        if hi / lo > 100:
            targets = np.logspace(math.log10(lo), math.log10(hi), n)
        else:
            targets = np.linspace(lo, hi, n)
        rows = [int(pos[np.argmin(np.abs(np.log(g[pos]) - math.log(t)))]) for t in targets]
    out = []
    for r in rows:
        if r not in out:
            out.append(r)
    return out


def plot_profiles(run, prefix, strains=None, dpi=120):
    st = run.series("strain")
    yc = run.profile("y_centre")
    P = run.profile("P")
    if st is None or yc is None or P is None or len(P) == 0:
        return None
    n = min(len(st), len(yc), len(P))
    g = st.value[:n]
    Pfb = run.profile("P_force_balance")
    if Pfb is not None and len(Pfb) < n:
        Pfb = None
    third = run.profile("frictional_fraction")
    third_name = "frictional fraction"
    if run.source == "model" or third is None:
        alt = run.profile("phi")
        if alt is not None:
            third, third_name = alt, r"area fraction $\phi$"
    if third is not None and len(third) < n:
        third = None
    rows = _pick_rows(g, strains)
    ncol = 1 + (Pfb is not None) + (third is not None)
    fig, axes = plt.subplots(1, ncol, figsize=(4.8 * ncol + 0.4, 5.4), sharey=True,
                             squeeze=False)
    axes = list(axes.ravel())
    ax_p = axes[0]
    ax_d = axes[1] if Pfb is not None else None
    ax_t = axes[-1] if third is not None else None
    cmap = plt.get_cmap("viridis")
    colour = [cmap(j / max(1, len(rows) - 1) * 0.9) for j in range(len(rows))]
    Prep = run.P_rep
    src = "dipoles" if run.source == "dem" else "model"
    for j, r in enumerate(rows):
        c = colour[j]
        y = yc.value[r]
        lab = r"$\gamma$ = %.3g" % g[r]
        p = P.value[r] / Prep
        ok = p > 0
        ax_p.plot(p[ok], y[ok], "-", color=c, lw=1.6, label=lab)
        if ax_d is not None:
            q = Pfb.value[r] / Prep
            okq = q > 0
            ax_p.plot(q[okq], y[okq], "o", mfc="none", mec=c, ms=4)
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = (Pfb.value[r] - P.value[r]) / P.value[r]
            ax_d.plot(rel, y, "-o", color=c, ms=3, lw=1.0, label=lab)
        if ax_t is not None:
            ax_t.plot(third.value[r], y, "-", color=c, lw=1.4, label=lab)
    if np.isfinite(run.P_hat) and run.geometry == "walls":
        ax_p.axvline(run.P_hat, color="k", lw=0.8, ls="--", label=r"$P_{ext}/P_{rep}$")
    ax_p.axvline(1.0, color="0.5", lw=0.6, ls=":")
    # legend proxies for the two estimates of P_p (docs/physics.md §7)
    ax_p.plot([], [], "-", color="0.3", lw=1.6, label="P (%s)" % src)
    if ax_d is not None:
        ax_p.plot([], [], "o", mfc="none", mec="0.3", ms=4, label="P (force balance)")
    ax_p.set_xscale("log")
    lo, hi = ax_p.get_xlim()
    nice_log_ticks(ax_p.xaxis, lo, hi)
    ax_p.set_xlabel(r"particle pressure $P_p/P_{rep}$")
    ax_p.set_ylabel(r"height $y$ [$a$] (from the bottom wall)")
    ax_p.set_title("a) $P_p(y)$" + (": dipoles (lines), force balance (symbols)"
                                    if ax_d is not None else " (%s)" % src),
                   loc="left", fontsize=9)
    ax_p.legend(fontsize=7, loc="best")
    letter = iter("bc")
    if ax_d is not None:
        ax_d.axvline(0, color="k", lw=0.6)
        ax_d.set_xlabel(r"$(P_{fb} - P_{dip}) / P_{dip}$")
        ax_d.set_title("%s) force balance vs dipoles" % next(letter), loc="left", fontsize=9)
    if ax_t is not None:
        ax_t.set_xlabel(third_name)
        ax_t.set_title("%s) %s" % (next(letter), third_name), loc="left", fontsize=9)
    wall = run.series("wall_position") if run.geometry == "walls" else None
    note = ""
    if wall is not None and len(wall) >= n:
        note = " (dotted: top-wall position)"
        for j, r in enumerate(rows):
            for ax in axes:
                ax.axhline(wall.value[r], color=colour[j], lw=0.5, ls=":")
    for ax in axes:
        ax.grid(alpha=0.25)
    fig.suptitle("layer profiles%s   %s" % (note, _label(run)), fontsize=9)
    fig.tight_layout()
    out = prefix + "_profiles.png"
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def plot_snapshot(run, prefix, dpi=120):
    if run.n_frames() == 0:
        return None
    fr = run.frame(-1)
    strain, tag = run.strain_at(fr["step"], fr["time"])
    r = np.asarray(fr["radius"], float)
    periodic = len(fr["boundary"]) > 1 and fr["boundary"][1] == "periodic"
    if periodic:
        ylim = (0.0, fr["height"])
    else:
        ylim = (fr["position"][:, 1].min() - r.max() - 0.3,
                fr["position"][:, 1].max() + r.max() + 0.3)
    fig, ax = movie.box_figure(fr["lx"], ylim[1] - ylim[0])
    movie.draw_frame(ax, fr, strain=strain, ylim=ylim)
    ax.set_title("%s\nlast frame (%d of %d): %s$\\gamma$ = %.4g, $t$ = %.4g $t_0$, N = %d"
                 % (_label(run), fr["index"] + 1, run.n_frames(), "prep " if tag else "",
                    strain, fr["time"], len(r)), fontsize=8, loc="left")
    out = prefix + "_snapshot.png"
    fig.savefig(out, dpi=max(dpi, movie.auto_dpi(fig, ax, ylim[1] - ylim[0])))
    plt.close(fig)
    return out


def main(argv):
    import argparse
    ap = argparse.ArgumentParser(description="Plots of one shearjam run (DEM or model).")
    ap.add_argument("file")
    ap.add_argument("prefix")
    ap.add_argument("--log", action="store_true", help="logarithmic strain axis")
    ap.add_argument("--no-cv", action="store_true", help="omit the constant-volume prediction")
    ap.add_argument("--strains", default=None, help="comma-separated profile strains")
    ap.add_argument("--dpi", type=int, default=120)
    a = ap.parse_args(argv)
    d = os.path.dirname(a.prefix)
    if d:
        os.makedirs(d, exist_ok=True)
    strains = [float(x) for x in a.strains.split(",")] if a.strains else None
    written = []
    with S.Run(a.file) as run:
        for fn in (lambda: plot_timeseries(run, a.prefix, a.log, not a.no_cv, a.dpi),
                   lambda: plot_spacetime(run, a.prefix, a.log, a.dpi),
                   lambda: plot_profiles(run, a.prefix, strains, a.dpi),
                   lambda: plot_snapshot(run, a.prefix, a.dpi)):
            out = fn()
            if out:
                written.append(out)
    for w in written:
        print(w)
    if not written:
        print("%s: nothing to plot (no strain series with data to plot against)" % a.file,
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
