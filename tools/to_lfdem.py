#!/usr/bin/python3
"""Write a frame of a Lees-Edwards run as an LF_DEM configuration file (README "From LF_DEM").

    tools/to_lfdem.py RUN.h5 OUT.dat [--frame K]

The inverse of `system.init = OUT.dat`: the two header lines LF_DEM's generator writes
(`# np1 np2 vf lx ly lz vf1 vf2 dispx dispy`, then `#` and the values), then `x y z radius` per
particle in particle-id order, with our x-y plane as LF_DEM's x-z plane (y = 0, ly = 0: a 2D
configuration), lengths in small radii (both codes), dispx = the Lees-Edwards offset of the
frame. np1 / np2 count the small / large particles and vf, vf1, vf2 are the area fractions.
Numbers are written with 17 significant digits, so reading the file back gives the frame's
positions exactly. Frame K defaults to -1 (the last). Walls runs are refused (LF_DEM's
Lees-Edwards format has no frozen walls). Exit status 0, or 2 with one line on bad input.
"""
import math
import os
import sys

import h5py
import numpy as np


def fail(msg):
    print("to_lfdem: " + msg, file=sys.stderr)
    sys.exit(2)


def main(argv):
    args = [a for a in argv[1:]]
    frame = -1
    if "--frame" in args:
        k = args.index("--frame")
        if k + 1 >= len(args):
            fail("--frame needs a value")
        try:
            frame = int(args[k + 1])
        except ValueError:
            fail("--frame %s is not an integer" % args[k + 1])
        del args[k:k + 2]
    if len(args) != 2:
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    run, out = args
    if not os.path.isfile(run):
        fail("no file %s" % run)
    try:
        f = h5py.File(run, "r")
    except OSError as e:
        fail("%s: not an HDF5 file (%s)" % (run, e))
    P = f.get("particles/all")
    if P is None or "position" not in P:
        fail("%s: no particle frames (/particles/all/position)" % run)
    geom = P["box"].attrs.get("geometry", b"")
    geom = geom.decode() if isinstance(geom, bytes) else str(geom)
    if geom != "lees_edwards":
        fail("%s: geometry %s: only Lees-Edwards frames map onto LF_DEM's format" % (run, geom or "?"))
    nf = P["position/value"].shape[0]
    if not -nf <= frame < nf:
        fail("%s: frame %d out of range (%d frames)" % (run, frame, nf))
    x = P["position/value"][frame]
    a = P["radius"][()]
    lx, ly = (float(v) for v in P["box/edges/value"][frame])
    shift = float(P["box/le_shift/value"][frame])
    small = np.isclose(a, a.min())
    area = math.pi * a ** 2
    box = lx * ly
    vf1, vf2 = area[small].sum() / box, area[~small].sum() / box
    with open(out + ".tmp", "w") as o:
        o.write("# np1 np2 vf lx ly lz vf1 vf2 dispx dispy\n")
        o.write("# %d %d %.17g %.17g 0 %.17g %.17g %.17g %.17g 0\n"
                % (small.sum(), (~small).sum(), vf1 + vf2, lx, ly, vf1, vf2, shift))
        for k in range(len(a)):
            o.write("%.17g 0 %.17g %.17g\n" % (x[k, 0], x[k, 1], a[k]))
    os.replace(out + ".tmp", out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
