#!/usr/bin/python3
"""Open a run's 3D H5MD view (OUT.h5md, io/h5md_view.h) with MDAnalysis and check it against
the run file read with h5py.

    tools/check_mdanalysis.py RUN.h5 [VIEW.h5md]

Checks, frame by frame: the number of frames and particles; positions (x, y from the run file,
z = 0); velocities; time; the box (l_x, l_y from the run file's edges, l_z = 2 a_max, right
angles); and, with h5py on the view, the spins mapped to z (angular_velocity, nonaffine_omega),
the non-affine velocity, radius and the box's dimension and boundary. MDAnalysis keeps
coordinates in float32, so positions compare to 1e-6 of the box size. Prints one line per
failed check; exit status 0 when all pass, 1 otherwise, 2 on bad arguments.
"""
import os
import sys
import warnings

import h5py
import numpy as np

# MDAnalysis 2.4 imports the deprecated xdrlib and makes its own DeprecationWarnings loud while
# importing: collect them instead of printing
with warnings.catch_warnings(record=True):
    import MDAnalysis as mda


def main(argv):
    if len(argv) not in (2, 3):
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 2
    run = argv[1]
    view = argv[2] if len(argv) == 3 else (run[:-3] if run.endswith(".h5") else run) + ".h5md"
    for p in (run, view):
        if not os.path.isfile(p):
            print("check_mdanalysis: no file %s" % p, file=sys.stderr)
            return 2
    bad = []

    def need(ok, what):
        if not ok:
            bad.append(what)

    m = h5py.File(run, "r")
    v = h5py.File(view, "r")
    P = m["particles/all"]
    nf, n = P["position/value"].shape[:2]
    if nf == 0:
        print("check_mdanalysis: %s: no frames yet (MDAnalysis cannot open an empty trajectory)" % view)
        return 1
    u = mda.Universe.empty(n, trajectory=False)
    u.load_new(view, format="H5MD", convert_units=False)
    need(u.trajectory.n_frames == nf, "frames: %d, run file has %d" % (u.trajectory.n_frames, nf))
    need(len(u.atoms) == n, "atoms: %d, run file has %d" % (len(u.atoms), n))
    amax = float(np.max(P["radius"][()]))
    edges = P["box/edges/value"][()]
    for ts in u.trajectory:
        k = ts.frame
        x = P["position/value"][k]
        vel = P["velocity/value"][k]
        scale = max(1.0, float(np.max(edges[k])))
        need(np.max(np.abs(ts.positions[:, :2] - x)) <= 1e-6 * scale, "frame %d: positions differ" % k)
        need(np.all(ts.positions[:, 2] == 0.0), "frame %d: z is not 0" % k)
        vs = max(1.0, float(np.max(np.abs(vel))))
        need(np.max(np.abs(ts.velocities[:, :2] - vel)) <= 1e-6 * vs, "frame %d: velocities differ" % k)
        need(np.all(ts.velocities[:, 2] == 0.0), "frame %d: v_z is not 0" % k)
        t = float(P["position/time"][k])
        need(abs(ts.time - t) <= 1e-6 * max(1.0, abs(t)), "frame %d: time %g, run file %g" % (k, ts.time, t))
        want = np.array([edges[k][0], edges[k][1], 2 * amax, 90, 90, 90])
        need(np.allclose(ts.dimensions, want, rtol=1e-6), "frame %d: box %s, expected %s" % (k, ts.dimensions, want))
    V = v["particles/all"]
    for name in ("angular_velocity", "nonaffine_omega"):
        w = V[name + "/value"][()]
        need(w.shape == (nf, n, 3), "%s: shape %s" % (name, w.shape))
        need(np.array_equal(w[:, :, 2], P[name + "/value"][()]) and not np.any(w[:, :, :2]),
             "%s: not (0, 0, w)" % name)
    na = V["nonaffine_velocity/value"][()]
    need(np.array_equal(na[:, :, :2], P["nonaffine_velocity/value"][()]) and not np.any(na[:, :, 2]),
         "nonaffine_velocity: not (u, v, 0)")
    need(np.array_equal(V["radius"][()], P["radius"][()]), "radius differs")
    need(int(V["box"].attrs["dimension"]) == 3, "box dimension is not 3")
    bnd = [b.decode() if isinstance(b, bytes) else str(b) for b in V["box"].attrs["boundary"]]
    geom = P["box"].attrs["geometry"]
    geom = geom.decode() if isinstance(geom, bytes) else str(geom)
    want = ["periodic", "none" if geom == "walls" else "periodic", "none"]
    need(bnd == want, "box boundary %s, expected %s" % (bnd, want))
    need("observables" not in v, "the view has /observables (MDAnalysis would read them per frame)")
    for b in bad:
        print("check_mdanalysis: %s: %s" % (view, b))
    if not bad:
        print("check_mdanalysis: %s: %d frames x %d particles, all checks ok" % (view, nf, n))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
