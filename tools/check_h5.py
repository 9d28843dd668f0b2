#!/usr/bin/python3
"""Validate a shearjam HDF5 output file against the documented layout (tools/h5schema.py).

usage: check_h5.py FILE.h5 [--all] [--quiet]
       check_h5.py --selftest DIR

Prints "ok" and exits 0 when the file is valid; otherwise prints the first problem (every
problem with --all) as "FILE: problem" and exits 1 (also when the file cannot be opened).
--selftest writes synthetic files into DIR, checks that they pass and that broken copies of
them (one defect each) fail; exits 1 if the checker misses a defect or rejects a good file.

Rules (DEM = /observables@source "dem", MODEL = "model"):
  * /h5md with attribute version = [1, 1]; /parameters with f_rep > 0, and for DEM geometry in
    {walls, lees_edwards}, mode in {transient, steady, solve}, n_particles >= 1, n_bins >= 1;
    /provenance with git, compiler, flags, host, date.
  * every series group {step, time, value}: step integer [n], time float [n], value [n, ...];
    unit attributes on time and value; step and time non-decreasing; every series and profile
    of a run segment has the same steps as its strain series (profile row k <-> strain[k]);
    strain non-decreasing; core series finite.
  * /observables attributes P_rep and P_ext (optional: files written before io/units.h lack
    them): P_rep = f_rep / (6 pi a) of /parameters (the small-radius convention, docs/physics.md
    §2), P_ext finite and >= 0, = P_hat P_rep for walls files (0 for Lees-Edwards).
  * DEM: all DEM series (phi_bulk included; wall_position only for walls); /observables/prep
    with the same series when mode = transient; profiles y_centre, P, P_force_balance, sigma_xy, phi,
    frictional_fraction of shape [n_out, n_bins]. MODEL: strain, wall_position, phi, P_bottom
    and profiles y_centre, P (all model profiles of one shape).
  * y_centre rows increasing, inside [0, wall_position] for walls (LE files store l_y as
    wall_position; it is not checked against y_centre there).
  * /particles/all (optional): position, velocity [n_frames, N, 2], angle, frictional
    [n_frames, N] with the same steps, frictional in {0, 1, 2}; radius [N] > 0 with unit;
    kind [N] in {0, 1, 2} with n_particles mobile ones (walls: both wall kinds present; LE:
    none); box/edges [2] (or a series [n_frames, 2]) with boundary [periodic, none] (walls) or
    [periodic, periodic] (LE); box/wall_top series [n_frames] for walls.
  * mode = solve (sim/run.c run_solve_mode): one particle frame with nonaffine_velocity
    [1, N, 2] and nonaffine_omega [1, N] series of the same step; /solve with the solver
    attributes (solver_path cholmod or pcg), pairs/{i, j, contact_state, h, dist [n_pairs];
    normal, force_total, force_spring [n_pairs, 2]} with units, ids in [0, N) and i < j, unit
    normals, finite values; stress/{contact, lubrication, dashpot, pairs, drag} [2, 2] in
    F_u/a with pairs = contact + lubrication + dashpot.
"""
import math
import os
import shutil
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import h5schema as S  # noqa: E402

h5py = S.h5py


class Problems(Exception):
    pass


