#!/usr/bin/python3
"""Figures of a Darcy-Reynolds model transient (`shearjam model CONFIG.ini`), optionally next to
a DEM run of the same conditions (paper Fig. 2b-d). Both files share the layout of
continuum/model.h: /observables/<name>/{step,time,value} and /observables/profiles/<name>.

usage: plot_model.py MODEL.h5 PREFIX [--dem DEM.h5] [--log] [--dpi D]

Writes
  PREFIX_fig2d.png    space-time map of P_p/P_rep (log colour) under the top-wall trajectory
                      H + dH(gamma); the contour P_p/P_rep = 10 marks the transient frictional
                      region. With --dem: the DEM map (Fig. 2b) beside the model (Fig. 2d), same
                      colour scale.
  PREFIX_fig2c.png    P_p^b/P_rep and tau/P_rep versus strain (model lines, DEM symbols), and the
                      top-wall displacement dH/a. tau is the layer average of the shear stress in
                      both: the model's mu P, the DEM's tau_layer (its top-wall traction, series
                      tau, is far lower).
                      The constant-volume pressure of the model file (attribute
                      P_constant_volume: the flow rules at J_f and the starting phi) is a dashed
                      line, or a note where it is infinite (no flowing state at that phi).
Beside each PNG, PREFIX_fig2X.csv holds the numbers it draws (h5schema.write_figure_csv; one row
a point, '#' lines say what and from which files; docs/physics.md §10 "Figure data"):
  fig2d.csv  series (dem | model), strain, y_over_a (bin centre), P_over_Prep; the top wall in
             fig2c.csv
  fig2c.csv  series (dem | model), strain, P_bottom_over_Prep, tau_over_Prep (the model's mu P,
             the DEM's tau_layer, as drawn), wall_position_over_a, dH_over_a, phi (over
             the gap), phi_bulk (the DEM's bulk slab; nan for the model); comment lines give
             P_ext/P_rep and the model's constant-volume P/P_rep
--log: logarithmic strain axis (the 0+ entry is drawn at the first positive output strain / 3).
Stresses are shown over P_rep = f_rep / (6 pi a), a = the small radius (the /observables P_rep
attribute, else from /parameters f_rep: h5schema.p_rep, docs/physics.md §2).
The reading helpers here (read_run, dem_pb0) are also used by tools/fig3.py.
"""
import argparse
import os
import sys

import numpy as np

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

import h5py  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402

SERIES = ("strain", "wall_position", "phi", "phi_bulk", "P_bottom", "tau", "tau_layer")
PROFILES = ("y_centre", "P", "phi", "v", "frictional_fraction")


def _text(v):
    if isinstance(v, (bytes, np.bytes_)):
        return v.decode("utf-8", "replace").rstrip("\x00")
    if isinstance(v, np.ndarray) and v.shape == ():
        return _text(v[()])
    return v


def attrs(obj):
    """Attributes of an HDF5 object as python scalars / strings."""
    out = {}
    for k, v in obj.attrs.items():
        v = _text(v)
        if isinstance(v, np.ndarray) and v.size == 1:
            v = v.ravel()[0]
        if isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out


def read_run(path):
    """A DEM or model run file as a dict: path, source ("model" | "dem"), params (dict of
    /parameters), P_rep, series {name: value array} and profiles {name: [n_out, n_cells]} for the
    names present. Raises OSError / KeyError for a file without /observables."""
    with h5py.File(path, "r") as f:
        params = attrs(f["parameters"]) if "parameters" in f else {}
        obs = f["observables"]
        src = _text(obs.attrs.get("source", f.attrs.get("source", "dem")))
        run = dict(path=path, source=str(src), params=params, series={}, profiles={},
                   obs_attrs=attrs(obs))
        for name in SERIES:
            if name in obs and "value" in obs[name]:
                run["series"][name] = np.asarray(obs[name]["value"][()], float)
        prof = obs.get("profiles")
        if isinstance(prof, h5py.Group):
            for name in PROFILES:
                if name in prof and "value" in prof[name]:
                    v = np.asarray(prof[name]["value"][()], float)
                    if v.ndim == 2:
                        run["profiles"][name] = v
    run["P_rep"] = S.p_rep(params, run["obs_attrs"])  # f_rep / (6 pi a), io/units.h
    return run


def dem_pb0(run, window=0.5, smooth=5):
    """P_p^b(gamma = 0+) of a run. A model file: its /observables attribute P_bottom_0plus (the
    instantaneous 0+ state). A DEM file: the estimator of tools/pb_early.py and docs/physics.md §9,
    the peak of the smooth-output running mean of P_bottom over 0 < strain <= window, once the
    frictional contact network has formed (the DEM's own P_bottom_0plus attribute is the jump at
    the first output, the viscous response of a still frictionless network). nan without data."""
    attrs = run.get("obs_attrs", {})
    src = attrs.get("source", "")
    src = src.decode() if isinstance(src, bytes) else str(src)
    if src == "model" and "P_bottom_0plus" in attrs:
        return float(attrs["P_bottom_0plus"])
    g, pb = run["series"].get("strain"), run["series"].get("P_bottom")
    if g is None or pb is None:
        return float(attrs.get("P_bottom_0plus", float("nan")))
    return S.pb_peak(g, pb, window, smooth)[0]


