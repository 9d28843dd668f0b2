/* Starting from a configuration (system.init, sim/init_file.h) and the one-solve mode
 * (protocol.mode = solve, sim/run.c): an HDF5 frame read back is the state that was written, its
 * first solve reproduces the velocities of that frame, a text file written from it gives the same
 * state, CHOLMOD and PCG agree on the solve, the /solve layout is the documented one, and every
 * bad file exits 2 with one line naming the file and the line or dataset, writing nothing.
 * Run from the repository root (tools/run_tests.sh does).
 *
 * History: a file carries no tangential springs (the loader starts every xi at 0). The runs here
 * use mu_p = 0: the critical-load rule then clips every tangential spring onto a zero cone before
 * its force is used (kernels/contact.h), so the forces of a state do not depend on its history
 * and the solve of a reloaded frame must equal the solve that the run did at that frame. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "io/params.h"
#include "sim/init_file.h"
#include "sim/sim.h"

#define BIN "build/shearjam"
#define DIR "build/testout/init"

/* frictionless (mu_p = 0) steady runs with snapshots; CHOLMOD, so the run's velocities are the
 * direct solve's (a warm-started PCG differs from a cold one by its tolerance) */
/* Explicit springs (spring_implicit = 0) in both: a run's stored velocities are then the
 * instantaneous solve of its frame, which the round trip and mode = solve reproduce; with the
 * implicit springs a run's velocities also carry dt K_s of its step (docs/physics.md §6). */
static const char *walls_cfg =
    "[system]\ngeometry = walls\nn_particles = 60\nH = 16\nseed = 3\n"
    "[physics]\nmu_p = 0\nJ = 1e-2\n[integrator]\nspring_implicit = 0\n"
    "[solver]\nsolver = cholmod\n"
    "[protocol]\nmode = steady\nstrain_end = 0.02\nout_dgamma = 0.005\nsnap_dgamma = 0.01\n"
    "checkpoint_dgamma = 1\nn_bins = 4\n"
    "[output]\nprogress = 0\n";

static const char *le_cfg =
    "[system]\ngeometry = lees_edwards\nn_particles = 80\nphi = 0.72\nseed = 5\n"
    "[physics]\nmu_p = 0\nrate = 1\n[integrator]\nspring_implicit = 0\n"
    "[solver]\nsolver = cholmod\n"
    "[protocol]\nmode = steady\nstrain_end = 0.02\nout_dgamma = 0.005\nsnap_dgamma = 0.01\n"
    "checkpoint_dgamma = 1\nn_bins = 4\n"
    "[output]\nprogress = 0\n";

/* ---------------------------------------------------------------- helpers */

static int exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0;
}

static void setup_dir(void)
{
    mkdir("build", 0755);
    mkdir("build/testout", 0755);
    mkdir(DIR, 0755);
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* Run the binary; returns the exit status, the first stderr line in errline and the number of
 * stderr lines in *nlines. */
static int run(const char *args, char *errline, size_t len, int *nlines)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "OMP_NUM_THREADS=1 " BIN " %s 2>" DIR "/stderr.txt >/dev/null", args);
    int st = system(cmd);
    errline[0] = '\0';
    int lines = 0;
    FILE *f = fopen(DIR "/stderr.txt", "r");
    if (f) {
        if (!fgets(errline, (int)len, f)) errline[0] = '\0';
        rewind(f);
        int ch;
        while ((ch = fgetc(f)) != EOF) lines += ch == '\n';
        fclose(f);
    }
    if (nlines) *nlines = lines;
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* Write DIR/name.ini from cfg, remove DIR/name.h5 and run it with further arguments extra. */
static int run_config(const char *name, const char *cfg, const char *extra, char *e, size_t len,
                      int *nlines)
{
    char ini[256], args[2048];
    setup_dir();
    snprintf(ini, sizeof ini, DIR "/%s.ini", name);
    write_file(ini, cfg);
    snprintf(args, sizeof args, DIR "/%s.h5", name);
    unlink(args);
    snprintf(args, sizeof args, "run %s --set output=" DIR "/%s.h5 %s", ini, name, extra);
    return run(args, e, len, nlines);
}

static void run_ok(const char *name, const char *cfg, const char *extra)
{
    char e[1024];
    int rc = run_config(name, cfg, extra, e, sizeof e, NULL);
    if (rc) fail_msg("%s: exit %d: %s", name, rc, e);
}

/* Dimensions of a dataset (rank returned, -1 when missing). */
static int ddims(hid_t f, const char *path, hsize_t *dims)
{
    if (H5Lexists(f, path, H5P_DEFAULT) <= 0) return -1;
    hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
    if (d < 0) return -1;
    hid_t sp = H5Dget_space(d);
    int r = H5Sget_simple_extent_ndims(sp);
    H5Sget_simple_extent_dims(sp, dims, NULL);
    H5Sclose(sp);
    H5Dclose(d);
    return r;
}

/* The whole dataset as doubles (or ints converted), malloc'ed; *n elements. */
static double *read_all(hid_t f, const char *path, size_t *n)
{
    hsize_t dims[4] = {0, 0, 0, 0};
    int r = ddims(f, path, dims);
    if (r < 0) fail_msg("missing dataset %s", path);
    size_t m = 1;
    for (int k = 0; k < r; k++) m *= dims[k];
    double *v = malloc((m ? m : 1) * sizeof(double));
    hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
    assert_true(H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) >= 0);
    H5Dclose(d);
    *n = m;
    return v;
}

/* Frame k (negative: from the end) of a series value dataset [nf, ...]: malloc'ed. */
static double *read_frame(hid_t f, const char *path, long k, size_t *per)
{
    hsize_t dims[4] = {0, 0, 0, 0};
    int r = ddims(f, path, dims);
    if (r < 1) fail_msg("missing dataset %s", path);
    if (k < 0) k += (long)dims[0];
    assert_true(k >= 0 && (hsize_t)k < dims[0]);
    hsize_t start[4] = {(hsize_t)k, 0, 0, 0}, count[4] = {1, dims[1], dims[2], dims[3]}, m = 1;
    for (int q = 1; q < r; q++) m *= dims[q];
    double *v = malloc(m * sizeof(double));
    hid_t d = H5Dopen2(f, path, H5P_DEFAULT), fs = H5Dget_space(d);
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
    hid_t ms = H5Screate_simple(1, &m, NULL);
    assert_true(H5Dread(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, v) >= 0);
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dclose(d);
    *per = m;
    return v;
}