class Checker:
    def __init__(self, stop_first=True):
        self.stop_first = stop_first
        self.problems = []

    def fail(self, msg):
        self.problems.append(msg)
        if self.stop_first:
            raise Problems(msg)

    def need(self, cond, msg):
        if not cond:
            self.fail(msg)
        return bool(cond)

    # -- pieces -------------------------------------------------------------------------------
    def series(self, group, name, where, extra_shape=None, n=None, steps=None, finite=False):
        """Check one {step,time,value} group; return (steps, value) or (None, None)."""
        path = "%s/%s" % (where, name)
        if not self.need(name in group and isinstance(group[name], h5py.Group),
                         "%s: missing series group" % path):
            return None, None
        g = group[name]
        for d in ("step", "time", "value"):
            if not self.need(d in g and isinstance(g[d], h5py.Dataset),
                             "%s: missing dataset %s" % (path, d)):
                return None, None
        st, tm, va = g["step"], g["time"], g["value"]
        ok = self.need(st.ndim == 1 and st.dtype.kind in "iu",
                       "%s/step: must be an integer 1-D dataset (is %s %s)"
                       % (path, st.dtype, st.shape))
        ok &= self.need(tm.ndim == 1 and tm.dtype.kind == "f",
                        "%s/time: must be a float 1-D dataset (is %s %s)"
                        % (path, tm.dtype, tm.shape))
        if not ok:
            return None, None
        self.need(va.ndim >= 1 and va.shape[0] == st.shape[0] == tm.shape[0],
                  "%s: lengths differ: step %d, time %d, value %s"
                  % (path, st.shape[0], tm.shape[0], va.shape))
        self.need("unit" in va.attrs, "%s/value: missing unit attribute" % path)
        self.need("unit" in tm.attrs, "%s/time: missing unit attribute" % path)
        if extra_shape is not None:
            self.need(tuple(va.shape[1:]) == tuple(extra_shape),
                      "%s/value: shape %s, expected [n%s]"
                      % (path, va.shape, "".join(", %d" % e for e in extra_shape)))
        if n is not None:
            self.need(va.shape[0] == n, "%s: %d entries, expected %d (as strain)"
                      % (path, va.shape[0], n))
        s = st[()]
        t = tm[()]
        self.need(np.all(np.diff(s) >= 0), "%s/step: not non-decreasing" % path)
        self.need(np.all(np.isfinite(t)), "%s/time: non-finite entries" % path)
        self.need(np.all(np.diff(t) >= 0), "%s/time: not non-decreasing" % path)
        if steps is not None and len(s) == len(steps):
            self.need(np.array_equal(s, steps),
                      "%s/step: differs from the strain series' steps" % path)
        v = va[()]
        if finite:
            self.need(np.all(np.isfinite(v)), "%s/value: non-finite entries" % path)
        return s, v

    def segment(self, obs, where, source, geometry, n_bins, require_profiles=True):
        """One run segment (/observables or /observables/prep)."""
        steps, strain = self.series(obs, "strain", where, extra_shape=(), finite=True)
        if strain is None:
            return
        n = len(strain)
        self.need(n >= 1, "%s/strain: empty" % where)
        self.need(np.all(np.diff(strain) >= 0), "%s/strain: not non-decreasing" % where)
        if source == "dem":
            required = list(S.DEM_REQUIRED_SERIES)
            if geometry == "walls":
                required += S.WALLS_ONLY_SERIES
        else:
            required = list(S.MODEL_REQUIRED_SERIES)
        core = {"wall_position", "phi", "phi_bulk", "tau", "P_bottom", "P_mean"}
        for name in required:
            if name != "strain":
                self.series(obs, name, where, extra_shape=(), n=n, steps=steps,
                            finite=name in core)
        # any further series present must be consistent too
        for name, g in obs.items():
            if name in ("prep", "profiles") or name in required or not isinstance(g, h5py.Group):
                continue
            if "value" in g:
                self.series(obs, name, where, n=n, steps=steps)
        wall = None
        if "wall_position" in obs and "value" in obs["wall_position"]:
            wall = obs["wall_position/value"][()]
        if "profiles" not in obs:
            self.need(not require_profiles, "%s/profiles: missing group" % where)
            return
        pg = obs["profiles"]
        names = list(S.DEM_PROFILES) if source == "dem" else ["y_centre", "P"]
        shape = None
        for name in names:
            s, v = self.series(pg, name, where + "/profiles", n=n, steps=steps,
                               finite=name in ("y_centre", "P"))
            if v is None:
                continue
            if not self.need(v.ndim == 2, "%s/profiles/%s/value: must be [n_out, n_bins], is %s"
                             % (where, name, v.shape)):
                continue
            if shape is None:
                shape = v.shape
                if source == "dem" and n_bins is not None:
                    self.need(v.shape[1] == n_bins,
                              "%s/profiles/%s/value: %d bins, /parameters n_bins = %d"
                              % (where, name, v.shape[1], n_bins))
            self.need(v.shape == shape, "%s/profiles/%s/value: shape %s differs from %s"
                      % (where, name, v.shape, shape))
            if name == "y_centre" and v.shape[0] == n:
                self.need(v.shape[1] < 2 or np.all(np.diff(v, axis=1) > 0),
                          "%s/profiles/y_centre: rows not increasing" % where)
                if wall is not None and len(wall) == n and geometry == "walls":
                    tol = 1e-6 * max(1.0, float(np.nanmax(np.abs(wall))))
                    self.need(np.all(v >= -tol) and np.all(v <= wall[:, None] + tol),
                              "%s/profiles/y_centre: outside [0, wall_position]" % where)
        for name, g in pg.items():  # extra profiles: same shape and steps
            if name in names or not isinstance(g, h5py.Group):
                continue
            s, v = self.series(pg, name, where + "/profiles", n=n, steps=steps)
            if v is not None and shape is not None:
                self.need(v.shape == shape, "%s/profiles/%s/value: shape %s differs from %s"
                          % (where, name, v.shape, shape))

    def particles(self, f, geometry, n_particles):
        pa = f["particles"].get("all")
        if not self.need(isinstance(pa, h5py.Group), "/particles/all: missing group"):
            return
        where = "/particles/all"
        if not self.need("position" in pa, "%s/position: missing" % where):
            return
        s0, pos = self.series(pa, "position", where)
        if pos is None:
            return
        if not self.need(pos.ndim == 3 and pos.shape[2] == 2,
                         "%s/position/value: must be [n_frames, N, 2], is %s"
                         % (where, pos.shape)):
            return
        nf, N = pos.shape[0], pos.shape[1]
        for name, (extra, _unit) in S.PARTICLE_SERIES.items():
            if name == "position":
                continue
            s, v = self.series(pa, name, where, extra_shape=(N,) + extra, n=nf, steps=s0)
            if name == "frictional" and v is not None:
                self.need(np.all(np.isin(v, (0, 1, 2))),
                          "%s/frictional/value: entries outside {0, 1, 2}" % where)
        self.need(np.all(np.isfinite(pos)), "%s/position/value: non-finite entries" % where)
        if self.need("radius" in pa and isinstance(pa["radius"], h5py.Dataset),
                     "%s/radius: missing dataset" % where):
            r = pa["radius"]
            self.need(r.shape == (N,), "%s/radius: shape %s, expected (%d,)" % (where, r.shape, N))
            self.need("unit" in r.attrs, "%s/radius: missing unit attribute" % where)
            self.need(np.all(r[()] > 0), "%s/radius: non-positive radii" % where)
        if self.need("kind" in pa and isinstance(pa["kind"], h5py.Dataset),
                     "%s/kind: missing dataset" % where):
            k = pa["kind"]
            if self.need(k.shape == (N,) and k.dtype.kind in "iu",
                         "%s/kind: must be integer (%d,), is %s %s" % (where, N, k.dtype, k.shape)):
                kv = k[()]
                self.need(np.all(np.isin(kv, (0, 1, 2))), "%s/kind: entries outside {0, 1, 2}"
                          % where)
                if n_particles is not None:
                    self.need(int(np.sum(kv == 0)) == n_particles,
                              "%s/kind: %d mobile particles, /parameters n_particles = %d"
                              % (where, int(np.sum(kv == 0)), n_particles))
                if geometry == "walls":
                    self.need(np.any(kv == 1) and np.any(kv == 2),
                              "%s/kind: walls geometry without bottom (1) and top (2) wall "
                              "particles" % where)
                elif geometry == "lees_edwards":
                    self.need(not np.any(kv != 0), "%s/kind: wall particles in a Lees-Edwards "
                              "file" % where)
        if not self.need("box" in pa and isinstance(pa["box"], h5py.Group),
                         "%s/box: missing group" % where):
            return
        box = pa["box"]
        if self.need("edges" in box, "%s/box/edges: missing" % where):
            e = box["edges"]
            if isinstance(e, h5py.Group):
                _, ev = self.series(box, "edges", where + "/box", extra_shape=(2,), n=nf)
            else:
                self.need(e.shape == (2,), "%s/box/edges: shape %s, expected (2,)"
                          % (where, e.shape))
                self.need("unit" in e.attrs, "%s/box/edges: missing unit attribute" % where)
                ev = e[()]
            if ev is not None:
                self.need(np.all(np.asarray(ev) > 0), "%s/box/edges: non-positive" % where)
        bnd = None
        if "boundary" in box.attrs:
            bnd = S.as_str_list(box.attrs["boundary"])
        elif "edges" in box and "boundary" in box["edges"].attrs:
            bnd = S.as_str_list(box["edges"].attrs["boundary"])
        if self.need(bnd is not None, "%s/box: missing boundary attribute" % where):
            want = {"walls": ["periodic", "none"],
                    "lees_edwards": ["periodic", "periodic"]}.get(geometry)
            if want:
                self.need(bnd == want, "%s/box: boundary %s, expected %s for %s"
                          % (where, bnd, want, geometry))
        if geometry == "walls":
            self.series(box, "wall_top", where + "/box", extra_shape=(), n=nf, steps=s0,
                        finite=True)

    # -- whole file ---------------------------------------------------------------------------
    def check(self, path):
        try:
            f = h5py.File(path, "r")
        except (OSError, IOError) as e:
            self.fail("cannot open as HDF5 (%s)" % e)
            return
        with f:
            if self.need("h5md" in f, "/h5md: missing group"):
                v = f["h5md"].attrs.get("version")
                self.need(v is not None and list(np.ravel(v)) == [1, 1],
                          "/h5md: version attribute must be [1, 1] (is %s)" % (v,))
            params = {}
            if self.need("parameters" in f, "/parameters: missing group"):
                params = S.attrs_dict(f["parameters"])
            if self.need("provenance" in f, "/provenance: missing group"):
                for k in ("git", "compiler", "flags", "host", "date"):
                    self.need(k in f["provenance"].attrs, "/provenance: missing attribute %s" % k)
            if "sweep" in f and "observables" not in f:
                self.sweep(f["sweep"])
                return
            if not self.need("observables" in f, "/observables: missing group"):
                return
            obs = f["observables"]
            source = S.as_str(obs.attrs.get("source", "")) or None
            self.need(source in ("dem", "model"),
                      "/observables: attribute source must be dem or model (is %r)" % source)
            source = source or "dem"
            fr = params.get("f_rep")
            fr_ok = self.need(isinstance(fr, (int, float)) and fr > 0,
                              "/parameters: f_rep missing or not positive (%r)" % (fr,))
            geometry = S.as_str(params.get("geometry", ""))
            if fr_ok:
                self.scales(obs, params, geometry)
            mode = S.as_str(params.get("mode", ""))
            n_particles = params.get("n_particles")
            n_bins = params.get("n_bins")
            if source == "dem":
                self.need(geometry in ("walls", "lees_edwards"),
                          "/parameters: geometry must be walls or lees_edwards (is %r)" % geometry)
                self.need(mode in ("transient", "steady", "solve"),
                          "/parameters: mode must be transient, steady or solve (is %r)" % mode)
                self.need(isinstance(n_particles, int) and n_particles >= 1,
                          "/parameters: n_particles missing or < 1 (%r)" % (n_particles,))
                self.need(isinstance(n_bins, int) and n_bins >= 1,
                          "/parameters: n_bins missing or < 1 (%r)" % (n_bins,))
            n_particles = n_particles if isinstance(n_particles, int) else None
            n_bins = n_bins if isinstance(n_bins, int) else None
            self.segment(obs, "/observables", source, geometry, n_bins)
            if source == "dem" and mode == "transient":
                if self.need("prep" in obs and isinstance(obs["prep"], h5py.Group),
                             "/observables/prep: missing (mode transient)"):
                    self.segment(obs["prep"], "/observables/prep", source, geometry, n_bins,
                                 require_profiles=False)
            elif "prep" in obs:
                self.segment(obs["prep"], "/observables/prep", source, geometry, n_bins,
                             require_profiles=False)
            if "particles" in f:
                self.particles(f, geometry if source == "dem" else None, n_particles)
            if source == "dem" and mode == "solve":
                self.solve(f)

    def scales(self, obs, params, geometry):
        """/observables attributes P_rep, P_ext (when present) against /parameters."""
        oa = S.attrs_dict(obs)
        want = S.p_rep(params)  # f_rep / (6 pi a): /parameters only
        close = lambda a, b: abs(a - b) <= 1e-9 * max(abs(a), abs(b))
        if "P_rep" in oa:
            v = S._attr_float(oa, "P_rep")
            self.need(v is not None and math.isfinite(v) and close(v, want),
                      "/observables: attribute P_rep = %r, expected f_rep / (6 pi a) = %.9g "
                      "(io/units.h; a file of the old mean-radius convention?)"
                      % (oa["P_rep"], want))
        if "P_ext" in oa:
            v = S._attr_float(oa, "P_ext")
            if not self.need(v is not None and math.isfinite(v) and v >= 0,
                             "/observables: attribute P_ext = %r, must be finite and >= 0"
                             % (oa["P_ext"],)):
                return
            P_hat = S._attr_float(params, "P_hat")
            if geometry == "walls" and P_hat is not None:
                self.need(close(v, P_hat * want),
                          "/observables: attribute P_ext = %.9g, expected P_hat P_rep = %.9g"
                          % (v, P_hat * want))

    def solve(self, f):
        """The additions of mode = solve: non-affine particle series and /solve."""
        pa = f.get("particles/all")
        N = None
        if self.need(isinstance(pa, h5py.Group) and "position" in pa,
                     "/particles/all/position: missing (mode solve)"):
            pos = pa["position/value"]
            N = pos.shape[1] if pos.ndim == 3 else None
            self.need(pos.shape[0] == 1, "/particles/all/position: %d frames, mode solve writes 1"
                      % pos.shape[0])
            s0 = pa["position/step"][()]
            for name, (extra, unit) in S.SOLVE_PARTICLE_SERIES.items():
                if self.need(name in pa, "/particles/all/%s: missing (mode solve)" % name):
                    _, v = self.series(pa, name, "/particles/all",
                                       extra_shape=(N,) + extra if N is not None else None,
                                       n=len(s0), steps=s0, finite=True)
                    if v is not None:
                        u = S.as_str(pa[name + "/value"].attrs.get("unit", ""))
                        self.need(u == unit, "/particles/all/%s/value: unit %r, expected %r"
                                  % (name, u, unit))
        if not self.need("solve" in f and isinstance(f["solve"], h5py.Group),
                         "/solve: missing group (mode solve)"):
            return
        g = f["solve"]
        for a in S.SOLVE_ATTRS:
            self.need(a in g.attrs, "/solve: missing attribute %s" % a)
        if "solver_path" in g.attrs:
            self.need(S.as_str(g.attrs["solver_path"]) in ("cholmod", "pcg"),
                      "/solve: solver_path must be cholmod or pcg")
        if self.need("pairs" in g and isinstance(g["pairs"], h5py.Group), "/solve/pairs: missing"):
            pg = g["pairs"]
            npair = None
            cols = {}
            for name, (extra, unit, kinds) in S.SOLVE_PAIRS.items():
                path = "/solve/pairs/" + name
                if not self.need(name in pg and isinstance(pg[name], h5py.Dataset),
                                 "%s: missing dataset" % path):
                    continue
                d = pg[name]
                if npair is None:
                    npair = d.shape[0] if d.ndim >= 1 else -1
                self.need(d.ndim >= 1 and d.shape == (npair,) + extra,
                          "%s: shape %s, expected (%s%s)" % (path, d.shape, npair,
                                                             "".join(", %d" % e for e in extra)))
                self.need(d.dtype.kind in kinds, "%s: dtype %s" % (path, d.dtype))
                self.need(S.as_str(d.attrs.get("unit", "")) == unit,
                          "%s: unit attribute must be %r" % (path, unit))
                cols[name] = d[()]
                if d.dtype.kind == "f":
                    self.need(np.all(np.isfinite(cols[name])), "%s: non-finite entries" % path)
            if "i" in cols and "j" in cols and cols["i"].shape == cols["j"].shape:
                i, j = cols["i"], cols["j"]
                self.need(np.all(i < j), "/solve/pairs: i < j violated")
                if N is not None:
                    self.need(np.all((i >= 0) & (j < N)), "/solve/pairs: ids outside [0, N)")
            if "normal" in cols and cols["normal"].ndim == 2:
                nn = np.sqrt((cols["normal"] ** 2).sum(1))
                self.need(np.all(np.abs(nn - 1) < 1e-9), "/solve/pairs/normal: not unit vectors")
        if self.need("stress" in g and isinstance(g["stress"], h5py.Group), "/solve/stress: missing"):
            st = g["stress"]
            val = {}
            for name in S.SOLVE_STRESS:
                path = "/solve/stress/" + name
                if not self.need(name in st and isinstance(st[name], h5py.Dataset),
                                 "%s: missing dataset" % path):
                    continue
                self.need(st[name].shape == (2, 2), "%s: shape %s, expected (2, 2)"
                          % (path, st[name].shape))
                self.need(S.as_str(st[name].attrs.get("unit", "")) == "F_u/a",
                          "%s: unit attribute must be 'F_u/a'" % path)
                val[name] = st[name][()]
            if all(k in val and val[k].shape == (2, 2)
                   for k in ("contact", "lubrication", "dashpot", "pairs")):
                tot = val["contact"] + val["lubrication"] + val["dashpot"]
                scale = max(1e-300, float(np.abs(val["pairs"]).max()), float(np.abs(tot).max()))
                self.need(np.abs(tot - val["pairs"]).max() <= 1e-9 * scale,
                          "/solve/stress: pairs differs from contact + lubrication + dashpot")