def _strain_x(g, logx):
    """Strain coordinates for plotting: on a log axis 0 (the 0+ entry) -> first positive / 3."""
    g = np.asarray(g, float).copy()
    if logx:
        pos = g[g > 0]
        if len(pos):
            g[g <= 0] = pos.min() / 3.0
    return g


def _map(ax, run, norm, logx, title):
    g = run["series"].get("strain")
    Y = run["profiles"].get("y_centre")
    P = run["profiles"].get("P")
    if g is None or Y is None or P is None or len(g) < 2:
        ax.text(0.5, 0.5, "no profiles", transform=ax.transAxes, ha="center")
        return None
    n = min(len(g), len(Y), len(P))
    x = _strain_x(g[:n], logx)
    keep = np.r_[True, np.diff(x) > 0]  # one column per distinct strain
    X = np.repeat(x[keep][:, None], Y.shape[1], axis=1)
    Z = np.clip(P[:n][keep] / run["P_rep"], norm.vmin, norm.vmax)
    im = ax.pcolormesh(X, Y[:n][keep], Z, norm=norm, cmap="RdYlBu_r", shading="gouraud",
                       rasterized=True)
    if Z.max() > 10 and Z.min() < 10:
        ax.contour(X, Y[:n][keep], Z, levels=[10.0], colors="k", linewidths=0.6)
    wall = run["series"].get("wall_position")
    if wall is not None:
        ax.plot(x[:len(wall)], wall[:len(x)], "k-", lw=1.4, label="top wall $H+\\delta H$")
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(r"strain $\gamma$")
    ax.set_ylabel(r"$y/a$")
    ax.set_title(title, loc="left", fontsize=10)
    return im


def _title(run):
    p = run["params"]
    return (r"%s  $H/a$=%g  $\hat P_{ext}$=%g  $J_i$=%g$\to J_f$=%g" %
            (run["source"].upper(), p.get("H", np.nan), p.get("P_hat", np.nan),
             p.get("J_i", np.nan), p.get("J_f", np.nan)) +
            (r"  $\gamma_0$=%g" % p["gamma0"] if run["source"] == "model" and "gamma0" in p
             else ""))


def fig2d(model, dem, prefix, logx=False, dpi=120):
    runs = [r for r in (dem, model) if r is not None]
    zs = [r["profiles"]["P"] / r["P_rep"] for r in runs if "P" in r["profiles"]]
    if not zs:
        return None
    lo = max(min(np.nanmin(z[z > 0]) for z in zs), 1e-3)
    hi = max(np.nanmax(z) for z in zs)
    norm = LogNorm(vmin=lo, vmax=max(hi, lo * 10))
    fig, axes = plt.subplots(1, len(runs), figsize=(6.2 * len(runs), 4.6), squeeze=False)
    im = None
    for ax, r, letter in zip(axes[0], runs, ("b" if dem is not None else "d", "d")):
        im = _map(ax, r, norm, logx, "%s) %s" % (letter, _title(r))) or im
    # a DEM run that has not yet reached the model's strain (one still going): where it is
    g_dem = dem["series"].get("strain") if dem is not None else None
    g_mod = model["series"].get("strain")
    if g_dem is not None and g_mod is not None and len(g_dem) and g_dem[-1] < 0.99 * g_mod[-1]:
        ax = axes[0][-1]
        ax.axvline(g_dem[-1], color="k", lw=1.0, ls="--")
        ax.text(g_dem[-1], 0.02, " DEM so far", transform=ax.get_xaxis_transform(), fontsize=8,
                va="bottom")
    if im is not None:
        cb = fig.colorbar(im, ax=list(axes[0]), shrink=0.9)
        cb.set_label(r"$P_p/P_{rep}$  (contour: 10)")
    out = prefix + "_fig2d.png"
    fig.savefig(out, dpi=dpi)
    rows = []
    for r in runs:
        g, Y, P = (r["series"].get("strain"), r["profiles"].get("y_centre"),
                   r["profiles"].get("P"))
        if g is None or Y is None or P is None:
            continue
        n = min(len(g), len(Y), len(P))
        rows += [(r["source"], g[k], y, v / r["P_rep"]) for k in range(n)
                 for y, v in zip(Y[k], P[k])]
    S.write_figure_csv(prefix + "_fig2d.csv", ["Fig 2b/d: space-time map of P_p/P_rep, one row "
                                               "a profile bin of an output (y: bin centre, a = "
                                               "the small radius)"]
                       + ["%s: %s" % (r["source"], r["path"]) for r in runs],
                       ("series", "strain", "y_over_a", "P_over_Prep"), rows)
    plt.close(fig)
    return out