static double frame_scalar(hid_t f, const char *path, long k)
{
    size_t per;
    double *v = read_frame(f, path, k, &per), x = v[0];
    free(v);
    return x;
}

static int attr_exists(hid_t f, const char *obj, const char *name)
{
    return H5Aexists_by_name(f, obj, name, H5P_DEFAULT) > 0;
}

static void attr_str(hid_t f, const char *obj, const char *name, char *buf, size_t len)
{
    buf[0] = '\0';
    hid_t a = H5Aopen_by_name(f, obj, name, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(a >= 0);
    hid_t t = H5Aget_type(a);
    size_t sz = H5Tget_size(t);
    assert_true(sz < len);
    hid_t mt = H5Tcopy(H5T_C_S1);
    H5Tset_size(mt, sz);
    H5Aread(a, mt, buf);
    buf[sz] = '\0';
    H5Tclose(mt);
    H5Tclose(t);
    H5Aclose(a);
}

static double attr_double(hid_t f, const char *obj, const char *name)
{
    double v = NAN;
    hid_t a = H5Aopen_by_name(f, obj, name, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(a >= 0);
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    return v;
}

/* Parameters of cfg (written to DIR/name.ini) with extra "key=value" overrides. */
static void params_of(const char *name, const char *cfg, const char **sets, int nsets, sj_params *p)
{
    char ini[256];
    sj_status st = SJ_STATUS_INIT;
    setup_dir();
    snprintf(ini, sizeof ini, DIR "/%s.ini", name);
    write_file(ini, cfg);
    sj_params_defaults(p);
    if (sj_params_load_ini(p, ini, &st)) fail_msg("%s", st.msg);
    for (int k = 0; k < nsets; k++)
        if (sj_params_set(p, sets[k], &st)) fail_msg("%s", st.msg);
}

/* max |a - b| / max |ref| over n values */
static double rel_diff(const double *a, const double *b, const double *ref, size_t n)
{
    double d = 0.0, m = 0.0;
    for (size_t k = 0; k < n; k++) {
        d = fmax(d, fabs(a[k] - b[k]));
        m = fmax(m, fabs(ref[k]));
    }
    return m > 0 ? d / m : d;
}

/* Velocities of frame k of a run, minus their affine part (v - v_inf, walls: their own
 * background, which is what a non-affine velocity of a wall particle means), in id order. */
static double *frame_nonaffine(hid_t f, long k, double gdot, int walls, int n)
{
    size_t per, nk;
    double *v = read_frame(f, "/particles/all/velocity/value", k, &per);
    double *x = read_frame(f, "/particles/all/position/value", k, &per);
    double *kind = read_all(f, "/particles/all/kind", &nk);
    double ytop = walls ? frame_scalar(f, "/particles/all/box/wall_top/value", k) : 0.0;
    for (int q = 0; q < n; q++) {
        double y = kind[q] == SJ_MOBILE ? x[2 * q + 1] : (kind[q] == SJ_WALL_TOP ? ytop : 0.0);
        v[2 * q] -= gdot * y;
    }
    free(x);
    free(kind);
    return v;
}

/* ---------------------------------------------------------------- round trips */

/* The state of an sj_sim in id order compared with frame k of a run file. */
static void compare_state(const sj_sim *s, hid_t f, long k, int walls)
{
    size_t per, nr, nk;
    double *x = read_frame(f, "/particles/all/position/value", k, &per);
    double *r = read_all(f, "/particles/all/radius", &nr);
    double *kind = read_all(f, "/particles/all/kind", &nk);
    assert_int_equal(s->p.n, (int)nr);
    int nm = 0;
    for (int q = 0; q < s->p.n; q++) {
        int id = s->p.id[q];
        assert_true(id >= 0 && id < s->p.n);
        assert_true(s->p.x[q] == x[2 * id]);
        assert_true(s->p.y[q] == x[2 * id + 1]);
        assert_true(s->p.a[q] == r[id]);
        assert_int_equal(s->p.kind[q], (int)kind[id]);
        assert_int_equal(q < s->p.n_mob, kind[id] == SJ_MOBILE);
        nm += kind[id] == SJ_MOBILE;
    }
    assert_int_equal(s->p.n_mob, nm);
    assert_int_equal(s->prm.n_particles, nm);
    size_t pe;
    double *e = read_frame(f, "/particles/all/box/edges/value", k, &pe);
    assert_true(s->box.lx == e[0]);
    if (walls) {
        assert_true(s->box.y_top == frame_scalar(f, "/particles/all/box/wall_top/value", k));
        assert_true(s->box.y_bot == 0.0);
        assert_true(sj_sim_gap(s) == e[1]);
    } else {
        assert_true(s->box.ly == e[1]);
        assert_true(s->box.le_shift == frame_scalar(f, "/particles/all/box/le_shift/value", k));
    }
    free(e);
    free(x);
    free(r);
    free(kind);
}

/* Lab velocities of a solved sim in id order [2 n]. */
static double *sim_velocities(const sj_sim *s)
{
    double *v = malloc((size_t)2 * s->p.n * sizeof(double));
    for (int q = 0; q < s->p.n; q++) {
        v[2 * s->p.id[q]] = s->p.vx[q];
        v[2 * s->p.id[q] + 1] = s->p.vy[q];
    }
    return v;
}

/* Write frame k of a run as a text init file (%.17g: exact round trip of every double). */
static void write_text_frame(hid_t f, long k, int walls, const char *path)
{
    size_t per, nr, nk;
    double *x = read_frame(f, "/particles/all/position/value", k, &per);
    double *r = read_all(f, "/particles/all/radius", &nr);
    double *kind = read_all(f, "/particles/all/kind", &nk);
    double *e = read_frame(f, "/particles/all/box/edges/value", k, &per);
    FILE *t = fopen(path, "w");
    assert_non_null(t);
    fprintf(t, "# frame %ld of a shearjam run\n# lx ly [le_shift]\n", k);
    if (walls) fprintf(t, "%.17g %.17g\n\n", e[0], frame_scalar(f, "/particles/all/box/wall_top/value", k));
    else fprintf(t, "%.17g %.17g %.17g\n\n", e[0], e[1],
                 frame_scalar(f, "/particles/all/box/le_shift/value", k));
    fprintf(t, "# x y radius kind\n");
    for (size_t q = 0; q < nr; q++) fprintf(t, "%.17g %.17g %.17g %d\n", x[2 * q], x[2 * q + 1], r[q], (int)kind[q]);
    fclose(t);
    free(x);
    free(r);
    free(kind);
    free(e);
}

static void roundtrip(const char *name, const char *cfg, int walls)
{
    char h5[256], txt[256], fr[64], ini[300];
    sj_status st = SJ_STATUS_INIT;
    run_ok(name, cfg, "");
    snprintf(h5, sizeof h5, DIR "/%s.h5", name);
    snprintf(txt, sizeof txt, DIR "/%s_frame.txt", name);
    hid_t f = H5Fopen(h5, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    hsize_t dims[4];
    assert_int_equal(ddims(f, "/particles/all/position/value", dims), 3);
    long nf = (long)dims[0];
    int n = (int)dims[1];
    assert_true(nf >= 3);
    long frames[] = {1, -1}; /* a middle frame, and the default (last) */
    for (int t = 0; t < 2; t++) {
        long k = frames[t];
        snprintf(ini, sizeof ini, "init=%s", h5);
        snprintf(fr, sizeof fr, "init_frame=%ld", k);
        const char *sets[] = {ini, fr, "n_particles=7"}; /* n_particles: ignored with init */
        sj_params p;
        params_of(name, cfg, sets, 3, &p);
        sj_sim s;
        int rc = sj_sim_init(&s, &p, &st);
        if (rc) fail_msg("init from %s frame %ld: %s", h5, k, st.msg);
        compare_state(&s, f, k, walls);
        rc = sj_sim_solve(&s, &st);
        if (rc) fail_msg("solve: %s", st.msg);
        /* the first solve equals the run's solve at that frame (same positions, no history) */
        double *v = sim_velocities(&s), *vf = NULL;
        size_t per;
        vf = read_frame(f, "/particles/all/velocity/value", k, &per);
        double *u = frame_nonaffine(f, k, s.gdot, walls, n);
        double d = rel_diff(v, vf, u, (size_t)2 * n);
        if (d > 1e-8) fail_msg("%s frame %ld: velocities differ by %.3g of max |v'|", name, k, d);
        /* the same frame as text, %.17g: the same state and the same solve */
        write_text_frame(f, k, walls, txt);
        snprintf(ini, sizeof ini, "init=%s", txt);
        const char *sets2[] = {ini};
        sj_params p2;
        params_of(name, cfg, sets2, 1, &p2);
        sj_sim s2;
        rc = sj_sim_init(&s2, &p2, &st);
        if (rc) fail_msg("init from %s: %s", txt, st.msg);
        compare_state(&s2, f, k, walls);
        assert_true(s2.gdot == s.gdot && s2.P_ext == s.P_ext);
        rc = sj_sim_solve(&s2, &st);
        if (rc) fail_msg("solve: %s", st.msg);
        double *v2 = sim_velocities(&s2);
        d = rel_diff(v, v2, u, (size_t)2 * n);
        if (d > 1e-12) fail_msg("%s frame %ld: text and HDF5 solves differ by %.3g", name, k, d);
        free(v);
        free(v2);
        free(vf);
        free(u);
        sj_sim_free(&s);
        sj_sim_free(&s2);
    }
    H5Fclose(f);
}

static void test_roundtrip_walls(void **state)
{
    (void)state;
    roundtrip("rt_walls", walls_cfg, 1);
}

static void test_roundtrip_le(void **state)
{
    (void)state;
    roundtrip("rt_le", le_cfg, 0);
}

/* ---------------------------------------------------------------- solve mode */

/* mode = solve from frame -1 of a run equals the run's velocities at that frame */
static void solve_matches_run(const char *name, const char *cfg, int walls)
{
    char src[128], extra[512];
    snprintf(src, sizeof src, "%s_src", name);
    run_ok(src, cfg, "");
    snprintf(extra, sizeof extra, "--set mode=solve --set init=" DIR "/%s.h5", src);
    run_ok(name, cfg, extra);
    char a[256], b[256];
    snprintf(a, sizeof a, DIR "/%s.h5", src);
    snprintf(b, sizeof b, DIR "/%s.h5", name);
    hid_t fa = H5Fopen(a, H5F_ACC_RDONLY, H5P_DEFAULT), fb = H5Fopen(b, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(fa >= 0 && fb >= 0);
    size_t per, per2, nu;
    double *xa = read_frame(fa, "/particles/all/position/value", -1, &per);
    double *xb = read_frame(fb, "/particles/all/position/value", 0, &per2);
    assert_int_equal(per, per2);
    assert_memory_equal(xa, xb, per * sizeof(double));
    double *va = read_frame(fa, "/particles/all/velocity/value", -1, &per);
    double *vb = read_frame(fb, "/particles/all/velocity/value", 0, &per2);
    double *u = read_all(fb, "/particles/all/nonaffine_velocity/value", &nu);
    assert_int_equal(nu, per);
    double d = rel_diff(va, vb, u, per);
    if (d > 1e-8) fail_msg("%s: solve mode differs from the run's frame by %.3g of max |v'|", name, d);
    /* nonaffine_velocity is v - v_inf of the same velocities */
    double gdot = attr_double(fb, "/solve", "gdot");
    double *u2 = frame_nonaffine(fb, 0, gdot, walls, (int)(per / 2));
    assert_true(rel_diff(u, u2, u, per) < 1e-12);
    free(xa); free(xb); free(va); free(vb); free(u); free(u2);
    H5Fclose(fa);
    H5Fclose(fb);
}

static void test_solve_matches_run(void **state)
{
    (void)state;
    solve_matches_run("sm_walls", walls_cfg, 1);
    solve_matches_run("sm_le", le_cfg, 0);
}

/* CHOLMOD and PCG on the same state agree to 1e-8 of max |v'| (walls from an init file, LE
 * from the random packing) */
static void test_solve_cholmod_pcg(void **state)
{
    (void)state;
    run_ok("cp_src", walls_cfg, "");
    const char *cases[][2] = {
        {"cp_walls_", "--set mode=solve --set init=" DIR "/cp_src.h5"},
        {"cp_le_", "--set mode=solve"},
    };
    for (int c = 0; c < 2; c++) {
        const char *cfg = c == 0 ? walls_cfg : le_cfg;
        double *u[2], *w[2];
        size_t n[2], nw[2];
        for (int k = 0; k < 2; k++) {
            char name[64], extra[512], path[256], buf[64];
            snprintf(name, sizeof name, "%s%s", cases[c][0], k ? "pcg" : "cholmod");
            snprintf(extra, sizeof extra, "%s --set solver=%s --set pcg_tol=1e-13 --set pcg_force_tol=0", cases[c][1],
                     k ? "pcg" : "cholmod");
            run_ok(name, cfg, extra);
            snprintf(path, sizeof path, DIR "/%s.h5", name);
            hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
            assert_true(f >= 0);
            attr_str(f, "/solve", "solver_path", buf, sizeof buf);
            assert_string_equal(buf, k ? "pcg" : "cholmod");
            assert_true(attr_double(f, "/solve", "solver_fallbacks") == 0.0);
            assert_true(attr_double(f, "/solve", "solver_residual") < (k ? 1e-12 : 1e-10));
            if (k) assert_true(attr_double(f, "/solve", "solver_iterations") > 0);
            u[k] = read_all(f, "/particles/all/nonaffine_velocity/value", &n[k]);
            w[k] = read_all(f, "/particles/all/nonaffine_omega/value", &nw[k]);
            H5Fclose(f);
        }
        assert_int_equal(n[0], n[1]);
        double d = rel_diff(u[0], u[1], u[0], n[0]), dw = rel_diff(w[0], w[1], w[0], nw[0]);
        if (d > 1e-8 || dw > 1e-8)
            fail_msg("%s: CHOLMOD and PCG differ by %.3g (v'), %.3g (w') relative", cases[c][0], d, dw);
        for (int k = 0; k < 2; k++) { free(u[k]); free(w[k]); }
    }
}

/* The documented /solve layout: datasets, shapes, units; the stress split adds up to the pair
 * stress of /observables; every mobile particle is force-free (pairs + drag); the drag stress
 * follows its stated definition; check_h5.py accepts the file. */
static void check_solve_layout(const char *file, int walls)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    hsize_t dims[4];
    assert_int_equal(ddims(f, "/particles/all/position/value", dims), 3);
    assert_int_equal(dims[0], 1);
    int n = (int)dims[1];
    assert_int_equal(ddims(f, "/particles/all/velocity/value", dims), 3);
    assert_true(dims[0] == 1 && (int)dims[1] == n && dims[2] == 2);
    assert_int_equal(ddims(f, "/particles/all/nonaffine_velocity/value", dims), 3);
    assert_true(dims[0] == 1 && (int)dims[1] == n && dims[2] == 2);
    assert_int_equal(ddims(f, "/particles/all/nonaffine_omega/value", dims), 2);
    assert_true(dims[0] == 1 && (int)dims[1] == n);
    const char *units[][2] = {
        {"/particles/all/nonaffine_velocity/value", "a/t0"}, {"/particles/all/nonaffine_omega/value", "1/t0"},
        {"/solve/pairs/i", "1"}, {"/solve/pairs/j", "1"}, {"/solve/pairs/contact_state", "1"},
        {"/solve/pairs/h", "1"}, {"/solve/pairs/dist", "a"}, {"/solve/pairs/normal", "1"},
        {"/solve/pairs/force_total", "F_u"}, {"/solve/pairs/force_spring", "F_u"},
        {"/solve/stress/contact", "F_u/a"}, {"/solve/stress/lubrication", "F_u/a"},
        {"/solve/stress/dashpot", "F_u/a"}, {"/solve/stress/pairs", "F_u/a"}, {"/solve/stress/drag", "F_u/a"},
    };
    for (size_t k = 0; k < sizeof units / sizeof units[0]; k++) {
        char buf[64];
        if (ddims(f, units[k][0], dims) < 0) fail_msg("%s: missing %s", file, units[k][0]);
        if (!attr_exists(f, units[k][0], "unit")) fail_msg("%s: no unit on %s", file, units[k][0]);
        attr_str(f, units[k][0], "unit", buf, sizeof buf);
        if (strcmp(buf, units[k][1])) fail_msg("%s: unit %s of %s, expected %s", file, buf, units[k][0], units[k][1]);
    }
    const char *attrs[] = {"solver", "solver_path", "solver_iterations", "solver_residual",
                           "solve_seconds", "solver_fallbacks", "gdot", "P_ext", "wall_velocity"};
    for (size_t k = 0; k < sizeof attrs / sizeof attrs[0]; k++)
        if (!attr_exists(f, "/solve", attrs[k])) fail_msg("%s: /solve@%s missing", file, attrs[k]);
    size_t np, m;
    double *pi = read_all(f, "/solve/pairs/i", &np), *pj = read_all(f, "/solve/pairs/j", &m);
    double *h = read_all(f, "/solve/pairs/h", &m), *dist = read_all(f, "/solve/pairs/dist", &m);
    double *nrm = read_all(f, "/solve/pairs/normal", &m), *ft = read_all(f, "/solve/pairs/force_total", &m);
    double *fs = read_all(f, "/solve/pairs/force_spring", &m);
    assert_int_equal(m, 2 * np);
    assert_true(np > (size_t)n / 2);
    double *x = read_all(f, "/particles/all/position/value", &m);
    double *a = read_all(f, "/particles/all/radius", &m), *kind = read_all(f, "/particles/all/kind", &m);
    double *u = read_all(f, "/particles/all/nonaffine_velocity/value", &m);
    double *e = read_all(f, "/particles/all/box/edges/value", &m);
    double hcut = attr_double(f, "/parameters", "h_cut");
    double sc[4] = {0}, sl[4] = {0}, sd[4] = {0}, sg[4] = {0}, fmax_ = 0.0;
    double area = e[0] * e[1];
    double *F = calloc((size_t)2 * n, sizeof(double));
    for (size_t q = 0; q < np; q++) {
        int i = (int)pi[q], j = (int)pj[q];
        assert_true(i >= 0 && i < j && j < n);
        if (q) assert_true(pi[q - 1] < i || (pi[q - 1] == i && pj[q - 1] < j));
        assert_true(h[q] < hcut);
        assert_true(fabs(2.0 * (dist[q] - a[i] - a[j]) / (a[i] + a[j]) - h[q]) < 1e-12);
        assert_true(fabs(hypot(nrm[2 * q], nrm[2 * q + 1]) - 1.0) < 1e-12);
        double r[2] = {dist[q] * nrm[2 * q], dist[q] * nrm[2 * q + 1]};
        for (int c = 0; c < 2; c++) {
            F[2 * i + c] += ft[2 * q + c];
            F[2 * j + c] -= ft[2 * q + c];
            fmax_ = fmax(fmax_, fabs(ft[2 * q + c]));
            for (int b = 0; b < 2; b++) {
                sc[2 * c + b] += r[c] * fs[2 * q + b] / area;
                (h[q] > 0 ? sl : sd)[2 * c + b] += r[c] * (ft[2 * q + b] - fs[2 * q + b]) / area;
            }
        }
    }
    /* Stokes force balance of every mobile particle: pair forces + drag -a V' = 0 */
    double ref[2] = {0.5 * e[0], 0.5 * e[1]};
    for (int k = 0; k < n; k++) {
        if (kind[k] == SJ_MOBILE)
            for (int c = 0; c < 2; c++)
                if (fabs(F[2 * k + c] - a[k] * u[2 * k + c]) > 1e-8 * fmax_)
                    fail_msg("%s: particle id %d not force-free (%.3g of the largest pair force)", file, k,
                             fabs(F[2 * k + c] - a[k] * u[2 * k + c]) / fmax_);
        for (int c = 0; c < 2; c++)
            for (int b = 0; b < 2; b++) sg[2 * c + b] -= (x[2 * k + c] - ref[c]) * (-a[k] * u[2 * k + b]) / area;
    }
    size_t m4;
    const char *names[] = {"/solve/stress/contact", "/solve/stress/lubrication", "/solve/stress/dashpot",
                           "/solve/stress/drag", "/solve/stress/pairs"};
    double *mine[] = {sc, sl, sd, sg};
    double *stp = read_all(f, names[4], &m4), scale = 0.0;
    for (int c = 0; c < 4; c++) scale = fmax(scale, fabs(stp[c]));
    for (int t = 0; t < 4; t++) {
        double *v = read_all(f, names[t], &m4);
        assert_int_equal(m4, 4);
        for (int c = 0; c < 4; c++) {
            if (fabs(v[c] - mine[t][c]) > 1e-9 * scale) fail_msg("%s: %s[%d] = %.10g, recomputed %.10g", file, names[t], c, v[c], mine[t][c]);
            if (t < 3) stp[c] -= v[c];
        }
        free(v);
    }
    for (int c = 0; c < 4; c++) assert_true(fabs(stp[c]) < 1e-9 * scale); /* pairs = the three parts */
    /* the pair stress is /observables' sigma: tau_layer = sym. xy, P_mean = -yy */
    free(stp);
    stp = read_all(f, names[4], &m4);
    size_t one;
    double *tl = read_all(f, "/observables/tau_layer/value", &one), *pm = read_all(f, "/observables/P_mean/value", &one);
    assert_int_equal(one, 1);
    assert_true(fabs(0.5 * (stp[1] + stp[2]) - tl[0]) < 1e-9 * scale);
    assert_true(fabs(-stp[3] - pm[0]) < 1e-9 * scale);
    (void)walls;
    free(tl); free(pm); free(stp); free(F);
    free(pi); free(pj); free(h); free(dist); free(nrm); free(ft); free(fs);
    free(x); free(a); free(kind); free(u); free(e);
    H5Fclose(f);
    char cmd[512];
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 tools/check_h5.py %s >/dev/null", file);
    assert_int_equal(system(cmd), 0);
}

static void test_solve_layout(void **state)
{
    (void)state;
    /* the files of the CHOLMOD/PCG test when it ran first, else made here */
    if (!exists(DIR "/cp_walls_cholmod.h5")) test_solve_cholmod_pcg(state);
    check_solve_layout(DIR "/cp_walls_cholmod.h5", 1);
    check_solve_layout(DIR "/cp_walls_pcg.h5", 1);
    check_solve_layout(DIR "/cp_le_cholmod.h5", 0);
    /* /parameters records the file's count, not the config's n_particles */
    hid_t f = H5Fopen(DIR "/cp_walls_cholmod.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    size_t nk;
    double *kind = read_all(f, "/particles/all/kind", &nk);
    int nm = 0;
    for (size_t k = 0; k < nk; k++) nm += kind[k] == 0;
    assert_int_equal((int)attr_double(f, "/parameters", "n_particles"), nm);
    free(kind);
    H5Fclose(f);
}

/* ---------------------------------------------------------------- bad files */

/* A text file in id order with a wall particle first: the output keeps the file order (ids) */
static const char *walls_txt =
    "# walls: ly = gap between the wall centre lines\n10 8\n"
    "1 0 1 1\n"                      /* line 3: bottom wall */
    "5 4 1\n"                        /* line 4: mobile */
    "7.5 4.5 1 0\n"                  /* line 5: mobile */
    "9 8 1 2\n"                      /* line 6: top wall */
    "4 0 1 1\n6 8 1 2\n";
static const char *le_txt = "10 12 3.5\n1 1 1\n5 5 1\n8 9 1.2 0\n";

static void bad_case(const char *cfg, const char *text, const char *extra, const char *want1,
                     const char *want2, int idx)
{
    char init[256], args[1024], e[1024];
    int lines = 0;
    snprintf(init, sizeof init, DIR "/bad%d.txt", idx);
    if (text) write_file(init, text);
    snprintf(args, sizeof args, "--set mode=solve %s%s %s", text ? "--set init=" : "", text ? init : "",
             extra);
    int rc = run_config("bad", cfg, args, e, sizeof e, &lines);
    if (rc != 2) fail_msg("bad case %d (%s): exit %d (%s)", idx, want2, rc, e);
    if (lines != 1) fail_msg("bad case %d: %d lines on stderr", idx, lines);
    if (!strstr(e, want1) || !strstr(e, want2))
        fail_msg("bad case %d: message '%s' lacks '%s' / '%s'", idx, e, want1, want2);
    if (exists(DIR "/bad.h5")) fail_msg("bad case %d wrote an output file", idx);
}

static void test_good_text_files(void **state)
{
    (void)state;
    char e[1024];
    setup_dir();
    write_file(DIR "/good_walls.txt", walls_txt);
    write_file(DIR "/good_le.txt", le_txt);
    assert_int_equal(run_config("good_walls", walls_cfg, "--set mode=solve --set init=" DIR "/good_walls.txt", e,
                                sizeof e, NULL), 0);
    assert_int_equal(run_config("good_le", le_cfg, "--set mode=solve --set init=" DIR "/good_le.txt", e,
                                sizeof e, NULL), 0);
    hid_t f = H5Fopen(DIR "/good_walls.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    size_t n, per;
    double *kind = read_all(f, "/particles/all/kind", &n);
    double *x = read_frame(f, "/particles/all/position/value", 0, &per);
    assert_int_equal(n, 6);
    double want_kind[] = {1, 0, 0, 2, 1, 2}, want_x[] = {1, 0, 5, 4, 7.5, 4.5, 9, 8, 4, 0, 6, 8};
    assert_memory_equal(kind, want_kind, sizeof want_kind);
    assert_memory_equal(x, want_x, sizeof want_x);
    assert_true(frame_scalar(f, "/particles/all/box/wall_top/value", 0) == 8.0);
    free(kind);
    free(x);
    H5Fclose(f);
    f = H5Fopen(DIR "/good_le.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(frame_scalar(f, "/particles/all/box/le_shift/value", 0) == 3.5);
    H5Fclose(f);
    assert_int_equal(system("/usr/bin/python3 tools/check_h5.py " DIR "/good_walls.h5 >/dev/null"), 0);
}

static void test_bad_text_files(void **state)
{
    (void)state;
    setup_dir();
    const char *W = walls_cfg, *L = le_cfg;
    struct { const char *cfg, *text, *want; } cases[] = {
        {L, "", "no header"},
        {L, "# only a comment\n\n", "no header"},
        {L, "10\n1 1 1\n", ":1:"},                                  /* header: missing column */
        {L, "10 12\n", "no particle lines"},
        {L, "10 12\n1 1 1\n5 5\n", ":3:"},                         /* missing column */
        {L, "10 12\n1 1 1 0 7\n", ":2:"},                          /* extra column */
        {L, "10 12\n1 1 1\n5 five 1\n", ":3:"},                    /* non-numeric */
        {L, "10 12\n1 1 1\n5 5 nan\n", ":3:"},                     /* NaN */
        {L, "10 12\n1 inf 1\n", ":2:"},                            /* Inf */
        {L, "10 12\n1 1 1\n5 5 0\n", ":3:"},                       /* radius 0 */
        {L, "10 12\n1 1 -1\n", ":2:"},                             /* negative radius */
        {L, "10 -12\n1 1 1\n", ":1:"},                             /* negative box */
        {L, "10 12\n1 1 1\n5 5 1 3\n", ":3:"},                     /* kind 3 */
        {L, "10 12\n1 1 1\n5 5 1 0.5\n", ":3:"},                   /* non-integer kind */
        {L, "10 12\n1 1 1\n10.5 5 1\n", ":3:"},                    /* x outside [0, lx] */
        {L, "10 12\n1 1 1\n-0.5 5 1\n", ":3:"},                    /* x < 0 */
        {L, "10 12\n1 1 1\n5 12.5 1\n", ":3:"},                    /* y outside [0, ly] */
        {L, "10 12\n1 1 1\n2.5 1 1\n", ":2:"},                     /* overlap -h = 0.5 */
        {L, "10 12\n1 1 1\n5 5 1 1\n", ":3:"},                     /* LE with a wall particle */
        {W, "10 8\n1 0 1 1\n5 4 1\n", "kind 2"},                   /* walls without a top wall */
        {W, "10 8\n5 4 1\n7 4 1\n", "kind 1"},                     /* walls without wall particles */
        {W, "10 8\n1 0 1 1\n9 8 1 2\n5 -1 1\n", ":4:"},            /* mobile below the bottom wall */
        {W, "10 8\n1 0 1 1\n9 8 1 2\n5 9 1\n", ":4:"},             /* mobile above the top wall */
        {W, "10 8\n1 0.5 1 1\n9 8 1 2\n5 4 1\n", ":2:"},           /* bottom wall off y = 0 */
        {W, "10 8\n1 0 1 1\n9 7 1 2\n5 4 1\n", ":3:"},             /* top wall off y = ly */
        {W, "10 8 2\n1 0 1 1\n9 8 1 2\n5 4 1\n", ":1:"},           /* le_shift with walls */
        {W, "10 8\n1 0 1 1\n9 8 1 2\n1.5 1.5 1\n", "line 4"},      /* overlap with the wall */
        {W, "10 8\n1 0 1 1\n9 8 1 2\n", "no mobile"},
    };
    int nc = (int)(sizeof cases / sizeof cases[0]);
    for (int k = 0; k < nc; k++) {
        char name[128];
        snprintf(name, sizeof name, "bad%d.txt", k);
        bad_case(cases[k].cfg, cases[k].text, "", name, cases[k].want, k);
    }
    /* unreadable: missing file, a directory */
    bad_case(L, NULL, "--set init=" DIR "/does_not_exist.txt", "does_not_exist.txt", "cannot open", nc);
    bad_case(L, NULL, "--set init=" DIR, DIR, "read error", nc + 1);
    /* tile with init */
    bad_case(L, "10 12\n1 1 1\n", "--set tile=2 --set n_particles=8", "tile", "bad", nc + 2);
}

/* LF_DEM configurations (its generator's header, x y z radius lines, the x-z plane): read into
 * x-y with the box (lx, lz) and the offset dispx, or the older single disp */
static const char *lfdem_txt = "# np1 np2 vf lx ly lz vf1 vf2 dispx dispy\n"
                               "# 2 1 0.1 20 0 24 0.05 0.05 3.5 0\n"
                               "2.0 0 3.0 1\n10.0 0 12.0 1\n15.0 0 20.0 1.4\n";
static const char *lfdem_old_txt = "# np1 np2 vf lx ly lz vf1 vf2 disp\n"
                                   "# 2 1 0.1 20 0 24 0.05 0.05 0\n"
                                   "2.0 0 3.0 1\n10.0 0 12.0 1\n15.0 0 20.0 1.4\n";

static void test_lfdem_files(void **state)
{
    (void)state;
    char e[1024];
    setup_dir();
    write_file(DIR "/lfdem.dat", lfdem_txt);
    write_file(DIR "/lfdem_old.dat", lfdem_old_txt);
    assert_int_equal(run_config("good_lfdem", le_cfg, "--set mode=solve --set init=" DIR "/lfdem.dat",
                                e, sizeof e, NULL), 0);
    assert_int_equal(run_config("good_lfdem_old", le_cfg,
                                "--set mode=solve --set init=" DIR "/lfdem_old.dat", e, sizeof e, NULL), 0);
    hid_t f = H5Fopen(DIR "/good_lfdem.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    size_t n, per;
    double *kind = read_all(f, "/particles/all/kind", &n);
    double *rad = read_all(f, "/particles/all/radius", &n);
    double *x = read_frame(f, "/particles/all/position/value", 0, &per);
    double *box = read_frame(f, "/particles/all/box/edges/value", 0, &per);
    assert_int_equal(n, 3);
    double want_kind[] = {0, 0, 0}, want_x[] = {2, 3, 10, 12, 15, 20}, want_r[] = {1, 1, 1.4};
    double want_box[] = {20, 24};
    assert_memory_equal(kind, want_kind, sizeof want_kind);
    assert_memory_equal(x, want_x, sizeof want_x);
    assert_memory_equal(rad, want_r, sizeof want_r);
    assert_memory_equal(box, want_box, sizeof want_box);
    assert_true(frame_scalar(f, "/particles/all/box/le_shift/value", 0) == 3.5);
    free(kind); free(rad); free(x); free(box);
    H5Fclose(f);
    f = H5Fopen(DIR "/good_lfdem_old.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(frame_scalar(f, "/particles/all/box/le_shift/value", 0) == 0.0);
    H5Fclose(f);
    const char *H = "# np1 np2 vf lx ly lz vf1 vf2 dispx dispy\n";
    char t[8][512];
    snprintf(t[0], sizeof t[0], "%s# 2 1 0.1 20 5 24 0.05 0.05 0 0\n2 0 3 1\n", H);     /* 3D */
    snprintf(t[1], sizeof t[1], "%s# 2 1 0.1 20 0 24 0.05 0.05 0 0\n2 0 3 1\n4 1 8 1\n", H); /* y != 0 */
    snprintf(t[2], sizeof t[2], "%s# 2 1 0.1 20 0 24 0.05 0.05 0 0\n2 0 3 1 0\n", H);   /* 5 columns */
    snprintf(t[3], sizeof t[3], "%s2 1 0.1 20 0 24 0.05 0.05 0 0\n2 0 3 1\n", H);       /* no '#' */
    snprintf(t[4], sizeof t[4], "%s# 2 1 0.1 20 0 24 0.05 0.05 0\n2 0 3 1\n", H);       /* 9 values */
    snprintf(t[5], sizeof t[5], "# np1 np2 vf lx ly lz vf1 vf2 np_wall1 np_wall2 z_bot z_top\n"
                                "# 2 1 0.1 20 0 24 0.05 0.05 1 1 0 24\n2 0 3 1\n");      /* walls */
    snprintf(t[6], sizeof t[6], "%s# 2 1 0.1 20 0 24 0.05 0.05 0 0\n", H);             /* no particles */
    snprintf(t[7], sizeof t[7], "%s# 2 1 0.1 20 0 24 0.05 0.05 0 0\n2 0 3 1\n2 0 26 1\n", H); /* z > lz */
    const char *want[8] = {"ly = 5", ":4:", ":3:", ":2:", ":2:", "np_wall1", "no particle", ":4:"};
    for (int k = 0; k < 8; k++) {
        char name[64];
        snprintf(name, sizeof name, "bad%d.txt", 100 + k);
        bad_case(le_cfg, t[k], "", name, want[k], 100 + k);
    }
    /* the file is Lees-Edwards: geometry = walls is refused */
    bad_case(walls_cfg, lfdem_txt, "", "bad108.txt", "kind 1", 108);
}

static void test_bad_h5_files(void **state)
{
    (void)state;
    run_ok("bh_src", walls_cfg, "");
    const char *src = DIR "/bh_src.h5";
    /* an HDF5 file without particles */
    hid_t f = H5Fcreate(DIR "/empty.h5", H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    assert_true(f >= 0);
    H5Fclose(f);
    struct { const char *cfg, *extra, *w1, *w2; } cases[] = {
        {walls_cfg, "--set init=" DIR "/bh_src.h5 --set init_frame=3", "init_frame = 3", "/particles/all/position/value"},
        {walls_cfg, "--set init=" DIR "/bh_src.h5 --set init_frame=-4", "init_frame = -4", "out of range"},
        {walls_cfg, "--set init=" DIR "/empty.h5", "empty.h5", "/particles/all/position/value"},
        {le_cfg, "--set init=" DIR "/bh_src.h5", "bh_src.h5", "/particles/all/kind"},   /* walls into LE */
        {walls_cfg, "--set init=" DIR "/bh_src.h5 --set overlap_max=1e-9", "/particles/all/position/value", "overlap"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char args[1024], e[1024];
        int lines = 0;
        snprintf(args, sizeof args, "--set mode=solve %s", cases[k].extra);
        int rc = run_config("bad", cases[k].cfg, args, e, sizeof e, &lines);
        if (rc != 2) fail_msg("h5 case %zu: exit %d (%s)", k, rc, e);
        if (lines != 1) fail_msg("h5 case %zu: %d stderr lines", k, lines);
        if (!strstr(e, cases[k].w1) || !strstr(e, cases[k].w2))
            fail_msg("h5 case %zu: '%s' lacks '%s' / '%s'", k, e, cases[k].w1, cases[k].w2);
        if (exists(DIR "/bad.h5")) fail_msg("h5 case %zu wrote an output file", k);
    }
    /* a damaged particle file: a NaN position, a non-positive radius */
    char cmd[1024];
    const char *edits[][2] = {
        {"p = f['particles/all/position/value']; v = p[()]; v[-1, 5, 0] = np.nan; p[...] = v", "non-finite"},
        {"r = f['particles/all/radius']; v = r[()]; v[7] = 0; r[...] = v", "/particles/all/radius"},
    };
    for (int k = 0; k < 2; k++) {
        snprintf(cmd, sizeof cmd, "cp %s " DIR "/damaged.h5 && /usr/bin/python3 -c \"import h5py, numpy as np\n"
                 "with h5py.File('" DIR "/damaged.h5', 'r+') as f:\n    %s\"", src, edits[k][0]);
        assert_int_equal(system(cmd), 0);
        char e[1024];
        int lines = 0;
        int rc = run_config("bad", walls_cfg, "--set mode=solve --set init=" DIR "/damaged.h5", e, sizeof e, &lines);
        if (rc != 2 || lines != 1 || !strstr(e, edits[k][1]) || !strstr(e, "damaged.h5"))
            fail_msg("damaged case %d: exit %d, '%s'", k, rc, e);
        assert_false(exists(DIR "/bad.h5"));
    }
}

/* system.init_height (sim/stack.h): a generator layer of gap 40 restacked to 100 a by the run,
 * and the refusals: below gap + 12, a file too thin to cut, Lees-Edwards, no init. */
static void test_restack(void **state)
{
    (void)state;
    char e[1024];
    int lines = 0;
    run_ok("rs_src", walls_cfg, "--set mode=solve --set H=40 --set n_particles=200");
    assert_int_equal(run_config("rs_out", walls_cfg, "--set mode=solve --set init=" DIR
                                "/rs_src.h5 --set init_height=100", e, sizeof e, NULL), 0);
    hid_t f = H5Fopen(DIR "/rs_src.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    size_t n_in, n_out, per;
    double *kind = read_all(f, "/particles/all/kind", &n_in);
    double *edges_in = read_frame(f, "/particles/all/box/edges/value", 0, &per);
    free(kind);
    H5Fclose(f);
    f = H5Fopen(DIR "/rs_out.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    kind = read_all(f, "/particles/all/kind", &n_out);
    double *edges = read_frame(f, "/particles/all/box/edges/value", 0, &per);
    assert_true(frame_scalar(f, "/particles/all/box/wall_top/value", 0) == 100.0);
    assert_true(edges[0] == edges_in[0] && edges[1] == 100.0);
    /* about 100 / 40 times the mobile particles (the wall zones are not repeated) */
    assert_true(n_out > 2 * n_in && n_out < 3 * n_in);
    free(kind);
    free(edges);
    free(edges_in);
    H5Fclose(f);
    struct { const char *cfg, *extra, *w1, *w2; } cases[] = {
        {walls_cfg, "--set init=" DIR "/rs_src.h5 --set init_height=50", "rs_src.h5", "init_height"},
        {walls_cfg, "--set init=" DIR "/rs_out.h5 --set init_height=110", "rs_out.h5", "gap + 12 a"},
        {walls_cfg, "--set init_height=80", "init_height", "needs system.init"},
    };
    run_ok("rs_thin", walls_cfg, "--set mode=solve");
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char args[1024];
        snprintf(args, sizeof args, "--set mode=solve %s", cases[k].extra);
        int rc = run_config("bad", cases[k].cfg, args, e, sizeof e, &lines);
        if (rc != 2 || lines != 1 || !strstr(e, cases[k].w1) || !strstr(e, cases[k].w2))
            fail_msg("restack case %zu: exit %d, '%s'", k, rc, e);
        assert_false(exists(DIR "/bad.h5"));
    }
    bad_case(walls_cfg, NULL, "--set init=" DIR "/rs_thin.h5 --set init_height=100", "rs_thin.h5",
             "too thin", 100);
    bad_case(le_cfg, le_txt, "--set init_height=100", "init_height", "walls only", 101);
}

int main(void)
{
    if (!exists(BIN)) {
        fprintf(stderr, "%s not built\n", BIN);
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_walls),
        cmocka_unit_test(test_roundtrip_le),
        cmocka_unit_test(test_solve_matches_run),
        cmocka_unit_test(test_solve_cholmod_pcg),
        cmocka_unit_test(test_solve_layout),
        cmocka_unit_test(test_good_text_files),
        cmocka_unit_test(test_bad_text_files), cmocka_unit_test(test_lfdem_files),
        cmocka_unit_test(test_bad_h5_files), cmocka_unit_test(test_restack),
    };
    return cmocka_run_group_tests_name("init", tests, NULL, NULL);
}