def _sweep_check(self, g):
    """A model sweep file (continuum/model.h): /sweep@kind, the swept axis and each branch's
    P_bottom_0plus of matching shape, positive and finite."""
    kind = S.as_str(g.attrs.get("kind", ""))
    if not self.need(kind in ("H", "J_f"), "/sweep: attribute kind must be H or J_f (is %r)" % kind):
        return
    if not self.need("H" in g and "J_f" in g, "/sweep: datasets H and J_f required"):
        return
    nH, nJ = g["H"].shape[0], g["J_f"].shape[0]
    for br in ("frictional", "frictionless"):
        if not self.need(br in g and "P_bottom_0plus" in g[br], "/sweep/%s/P_bottom_0plus missing" % br):
            continue
        v = g[br]["P_bottom_0plus"][()]
        want = (nH,) if kind == "H" else (nH, nJ)
        self.need(v.shape == want, "/sweep/%s/P_bottom_0plus: shape %s, expected %s" % (br, v.shape, want))
        self.need(np.all(np.isfinite(v)) and np.all(v > 0),
                  "/sweep/%s/P_bottom_0plus: values must be positive and finite" % br)


Checker.sweep = _sweep_check


def check_file(path, stop_first=True):
    """List of problems of path (empty when valid; only the first unless stop_first=False)."""
    c = Checker(stop_first)
    try:
        c.check(path)
    except Problems:
        pass
    return c.problems


