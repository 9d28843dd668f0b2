#!/usr/bin/python3
"""Scan the continuum model's 0+ solution over a grid of conditions: every sweep in H must solve
and give a P_b(0+) that moves monotonically away from P_ext as H grows.

usage: model_scan.py [--bin build/shearjam] [--config configs/model_fig3c.ini]
                     [--rules paper,FILE ...] [--gamma0 G] [--P-hat 0.2,0.75]
                     [--phi flow,0.8176,0.82] [--J-f 0.0012,...] [--H 10:3200:40] [--tmp DIR]

The 0+ problem can have three solutions where the frictional transition comes close to the
layer's phi (docs/physics.md §9 "Which solution at 0+"). The model takes the one whose bottom
pressure is nearest P_ext, so P_b(0+) cannot decrease with H (or, in a compacting layer, increase);
a sweep that breaks this has landed on another solution somewhere. For each combination of flow
rules (`paper`: the model's built-in SM2 constants with the config's gamma0; else a flow-rule
file, e.g. out/figures/flowrules_fit.ini, with --gamma0 if given), P_hat, starting phi (`flow`: the flow rule's phi at
J_i) and J_f, one `shearjam model --sweep H` over a geometric H grid (H_min:H_max:count) is run
and both branches (frictional, frictionless) are checked. One line per sweep that fails (a solve
that failed, or the number of steps against the monotone direction); a summary line last.
Exit 0 when every sweep passes, 1 when one fails, 2 on bad input.
"""
import argparse
import os
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402

J_F = "0.0012,0.0015,0.002,0.003,0.005,0.01,0.1,1"


def h_grid(text):
    try:
        lo, hi, n = text.split(":")
        lo, hi, n = float(lo), float(hi), int(n)
    except ValueError:
        lo = hi = n = 0
    if not (0 < lo < hi and n >= 2):
        return None
    return np.geomspace(lo, hi, n)


def check(p, P_ext):
    """(failed solves, steps against the direction away from P_ext) of one branch's sweep."""
    bad = int(np.isnan(p).sum())
    q = p[np.isfinite(p)]
    if q.size < 2:
        return bad, 0
    sign = np.sign(np.median(q) - P_ext) or 1.0
    d = np.diff(q) * sign
    return bad, int((d < -1e-9 * np.abs(q[1:])).sum())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="build/shearjam")
    ap.add_argument("--config", default="configs/model_fig3c.ini")
    ap.add_argument("--rules", default="paper")
    ap.add_argument("--gamma0", type=float, default=None)
    ap.add_argument("--P-hat", dest="P_hat", default="0.2,0.75")
    ap.add_argument("--phi", default="flow,0.8176,0.82")
    ap.add_argument("--J-f", dest="J_f", default=J_F)
    ap.add_argument("--H", default="10:3200:40")
    ap.add_argument("--tmp", default=None)
    a = ap.parse_args()
    H = h_grid(a.H)
    if H is None:
        print("model_scan.py: --H %s: need H_min:H_max:count with 0 < H_min < H_max, count >= 2"
              % a.H, file=sys.stderr)
        return 2
    for path, what in ((a.bin, "binary"), (a.config, "config")):
        if not os.path.isfile(path):
            print("model_scan.py: %s: no such %s" % (path, what), file=sys.stderr)
            return 2
    rules = [r for r in a.rules.split(",") if r]
    for r in rules:
        if r != "paper" and not os.path.isfile(r):
            print("model_scan.py: --rules %s: no such flow-rule file" % r, file=sys.stderr)
            return 2
    lists = {}
    for key in ("P_hat", "J_f"):
        try:
            lists[key] = [float(t) for t in getattr(a, key).split(",") if t.strip()]
        except ValueError:
            lists[key] = []
        if not lists[key] or min(lists[key]) <= 0:
            print("model_scan.py: --%s %s: need a comma list of positive numbers"
                  % (key.replace("_", "-"), getattr(a, key)), file=sys.stderr)
            return 2
    phis = []
    for t in a.phi.split(","):
        try:
            phis.append(None if t == "flow" else float(t))
        except ValueError:
            print("model_scan.py: --phi %s: need `flow` or numbers" % a.phi, file=sys.stderr)
            return 2
    sweep_H = ",".join("%.4g" % h for h in H)  # the key's value is at most 255 characters
    n = failed = 0
    with tempfile.TemporaryDirectory(dir=a.tmp) as tmp:
        out = os.path.join(tmp, "scan.h5")
        for r in rules:
            base = [] if r == "paper" else ["--set", "flowrules=" + r]
            if r != "paper" and a.gamma0 is not None:
                base += ["--set", "gamma0=%.17g" % a.gamma0]
            for ph in lists["P_hat"]:
                for phi in phis:
                    for jf in lists["J_f"]:
                        sets = base + ["--sweep", "H", "--set", "P_hat=%.17g" % ph,
                                       "--set", "J_f=%.17g" % jf, "--set", "sweep_H=" + sweep_H]
                        if phi is not None:
                            sets += ["--set", "phi_init=%.17g" % phi]
                        what = "rules %s P_hat %g phi %s J_f %g" % (
                            r, ph, "flow" if phi is None else "%g" % phi, jf)
                        n += 1
                        try:
                            S.run_model(a.bin, a.config, sets, out)
                        except S.ModelFailed as e:
                            # the sweep writes its file even when a case fails (exit 3)
                            if not os.path.isfile(out):
                                print("%s: %s" % (what, str(e).split(out + ": ", 1)[-1]))
                                failed += 1
                                continue
                        with h5py.File(out, "r") as f:
                            # P_rep = f_rep / (6 pi a), a = 1 (docs/physics.md §2)
                            f_rep = float(f["parameters"].attrs.get("f_rep", 1.0))
                            P_ext = ph * f_rep / (6 * np.pi)
                            rows = []
                            for br in ("frictional", "frictionless"):
                                bad, back = check(f["sweep/%s/P_bottom_0plus" % br][:], P_ext)
                                if bad or back:
                                    rows.append("%s: %d failed, %d steps back" % (br, bad, back))
                        os.remove(out)
                        if rows:
                            failed += 1
                            print("%s: %s" % (what, "; ".join(rows)))
    print("model_scan.py: %d sweeps of %d H (%g to %g), %d failed" % (n, len(H), H[0], H[-1],
                                                                      failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
