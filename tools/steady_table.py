#!/usr/bin/python3
"""Table of steady walls runs and the fit of f = exp(-A / P_hat) (docs/physics.md §7).

usage: tools/steady_table.py RUN.h5 [RUN.h5 ...]

Each RUN.h5 is a `mode = steady` walls run; its /observables/steady averages (strains after
steady_from * strain_end) give one row: J, P_hat, frictional fraction, phi (over the gap),
phi_bulk, mu = tau_layer / P_mean, P_bottom / P_ext, largest overlap. Then, at each J, A of
f = exp(-A / P_hat) is fitted two ways:
  * least squares in f over every point (golden-section search on A in [1e-3, 1e3]);
  * the mean of the point estimates A_k = -P_hat ln f over the points with 0.02 < f < 0.98,
    where f is resolved by the finite number of contacts.
Markdown on stdout. Exits 2 (one line on stderr) for a missing file or a file that is not a
steady walls run.
"""
import math
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402


def row(path):
    try:
        f = h5py.File(path, "r")
    except OSError as e:
        sys.exit(print(f"steady_table: {path}: cannot open ({e})", file=sys.stderr) or 2)
    with f:
        prm = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f["/parameters"].attrs.items()}
        if str(prm.get("mode")) != "steady" or str(prm.get("geometry")) != "walls" or "/observables/steady" not in f:
            print(f"steady_table: {path}: not a steady walls run", file=sys.stderr)
            sys.exit(2)
        st = f["/observables/steady"].attrs
        g = f["/observables/strain/value"][:]
        sel = g >= float(prm["steady_from"]) * float(prm["strain_end"])
        ov = float(np.max(f["/observables/max_overlap/value"][:][sel])) if sel.any() else math.nan
        P_ext = S.p_ext(prm, f["/observables"].attrs)  # P_hat f_rep / (6 pi), io/units.h
        return dict(J=float(prm["J"]), P_hat=float(prm["P_hat"]), kn=float(prm["kn"]), kt=float(prm["kt"]),
                    frac=float(st["frictional_fraction"]), frac_std=float(st["frictional_fraction_std"]),
                    phi=float(st["phi"]), phi_bulk=float(st.get("phi_bulk", math.nan)),
                    mu=float(st["mu"]), mu_std=float(st["mu_std"]),
                    Pb=float(st["P_bottom"]) / P_ext, overlap=ov, strain=float(prm["strain_end"]),
                    status=str(f["/observables"].attrs.get("status", b"").decode()
                               if isinstance(f["/observables"].attrs.get("status", b""), bytes)
                               else f["/observables"].attrs.get("status", "")))


def fit_lsq(P, f):
    """A minimising sum (f - exp(-A / P))^2 over A in [1e-3, 1e3] (h5schema.minimise_log)."""
    return S.minimise_log(lambda A: float(np.sum((f - np.exp(-A / P)) ** 2)), 1e-3, 1e3,
                          n_grid=400, iters=80)[0]


def main(paths):
    if not paths:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        sys.exit(2)
    rows = sorted((row(p) for p in paths), key=lambda r: (r["J"], r["P_hat"]))
    print("| J | P_hat | kn | kt | frictional fraction | phi (gap) | phi_bulk | mu | P_b/P_ext | max overlap | A_k = -P_hat ln f |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        Ak = -r["P_hat"] * math.log(r["frac"]) if 0 < r["frac"] < 1 else math.nan
        print(f"| {r['J']:g} | {r['P_hat']:g} | {r['kn']:g} | {r['kt']:g} | {r['frac']:.4f} ± {r['frac_std']:.4f} | "
              f"{r['phi']:.4f} | {r['phi_bulk']:.4f} | {r['mu']:.3f} ± {r['mu_std']:.3f} | {r['Pb']:.3f} | "
              f"{r['overlap']:.4f} | {Ak:.2f} |")
    print()
    for J in sorted({r["J"] for r in rows}):
        sub = [r for r in rows if r["J"] == J]
        P = np.array([r["P_hat"] for r in sub])
        f = np.array([r["frac"] for r in sub])
        A_lsq = fit_lsq(P, f)
        mid = [(-p * math.log(x)) for p, x in zip(P, f) if 0.02 < x < 0.98]
        A_mid = float(np.mean(mid)) if mid else math.nan
        print(f"J = {J:g}: A (least squares in f, {len(sub)} points) = {A_lsq:.3f}; "
              f"A (mean of -P_hat ln f over {len(mid)} points with 0.02 < f < 0.98) = {A_mid:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
