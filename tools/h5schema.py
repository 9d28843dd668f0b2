#!/usr/bin/python3
"""The shearjam HDF5 output layout (H5MD 1.1 style), read helpers shared by the tools, the
Wyart-Cates flow rules (docs/physics.md §9, SM2) and a synthetic-file generator for testing the tools.

Layout (docs/physics.md §7, §10; written by io/h5.c and the simulation / model output code):

    /h5md                       attribute version = [1, 1]; groups author, creator
    /parameters                 one attribute per parameter-table row (io/params.def)
    /provenance                 git, compiler, flags, host, date, [command], hdf5, units
    /observables                attributes source = "dem" | "model", P_rep, P_ext (F_u/a; files
                                written before the small-radius convention lack them)
      <name>/{step,time,value}  scalar series; value has attribute unit, time unit t0
      prep/<name>/...           the preparation run at J_i (DEM, mode transient); attributes
                                strain_reached and steady (1: the criterion held, 0: it
                                stopped at prep_strain_max), written when the step comes
      profiles/<name>/...       value [n_out, n_bins]; row k belongs to strain/value[k]
    /particles/all              DEM snapshots (optional)
      position, velocity        {step,time,value [n_frames, N, 2]}
      angle, frictional         {step,time,value [n_frames, N]}; frictional 0 none,
                                1 frictionless contact only, 2 frictional contact
      radius [N], kind [N]      fixed; kind 0 mobile, 1 bottom wall, 2 top wall
      box/edges [2]             l_x and height (walls) or l_y; boundary attribute on box (or
                                edges): [periodic, none] (walls) or [periodic, periodic]
      box/wall_top/{step,time,value [n_frames]}   walls only
      nonaffine_velocity, nonaffine_omega          mode solve: {step,time,value [1, N, 2] / [1, N]}
    /solve                      mode solve: attributes solver, solver_path, solver_iterations,
                                solver_residual, solve_seconds, solver_fallbacks, gdot, P_ext
      pairs/{i,j,contact_state,h,dist [n_pairs]; normal,force_total,force_spring [n_pairs, 2]}
      stress/{contact,lubrication,dashpot,pairs,drag [2, 2]}   F_u/a

Units (docs/physics.md §2, io/units.h): length a = the SMALL particle radius (code radii 1 and
size_ratio = 1.4), force F_u, time t0 = 6 pi eta0 a^2 / F_u with eta0 = 1/(6 pi); stresses in
F_u/a. P_rep = f_rep / (6 pi a), P_hat = P / P_rep, so P_ext = P_hat f_rep / (6 pi);
J = eta0 gdot a / P, so gdot = J P / eta0 = 6 pi J P = J P_hat f_rep. The tools convert only
through p_rep(), p_ext(), gdot_from_J(), J_from_gdot() and radii() below.

Command line (mainly for testing):
    h5schema.py synth KIND PATH [--seed S] [--set KEY=VALUE ...]
                                 KIND: walls_transient | walls_steady | le_steady | model |
                                       walls_solve
    h5schema.py describe FILE                print the tree with shapes and units
    h5schema.py checkpoint FILE              where a run's checkpoint stands (strain, run time;
                                             exit 2 for a file that is not one)
    h5schema.py smoke DIR                    end-to-end test of every tool (exit 1 on failure)
"""
import glob
import math
import os
import re
import sys

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover - the tools require h5py (tools/deps.sh installs it)
    h5py = None

# ---------------------------------------------------------------------------------------------
# Schema: names and units (the checker, tools/check_h5.py, and the plotters use these tables).
# ---------------------------------------------------------------------------------------------

#: The observable table of io/observables.h (the one the DEM and the model write from), parsed
#: from its rows R(X, name, "unit", dem, model, "meaning"): name -> (unit, dem, model, meaning),
#: dem / model 0 not written, 1 written, 2 written and required of every file of that source.
_OBS_ROW = re.compile(r'^R\(X, (\w+), "([^"]*)", ([012]), ([012]), "([^"]*)"\)')


def _observable_table():
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "io", "observables.h")
    scalars, profiles, cur = {}, {}, None
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("#define SJ_OBS_TABLE"):
                cur = scalars
            elif line.startswith("#define SJ_PROF_TABLE"):
                cur = profiles
            m = _OBS_ROW.match(line.strip())
            if m and cur is not None:
                cur[m.group(1)] = (m.group(2), int(m.group(3)), int(m.group(4)), m.group(5))
    if not scalars or not profiles:
        raise RuntimeError(f"{path}: no observable rows parsed")
    return scalars, profiles


OBSERVABLES, PROFILES = _observable_table()
#: scalar time series of a DEM file: name -> unit
DEM_SERIES = {k: v[0] for k, v in OBSERVABLES.items() if v[1] >= 1}
#: names every DEM file must have (wall_position only for walls: WALLS_ONLY_SERIES)
DEM_REQUIRED_SERIES = [k for k, v in OBSERVABLES.items() if v[1] == 2]
WALLS_ONLY_SERIES = ["wall_position"]
#: continuum-model files use the same names; these must exist
MODEL_REQUIRED_SERIES = [k for k, v in OBSERVABLES.items() if v[2] == 2]
#: profiles (/observables/profiles/<name>): name -> unit
DEM_PROFILES = {k: v[0] for k, v in PROFILES.items() if v[1] >= 1}
MODEL_PROFILES = {k: v[0] for k, v in PROFILES.items() if v[2] >= 1}

#: particle elements: name -> (trailing value shape after [n_frames, N], unit)
PARTICLE_SERIES = {
    "position": ((2,), "a"),
    "velocity": ((2,), "a/t0"),
    "angle": ((), "rad"),
    "frictional": ((), "1"),
}
FRICTION_STATES = {0: "no contact", 1: "frictionless contact", 2: "frictional contact"}
#: mode = solve (sim/run.c run_solve_mode): extra particle series of the one frame
SOLVE_PARTICLE_SERIES = {
    "nonaffine_velocity": ((2,), "a/t0"),   # v - v_inf (walls: their own background)
    "nonaffine_omega": ((), "1/t0"),        # w - w_inf, w_inf = -gdot/2
}
#: /solve/pairs/<name> [n_pairs, trailing...]: name -> (trailing shape, unit, dtype kinds)
SOLVE_PAIRS = {
    "i": ((), "1", "iu"), "j": ((), "1", "iu"),   # particle ids, i < j
    "contact_state": ((), "1", "iu"),             # 0 none, 1 frictionless, 2 stick, 3 slide
    "h": ((), "1", "f"), "dist": ((), "a", "f"),
    "normal": ((2,), "1", "f"),                   # unit vector i -> j
    "force_total": ((2,), "F_u", "f"),            # springs + lubrication / dashpot, on i
    "force_spring": ((2,), "F_u", "f"),           # contact springs on i
}
#: /solve/stress/<name> [2, 2] in F_u/a; pairs = contact + lubrication + dashpot
SOLVE_STRESS = ["contact", "lubrication", "dashpot", "pairs", "drag"]
#: attributes of /solve
SOLVE_ATTRS = ["solver", "solver_path", "solver_iterations", "solver_residual", "solve_seconds",
               "solver_fallbacks", "gdot", "P_ext", "wall_velocity"]
KIND_MOBILE, KIND_BOTTOM, KIND_TOP = 0, 1, 2

#: /observables/steady attributes (and <name>_std) of mode = steady (sim/run.c steady_averages;
#: Lees-Edwards runs have no P_bottom and phi_bulk there)
STEADY_NAMES = ["phi", "phi_bulk", "mu", "tau", "tau_layer", "P_mean", "P_bottom",
                "frictional_fraction", "contacts_per_particle"]

#: Wyart-Cates flow-rule parameters of the paper (SM2); /parameters model rows override them
WC_PAPER = dict(phi0=0.843, k0=0.55, beta0=0.5, phi1=0.809, k1=0.68, beta1=0.44, A=4.5)

# ---------------------------------------------------------------------------------------------
# Units (docs/physics.md §2, io/units.h): the one place in the Python tools that turns reduced
# numbers into code quantities.
# ---------------------------------------------------------------------------------------------

#: eta0 in code units (t0 = 6 pi eta0 a^2 / F_u = 1)
ETA0 = 1.0 / (6.0 * math.pi)
#: the length unit a, the SMALL radius, in code units
A_UNIT = 1.0


def _attr_float(attrs, name):
    """attrs[name] as a float (attrs: a dict or an h5py AttributeManager), or None."""
    if attrs is None:
        return None
    try:
        if name not in attrs:
            return None
        v = attrs[name]
        if isinstance(v, np.ndarray):
            v = v.ravel()[0] if v.size == 1 else None
        return float(v)
    except (TypeError, ValueError, KeyError):
        return None


def p_rep(params, obs_attrs=None):
    """P_rep (F_u/a) of a file: the /observables attribute P_rep when present (obs_attrs: the
    attributes of /observables, dict or h5py attrs), else f_rep / (6 pi a) from /parameters
    (io/units.h sj_units_P_rep; f_rep defaults to 1)."""
    v = _attr_float(obs_attrs, "P_rep")
    if v is not None and math.isfinite(v) and v > 0:
        return v
    f_rep = _attr_float(params, "f_rep")
    return (1.0 if f_rep is None else f_rep) / (6.0 * math.pi * A_UNIT)


def p_ext(params, obs_attrs=None):
    """P_ext (F_u/a) of a walls file: the /observables attribute P_ext when present and positive,
    else P_hat P_rep (nan without P_hat). Lees-Edwards files impose no pressure (attribute 0)."""
    v = _attr_float(obs_attrs, "P_ext")
    if v is not None and math.isfinite(v) and v > 0:
        return v
    P_hat = _attr_float(params, "P_hat")
    return float("nan") if P_hat is None else P_hat * p_rep(params, obs_attrs)


def gdot_from_J(J, P):
    """Shear rate (1/t0) of viscous number J at pressure P (F_u/a): J = eta0 gdot a / P."""
    return J * P / (ETA0 * A_UNIT)


def J_from_gdot(gdot, P):
    """Viscous number eta0 gdot a / P of shear rate gdot (1/t0) at pressure P (F_u/a)."""
    return ETA0 * gdot * A_UNIT / P


def radii(size_ratio=1.4):
    """(small, large) radius of the bidisperse mixture in code units: (a, size_ratio a)."""
    return A_UNIT, A_UNIT * float(size_ratio)

# ---------------------------------------------------------------------------------------------
# Reading helpers
# ---------------------------------------------------------------------------------------------


def pb_peak(strain, pb, window=0.5, smooth=5):
    """The DEM's P_b(0+) estimator (docs/physics.md §9): the peak of the smooth-output running
    mean of P_bottom over 0 < strain <= window, reached once the frictional contact network has
    formed. Only outputs whose running mean is complete count (not the last smooth // 2 of a run,
    whose mean would be padded with zeros). Returns (peak, index of the peak output), or
    (nan, None) without outputs there."""
    g, p = np.asarray(strain, float), np.asarray(pb, float)
    k = max(1, int(smooth))
    full = np.ones(len(p), bool)
    if len(p) > k:
        ps = np.convolve(p, np.ones(k) / k, mode="same")
        h = k // 2
        full[:h] = False
        full[len(p) - h:] = False
    else:
        ps = p
    m = (g > 0) & (g <= window) & np.isfinite(ps) & full
    if not m.any():
        return float("nan"), None
    i = int(np.flatnonzero(m)[np.argmax(ps[m])])
    return float(ps[i]), i