# ---------------------------------------------------------------------------------------------
# Self-test: good synthetic files pass, each single defect is caught.
# ---------------------------------------------------------------------------------------------

def _mutations():
    """(name, base kind, function(f)) breaking one rule each."""
    def delete(p):
        return lambda f: f.__delitem__(p)

    def del_attr(p, a):
        return lambda f: f[p].attrs.__delitem__(a)

    def set_attr(p, a, v):
        return lambda f: f[p].attrs.__setitem__(a, v)

    def replace(p, fn):
        def m(f):
            d = f[p]
            data = fn(d[()])
            attrs = dict(d.attrs)
            del f[p]
            nd = f.create_dataset(p, data=data)
            for k, v in attrs.items():
                nd.attrs[k] = v
        return m

    W, L, M, V = "walls_transient", "le_steady", "model", "walls_solve"
    return [
        ("no h5md", W, delete("h5md")),
        ("bad version", W, set_attr("h5md", "version", np.array([1, 0], np.int32))),
        ("no provenance git", W, del_attr("provenance", "git")),
        ("no source", W, del_attr("observables", "source")),
        ("bad geometry", W, set_attr("parameters", "geometry", np.bytes_(b"slab"))),
        ("no tau", W, delete("observables/tau")),
        ("no phi_bulk", W, delete("observables/phi_bulk")),
        ("prep no phi_bulk", W, delete("observables/prep/phi_bulk")),
        ("LE no phi_bulk", L, delete("observables/phi_bulk")),
        ("old P_rep = f_rep", W, set_attr("observables", "P_rep", 1.0)),
        ("P_ext not P_hat P_rep", W, set_attr("observables", "P_ext", 0.75)),
        ("no wall_position (walls)", W, delete("observables/wall_position")),
        ("no prep (transient)", W, delete("observables/prep")),
        ("prep series missing", W, delete("observables/prep/mu")),
        ("no unit", W, del_attr("observables/P_bottom/value", "unit")),
        ("no time unit", W, del_attr("observables/phi/time", "unit")),
        ("short value", W, replace("observables/phi/value", lambda v: v[:-1])),
        ("short step", W, replace("observables/mu/step", lambda v: v[:-1])),
        ("float step", W, replace("observables/tau/step", lambda v: v.astype(float))),
        ("step mismatch", W, replace("observables/mu/step", lambda v: v + 1)),
        ("time decreasing", W, replace("observables/phi/time", lambda v: v[::-1].copy())),
        ("nan in P_bottom", W, replace("observables/P_bottom/value",
                                       lambda v: np.where(np.arange(len(v)) == 3, np.nan, v))),
        ("no profiles", W, delete("observables/profiles")),
        ("no P_force_balance", W, delete("observables/profiles/P_force_balance")),
        ("profile bins", W, replace("observables/profiles/sigma_xy/value", lambda v: v[:, :-1])),
        ("profile rows", W, replace("observables/profiles/P/value", lambda v: v[:-1])),
        ("y_centre above wall", W, replace("observables/profiles/y_centre/value",
                                           lambda v: v * 2)),
        ("position shape", W, replace("particles/all/position/value", lambda v: v[:, :, :1])),
        ("velocity frames", W, replace("particles/all/velocity/value", lambda v: v[:-1])),
        ("frictional values", W, replace("particles/all/frictional/value", lambda v: v + 3)),
        ("radius unit", W, del_attr("particles/all/radius", "unit")),
        ("kind count", W, replace("particles/all/kind", lambda v: np.where(v == 0, 1, v)
                                  .astype(np.int32))),
        ("no wall_top", W, delete("particles/all/box/wall_top")),
        ("boundary", W, set_attr("particles/all/box", "boundary",
                                 np.array([b"periodic", b"periodic"]))),
        ("LE wall kind", L, replace("particles/all/kind", lambda v: np.where(
            np.arange(len(v)) == 0, 1, v).astype(np.int32))),
        ("LE no mu", L, delete("observables/mu")),
        ("model no P profile", M, delete("observables/profiles/P")),
        ("model no wall_position", M, delete("observables/wall_position")),
        ("solve no /solve", V, delete("solve")),
        ("solve no force_total", V, delete("solve/pairs/force_total")),
        ("solve pair unit", V, del_attr("solve/pairs/dist", "unit")),
        ("solve pair order", V, replace("solve/pairs/i", lambda v: v + 10 ** 6)),
        ("solve short normal", V, replace("solve/pairs/normal", lambda v: v[:-1])),
        ("solve stress shape", V, replace("solve/stress/drag", lambda v: v[:1])),
        ("solve stress split", V, replace("solve/stress/pairs", lambda v: v + 1.0)),
        ("solve no nonaffine", V, delete("particles/all/nonaffine_velocity")),
        ("solve no solver_path", V, del_attr("solve", "solver_path")),
    ]