def fig2c(model, dem, prefix, logx=False, dpi=120):
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 7.0), sharex=True)
    rows, about = [], ["Fig 2c: P_b/P_rep, tau/P_rep and the top wall against strain; tau: "
                       "the model's mu P, the DEM's layer average tau_layer"]
    for r, style in ((model, "line"), (dem, "points")):
        if r is None or "strain" not in r["series"]:
            continue
        x = _strain_x(r["series"]["strain"], logx)
        tag = r["source"]
        # tau: the model's is the layer average of mu P; the DEM's like quantity is the layer
        # average of the particle shear stress (tau_layer), not the top wall's traction (tau),
        # which is far lower (docs/physics.md §10)
        tau = "tau_layer" if r["source"] != "model" and "tau_layer" in r["series"] else "tau"
        g = r["series"]["strain"]
        col = lambda name: (r["series"][name] if name in r["series"]
                            else np.full(len(g), np.nan))
        pb, tv, w = col("P_bottom"), col(tau), col("wall_position")
        ph, pbk = col("phi"), col("phi_bulk")
        n = min(len(g), len(pb), len(tv), len(w), len(ph), len(pbk))
        rows += [(tag, g[k], pb[k] / r["P_rep"], tv[k] / r["P_rep"], w[k], w[k] - w[0], ph[k],
                  pbk[k]) for k in range(n)]
        about.append("%s: %s (tau column: %s)" % (tag, r["path"], tau))
        for name, col, lab in (("P_bottom", "#7b2f9e", r"$P_p^b$"), (tau, "#d62728", r"$\tau$")):
            v = r["series"].get(name)
            if v is None:
                continue
            if style == "line":
                a1.plot(x, v / r["P_rep"], "-", color=col, lw=1.6, label="%s %s" % (lab, tag))
            else:
                a1.plot(x, v / r["P_rep"], "o", color=col, ms=3, mfc="none",
                        label="%s %s" % (lab, tag))
        w = r["series"].get("wall_position")
        if w is not None:
            a2.plot(x, w - w[0], "-" if style == "line" else "o", color="k", lw=1.4, ms=3,
                    mfc="none", label=tag)
    # the constant-volume prediction: the flow rules' pressure at J_f and the starting phi
    cv = float(model.get("obs_attrs", {}).get("P_constant_volume", np.nan))
    if np.isfinite(cv):
        a1.axhline(cv / model["P_rep"], color="#2ca02c", lw=1.2, ls="--",
                   label=r"constant volume $P$")
    elif cv == np.inf:  # a legend entry, not free text (which the legend can cover)
        a1.plot([], [], " ", label="constant volume: no flowing state\n(the flow rules shear-jam)")
    about += ["P_ext/P_rep = %s" % S.csv_cell(float(model["params"].get("P_hat", np.nan))),
              "model constant-volume P/P_rep = %s" % S.csv_cell(float(cv / model["P_rep"]))]
    S.write_figure_csv(prefix + "_fig2c.csv", about,
                       ("series", "strain", "P_bottom_over_Prep", "tau_over_Prep",
                        "wall_position_over_a", "dH_over_a", "phi", "phi_bulk"), rows)
    a1.set_yscale("log")
    a1.set_ylabel(r"stress $/P_{rep}$")
    a1.axhline(model["params"].get("P_hat", np.nan), color="0.5", lw=0.8, ls=":",
               label=r"$P_{ext}/P_{rep}$")
    a1.legend(fontsize=8)
    a1.set_title("c) " + _title(model), loc="left", fontsize=9)
    a2.set_ylabel(r"top-wall displacement $\delta H/a$")
    a2.set_xlabel(r"strain $\gamma$")
    a2.legend(fontsize=8)
    for a in (a1, a2):
        if logx:
            a.set_xscale("log")
        a.grid(alpha=0.25)
    fig.tight_layout()
    out = prefix + "_fig2c.png"
    fig.savefig(out, dpi=dpi)
    plt.close(fig)
    return out


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("model")
    ap.add_argument("prefix")
    ap.add_argument("--dem", default=None, help="DEM run file of the same conditions")
    ap.add_argument("--log", action="store_true", help="logarithmic strain axis")
    ap.add_argument("--dpi", type=int, default=120)
    a = ap.parse_args(argv)
    try:
        model = read_run(a.model)
        dem = read_run(a.dem) if a.dem else None
    except (OSError, KeyError) as e:
        print("plot_model.py: %s" % e, file=sys.stderr)
        return 2
    for out in (fig2d(model, dem, a.prefix, a.log, a.dpi), fig2c(model, dem, a.prefix, a.log,
                                                                   a.dpi)):
        if out:
            print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