def pb_peak_at_end(strain, pb, window=0.5, smooth=5):
    """True when the estimator's peak (pb_peak) is the last output it could take and the run
    ended inside the window: P_b may still have been rising, so the value is a lower bound (a
    run cut short before its peak). False for a peak inside the run, None without one."""
    g = np.asarray(strain, float)
    _, i = pb_peak(strain, pb, window, smooth)
    if i is None:
        return None
    k = max(1, int(smooth))
    last = len(g) - 1 - (k // 2 if len(g) > k else 0)
    return bool(i >= last and g[-1] < window)


def seed_groups(runs, key, value):
    """Runs of one set-up (seeds differ) together: {key(run): dict(runs, n, mean, sd)} of
    value(run) over the group's runs with a finite value; sd (ddof = 1) is nan below two."""
    groups = {}
    for r in runs:
        groups.setdefault(key(r), []).append(r)
    out = {}
    for k, rs in groups.items():
        v = np.array([value(r) for r in rs], float)
        v = v[np.isfinite(v)]
        out[k] = dict(runs=rs, n=len(v), mean=float(v.mean()) if len(v) else float("nan"),
                      sd=float(v.std(ddof=1)) if len(v) > 1 else float("nan"))
    return out


def csv_cell(v):
    """One value as write_figure_csv writes it: floats with 7 significant digits ('nan', 'inf'
    as such), booleans as 0 / 1, anything else as str."""
    if isinstance(v, (float, np.floating)):
        return "%.7g" % v
    if isinstance(v, (bool, np.bool_)):
        return str(int(v))
    return str(v)


def write_figure_csv(path, about, columns, rows):
    """The numbers a figure panel draws, beside its PNG (docs/physics.md §10 "Figure data"):
    '# ' comment lines (about: a string or lines: what the panel shows, its units and sources),
    one header row of column names, one row per drawn point, each value as csv_cell writes it
    ('nan' where a value is missing). Returns
    path. Read back with read_figure_csv, numpy.genfromtxt(path, delimiter=',', names=True,
    dtype=None, encoding=None) or pandas.read_csv(path, comment='#')."""
    import csv
    with open(path, "w", newline="") as f:
        for line in ([about] if isinstance(about, str) else list(about)):
            for part in str(line).splitlines() or [""]:
                f.write("# %s\n" % part)
        w = csv.writer(f, lineterminator="\n")
        w.writerow(columns)
        for r in rows:
            if len(r) != len(columns):
                raise ValueError("%s: a row of %d values for %d columns" % (path, len(r),
                                                                            len(columns)))
            w.writerow([csv_cell(v) for v in r])
    return path


def read_figure_csv(path):
    """A file of write_figure_csv: (comment lines without '# ', list of row dicts with the
    numeric cells as floats)."""
    import csv
    notes, body = [], []
    with open(path, newline="") as f:
        for line in f:
            if line.startswith("#"):
                notes.append(line[1:].strip())
            else:
                body.append(line)
    rows = []
    for r in csv.DictReader(body):
        out = {}
        for k, v in r.items():
            try:
                out[k] = float(v)
            except (TypeError, ValueError):
                out[k] = v
        rows.append(out)
    return notes, rows


# Above this H/a the Fig 3a frictionless comparison (mu_p = 0) has no step of its own: its point
# is the step of its preparation run, DIR/fig3a_prep/H<H>_mu0.h5, on the preparation's springs
# (tools/layer.sh layer_mu0_step, which writes the job lines; docs/physics.md §8)
MU0_STEP_HMAX = 800.0


def layer_disp_max(kn, jf=None):
    """The largest displacement per step (units of a) a transient step to J_f = jf takes on
    springs kn (tools/layer.sh layer_disp_step, which writes the job lines): jf >= 0.01 or None,
    the high-pressure rule, the config default 2e-3 up to kn = 102400 and 2e-3 * 102400 / kn
    above (docs/physics.md §8); jf < 0.01, the transition rule, 2e-3 * 25600 / kn, at most 2e-3
    (docs/physics.md §9 "A time step for the transition")."""
    if jf is not None and jf < 0.01:
        return 2e-3 if kn <= 25600 else float("%.4g" % (2e-3 * 25600 / kn))
    return 2e-3 if kn <= 102400 else float("%.3g" % (2e-3 * 102400 / kn))


#: a Lees-Edwards box of the constant-volume check (tools/cv_jobs.sh) counts as jammed once its
#: P/P_rep passes this: flowing boxes stay within a few P_rep on the soft springs of
#: configs/cv_fig3c.ini (below 4 also in the packing's start-up; the model's flowing P_cv at the
#: Fig 3c rates is at most ~2) and below 16 on the stiff ones of STAGE=step (at most 32 when
#: stepped from soft springs); jammed ones climb to ~10^2-10^3 on the soft springs, ~10^4 on
#: the stiff ones (report.py, tools/layer_region.py)
CV_JAM = 50.0


def file_H(f):
    """H/a from a run file's name (H400_s1.h5, H100_J0.1_s1.h5, cal_H60.h5), nan without one."""
    m = re.search(r"H(\d+(?:\.\d+)?)", os.path.basename(f))
    return float(m.group(1)) if m else float("nan")


def fig3a_dem_paths(d):
    """The Fig 3a DEM runs of a figures directory: DIR/fig3a/*.h5 and, above H/a = MU0_STEP_HMAX,
    the frictionless preparations DIR/fig3a_prep/H<H>_mu0.h5 (their own step is the point)."""
    paths = sorted(glob.glob(os.path.join(d, "fig3a", "*.h5")))
    return paths + [p for p in sorted(glob.glob(os.path.join(d, "fig3a_prep", "H*_mu0.h5")))
                    if file_H(p) > MU0_STEP_HMAX]


def bisect_log(on_a_side, a, b, iters=30):
    """Bisection in log x between a and b (a > 0, b > 0, either order) for the point where the
    predicate on_a_side(x) turns from True (a's side) to False (b's side); returns the log-midpoint
    of the last bracket."""
    la, lb = math.log(a), math.log(b)
    for _ in range(iters):
        mid = 0.5 * (la + lb)
        if on_a_side(math.exp(mid)):
            la = mid
        else:
            lb = mid
    return math.exp(0.5 * (la + lb))


def minimise_log(cost, lo, hi, n_grid=25, iters=40):
    """Minimise cost(x) over x in [lo, hi] (lo > 0): a scan of n_grid log-spaced values, then a
    golden-section search in log x between the neighbours of the best one. Returns
    (x, cost(x), grid, costs of the grid)."""
    grid = np.logspace(math.log10(lo), math.log10(hi), n_grid)
    cs = np.array([cost(x) for x in grid])
    k = int(np.argmin(cs))
    a, b = math.log(grid[max(k - 1, 0)]), math.log(grid[min(k + 1, n_grid - 1)])
    r = (math.sqrt(5) - 1) / 2
    for _ in range(iters):
        c, d = b - r * (b - a), a + r * (b - a)
        if cost(math.exp(c)) < cost(math.exp(d)):
            b = d
        else:
            a = c
    x = math.exp(0.5 * (a + b))
    return x, cost(x), grid, cs


def as_str(v):
    """Decode an HDF5 attribute (fixed-length bytes from the C writer, str, numpy scalar)."""
    if isinstance(v, (bytes, np.bytes_)):
        return v.decode("utf-8", "replace").rstrip("\x00")
    if isinstance(v, np.ndarray) and v.shape == ():
        return as_str(v[()])
    return str(v)


def as_str_list(v):
    """An attribute holding several strings: an array of strings or one 'a,b' / 'a b' string."""
    if isinstance(v, np.ndarray) and v.ndim >= 1:
        return [as_str(x) for x in v.ravel()]
    s = as_str(v)
    for sep in (",", " "):
        if sep in s:
            return [p.strip() for p in s.split(sep) if p.strip()]
    return [s]


def attrs_dict(obj):
    """All attributes of an HDF5 object as python values (strings decoded, scalars unboxed)."""
    out = {}
    for k, v in obj.attrs.items():
        if isinstance(v, (bytes, np.bytes_, str)):
            out[k] = as_str(v)
        elif isinstance(v, np.ndarray) and v.shape == ():
            out[k] = v[()].item() if hasattr(v[()], "item") else v[()]
        elif isinstance(v, np.ndarray) and v.size == 1 and v.dtype.kind in "iuf":
            out[k] = v.ravel()[0].item()
        elif isinstance(v, np.generic):
            out[k] = v.item()
        else:
            out[k] = v
    return out


class Series:
    """One H5MD time series: step (int64 [n]), time ([n], t0), value ([n, ...]) and its unit."""

    def __init__(self, step, time, value, unit):
        self.step, self.time, self.value, self.unit = step, time, value, unit

    def __len__(self):
        return len(self.value)


def read_series(group, name):
    """The series group[name] as a Series, or None when absent or incomplete."""
    if group is None or name not in group:
        return None
    g = group[name]
    if not isinstance(g, h5py.Group) or "value" not in g:
        return None
    value = g["value"][()]
    step = g["step"][()] if "step" in g else np.arange(len(value))
    time = g["time"][()] if "time" in g else np.full(len(value), np.nan)
    unit = as_str(g["value"].attrs["unit"]) if "unit" in g["value"].attrs else ""
    return Series(np.asarray(step), np.asarray(time, dtype=float), np.asarray(value), unit)


def checkpoint_progress(path):
    """Where a run's checkpoint (OUT.h5.d/checkpoint.h5 of io/checkpoint.c) stands, in words:
    "preparation at strain 1.49 of at most 3, 12535 s of run" or "strain 4.36 of 5, 40206 s of
    run" (the run's wall time over all its attempts). Raises OSError / KeyError for a file that
    is not a checkpoint."""
    with h5py.File(path, "r") as f:
        a, p = f.attrs, f["parameters"].attrs
        g, wall = float(a["strain"]), float(a["run_wall_seconds"])
        if int(a["run_phase"]) == 0:
            where = "preparation at strain %.4g of at most %.4g" % (g, float(p["prep_strain_max"]))
        else:
            where = "strain %.4g of %.4g" % (g, float(p["strain_end"]))
    return "%s, %.0f s of run" % (where, wall)


def run_status(path):
    """The /observables status attribute of a DEM run file ("complete", "running",
    "interrupted by ...", "failed: ..."), "complete" for a file without one (model outputs,
    older files)."""
    with h5py.File(path, "r") as f:
        obs = f.get("observables")
        if not isinstance(obs, h5py.Group) or "status" not in obs.attrs:
            return "complete"
        return as_str(obs.attrs["status"])


class Run:
    """Read access to one shearjam output file (DEM or continuum model).

    Attributes: params (dict of /parameters), obs_attrs (dict of /observables attributes),
    source ("dem" | "model"), geometry, mode, f_rep (F_u), P_hat, P_rep = p_rep() (F_u/a; the
    file's /observables P_rep, else f_rep / (6 pi a)) and P_ext = p_ext() (F_u/a). Methods
    return None for anything missing, so the plotters draw what exists.
    """

    def __init__(self, path):
        self.path = path
        self.f = h5py.File(path, "r")
        self.params = attrs_dict(self.f["parameters"]) if "parameters" in self.f else {}
        obs = self.f.get("observables")
        self.obs_group = obs if isinstance(obs, h5py.Group) else None
        self.obs_attrs = attrs_dict(self.obs_group) if self.obs_group is not None else {}
        src = self.obs_group.attrs.get("source", "dem") if self.obs_group is not None else "dem"
        self.source = as_str(src)
        self.geometry = as_str(self.params.get("geometry", "walls"))
        self.mode = as_str(self.params.get("mode", "transient"))
        self.f_rep = float(self.params.get("f_rep", 1.0))
        self.P_hat = float(self.params.get("P_hat", float("nan")))
        self.P_rep = p_rep(self.params, self.obs_attrs)
        self.P_ext = p_ext(self.params, self.obs_attrs)

    def close(self):
        self.f.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- observables ---------------------------------------------------------------------------
    def _segment(self, prep):
        """/observables, or /observables/prep when prep; None when absent."""
        g = self.obs_group
        if g is not None and prep:
            g = g.get("prep")
            if not isinstance(g, h5py.Group):
                return None
        return g

    def series(self, name, prep=False):
        """Scalar series /observables[/prep]/name, or None."""
        g = self._segment(prep)
        if g is None:
            return None
        return read_series(g, name)

    def has_prep(self):
        return self.obs_group is not None and isinstance(self.obs_group.get("prep"), h5py.Group)

    def profile(self, name, prep=False):
        """Profile series /observables[/prep]/profiles/name (value [n_out, n_bins]), or None."""
        g = self._segment(prep)
        if g is None:
            return None
        p = g.get("profiles")
        if not isinstance(p, h5py.Group):
            return None
        s = read_series(p, name)
        if s is not None and s.value.ndim != 2:
            return None
        return s

    # -- particles ------------------------------------------------------------------------------
    def particles(self):
        """The /particles/all group, or None."""
        p = self.f.get("particles/all")
        return p if isinstance(p, h5py.Group) else None

    def n_frames(self):
        p = self.particles()
        if p is None or "position" not in p or "value" not in p["position"]:
            return 0
        return p["position/value"].shape[0]

    def box(self):
        """(edges array [2] or [n_frames, 2] or None, boundary list)."""
        p = self.particles()
        if p is None or "box" not in p:
            return None, []
        b = p["box"]
        edges = None
        bnd = []
        if "edges" in b:
            e = b["edges"]
            if isinstance(e, h5py.Group):
                edges = e["value"][()] if "value" in e else None
            else:
                edges = e[()]
                if "boundary" in e.attrs:
                    bnd = as_str_list(e.attrs["boundary"])
        if "boundary" in b.attrs:
            bnd = as_str_list(b.attrs["boundary"])
        return edges, bnd

    def frame(self, k):
        """Particle frame k as a dict: position [N,2], radius, kind, frictional (or None), step,
        time, lx, height (wall gap or l_y), boundary, wall_top (or None)."""
        p = self.particles()
        n = self.n_frames()
        if k < 0:
            k += n
        pos = p["position/value"][k]
        radius = p["radius"][()] if "radius" in p else np.ones(pos.shape[0])
        kind = p["kind"][()] if "kind" in p else np.zeros(pos.shape[0], dtype=int)
        fric = None
        if "frictional" in p and "value" in p["frictional"]:
            fric = p["frictional/value"][k]
        step = int(p["position/step"][k]) if "step" in p["position"] else k
        time = float(p["position/time"][k]) if "time" in p["position"] else float("nan")
        edges, bnd = self.box()
        if edges is not None and np.ndim(edges) == 2:
            edges = edges[min(k, len(edges) - 1)]
        def box_series(name):
            if "box" in p and name in p["box"] and "value" in p["box/" + name]:
                v = p["box/" + name + "/value"]
                if k < v.shape[0]:
                    return float(v[k])
            return None

        periodic_y = len(bnd) > 1 and bnd[1] == "periodic"
        wall_top = None if periodic_y else box_series("wall_top")
        le_shift = box_series("le_shift") if periodic_y else None
        lx = float(edges[0]) if edges is not None else float(np.ptp(pos[:, 0]))
        if periodic_y and edges is not None:
            height = float(edges[1])  # l_y
        elif wall_top is not None:
            height = wall_top
        elif edges is not None:
            height = float(edges[1])
        else:
            height = float(pos[:, 1].max())
        return dict(position=pos, radius=radius, kind=kind, frictional=fric, step=step,
                    time=time, lx=lx, height=height, boundary=bnd, wall_top=wall_top,
                    le_shift=le_shift, index=k)

    def strain_at(self, step, time):
        """Strain of a particle frame (frames are written in the main run only, whose step and
        time restart at 0 after the preparation): the /observables/strain entry with the same
        step, else interpolated in time. Returns (strain, tag); tag is '' (kept for callers)."""
        s = self.series("strain")
        if s is None or len(s) == 0:
            return float("nan"), ""
        hit = np.nonzero(s.step == step)[0]
        if len(hit):
            return float(s.value[hit[-1]]), ""
        if np.isfinite(time):
            return float(np.interp(time, s.time, s.value)), ""
        return float("nan"), ""


def wc_params(params=None):
    """Wyart-Cates parameters: the model rows of /parameters when present, else WC_PAPER."""
    wc = dict(WC_PAPER)
    if params:
        for k in wc:
            if k in params:
                try:
                    wc[k] = float(params[k])
                except (TypeError, ValueError):
                    pass
    return wc


def read_ini(path):
    """The numeric key = value lines of a model INI file (a flow-rule file of tools/plot_steady.py,
    a law file of tools/gamma0_local.py) and their '+-' comments: {key: (value, sd)}."""
    vals = {}
    with open(path) as fh:
        for line in fh:
            line = line.strip()
            if not line or line[0] in ";#[" or "=" not in line:
                continue
            k, rest = line.split("=", 1)
            v, _, com = rest.partition(";")
            sd = np.nan
            if "+-" in com:
                try:
                    sd = float(com.split("+-", 1)[1].split()[0])
                except ValueError:
                    pass
            try:
                vals[k.strip()] = (float(v), sd)
            except ValueError:
                pass
    return vals


class ModelFailed(RuntimeError):
    """`shearjam model` exited non-zero; the message is the model's last stderr line."""


def run_model(binary, config, sets, out):
    """Run `binary model config` with the --set pairs sets (a flat list: "--set", "k=v", ...) and
    output=out last; returns out. Raises ModelFailed with the model's last stderr line."""
    import subprocess
    cmd = [binary, "model", config] + list(sets) + ["--set", "output=" + out]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise ModelFailed("%s: %s" % (" ".join(cmd), (r.stderr.strip().splitlines() or ["?"])[-1]))
    return out


def wc_phi_st(J, P_hat, wc=None, frictionless=False):
    """phi_st(J, P_hat) = phi_J(f) - K(f) J^beta(f), f = exp(-A / P_hat) (SM2; docs/physics.md §9)."""
    wc = wc or WC_PAPER
    J = np.asarray(J, dtype=float)
    P_hat = np.asarray(P_hat, dtype=float)
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        f = np.zeros_like(P_hat * J) if frictionless else np.exp(-wc["A"] / P_hat) + 0 * J
    phiJ = f * wc["phi1"] + (1 - f) * wc["phi0"]
    K = f * wc["k1"] + (1 - f) * wc["k0"]
    beta = f * wc["beta1"] + (1 - f) * wc["beta0"]
    return phiJ - K * J ** beta


def wc_pressure_at_fixed_phi(phi, gdot, P_rep, wc=None, frictionless=False,
                             P_hat_range=(1e-4, 1e8)):
    """Constant-volume prediction of the flow rules: the smallest particle pressure P with
    phi = phi_st(J = eta0 gdot a / P, P / P_rep) (J_from_gdot; eta0 = 1/(6 pi), a = 1).

    Returns inf where no P in P_hat_range solves it (the 'forbidden' region of Fig. 1b: constant
    volume would need an infinite stress), nan for nan input. Scans a log grid for the first sign
    change from low P (the low-stress branch of an S-shaped flow curve), then bisects in log P.
    """
    if not np.isfinite(phi):
        return float("nan")
    lo, hi = P_hat_range
    grid = np.logspace(math.log10(lo), math.log10(hi), 600) * P_rep

    def g(P):
        return wc_phi_st(J_from_gdot(gdot, P), P / P_rep, wc, frictionless) - phi

    vals = g(grid)
    idx = np.nonzero((vals[:-1] < 0) & (vals[1:] >= 0))[0]
    if len(idx) == 0:
        return float("inf") if vals[0] < 0 else float(grid[0])
    a, b = math.log(grid[idx[0]]), math.log(grid[idx[0] + 1])
    for _ in range(60):
        m = 0.5 * (a + b)
        if g(math.exp(m)) < 0:
            a = m
        else:
            b = m
    return math.exp(0.5 * (a + b))


# ---------------------------------------------------------------------------------------------
# Synthetic files (for developing and testing the tools without the C writer)
# ---------------------------------------------------------------------------------------------

#: a realistic /parameters echo (defaults of io/params.def and continuum/model_params.def)
_PARAMS_DEFAULT = dict(
    geometry="walls", n_particles=300, H=30.0, phi=0.78, phi_insert=0.5, aspect=1.0,
    size_ratio=1.4, seed=1, f_rep=1.0, mu_p=0.5, kn=2000.0, kt=1000.0, delta=1e-3, h_cut=0.5,
    P_hat=0.75, J_i=1e-3, J_f=1e-1, J=1e-2, rate=1.0, solver="cholmod", wall_solve="augmented",
    pcg_tol=1e-10, pcg_maxit=5000, disp_max=2e-3, dgamma_max=1e-2, dt_max=10.0, skin=0.4,
    overlap_max=0.2, mode="transient", prep_strain_max=5.0, prep_strain_min=0.5,
    prep_window=0.5, prep_tol=2e-3, strain_end=2.0, out_log_start=1e-4, out_log_per_decade=8,
    out_dgamma=0.02, snap_dgamma=0.2, checkpoint_dgamma=1.0, n_bins=16, steady_from=0.5,
    bulk_margin=6.0, spring_cfl=0.5, init="", init_frame=-1,
    output="out/run.h5", progress=1, threads="auto", gamma0=0.1, phi0=0.843, k0=0.55, beta0=0.5,
    phi1=0.809, k1=0.68, beta1=0.44, A=4.5, frictionless=0,
)


def _bytes_attr(obj, name, s):
    """Fixed-length string attribute, as the C writer (io/h5.c sj_h5_attr_str) stores it."""
    obj.attrs.create(name, np.bytes_(s.encode()))


def _write_series(group, name, step, time, value, unit):
    g = group.create_group(name)
    g.create_dataset("step", data=np.asarray(step, dtype=np.int64), maxshape=(None,))
    t = g.create_dataset("time", data=np.asarray(time, dtype=float), maxshape=(None,))
    _bytes_attr(t, "unit", "t0")
    value = np.asarray(value, dtype=float)
    v = g.create_dataset("value", data=value, maxshape=(None,) + value.shape[1:])
    _bytes_attr(v, "unit", unit)
    return g


def _write_header(f, params, command):
    h = f.create_group("h5md")
    h.attrs.create("version", np.array([1, 1], dtype=np.int32))
    _bytes_attr(h.create_group("author"), "name", "shearjam")
    cr = h.create_group("creator")
    _bytes_attr(cr, "name", "shearjam")
    _bytes_attr(cr, "version", "synthetic")
    p = f.create_group("parameters")
    for k, v in params.items():
        if isinstance(v, str):
            _bytes_attr(p, k, v)
        elif isinstance(v, (int, np.integer)) and not isinstance(v, bool):
            p.attrs.create(k, np.int64(v))
        else:
            p.attrs.create(k, float(v))
    pv = f.create_group("provenance")
    for k, v in dict(git="synthetic", compiler="none (tools/h5schema.py make_synthetic)",
                     flags="", host="localhost", date="1970-01-01T00:00:00Z",
                     command=command, hdf5=h5py.version.hdf5_version,
                     units="length a (small radius), force F_u, time t0 = 6 pi eta0 a^2 / F_u"
                     ).items():
        _bytes_attr(pv, k, v)


def _bidisperse_radii(rng, n, ratio=1.4):
    """Equal-area bidisperse mixture of radii a = 1 and ratio a (docs/physics.md §2):
    N_s a_s^2 = N_l a_l^2."""
    a_s, a_l = radii(ratio)
    n_l = int(round(n * a_s ** 2 / (a_s ** 2 + a_l ** 2)))
    r = np.r_[np.full(n - n_l, a_s), np.full(n_l, a_l)]
    rng.shuffle(r)
    return r


def _relax_packing(rng, r, lx, ylo, yhi, periodic_y, iters=400):
    """Random positions pushed apart pairwise (periodic x, hard or periodic y): a dense,
    nearly overlap-free disc packing that looks like a sheared layer."""
    n = len(r)
    ly = yhi - ylo
    x = rng.uniform(0, lx, n)
    y = rng.uniform(ylo + r, yhi - r) if not periodic_y else rng.uniform(ylo, yhi, n)
    s = r[:, None] + r[None, :]
    for _ in range(iters):
        dx = x[:, None] - x[None, :]
        dx -= lx * np.round(dx / lx)
        dy = y[:, None] - y[None, :]
        if periodic_y:
            dy -= ly * np.round(dy / ly)
        d = np.sqrt(dx * dx + dy * dy) + np.eye(n)
        ov = np.clip(s - d, 0, None)
        np.fill_diagonal(ov, 0)
        if ov.max() < 1e-3:
            break
        push = 0.5 * ov / d
        x += (push * dx).sum(1)
        y += (push * dy).sum(1)
        x %= lx
        if periodic_y:
            y = ylo + (y - ylo) % ly
        else:
            y = np.clip(y, ylo + r, yhi - r)
    return x, y


def _wall_row(lx, rng, size_ratio=1.4):
    """A rough wall: a row of touching frozen discs of alternating size (radii 1 and
    size_ratio) spanning l_x."""
    rows = []
    total = 0.0
    sizes = list(radii(size_ratio))
    while True:
        a = sizes[len(rows) % 2]
        if total + 2 * a > lx:
            break
        rows.append(a)
        total += 2 * a
    rows = np.array(rows) * lx / total  # stretch so the row closes periodically
    xs = np.cumsum(2 * rows) - rows
    return xs, rows


def _frictional_fraction(P, P_rep, A=4.5):
    """The order parameter f = exp(-A / P_hat), P_hat = P / P_rep, of the flow rules (SM2) as a
    stand-in."""
    with np.errstate(divide="ignore", over="ignore"):
        return np.exp(-A * P_rep / np.maximum(P, 1e-300))


def make_synthetic(path, kind="walls_transient", seed=1, **over):
    """Write a realistic-looking synthetic output file with the documented layout.

    kind: "walls_transient" (prep at J_i, step to J_f, particles, wall_top),
          "walls_steady" (one J; phi, mu from the flow rules plus noise; for plot_steady),
          "le_steady" (Lees-Edwards, no walls: no wall_position / wall_top, periodic box),
          "model" (continuum model: /observables@source = "model", profiles y_centre, P, phi,
          v, frictional_fraction; no particles).
    over: /parameters overrides (e.g. H=60, P_hat=50, J=3e-2) and generator knobs
          (particles=False, mu_base for steady runs, noise, n_cells for the model).
    The physics is a caricature with the right orders of magnitude: phi relaxes from
    phi_st(J_i) to phi_st(J_f) over a strain gamma0, the layer dilates uniformly, and the Darcy
    drag gives P(y) = P_ext + 3 eta0 phi eps (gap^2 - y^2) (docs/physics.md §9 with v = eps y).
    Returns the path.
    """
    rng = np.random.default_rng(seed)
    params = dict(_PARAMS_DEFAULT)
    knobs = {k: over.pop(k) for k in list(over) if k not in params}
    params.update(over)
    noise = knobs.get("noise", 0.05)
    want_particles = knobs.get("particles", kind in ("walls_transient", "le_steady", "walls_solve"))
    if kind == "le_steady":
        params.update(geometry="lees_edwards", mode="steady")
        params.setdefault("rate", 1.0)
    elif kind == "walls_steady":
        params.update(geometry="walls", mode="steady")
    elif kind == "walls_solve":  # mode = solve: one row, one frame, /solve (sim/run.c)
        params.update(geometry="walls", mode="solve")
    elif kind == "model":
        params.update(geometry="walls", mode="transient")
    elif kind != "walls_transient":
        raise ValueError("unknown synthetic kind %r" % kind)
    wc = wc_params(params)
    P_rep = p_rep(params)
    P_ext = p_ext(params)  # P_hat f_rep / (6 pi)
    H = float(params["H"])
    nb = int(params["n_bins"]) if kind != "model" else knobs.get("n_cells", 64)
    eta0 = ETA0
    command = "shearjam run (synthetic %s, seed %d)" % (kind, seed)

    with h5py.File(path, "w") as f:
        _write_header(f, params, command)
        obs = f.create_group("observables")
        _bytes_attr(obs, "source", "model" if kind == "model" else "dem")
        # the stress scales, as sim/run.c and continuum/model_cli.c write them
        obs.attrs["P_rep"] = float(P_rep)
        obs.attrs["P_ext"] = float(P_ext) if kind != "le_steady" else 0.0

        def write_block(group, strain, gdot, phi, gap, P_ext_, eps, mu_c, prof_names, step0):
            """Series + profiles for one run segment; returns (steps, times)."""
            n = len(strain)
            time = strain / gdot
            step = step0 + np.round(strain / min(params["dgamma_max"], 1e-3)).astype(np.int64)
            step = np.maximum.accumulate(step + np.arange(n))  # strictly increasing
            yc = (np.arange(nb) + 0.5)[None, :] / nb * gap[:, None]
            lognoise = (lambda shape, s: np.exp(s * rng.standard_normal(shape))) \
                if kind != "model" else (lambda shape, s: np.ones(shape))
            # Darcy drag of a uniformly dilating layer (docs/physics.md §9), v = eps y from the bottom wall
            Pden = P_ext_ + 3 * eta0 * phi[:, None] * eps[:, None] * (gap[:, None] ** 2 - yc ** 2)
            P = Pden * lognoise(Pden.shape, noise)
            Pfb = Pden * lognoise(Pden.shape, 0.6 * noise)
            ff = _frictional_fraction(Pden, P_rep, wc["A"])
            mu_y = mu_c + 0.25 * ff
            sxy = mu_y * P
            phi_y = phi[:, None] * (1 + 0.01 * rng.standard_normal(P.shape)) if kind != "model" \
                else np.repeat(phi[:, None], nb, axis=1)
            prof = dict(y_centre=yc, P=P, P_force_balance=Pfb, sigma_xy=sxy, phi=phi_y,
                        frictional_fraction=ff, v=eps[:, None] * yc)
            tau = (mu_y * Pden).mean(1) * lognoise(n, 0.5 * noise)
            # phi_bulk: the slab bulk_margin away from each wall line; the wall roughness orders
            # (and dilutes) the layers next to the walls, so phi over the gap is lower. The
            # flow rules hold in the bulk: phi (the caricature's phi_st) goes to phi_bulk.
            if kind in ("le_steady", "model"):
                phi_bulk, phi_gap = phi, phi
            else:
                phi_bulk = phi * (1 + 0.0005 * rng.standard_normal(n))
                phi_gap = phi * (1 - 1.6 / np.maximum(gap, 4.0))
            series = dict(
                strain=strain, wall_position=gap, phi=phi_gap, phi_bulk=phi_bulk, tau=tau,
                tau_layer=tau * lognoise(n, 0.02), P_bottom=P[:, 0], P_mean=P.mean(1),
                mu=tau / P.mean(1), frictional_fraction=ff.mean(1),
                contacts_per_particle=2.6 + 0.9 * ff.mean(1) - 0.3 * np.tanh(eps / gdot),
                max_overlap=5 * P[:, 0] / params["kn"],
                dt=np.minimum(params["dt_max"], 0.2 * params["disp_max"] / gdot) * np.ones(n),
                solver_iterations=np.round(80 + 400 * ff.mean(1) + 20 * rng.random(n)),
                solver_residual=10 ** rng.uniform(-11.5, -10, n))
            units = dict(DEM_SERIES, wall_velocity="a/t0", wall_force_residual="F_u",
                         solve_seconds="s")
            if kind == "model":
                # what continuum/model_cli.c writes
                series = {k: series[k] for k in ("strain", "wall_position", "phi", "P_bottom",
                                                 "tau")}
            else:
                # extras of sim/measure.h beyond the documented list
                series.update(wall_velocity=eps * gap,
                              wall_force_residual=1e-12 * rng.standard_normal(n),
                              solve_seconds=1e-3 * (1 + rng.random(n)))
                # sim/run.c: l_y in wall_position for Lees-Edwards, a mean P in P_bottom

            for name, val in series.items():
                _write_series(group, name, step, time, val, units[name])
            pg = group.create_group("profiles")
            table = MODEL_PROFILES if kind == "model" else DEM_PROFILES
            for name in prof_names:
                _write_series(pg, name, step, time, prof[name], table[name])
            return step, time

        prof_names = list(MODEL_PROFILES if kind == "model" else DEM_PROFILES)
        if kind in ("walls_transient", "model"):
            J_i, J_f = float(params["J_i"]), float(params["J_f"])
            gd_i, gd_f = gdot_from_J(J_i, P_ext), gdot_from_J(J_f, P_ext)  # = J P_hat f_rep
            phi_i = float(wc_phi_st(J_i, params["P_hat"], wc))
            phi_f = float(wc_phi_st(J_f, params["P_hat"], wc))
            area = phi_i * H  # per unit l_x: sum(pi a^2) / l_x, fixed by the initial state
            g0 = 0.3 if kind == "walls_transient" else float(params["gamma0"]) * 3
            s_end = float(params["strain_end"])
            last_prep_step = -1
            if kind == "walls_transient":
                # preparation: compaction from the loose packing to phi_st(J_i), then steady
                sp = np.arange(0.0, 2.0 + 1e-9, 0.02)
                phi_p = phi_i - (phi_i - 0.79) * np.exp(-sp / 0.25)
                phi_p *= 1 + 0.002 * rng.standard_normal(len(sp))
                gap_p = area / phi_p
                eps_p = -np.gradient(phi_p, sp) / phi_p * gd_i  # compaction: eps < 0
                eps_p = np.clip(eps_p, 0, None)
                prep = obs.create_group("prep")
                steps_p, _ = write_block(prep, sp, gd_i, phi_p, gap_p, P_ext, eps_p, 0.1,
                                         list(DEM_PROFILES), 0)
                last_prep_step = int(steps_p[-1])
                # as sim/run.c writes them when the preparation ends
                prep.attrs["strain_reached"] = float(sp[-1])
                prep.attrs["steady"] = np.int32(knobs.get("prep_steady", 1))
            # main run: log-spaced outputs from out_log_start, then every out_dgamma (docs/physics.md §8)
            lo = float(params["out_log_start"])
            npd = int(params["out_log_per_decade"])
            dg = float(params["out_dgamma"])
            ndec = math.log10(dg / lo)
            s_log = np.logspace(math.log10(lo), math.log10(dg), int(round(ndec * npd)) + 1)[:-1]
            s = np.r_[0.0, s_log, np.arange(dg, s_end + 1e-9, dg)]
            phi = phi_f + (phi_i - phi_f) * np.exp(-s / g0)
            if kind == "walls_transient":
                phi *= 1 + 0.001 * rng.standard_normal(len(s))
                phi[0] = phi_i
            gap = area / phi
            # eps = (d gap / dt) / gap from the noiseless relaxation
            eps = (phi_i - phi_f) * np.exp(-s / g0) / g0 / (phi_f + (phi_i - phi_f)
                                                             * np.exp(-s / g0)) * gd_f
            step0 = last_prep_step + 1
            steps, times = write_block(obs, s, gd_f, phi, gap, P_ext, eps, 0.1, prof_names,
                                       step0)
            frame_strains = np.arange(0, s_end + 1e-9, float(params["snap_dgamma"]))
            frame_gap = np.interp(frame_strains, s, gap)
            frame_P = lambda y, k: (P_ext + 3 * eta0 * np.interp(frame_strains[k], s, phi)
                                    * np.interp(frame_strains[k], s, eps)
                                    * (frame_gap[k] ** 2 - y ** 2))
        else:  # steady: walls at imposed J, or Lees-Edwards at imposed rate and phi
            s_end = float(params["strain_end"])
            s = np.arange(0.0, s_end + 1e-9, float(params["out_dgamma"]))
            if kind == "walls_solve":
                s = np.zeros(1)
            if kind in ("walls_steady", "walls_solve"):
                J = float(params["J"])
                gd = gdot_from_J(J, P_ext)
                phi_ss = float(wc_phi_st(J, params["P_hat"], wc))
                P_lay = P_ext
            else:
                gd = float(params["rate"])
                phi_ss = float(params["phi"])
                P_lay = wc_pressure_at_fixed_phi(phi_ss, gd, P_rep, wc)
                if not np.isfinite(P_lay):
                    P_lay = 1e3 * P_rep
                J = J_from_gdot(gd, P_lay)
            # start-up transient then fluctuations about the steady state
            phi = phi_ss + (0.8 - phi_ss) * np.exp(-s / 0.2) if kind != "le_steady" \
                else np.full(len(s), phi_ss)
            phi = phi * (1 + 0.002 * rng.standard_normal(len(s)))
            H_ = H if kind != "le_steady" else float(params["aspect"]) * math.sqrt(
                params["n_particles"] * math.pi * 1.0 / phi_ss / params["aspect"])
            gap = H_ * phi_ss / phi if kind != "le_steady" else np.full(len(s), H_)
            eps = np.zeros(len(s))
            # synthetic mu rule: mu = mu_base + 0.25 f + 0.9 J^0.5 (write_block adds 0.25 f)
            mu_c = knobs.get("mu_base", 0.1) + 0.9 * math.sqrt(J)
            steps, times = write_block(obs, s, gd, phi, gap, P_lay, eps, mu_c, prof_names, 0)
            frame_strains = np.arange(0, s_end + 1e-9, float(params["snap_dgamma"]))
            if kind == "walls_solve":
                frame_strains = np.zeros(1)
            frame_gap = np.interp(frame_strains, s, gap)
            frame_P = lambda y, k: np.full(np.shape(y), P_lay)

        _bytes_attr(obs, "status", "complete")
        if kind in ("walls_transient", "model") and "P_bottom" in obs:
            obs.attrs["P_bottom_0plus"] = float(obs["P_bottom/value"][1])
        if kind in ("walls_steady", "le_steady"):  # sim/run.c steady_averages()
            st = obs.create_group("steady")
            sel = obs["strain/value"][()] >= params["steady_from"] * params["strain_end"]
            for name in STEADY_NAMES:
                if kind == "le_steady" and name in ("P_bottom", "phi_bulk"):
                    continue  # walls quantities: sim/run.c skips them for Lees-Edwards
                v = obs[name + "/value"][()][sel]
                st.attrs[name] = float(v.mean())
                st.attrs[name + "_std"] = float(v.std())
        if kind == "model":
            _bytes_attr(f, "source", "model")
        if want_particles and kind != "model":
            _write_particles(f, rng, params, frame_strains, frame_gap, frame_P, s, steps,
                             times, wc)
        if kind == "walls_solve":
            _write_solve(f, rng, params)
    return path


def _write_solve(f, rng, params):
    """What mode = solve adds (sim/run.c run_solve_mode): the non-affine particle velocities of
    the one frame, the pair table of the pairs with h < h_cut and the stress split, with random
    but consistent values (pairs = contact + lubrication + dashpot)."""
    pa = f["particles/all"]
    pos = pa["position/value"][0]
    rad = pa["radius"][()]
    kind = pa["kind"][()]
    N = len(rad)
    step, time = pa["position/step"][()], pa["position/time"][()]
    _write_series(pa, "nonaffine_velocity", step, time, rng.standard_normal((1, N, 2)),
                  SOLVE_PARTICLE_SERIES["nonaffine_velocity"][1])
    _write_series(pa, "nonaffine_omega", step, time, rng.standard_normal((1, N)),
                  SOLVE_PARTICLE_SERIES["nonaffine_omega"][1])
    lx = float(pa["box/edges/value"][0, 0])
    d = pos[None, :, :] - pos[:, None, :]
    d[..., 0] -= lx * np.round(d[..., 0] / lx)
    dist = np.sqrt((d ** 2).sum(-1))
    asum = rad[:, None] + rad[None, :]
    h = 2 * (dist - asum) / asum
    wall = kind != KIND_MOBILE
    ok = (h < float(params["h_cut"])) & ~(wall[:, None] & wall[None, :])
    ii, jj = np.nonzero(np.triu(ok, 1))
    npair = len(ii)
    n = d[ii, jj] / dist[ii, jj][:, None]
    fs = np.where((h[ii, jj] <= 0)[:, None], -n * rng.random((npair, 1)), 0.0)
    ft = fs + 0.1 * rng.standard_normal((npair, 2))
    sp = f.create_group("solve")
    pg = sp.create_group("pairs")
    cols = dict(i=ii.astype(np.int32), j=jj.astype(np.int32),
                contact_state=np.where(h[ii, jj] <= 0, 1, 0).astype(np.int32), h=h[ii, jj],
                dist=dist[ii, jj], normal=n, force_total=ft, force_spring=fs)
    for name, v in cols.items():
        ds = pg.create_dataset(name, data=v)
        _bytes_attr(ds, "unit", SOLVE_PAIRS[name][1])
    area = lx * float(pa["box/wall_top/value"][0])
    r = (dist[ii, jj][:, None] * n)
    hyd = ft - fs
    lub = h[ii, jj] > 0
    parts = dict(contact=r.T @ fs / area, lubrication=r[lub].T @ hyd[lub] / area,
                 dashpot=r[~lub].T @ hyd[~lub] / area, drag=rng.standard_normal((2, 2)))
    parts["pairs"] = parts["contact"] + parts["lubrication"] + parts["dashpot"]
    st = sp.create_group("stress")
    for name in SOLVE_STRESS:
        ds = st.create_dataset(name, data=parts[name])
        _bytes_attr(ds, "unit", "F_u/a")
    st.attrs["area"] = area
    for k, v in dict(solver="cholmod", solver_path="cholmod", units="synthetic").items():
        _bytes_attr(sp, k, v)
    for k, v in dict(solver_iterations=0, solver_fallbacks=0).items():
        sp.attrs[k] = np.int64(v)
    P_ext = p_ext(params)
    for k, v in dict(solver_residual=1e-15, solve_seconds=1e-3,
                     gdot=gdot_from_J(float(params["J"]), P_ext), P_ext=P_ext,
                     wall_velocity=0.0).items():
        sp.attrs[k] = float(v)


def _write_particles(f, rng, params, frame_strains, frame_gap, frame_P, s, steps, times, wc):
    """H5MD /particles/all: a relaxed bidisperse packing, sheared affinely and dilated with the
    wall gap, frictional state drawn from the local pressure."""
    walls = params["geometry"] == "walls"
    nmob = int(params["n_particles"])
    r_m = _bidisperse_radii(rng, nmob, params["size_ratio"])
    area = np.sum(math.pi * r_m ** 2)
    gap0 = float(frame_gap[0])
    P_rep = p_rep(params)
    if walls:
        # l_x from the mobile area in the space between the wall rows (a visible, dense layer)
        lx = area / (0.80 * (gap0 - 1.0))
        x, y = _relax_packing(rng, r_m, lx, 0.6, gap0 - 0.6, False)
        xb, rb = _wall_row(lx, rng, params["size_ratio"])
        xt, rt = _wall_row(lx, rng, params["size_ratio"])
        xt = (xt + 0.37 * lx) % lx
        radius = np.r_[r_m, rb, rt]
        kind = np.r_[np.zeros(nmob, int), np.ones(len(rb), int), np.full(len(rt), 2)]
    else:
        ly = gap0
        lx = area / (float(params["phi"]) * ly)
        x, y = _relax_packing(rng, r_m, lx, 0.0, ly, True)
        radius = r_m
        kind = np.zeros(nmob, int)
    N = len(radius)
    nf = len(frame_strains)
    fstep = np.interp(frame_strains, s, steps).round().astype(np.int64)
    ftime = np.interp(frame_strains, s, times)
    pos = np.zeros((nf, N, 2))
    vel = np.zeros((nf, N, 2))
    ang = np.zeros((nf, N))
    fr = np.zeros((nf, N))
    gdot = float(frame_strains[-1] / ftime[-1]) if ftime[-1] > 0 else 1.0
    for k, g in enumerate(frame_strains):
        scale = frame_gap[k] / gap0
        ym = y * scale if walls else y
        # affine shear of the walls layer (an LE packing is left unsheared: its images would
        # need the LE offset to stay overlap-free)
        xm = (x + (g * ym if walls else 0.0) + 0.05 * rng.standard_normal(nmob)) % lx
        ym = ym + 0.02 * rng.standard_normal(nmob)
        if walls:
            top = frame_gap[k]
            xw_t = (xt + g * top) % lx
            pos[k] = np.c_[np.r_[xm, xb, xw_t], np.r_[ym, np.zeros(len(rb)),
                                                       np.full(len(rt), top)]]
            P_loc = frame_P(ym, k)
        else:
            pos[k] = np.c_[xm, ym % gap0]
            P_loc = frame_P(ym, k)
        vel[k, :, 0] = gdot * pos[k, :, 1] + 0.1 * gdot * rng.standard_normal(N)
        vel[k, :, 1] = 0.1 * gdot * rng.standard_normal(N)
        ang[k] = -0.5 * g + 0.3 * rng.standard_normal(N)
        p2 = _frictional_fraction(P_loc, P_rep, wc["A"])
        u = rng.random(nmob)
        state = np.where(u < p2, 2, np.where(u < p2 + (1 - p2) * 0.75, 1, 0))
        fr[k, :nmob] = state
        if walls:
            fr[k, nmob:] = 0
    pa = f.create_group("particles/all")
    for name, val in (("position", pos), ("velocity", vel), ("angle", ang), ("frictional", fr)):
        _write_series(pa, name, fstep, ftime, val, PARTICLE_SERIES[name][1])
    d = pa.create_dataset("radius", data=radius)
    _bytes_attr(d, "unit", "a")
    pa.create_dataset("kind", data=kind.astype(np.int32))
    # as sim/run.c writes the box: edges, wall_top (0 for LE) and le_shift are series
    box = pa.create_group("box")
    _bytes_attr(box, "boundary", "periodic,none" if walls else "periodic,periodic")
    _bytes_attr(box, "geometry", params["geometry"])
    _write_series(box, "edges", fstep, ftime, np.c_[np.full(nf, lx), frame_gap], "a")
    _write_series(box, "wall_top", fstep, ftime, frame_gap if walls else np.zeros(nf), "a")
    _write_series(box, "le_shift", fstep, ftime,
                  np.zeros(nf) if walls else (frame_strains * frame_gap) % lx, "a")
    pa.create_dataset("id", data=np.arange(N, dtype=np.int32))


# ---------------------------------------------------------------------------------------------


def describe(path, out=sys.stdout):
    """Print every group / dataset with shape, dtype and unit."""
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                u = obj.attrs.get("unit")
                out.write("%-55s %-18s %-8s %s\n" % (name, obj.shape, obj.dtype,
                                                     as_str(u) if u is not None else ""))
            else:
                out.write("%s/\n" % name)
        f.visititems(visit)


def smoke(outdir):
    """End-to-end test of the tools on synthetic files: check_h5 accepts them (and its own
    defect self-test passes), plot_run / movie / plot_steady write non-empty PNGs for walls
    transient (DEM with prep and particles), Lees-Edwards steady and model files, and the
    steady fit recovers the flow-rule parameters the synthetic runs were made with (SM2 values,
    0.2 % noise): |phi_J error| < 0.003, |k error| < 0.03, |beta error| < 0.03, |A - 4.5| < 0.1;
    with the binary built, fig3.py and report.py on synthetic Fig 3a transients, the report with
    a fit of its own directory (its residual table, the model's band from the fit's bootstrap
    resamples, the starting phi), a Fig 3c row (a synthetic step beside a Fig 3c sweep: the model
    from both starting phi and the constant-volume columns) and the constant-volume check on
    synthetic Lees-Edwards boxes (the boxes' J_max bracket holds the model's); the figure CSVs
    (Fig 2c/2d of plot_model.py, Fig 3a/3b/3c of fig3.py) against the numbers read here from
    the files they come from. Returns 0 when everything passes, 1 otherwise."""
    import os
    import re
    import subprocess
    here = os.path.dirname(os.path.abspath(__file__))
    py = sys.executable or "/usr/bin/python3"
    os.makedirs(outdir, exist_ok=True)
    fails = []

    def run(args, expect_rc=0):
        r = subprocess.run([py] + args, capture_output=True, text=True)
        ok = r.returncode == expect_rc
        print("%-4s %s" % ("ok" if ok else "FAIL", " ".join(os.path.basename(x) for x in args)))
        if not ok:
            fails.append(" ".join(args))
            sys.stdout.write(r.stdout[-2000:] + r.stderr[-2000:])
        return r

    def exists(path):
        ok = os.path.isfile(path) and os.path.getsize(path) > 5000
        if not ok:
            fails.append("missing or tiny " + path)
            print("FAIL missing or tiny %s" % path)

    tool = lambda n: os.path.join(here, n)

    def run_pb0(path):  # a DEM file's P_b(0+)/P_rep, read here (fig3.py's estimator, window 0.5)
        with h5py.File(path, "r") as f:
            pr = p_rep(attrs_dict(f["parameters"]), attrs_dict(f["observables"]))
            return pb_peak(f["observables/strain/value"][()],
                           f["observables/P_bottom/value"][()], 0.5)[0] / pr

    def csv_check(path, what, cond):
        ok = bool(cond)
        print("%-4s %s: %s" % ("ok" if ok else "FAIL", os.path.basename(path), what))
        if not ok:
            fails.append("%s: %s" % (path, what))

    def close(a, b, rel=1e-5):
        return math.isfinite(a) and math.isfinite(b) and abs(a - b) <= rel * max(abs(a), abs(b))

    def figure_csv(path):  # (notes, rows) or ([], []) with the failure recorded
        try:
            return read_figure_csv(path)
        except OSError as e:
            fails.append("%s: %s" % (path, e))
            print("FAIL %s: %s" % (path, e))
            return [], []

    files = {}
    for kind in ("walls_transient", "le_steady", "model"):
        files[kind] = make_synthetic(os.path.join(outdir, kind + ".h5"), kind, seed=11)
        run([tool("check_h5.py"), files[kind]])
    run([tool("check_h5.py"), "--selftest", os.path.join(outdir, "selftest")])
    for kind, path in files.items():
        for log in ([], ["--log"]):
            pre = os.path.join(outdir, kind + ("_log" if log else ""))
            run([tool("plot_run.py"), path, pre] + log)
            for part in ("timeseries", "spacetime", "profiles") + (
                    ("snapshot",) if kind != "model" else ()):
                exists("%s_%s.png" % (pre, part))
    mdir = os.path.join(outdir, "movie")
    run([tool("movie.py"), files["walls_transient"], mdir, "--every", "4", "--no-mp4"])
    exists(os.path.join(mdir, "frame_00000.png"))
    run([tool("movie.py"), files["model"], mdir], expect_rc=1)  # no particles: an error
    # Fig 2c/d's numbers beside their PNGs (plot_model.py): every output of both files, as drawn
    pre = os.path.join(outdir, "fig2")
    run([tool("plot_model.py"), files["model"], pre, "--dem", files["walls_transient"]])
    notes, rows = figure_csv(pre + "_fig2c.csv")
    with h5py.File(files["walls_transient"], "r") as f:
        pr = p_rep(attrs_dict(f["parameters"]), attrs_dict(f["observables"]))
        g_d = f["observables/strain/value"][()]
        pb_d = f["observables/P_bottom/value"][()] / pr
        w_d = f["observables/wall_position/value"][()]
        phb_d = f["observables/phi_bulk/value"][()]
        nbin = f["observables/profiles/P/value"].shape
    with h5py.File(files["model"], "r") as f:
        nbin_m = f["observables/profiles/P/value"].shape
    dem = [r for r in rows if r.get("series") == "dem"]
    csv_check(pre + "_fig2c.csv", "%d DEM rows for %d outputs, P_b, dH, phi_bulk as in the file"
              % (len(dem), len(g_d)),
              len(dem) == len(g_d) and all(close(r["strain"], g, 1e-6) or g == 0 == r["strain"]
                                           for r, g in zip(dem, g_d))
              and all(close(r["P_bottom_over_Prep"], v) for r, v in zip(dem, pb_d))
              and all(abs(r["dH_over_a"] - (w - w_d[0])) < 1e-5 * max(1.0, abs(w))
                      for r, w in zip(dem, w_d))
              and all(close(r["phi_bulk"], v) for r, v in zip(dem, phb_d))
              and any(n.startswith("P_ext/P_rep = ") for n in notes))
    notes, rows = figure_csv(pre + "_fig2d.csv")
    csv_check(pre + "_fig2d.csv", "one row per profile bin and output of each file (%d)"
              % len(rows), sum(r.get("series") == "dem" for r in rows) == nbin[0] * nbin[1]
              and sum(r.get("series") == "model" for r in rows) == nbin_m[0] * nbin_m[1])
    steady = []
    for i, J in enumerate((1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 3e-1)):
        for P_hat in (0.1, 1000.0):
            steady.append(make_synthetic(os.path.join(outdir, "steady_%g_%g.h5" % (P_hat, J)),
                                         "walls_steady", seed=100 + 2 * i + (P_hat > 1),
                                         J=J, P_hat=P_hat))
    branch_runs = list(steady)  # the two branches' runs, without the transition's below
    for P_hat in (3.0, 6.0):
        steady.append(make_synthetic(os.path.join(outdir, "steady_%g_0.01.h5" % P_hat),
                                     "walls_steady", seed=int(200 + P_hat), J=1e-2, P_hat=P_hat))
    pre = os.path.join(outdir, "steady")
    run([tool("plot_steady.py")] + steady + [pre])
    exists(pre + ".png")
    try:
        txt = open(pre + "_fit.txt").read()
        val = lambda k: float(re.search(r"^%s = ([-0-9.eE+]+)" % re.escape(k), txt, re.M)
                                .group(1))
        for b, (pj, pk, pb) in (("frictionless", ("phi0", "k0", "beta0")),
                                ("frictional", ("phi1", "k1", "beta1"))):
            for key, ref, tol in (("phi_J", WC_PAPER[pj], 3e-3), ("k", WC_PAPER[pk], 3e-2),
                                  ("beta", WC_PAPER[pb], 3e-2)):
                got = val("%s.%s" % (b, key))
                ok = abs(got - ref) < tol
                print("%-4s fit %s.%s = %.4f (made with %.4f, tol %g)"
                      % ("ok" if ok else "FAIL", b, key, got, ref, tol))
                if not ok:
                    fails.append("fit %s.%s" % (b, key))
        for key, tol in (("A_from_frictional_fraction", 0.1), ("A_fit_phi", 0.2)):
            A = val(key)
            ok = abs(A - WC_PAPER["A"]) < tol
            print("%-4s fit %s = %.3f (made with %.1f)" % ("ok" if ok else "FAIL", key, A,
                                                          WC_PAPER["A"]))
            if not ok:
                fails.append("fit " + key)
    except (OSError, AttributeError, ValueError) as e:
        fails.append("fit file: %s" % e)
        print("FAIL fit file: %s" % e)
    # Fig 3 and the report on synthetic Fig 3a transients (2 seeds per H, one mu_p = 0 run),
    # against a real model sweep when the binary is built (tests run after `make`)
    fdir = os.path.join(outdir, "figs")
    os.makedirs(os.path.join(fdir, "fig3a"), exist_ok=True)
    for H in (30.0, 60.0, 120.0):
        for s in (1, 2):
            # preparations that stopped at their cap unsteady: H = 60 seed 2 (left out of the
            # mean: seed 1 is steady), both seeds at H = 120 (kept, flagged)
            make_synthetic(os.path.join(fdir, "fig3a", "H%g_s%d.h5" % (H, s)), "walls_transient",
                           seed=300 + 10 * int(H) + s, H=H, P_hat=0.2, J_i=1e-3, J_f=0.1,
                           prep_steady=int(H == 30.0 or (H == 60.0 and s == 1)))
    make_synthetic(os.path.join(fdir, "fig3a", "H30_mu0.h5"), "walls_transient", seed=399, H=30.0,
                   P_hat=0.2, J_i=1e-3, J_f=0.1, mu_p=0.0)
    # frictionless preparations: above H/a = MU0_STEP_HMAX the step of one is the mu_p = 0 point
    # (fig3a_dem_paths); at or below it the step on the step springs is
    os.makedirs(os.path.join(fdir, "fig3a_prep"), exist_ok=True)
    for H in (120.0, 960.0):
        make_synthetic(os.path.join(fdir, "fig3a_prep", "H%g_mu0.h5" % H), "walls_transient",
                       seed=700 + int(H), H=H, P_hat=0.2, J_i=1e-3, J_f=0.1, mu_p=0.0)
    want = sorted(os.path.join(fdir, "fig3a", x) for x in os.listdir(os.path.join(fdir, "fig3a"))
                  if x.endswith(".h5")) + [os.path.join(fdir, "fig3a_prep", "H960_mu0.h5")]
    ok = fig3a_dem_paths(fdir) == want
    print("%-4s fig3a_dem_paths: fig3a/*.h5 and the frictionless preparation above H/a = %g"
          % ("ok" if ok else "FAIL", MU0_STEP_HMAX))
    if not ok:
        fails.append("fig3a_dem_paths: %s" % fig3a_dem_paths(fdir))
    # the denser preparation (report "A denser preparation"): J_i = 1e-4 at H = 60 and 120
    os.makedirs(os.path.join(fdir, "fig3a_ji"), exist_ok=True)
    for H in (60.0, 120.0):
        make_synthetic(os.path.join(fdir, "fig3a_ji", "H%g_Ji1e-4_s1.h5" % H), "walls_transient",
                       seed=500 + int(H), H=H, P_hat=0.2, J_i=1e-4, J_f=0.1, prep_steady=1)
    # restacked preparations (report "Restacked preparations against fresh ones") at H = 30,
    # beside the two steady fresh seeds there
    os.makedirs(os.path.join(fdir, "fig3a_stack"), exist_ok=True)
    for s in (1, 2):
        make_synthetic(os.path.join(fdir, "fig3a_stack", "H30_s%d.h5" % s), "walls_transient",
                       seed=600 + s, H=30.0, P_hat=0.2, J_i=1e-3, J_f=0.1, prep_steady=1)
    # the seeds' spread (report "The seeds' spread"): the two steady H = 30 packings, each
    # stepped from three instants of its re-preparation (tools/fig3a_jobs.sh STARTS)
    os.makedirs(os.path.join(fdir, "fig3a_starts"), exist_ok=True)
    for s in (1, 2):
        for i, L in enumerate((0.1, 0.2, 0.3)):
            make_synthetic(os.path.join(fdir, "fig3a_starts", "H30_s%d_r%g.h5" % (s, L)),
                           "walls_transient", seed=650 + 10 * s + i, H=30.0, P_hat=0.2, J_i=1e-3,
                           J_f=0.1, init=os.path.join(fdir, "fig3a", "H30_s%d.h5" % s),
                           init_frame=0, prep_strain_min=L, prep_strain_max=L, particles=False)
    binary = os.path.join(os.path.dirname(here), "build", "shearjam")
    if os.access(binary, os.X_OK):
        sweep = os.path.join(fdir, "model_fig3.h5")
        r = subprocess.run([binary, "model", os.path.join(os.path.dirname(here), "configs",
                                                          "model_fig3.ini"),
                            "--sweep", "H", "--set", "sweep_H=12.5,30,60,120",
                            "--set", "output=" + sweep], capture_output=True, text=True)
        if r.returncode != 0:
            fails.append("model sweep: " + r.stderr[-300:])
        else:
            dems = sorted(os.path.join(fdir, "fig3a", x) for x in os.listdir(os.path.join(fdir, "fig3a")))
            run([tool("fig3.py"), "--sweep-H", sweep, "--dem-dir", fdir,
                 "--out", os.path.join(fdir, "fig3")])
            for part in ("fig3a", "fig3b"):
                exists(os.path.join(fdir, "fig3_%s.png" % part))
            # their numbers (fig3_fig3a.csv): the sweep's P_b(0+) per H, the seeds' means with
            # H = 60 seed 2 left out (unsteady beside a steady seed 1), H = 120 flagged
            notes, rows = figure_csv(os.path.join(fdir, "fig3_fig3a.csv"))
            with h5py.File(sweep, "r") as f:
                pr = p_rep(attrs_dict(f["parameters"]), attrs_dict(f["sweep"]))
                mod = dict(zip(f["sweep/H"][()], f["sweep/frictional/P_bottom_0plus"][()].ravel()
                               / pr))
            m = {r["H_over_a"]: r["Pb0_over_Prep"] for r in rows
                 if r["series"] == "model" and r["branch"] == "frictional"}
            csv_check("fig3_fig3a.csv", "the model's frictional P_b(0+) at the sweep's %d H"
                      % len(mod), sorted(m) == sorted(mod) and all(close(m[h], v)
                                                                   for h, v in mod.items()))
            d = {(r["H_over_a"], r["branch"]): r for r in rows if r["series"] == "dem"}
            f3 = lambda n: os.path.join(fdir, "fig3a", n)
            mean30 = (run_pb0(f3("H30_s1.h5")) + run_pb0(f3("H30_s2.h5"))) / 2
            checks = ((30.0, "frictional", mean30, 2, ""),
                      (60.0, "frictional", run_pb0(f3("H60_s1.h5")), 1, ""),
                      (120.0, "frictional", (run_pb0(f3("H120_s1.h5")) + run_pb0(f3("H120_s2.h5")))
                       / 2, 2, "preparation not steady"),
                      (30.0, "frictionless", run_pb0(f3("H30_mu0.h5")), 1, ""),
                      # gamma_D at H/a = 960 is above the synthetic cap of 5 strains
                      (960.0, "frictionless",
                       run_pb0(os.path.join(fdir, "fig3a_prep", "H960_mu0.h5")), 1,
                       "preparation shorter than its relaxation strain (fill decides)"))
            for h, b, v, n, note in checks:
                r = d.get((h, b))
                csv_check("fig3_fig3a.csv", "DEM %s H/a = %g: %.6g over %d seed(s)%s"
                          % (b, h, v, n, ", " + note if note else ""),
                          r is not None and close(r["Pb0_over_Prep"], v) and r["n_seeds"] == n
                          and r["note"] == note)
            left = [r for r in rows if r["series"] == "dem_left_out"]
            csv_check("fig3_fig3a.csv", "H/a = 60 seed 2 is the one seed left out",
                      len(left) == 1 and left[0]["H_over_a"] == 60.0
                      and close(left[0]["Pb0_over_Prep"], run_pb0(f3("H60_s2.h5")))
                      and left[0]["note"].endswith("H60_s2.h5"))
            csv_check("fig3_fig3a.csv", "its comment lines name the sweep and the DEM files",
                      any(n.startswith("model: " + sweep) for n in notes)
                      and sum(n.startswith("dem: ") for n in notes) == 8)
            notes, rows = figure_csv(os.path.join(fdir, "fig3_fig3b.csv"))
            dh = {r["H_over_a"] for r in rows if r["series"] == "dem"}
            csv_check("fig3_fig3b.csv", "model and DEM profiles (DEM at H/a %s), y/H in [0, 1]"
                      % sorted(dh), dh and any(r["series"] == "model" for r in rows)
                      and all(-1e-9 <= r["y_over_H"] <= 1.0 + 1e-9 and r["P_over_Prep"] > 0
                              for r in rows))
            # the paper tier's own fit beside the runs: the report's residual table and the
            # model's band from the fit's bootstrap resamples
            run([tool("plot_steady.py")] + steady + [os.path.join(fdir, "sm1_steady"),
                                                     "--write-ini",
                                                     os.path.join(fdir, "flowrules_fit.ini"),
                                                     "--bootstrap", "20", "--A-from", "phi"])
            # gamma0 and the drag inside the layers (report "γ0 and the drag inside the DEM
            # layers"); the synthetic profiles give no law, so no --write-law
            run([tool("gamma0_local.py")] + dems + [os.path.join(fdir, "g0local")])
            # a Fig 3c sweep (paper's rules; J_max ~ 0.0035 at phi = 0.8176), for the Fig 3c
            # section and the constant-volume boxes' section
            r = subprocess.run([binary, "model", os.path.join(os.path.dirname(here), "configs",
                                                              "model_fig3c.ini"),
                                "--sweep", "Jf", "--set", "sweep_H_J_f=25",
                                "--set", "sweep_J_f=0.001,0.003,0.01",
                                "--set", "output=" + os.path.join(fdir, "model_fig3c.h5")],
                               capture_output=True, text=True)
            if r.returncode != 0:
                fails.append("model Jf sweep: " + r.stderr[-300:])
            # one Fig 3c step (H = 25, J_f = 0.01): a row of the Fig 3c table
            os.makedirs(os.path.join(fdir, "fig3c"), exist_ok=True)
            make_synthetic(os.path.join(fdir, "fig3c", "H25_J0.01_s1.h5"), "walls_transient",
                           seed=710, H=25.0, P_hat=0.75, J_i=1e-3, J_f=0.01, prep_steady=1,
                           particles=False)
            # Fig 3c's numbers (fig3c.py --sweep-Jf): the model per J_f, the constant volume,
            # the DEM step
            step = os.path.join(fdir, "fig3c", "H25_J0.01_s1.h5")
            run([tool("fig3.py"), "--sweep-Jf", os.path.join(fdir, "model_fig3c.h5"), "--dem",
                 step, "--out", os.path.join(fdir, "fig3jf")])
            notes, rows = figure_csv(os.path.join(fdir, "fig3jf_fig3c.csv"))
            ser = lambda k: [r for r in rows if r["series"] == k]
            dem = ser("dem")
            csv_check("fig3jf_fig3c.csv", "3 J_f of the model per branch, 3 constant-volume rows, "
                      "the DEM step", len([r for r in ser("model") if r["branch"] == "frictional"])
                      == 3 and len(ser("constant_volume")) == 3 and len(dem) == 1
                      and dem[0]["H_over_a"] == 25.0 and close(dem[0]["J_f"], 0.01)
                      and close(dem[0]["Pb0_over_Prep"], run_pb0(step)))
            # Fig 3c's constant-volume limit in the DEM (report section of that name):
            # Lees-Edwards boxes at phi = 0.8176 whose pressure is the paper's rules'
            # constant-volume P (1e3 P_rep where there is none): they flow at J_f = 0.002 and
            # 0.003 and jam at 0.005
            os.makedirs(os.path.join(fdir, "cv"), exist_ok=True)
            for k, jf in enumerate((0.002, 0.003, 0.005)):
                make_synthetic(os.path.join(fdir, "cv", "phi0.8176_J%g_s1.h5" % jf), "le_steady",
                               seed=700 + k, phi=0.8176, rate=0.75 * jf, n_particles=1000,
                               strain_end=1.5, out_dgamma=0.05, steady_from=0.5,
                               particles=False)
            # the same boxes on stiff springs, stepped (cv_step): the section beside the soft
            # boxes at the same points
            os.makedirs(os.path.join(fdir, "cv_step"), exist_ok=True)
            for k, jf in enumerate((0.003, 0.005)):
                make_synthetic(os.path.join(fdir, "cv_step", "H400_phi0.8176_J%g_s1.h5" % jf),
                               "le_steady", seed=720 + k, phi=0.8176, rate=0.75 * jf,
                               n_particles=1000, kn=163840.0, strain_end=0.3, out_dgamma=0.01,
                               disp_max=layer_disp_max(163840.0, jf), steady_from=0.5,
                               particles=False)
            # the transition on the steps' fixed springs (report "The transition on the steps'
            # springs"): runs at J = 0.01 beside the SM1 ones at P_hat = 3 and 6, made with
            # A = 9, fitted with SM1's branches only (the SM1 runs across the transition left
            # out, as tools/figures.sh does): A adjusted to them must come back near 9
            os.makedirs(os.path.join(fdir, "sm1_kn"), exist_ok=True)
            kn_runs = [make_synthetic(os.path.join(fdir, "sm1_kn", "H400_J0.01_P%g_s1.h5" % ph),
                                      "walls_steady", seed=int(800 + ph), J=1e-2, P_hat=ph,
                                      A=9.0, kn=163840.0) for ph in (3.0, 6.0)]
            run([tool("plot_steady.py")] + branch_runs + kn_runs
                + [os.path.join(fdir, "sm1_kn_steady"), "--write-ini",
                   os.path.join(fdir, "flowrules_kn.ini"), "--bootstrap", "20", "--A-from", "phi"])
            try:
                txt = open(os.path.join(fdir, "sm1_kn_steady_fit.txt")).read()
                A = float(re.search(r"^A_fit_phi = ([-0-9.eE+]+)", txt, re.M).group(1))
                ok = abs(A - 9.0) < 0.5
                print("%-4s fixed springs' fit A_fit_phi = %.3f (made with 9)"
                      % ("ok" if ok else "FAIL", A))
                if not ok:
                    fails.append("fixed springs' fit A_fit_phi = %g" % A)
            except (OSError, AttributeError, ValueError) as e:
                fails.append("fixed springs' fit file: %s" % e)
            run([tool("report.py"), fdir, "--bin", binary, "--band", "5"])
            try:
                rep = open(os.path.join(fdir, "report.md")).read()
                # each H row: the 2-seed mean with its spread and count, the step's springs,
                # the preparations (fill, steady count, phi_bulk, P_b/P_ext, where the steps
                # start), the model from the flow rule and from the DEM's phi_bulk with their
                # differences; H = 30 also mu_p = 0
                num, dif = r"[0-9.e+]+", r"[+-][0-9]+ %%"  # formatted twice
                prep = r"fill 0\.78; steady %s; φ_bulk 0\.8[0-9]{3}; P_b/P_ext [0-9.]+–[0-9.]+"
                band = r"[0-9.e+]+–[0-9.e+]+"
                step = r"; at the step P_b/P_ext [0-9.]+–[0-9.]+"  # fig3.step_start's range
                row = (r"^\| %%s \| %s ± %%s \(%%d\) \| %s \| %s%%s%s \| %s \| %s \| %s \|"
                       r" %s \| %s \| %s \| " % (num, num, prep, step, num, band, dif, num, band,
                                                  dif))
                left = r"; left out, unsteady: P_b\(0⁺\) %s \(φ_bulk 0\.8[0-9]{3}, P_b/P_ext [0-9.]+\)" % num
                for pat in (row % ("30", num, 2, "2/2", "") + r"[0-9.e+]+ ± — \(1\) \|",
                            row % ("60", "—", 1, "1/1", left) + r"— \|",
                            row % ("120", num, 2, "0/2", "") + r"— \|",
                            # the sweep stops at 120: no model beside it
                            r"^\| 960 \| — \| — \| — \| — \| — \| — \| — \| — \| — \| %s ± — \(1\);"
                            r" the preparation's step, k_n [0-9.e+]+ \| — \| — \|$" % num,
                            r"^Slope d ln P_b / d ln H between H/a = 60 and 120: DEM [0-9.-]+, "
                            r"model \(flow rule\) [0-9.-]+, model \(DEM φ\) [0-9.-]+",
                            r"^Not every preparation ended steady at H/a = 120:",
                            r"^The DEM's mean ± sd meets the model's band at [0-3] of 2 H ≥ 50",
                            r"^Starting φ: the sweep \(flow rule at J_i\) 0\.8[0-9]{3}; the SM1"
                            r" runs at J_i \(frictionless, 1\) 0\.8[0-9]{3}; the preparations'"
                            r" φ_bulk at H/a ≥ 50 0\.8[0-9]{3}–0\.8[0-9]{3} \(4 runs\)",
                            r"^\| frictional \| 0\.01 \| 1 \| 0\.[0-9]{4} ± — \| 0\.[0-9]{4} \|"
                            r" [+-]0\.[0-9]{4} \| [0-9.]+ \| [0-9.]+ \| [+-][0-9]+ % \| yes \|",
                            # across the transition: the intermediate runs against the mixture
                            r"^\| 0\.01 \| 3 \| 1 \| 0\.[0-9]{4} \| 0\.[0-9]{4} \| [+-]0\.[0-9]{4} \|"
                            r" 0\.[0-9]{3} \| 0\.[0-9]{3} \|$",
                            r"^\| 30 \| 2 \| [0-9.e+]+ / [0-9.e+]+ \|",
                            # the preparations across the layer: only H/a >= 100 (two seeds),
                            # each half's phi and P, the model from either half and phi_bulk
                            r"^\| 120 \| 2 \| 0\.[78][0-9]{3} \| 0\.[78][0-9]{3} \|"
                            r" [+-]0\.[0-9]{4} … [+-]0\.[0-9]{4} \| [0-9]\.[0-9]{2} \|"
                            r" [0-9]\.[0-9]{2} \| %s \| %s \| %s \| %s / %s \|$"
                            % ((num,) * 3 + (dif % (),) * 2),
                            r"^\| 30 \| %s ± %s \(2\) \| 0\.8[0-9]{3} \| 0\.[0-9]{3} \|"
                            r" 0\.[0-9]{3}–0\.[0-9]{3} \|" % (num, num),
                            r"^## Contact stiffness\n\nNo stiffness ladder",
                            # the Fig 3c row: the model from the flow rule's and the DEM's φ,
                            # and the constant-volume state at both (jammed at J_f = 0.01)
                            r"^\| 25 \| 0\.01 \| [0-9.]+ ± — \(1\) \| 2000 \| 0\.8[0-9]{3} \| [0-9.]+ \|"
                            r" [+-][0-9]+ % \| [0-9.]+ \| [+-][0-9]+ % \| jammed \| jammed \|$",
                            # the boxes flow below the rules' J_max and jam above it
                            r"^\| 1000 \| 0\.8176 \| 0\.003 \| 1 \| none \| — \| [0-9.]+ \|"
                            r" 0\.[0-9]{3} \| [0-9.e-]+ \| [+-]0\.00[0-9]{2} \| [0-9.]+ \|$",
                            r"^\| 1000 \| 0\.8176 \| 0\.005 \| 1 \| 1 of 1 \| [0-9.]+ \|"
                            r" [0-9.e+]+ \| 0\.[0-9]{3} \| — \| — \| none \(jammed\) \|$",
                            r"^\| 1000 \| 0\.8176 \| 0\.003 – 0\.005 \| 0\.00[34][0-9]* \|"
                            r" 0\.[6-9][0-9] – 1\.[0-9]{2} \|$",
                            # the stiff boxes beside the soft ones, and their bracket
                            r"^\| 0\.8176 \| 0\.003 \| 1\.64e\+05 \| 0\.0003125 \| 1 \| none \| — \|"
                            r" [0-9.]+ \| 0\.[0-9]{3} \| none / — \|$",
                            r"^\| 0\.8176 \| 0\.005 \| 1\.64e\+05 \| 0\.0003125 \| 1 \| 1 of 1 \|"
                            r" [0-9.]+ \|"
                            r" [0-9.e+]+ \| 0\.[0-9]{3} \| 1 of 1 / [0-9.]+ \|$",
                            r"^\| 0\.8176 \| 0\.003 – 0\.005 \| 0\.003 – 0\.005 \| 0\.00[34][0-9]* \|"
                            r" 0\.[6-9][0-9] – 1\.[0-9]{2} \|$",
                            # the transition on the steps' springs: a run beside SM1's, the
                            # model's J_max and Fig 3c on both rule sets
                            r"^\| 0\.01 \| 3 \| 0\.002 \* \| 0\.[78][0-9]{3} \(1\) \| 0\.[78][0-9]{3} \(1\) \|"
                            r" [+-]0\.[0-9]{4} \| 0\.[0-9]{3} / 0\.[0-9]{3} \| [0-9.]+ / [0-9.]+ \|"
                            r" [+-]0\.[0-9]{4} \| [+-]0\.[0-9]{4} \|$",
                            r"^A three ways \(`[^`]*sm1_kn_steady_fit\.txt`\): ",
                            r"^Slope d ln P_b / d ln H between H/a = 60 and 120: DEM [0-9.-]+,"
                            r" model \(SM1\) [0-9.-]+, model \(fixed springs\) [0-9.-]+\.$",
                            r"^\| 0\.8176 \| 1\.64e\+05 \| 0\.003 – 0\.005 \| 0\.00[34][0-9]* \|"
                            r" 0\.[6-9][0-9] – 1\.[0-9]{2} \| 0\.0[0-9]+ \| [0-9.]+ – [0-9.]+ \|$",
                            r"^\| 25 \| 0\.01 \| [0-9.]+ ± — \(1\) \| 2000 \| 0\.8[0-9]{3} \| [0-9.]+ \|"
                            r" [+-][0-9]+ % \| [0-9.]+ \| [+-][0-9]+ % \|$",
                            # A three ways, the model's adjusted to phi (--A-from phi)
                            r"^A three ways \(`[^`]+`\): from the runs' fractions of frictional"
                            r" contacts, 4\.50[0-9]*; adjusted to their φ_bulk .*\), 4\.[45][0-9]*"
                            r" \(2 run\(s\) with J <= inf, rms [0-9.e-]+, bootstrap sd [0-9.e-]+\)\."
                            r" The model runs on 4\.[45][0-9]*, the one adjusted to φ_bulk\.",
                            r"^\| 0\.01 \| 4\.[45][0-9]* \| 2 run\(s\), rms [0-9.e-]+ \|$",
                            r"^\| A \(f = exp\(−A/P̂\)\) \| 4\.[45][0-9]* ± [0-9.e-]+ \| 4\.5 \|$",
                            r"^\*\*Drag\.\*\* The DEM layers obey Darcy's law with R = [0-9.]+ a:"
                            r" the median over 6 frictional runs",
                            r"^\| H/a \| γ0, γ 0\.0056–0\.032 \| γ0, γ 0\.032–0\.1 \| J \|",
                            r"^\| 120 \| 0\.001 \| %s ± %s \(2\) \| 0\.8[0-9]{3} \| %s \| %s \|\n"
                            r"\| 120 \| 0\.0001 \| %s ± — \(1\) \| 0\.8[0-9]{3} \| %s \| %s \|\n"
                            r"\| 120 \| ratio \| [0-9.]+ \|  \| [0-9.]+ \|  \|$"
                            % (num, num, num, dif.replace("%%", "%"), num, num,
                               dif.replace("%%", "%")),
                            r"^Slope d ln P_b / d ln H of the denser preparations between H/a = 60"
                            r" and 120: DEM [0-9.-]+, model [0-9.-]+\.",
                            r"^\| 30 \| fresh \| %s ± %s \(2\) \| %s, %s \| 0\.8[0-9]{3} \|"
                            % (num, num, num, num),
                            r"^\| 30 \| restacked \| %s ± %s \(2\) \| %s, %s \| 0\.8[0-9]{3} \|"
                            r" [0-9.]+–[0-9.]+ \| 2/2 \| [0-9.]+, [0-9.]+ \| %s \| %s \|"
                            % (num, num, num, num, num, dif.replace("%%", "%")),
                            r"^\| 30 \| restacked / fresh \| [0-9.]+ \| difference -?[0-9.]+"
                            r" standard errors \|",
                            r"^\| 30 \| H30_s1\.h5 \| 0\.1, 0\.2, 0\.3 \| %s ± %s \(3\) \| %s–%s \|"
                            r" [0-9.]+–[0-9.]+ \| 0\.8[0-9]{3} \|$" % (num, num, num, num),
                            r"^\| 30 \| 6 \(2\) \| %s ± %s \| %s \| %s \([0-9]+ %% of the mean\) \|"
                            r" %s \| [0-9]+ %% \| [0-9.]+ \(1, 4\) \| %s ± %s \(2\); standard error"
                            r" %s \| %s \(φ_bulk 0\.8[0-9]{3}\) \| %s \|$"
                            % (num, num, num, num, num, num, num, num, num, dif.replace("%%", "%")),
                            r"^Gap to frictional jamming at H/a = 120: the preparations' φ_bulk"
                            r" 0\.8[0-9]{3} − φ1 0\.8[0-9]{3} = -?0\.[0-9]{4} \(the paper's model:"
                            r" φ0 − k0 J_i\^β0 − φ1 = 0\.0166\)\. (At the model's mid-depth J ="
                            r" [0-9.e+-]+, k1 J\^β1 = 0\.[0-9]{4} and the local slope .* about"
                            r" [0-9.]+:|The model's mid-depth state is not yet frictional)"):
                    ok = re.search(pat, rep, re.M) is not None
                    print("%-4s report.md has /%s/" % ("ok" if ok else "FAIL", pat[:50]))
                    if not ok:
                        fails.append("report.md: " + pat)
            except OSError as e:
                fails.append("report.md: %s" % e)
            # the summary under the header: its lines, and its Fig 3a differences are the
            # table's (H/a = 60: the one steady seed; 120: two)
            try:
                rep = open(os.path.join(fdir, "report.md")).read()
                sec = rep.split("\n## Summary\n", 1)
                ok = len(sec) == 2 and sec[0].count("\n## ") == 0
                summ = sec[1].split("\n## ", 1)[0] if ok else ""
                pc = r"[+-][0-9]+ %"
                for pat in (r"^- SM Fig 1 \(`[^`]+`\): frictionless: φ0, k0, β0 .* \(paper 0\.843,"
                            r" 0\.55, 0\.5\); frictional: φ1, k1, β1 .* \(paper 0\.809, 0\.68,"
                            r" 0\.44\); A \(f = exp\(−A/P̂\)\) 4\.[45][0-9]* ± [0-9.e-]+ \(paper"
                            r" 4\.5\)\.$",
                            r"^- Fig 3a \(P̂ = 0\.2, J_i = 0\.001 → J_f = 0\.1\): the model within"
                            r" 20 %% of the DEM at H/a ≥ 50 from the DEM's φ_bulk at [0-2] of 2 H,"
                            r" from the flow rule's φ at [0-2] of 2 \(target: all\); model − DEM,"
                            r" DEM φ / flow rule: H/a 60 (%s) / (%s) \(DEM [0-9.e+]+, 1 seed\);"
                            r" H/a 120 (%s) / (%s) \(DEM [0-9.e+]+, 2 seeds\)\.$" % ((pc,) * 4),
                            # mu_p = 0 at H = 30 (beside the model) and 960 (beyond the sweep)
                            r"^- Fig 3a without friction \(μ_p = 0\): the frictionless model within"
                            r" 20 % of the DEM at [01] of 1 H beside the sweep \(model − DEM:"
                            r" H/a 30 [+-][0-9]+ %, H/a 960 —; —: no such H in the sweep\)\.$",
                            r"^- Fig 3a slope d ln P_b / d ln H between the two largest H, 60 and"
                            r" 120: DEM [0-9.-]+, model \(DEM φ\) [0-9.-]+ \(target ≥ 1\.8 at the"
                            r" largest H: (met|missed)\)\.$",
                            r"^- The γ0 at which the model from the DEM's φ_bulk meets the DEM's"
                            r" Fig 3a P_b\(0⁺\): .*[0-9.]+ at H/a = 120 \(the model runs on"
                            r" [0-9.]+\)\.$",
                            r"^- Fig 3c \(P̂ = 0\.75, J_i = 0\.001\): the model from the DEM's"
                            r" φ_bulk within 20 % of the DEM at [0-9]+ of [0-9]+ \(H/a, J_f\)"
                            r" points at H/a = 25",
                            # no run_job.sh markers and no job lists here
                            r"^- Run time: 0 finished runs, 0 s \(0\.0 h\) of runs in all\.$"):
                    m = re.search(pat, summ, re.M)
                    print("%-4s report.md's summary has /%s/" % ("ok" if m else "FAIL",
                                                                 pat[:50]))
                    if not m:
                        fails.append("report.md summary: " + pat)
                    elif "H/a 60" in pat:  # against the Fig 3a table's difference columns
                        f3 = rep.split("\n## Fig 3a: ", 1)[1].split("\n## ", 1)[0]
                        cols = {h: re.search(r"^\| %s \|(.*)$" % h, f3, re.M).group(1)
                                .split(" | ") for h in ("60", "120")}
                        want = (cols["60"][8], cols["60"][5], cols["120"][8], cols["120"][5])
                        ok = m.groups() == want
                        print("%-4s report summary's Fig 3a differences %s are the table's %s"
                              % ("ok" if ok else "FAIL", m.groups(), want))
                        if not ok:
                            fails.append("report summary's Fig 3a differences")
            except (OSError, IndexError, AttributeError) as e:
                fails.append("report.md summary: %s" % e)
            # fig3.packing_spread on those six steps against the balanced one-way
            # random-effects estimates written out here
            try:
                import report as R
                sd = os.path.join(fdir, "fig3a_starts")
                sta = R.F3.read_dems([os.path.join(sd, x) for x in sorted(os.listdir(sd))
                                      if x.endswith(".h5")], 0.5)
                sp = R.F3.packing_spread(sta)
                v = np.array([[r["pb0"] / r["P_rep"] for r in sta if r["prep_from"] == pk]
                              for pk in sorted({r["prep_from"] for r in sta})])
                sw2 = v.var(axis=1, ddof=1).mean()
                sp2 = max(0.0, (3 * v.mean(axis=1).var(ddof=1) - sw2) / 3)
                ok = (sp["k"] == 2 and sp["N"] == 6 and close(sp["s_w"] ** 2, sw2)
                      and abs(sp["s_p"] ** 2 - sp2) <= 1e-9 * (sp2 + sw2)
                      and close(sp["F"], 3 * v.mean(axis=1).var(ddof=1) / sw2)
                      and close(sp["se"] ** 2, sp2 / 2 + sw2 / 6) and close(sp["mean"], v.mean()))
                print("%-4s fig3.packing_spread: s_w %.4g, s_p %.4g, F %.3g on 2 packings of 3"
                      " steps" % ("ok" if ok else "FAIL", sp["s_w"], sp["s_p"], sp["F"]))
                if not ok:
                    fails.append("fig3.packing_spread")
            except (ImportError, OSError, KeyError) as e:
                fails.append("fig3.packing_spread: %s" % e)
            # the report's γ0 from a peak, round trip: the model's P_b(0+) at γ0 = 0.3 must
            # give back 0.3
            try:
                import argparse
                import tempfile
                import report as R
                sw = R.F3.read_sweep(sweep)
                args = argparse.Namespace(bin=binary)
                cfg = os.path.join(os.path.dirname(here), "configs", "model_fig3.ini")
                with tempfile.TemporaryDirectory() as tmp:
                    base = R.ModelAtPhi(args, sw, cfg, "H", tmp)
                    p3 = R.ModelAtPhi(args, sw, cfg, "H", tmp, ["--set", "gamma0=0.3"])(60.0, 0.82)
                    g = R.gamma0_for(base, 60.0, 0.82, p3)
                ok = math.isfinite(g) and abs(g / 0.3 - 1) < 1e-3
                print("%-4s gamma0 from a model P_b(0+) of %.4g at gamma0 = 0.3: %.6g"
                      % ("ok" if ok else "FAIL", p3, g))
                if not ok:
                    fails.append("report.gamma0_for: %g for 0.3" % g)
            except (ImportError, OSError, ValueError) as e:
                fails.append("report.gamma0_for: %s" % e)
            # the slope estimate 2/(1 + beta1 x) of a thick layer (docs/physics.md §9), by hand:
            # J = 0.1 * 0.2 / 2000 = 1e-5, k1 J^beta1 = 0.5 * 1e-2 = 0.005, x = 0.005 / (0.82 -
            # 0.81 + 0.005) = 1/3, slope 2 / (1 + 0.4 / 3) = 1.76; at P = 10 P_rep f = 0.64:
            # no estimate
            try:
                import report as R

                def gap(p_mid):
                    sw = dict(params=dict(phi1=0.81, k1=0.5, beta1=0.4, A=4.5), P_rep=1.0,
                              attrs=dict(J_i=1e-3, J_f=0.1, P_hat=0.2),
                              frictional=dict(cases={0: dict(H=800.0, P=np.array([1.0, p_mid, 1.0]))}))
                    return " ".join(R.slope_gap_lines(sw, 800.0, 0.82))
                hi, lo = gap(2000.0), gap(10.0)
                ok = ("0.8200 − φ1 0.8100 = 0.0100 (the paper's model: φ0 − k0 J_i^β0 − φ1 = 0.0166)"
                      in hi and "J = 1e-05, k1 J^β1 = 0.0050 " in hi and "is about 1.76:" in hi
                      and "not yet frictional there (f = 0.64 at P/P_rep = 10)" in lo)
                print("%-4s report.slope_gap_lines: %s | %s" % ("ok" if ok else "FAIL", hi[-90:],
                                                                lo[-80:]))
                if not ok:
                    fails.append("report.slope_gap_lines: " + hi + " | " + lo)
            except (ImportError, ValueError) as e:
                fails.append("report.slope_gap_lines: %s" % e)
            # a layer's two halves, by hand: gap 100, 25 slabs of 4 a, margin 6: the bulk is
            # slabs 2-22 (8-92 a), the middle slab 12 (48-52) in neither half; phi 0.80 below
            # it and 0.82 above (the wall slabs 0.5, left out), P = the slab's height: the mean
            # centres 28 (10 ... 46) and 72 (54 ... 90)
            try:
                import fig3 as F3
                yc = 2.0 + 4.0 * np.arange(25)
                phi = np.where(np.arange(25) <= 12, 0.80, 0.82)
                phi[[0, 1, 23, 24]] = 0.5
                got = F3.layer_halves(yc, 100.0, phi, yc, 6.0)
                ok = np.allclose(got, (0.80, 0.82, 28.0, 72.0), rtol=0, atol=1e-12)
                print("%-4s fig3.layer_halves: %s" % ("ok" if ok else "FAIL",
                                                      ", ".join("%.4g" % v for v in got)))
                if not ok:
                    fails.append("fig3.layer_halves: %s" % (got,))
            except ImportError as e:
                fails.append("fig3.layer_halves: %s" % e)
            # the relaxation strain, by hand: gamma_D on the fitted frictionless branch (k0
            # 0.325692, beta0 0.354765) at J_i = 1e-3 and size ratio 1.4 is
            # 4 (3 (1 + 1/1.4)) k0 beta0 1e-3^1.354765 / pi^2 = 2.0769e-5 (H/a)^2: 19.1 at
            # H/a = 960, above a 3-strain cap (fill-decided), 0.30 at 120 (not)
            try:
                import fig3 as F3
                br = (0.325692, 0.354765)

                def seed(h):
                    return dict(prep=dict(H=h, J_i=1e-3, size_ratio=1.4, cap=3.0))
                gd = F3.relax_strain(seed(960.0)["prep"], br)
                ok = (abs(gd / (2.0769e-5 * 960.0 ** 2) - 1) < 1e-4
                      and F3.fill_decided(seed(960.0), br) and not F3.fill_decided(seed(120.0), br)
                      and not F3.fill_decided(seed(960.0), None))
                print("%-4s fig3.relax_strain: %.4g at H/a = 960; fill_decided there, not at 120"
                      % ("ok" if ok else "FAIL", gd))
                if not ok:
                    fails.append("fig3.relax_strain / fill_decided")
                # the report's Fig 3a section on the synthetic runs with the H = 60 and 120 caps
                # cut to 0.01 strain (below their gamma_D on the sweep's branch): both H named
                # fill-decided, with each unsteady seed's P_b/P_ext over its last strain (the
                # synthetic preparations run 2 strains; at 60 the seed left out beside a steady
                # one), and 120 stays "not steady"
                import report as R
                d3 = F3.read_dems(sorted(os.path.join(fdir, "fig3a", x)
                                         for x in os.listdir(os.path.join(fdir, "fig3a"))), 0.5)
                sw3 = F3.read_sweep(sweep)
                h120 = [r for r in d3 if float(r["params"]["H"]) == 120.0]
                h60 = [r for r in d3 if float(r["params"]["H"]) == 60.0
                       and r["prep_steady"] is False]  # seed 2, left out beside seed 1
                for r in d3:
                    if float(r["params"]["H"]) in (60.0, 120.0):
                        r["prep"]["cap"] = 0.01
                gd = [F3.relax_strain(x[0]["prep"], F3.sweep_branch(sw3)) for x in (h60, h120)]
                want = ("At H/a = 60 (γ_D %.2g against a cap of 0.01; P_b/P_ext over the last"
                        " strain of the unsteady seeds %.2f); 120 (γ_D %.2g against a cap of 0.01;"
                        " P_b/P_ext over the last strain of the unsteady seeds %s)"
                        % (gd[0], h60[0]["prep"]["pb1"], gd[1],
                           ", ".join("%.2f" % r["prep"]["pb1"] for r in h120)))
                sec = R.fig3a_section(d3, sw3)
                with h5py.File(h120[0]["path"], "r") as f:  # pb1 from the file, by hand
                    g_, P_ = f["observables/prep/strain/value"][()], \
                        f["observables/prep/P_bottom/value"][()]
                    pb1 = P_[g_ >= g_[-1] - 1.0].mean() / p_ext(attrs_dict(f["parameters"]))
                ok = (close(pb1, h120[0]["prep"]["pb1"]) and any(x.startswith(want) for x in sec)
                      and R.fmt_h(1600.0) == "1600" and R.fmt_h(12.5) == "12.5"
                      and any(x.startswith("Not every preparation ended steady at H/a = 120")
                              for x in sec))
                print("%-4s report.fig3a_section, a fill-decided H: %s" % ("ok" if ok else "FAIL",
                                                                         want))
                if not ok:
                    fails.append("report.fig3a_section, a fill-decided H")
                # where the fill decides, an unsteady seed whose P_b/P_ext over its last strain is
                # within fig3.PB1_KEEP of 1 counts as steady: H = 60 seed 2 (pb1 1.23 in the
                # synthetic file) is kept beside seed 1, both H = 120 seeds (1.99, 1.96) are
                # not; without the sweep's branch seed 2 is left out as before
                br3 = F3.sweep_branch(sw3)
                k60 = [F3.kept_by_last_strain(r, br3) for r in h60]
                k120 = [F3.kept_by_last_strain(r, br3) for r in h120]
                left_b = F3.split_unsteady(d3, branch=br3)[1]
                left_n = F3.split_unsteady(d3)[1]
                F3.fig3a(sw3, d3, os.path.join(fdir, "fillcut"), 60)
                rows3 = figure_csv(os.path.join(fdir, "fillcut_fig3a.csv"))[1]
                r60 = [r for r in rows3 if r["series"] == "dem" and r["H_over_a"] == 60.0]
                r120 = [r for r in rows3 if r["series"] == "dem" and r["H_over_a"] == 120.0]
                pb60 = (run_pb0(h60[0]["path"]) + run_pb0(
                    h60[0]["path"].replace("H60_s2", "H60_s1"))) / 2
                kept_txt = "kept, unsteady at its cap: P_b/P_ext over its last strain %.2f" \
                    % h60[0]["prep"]["pb1"]
                ok = (abs(h60[0]["prep"]["pb1"] - 1) <= F3.PB1_KEEP
                      and all(abs(r["prep"]["pb1"] - 1) > F3.PB1_KEEP for r in h120)
                      and k60 == [True] and k120 == [False, False] and left_b == []
                      and [r["path"] for r in left_n] == [h60[0]["path"]]
                      and len(r60) == 1 and r60[0]["n_seeds"] == 2
                      and close(r60[0]["Pb0_over_Prep"], pb60)
                      and not r60[0]["note"].startswith("preparation not steady")
                      and r60[0]["note"].endswith("kept: P_b/P_ext over its last strain within"
                                                  " %g of 1" % F3.PB1_KEEP)
                      and len(r120) == 1 and r120[0]["note"].startswith("preparation not steady")
                      and any(kept_txt in x for x in sec)
                      and not any(x.startswith("Not every preparation ended steady at H/a = 60")
                                  for x in sec))
                print("%-4s fig3.kept_by_last_strain: H/a = 60 seed 2 kept (%s), H/a = 120 not;"
                      " fig3a.csv and the report say so" % ("ok" if ok else "FAIL", kept_txt))
                if not ok:
                    fails.append("fig3.kept_by_last_strain")
                # where the steps start: fig3.step_start is the last output of the run's own
                # preparation phase over P_ext (by hand from the file); start_slope finds the
                # slope of ln pb0 on ln start_pb within groups (0.6 on made-up runs, R^2 1; NaN
                # below three runs), and the report says the H >= 50 slope of the synthetic runs
                with h5py.File(h120[0]["path"], "r") as f:
                    sp = f["observables/prep/P_bottom/value"][()][-1] / p_ext(
                        attrs_dict(f["parameters"]))
                fake = {k: dict(runs=[dict(start_pb=x, pb0=c * x ** 0.6, P_rep=1.0)
                                      for x in (0.8, 1.1, 1.5)]) for k, c in ((1, 2.0), (2, 50.0))}
                b6, r6, n6, g6 = F3.start_slope(fake)
                b1 = F3.start_slope({1: dict(runs=fake[1]["runs"][:2])})[0]
                gs = F3.group_dems([r for r in d3 if float(r["params"]["H"]) >= 50
                                    and float(r["params"].get("mu_p", 0)) > 0])
                bs, rs, ns, ngs = F3.start_slope(gs)
                want_s = "ln P_b(0⁺) follows its ln with slope %.2f (R² %.2f; %d seeds of %d H" \
                    % (bs, rs, ns, ngs)
                ok = (close(sp, h120[0]["start_pb"]) and abs(b6 - 0.6) < 1e-12
                      and abs(r6 - 1) < 1e-12 and (n6, g6) == (6, 2) and not np.isfinite(b1)
                      and (ns, ngs) == (4, 2) and any(want_s in x for x in sec)
                      and any("at the step P_b/P_ext" in x for x in sec))
                print("%-4s fig3.step_start / start_slope: %s" % ("ok" if ok else "FAIL", want_s))
                if not ok:
                    fails.append("fig3.step_start / start_slope")
                # a step from a prepared packing (its init an existing file, as
                # tools/fig3a_jobs.sh STAGE=main writes it): read_dems takes the preparation
                # from the init file and the re-preparation's strain from its own
                # prep_strain_max; a run of its own preparation (the synthetic fig3a runs) has none
                os.makedirs(os.path.join(fdir, "reprep"), exist_ok=True)
                rp = make_synthetic(os.path.join(fdir, "reprep", "H120_s9.h5"), "walls_transient",
                                    seed=731, H=120.0, init=h120[0]["path"], init_frame=0,
                                    prep_strain_min=0.2, prep_strain_max=0.2, particles=False)
                r9 = F3.read_dems([rp], 0.5)
                ok = (len(r9) == 1 and r9[0]["reprep"] == 0.2
                      and r9[0].get("prep_from") == h120[0]["path"]
                      and not any(np.isfinite(r["reprep"]) for r in d3))
                print("%-4s fig3.read_dems: a step's re-preparation strain from its"
                      " prep_strain_max (%s), none for a run of its own preparation"
                      % ("ok" if ok else "FAIL", r9[0]["reprep"] if r9 else "no run"))
                if not ok:
                    fails.append("fig3.read_dems reprep")
            except ImportError as e:
                fails.append("fig3.relax_strain: %s" % e)
    else:
        print("skip fig3.py / report.py (no %s)" % binary)
    print("smoke: %s" % ("ok" if not fails else "%d FAILED" % len(fails)))
    return 1 if fails else 0


def main(argv):
    import argparse
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("synth", help="write a synthetic file")
    s.add_argument("kind", choices=["walls_transient", "walls_steady", "le_steady", "model",
                                    "walls_solve"])
    s.add_argument("path")
    s.add_argument("--seed", type=int, default=1)
    s.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="parameter override, e.g. --set H=60 --set P_hat=50")
    d = sub.add_parser("describe", help="print the tree of a file")
    d.add_argument("path")
    sm = sub.add_parser("smoke", help="end-to-end test of all tools on synthetic files")
    sm.add_argument("outdir")
    c = sub.add_parser("checkpoint", help="where a run's checkpoint stands")
    c.add_argument("path")
    a = ap.parse_args(argv)
    if a.cmd == "smoke":
        return smoke(a.outdir)
    if a.cmd == "checkpoint":
        try:
            print(checkpoint_progress(a.path))
        except (OSError, KeyError, ValueError) as e:
            print("h5schema.py: %s: not a checkpoint (%s)" % (a.path, e), file=sys.stderr)
            return 2
        return 0
    if a.cmd == "synth":
        over = {}
        for kv in a.set:
            k, v = kv.split("=", 1)
            try:
                over[k] = int(v)
            except ValueError:
                try:
                    over[k] = float(v)
                except ValueError:
                    over[k] = v
        make_synthetic(a.path, a.kind, a.seed, **over)
        print(a.path)
    else:
        describe(a.path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