def selftest(outdir):
    os.makedirs(outdir, exist_ok=True)
    bad = 0
    base = {}
    for kind in ("walls_transient", "walls_steady", "le_steady", "model", "walls_solve"):
        p = os.path.join(outdir, "good_%s.h5" % kind)
        S.make_synthetic(p, kind, seed=3)
        base[kind] = p
        probs = check_file(p, stop_first=False)
        print("%-34s %s" % ("good " + kind, "ok" if not probs else "REJECTED: " + probs[0]))
        bad += bool(probs)
    for i, (name, kind, mut) in enumerate(_mutations()):
        p = os.path.join(outdir, "bad_%02d.h5" % i)
        shutil.copy(base[kind], p)
        with h5py.File(p, "r+") as f:
            mut(f)
        probs = check_file(p)
        print("%-34s %s" % ("defect " + name, "caught: " + probs[0] if probs else "MISSED"))
        bad += not probs
    print("selftest: %s" % ("ok" if not bad else "%d FAILED" % bad))
    return 1 if bad else 0


def main(argv):
    import argparse
    ap = argparse.ArgumentParser(description="Validate a shearjam HDF5 output file.")
    ap.add_argument("file", nargs="?")
    ap.add_argument("--all", action="store_true", help="list every problem, not just the first")
    ap.add_argument("--quiet", action="store_true", help="print nothing when ok")
    ap.add_argument("--selftest", metavar="DIR", help="run the checker's own test in DIR")
    a = ap.parse_args(argv)
    if a.selftest:
        return selftest(a.selftest)
    if not a.file:
        ap.error("FILE.h5 required")
    probs = check_file(a.file, stop_first=not a.all)
    if probs:
        for p in probs:
            print("%s: %s" % (a.file, p))
        return 1
    if not a.quiet:
        print("ok")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
