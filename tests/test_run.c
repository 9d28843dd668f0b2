/* End-to-end runs of the shearjam binary: wall and Lees–Edwards runs write the documented HDF5
 * layout, a restart reproduces the uninterrupted trajectory bit for bit, bad input exits 2 and
 * writes nothing. Run from the repository root (tools/run_tests.sh does). */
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

#define BIN "build/shearjam"
#define DIR "build/testout"

static const char *wall_cfg =
    "[system]\ngeometry = walls\nn_particles = 60\nH = 12\nseed = 3\n"
    "[physics]\nP_hat = 0.75\nJ_i = 1e-3\nJ_f = 1e-1\n"
    "[protocol]\nmode = transient\nprep_strain_min = 0.004\nprep_strain_max = 0.01\nprep_window = 0.002\n"
    "strain_end = 0.012\nout_log_start = 1e-4\nout_log_per_decade = 4\nout_dgamma = 0.002\n"
    "snap_dgamma = 0.004\ncheckpoint_dgamma = 0.005\nn_bins = 5\n"
    "[output]\nprogress = 0\n";

static const char *le_cfg =
    "[system]\ngeometry = lees_edwards\nn_particles = 80\nphi = 0.75\n"
    "[physics]\nrate = 1\nf_rep = 0.01\nkn = 20000\nkt = 10000\n"
    "[protocol]\nmode = steady\nstrain_end = 0.01\nout_dgamma = 0.0025\nsnap_dgamma = 0.005\n"
    "checkpoint_dgamma = 1\nn_bins = 4\n"
    "[output]\nprogress = 0\n";

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static int run(const char *args, char *errline, size_t len)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "OMP_NUM_THREADS=1 " BIN " %s 2>" DIR "/stderr.txt >/dev/null", args);
    int st = system(cmd);
    if (errline) {
        errline[0] = '\0';
        FILE *f = fopen(DIR "/stderr.txt", "r");
        if (f) {
            if (!fgets(errline, (int)len, f)) errline[0] = '\0';
            fclose(f);
        }
    }
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

static int exists(const char *p)
{
    struct stat sb;
    return stat(p, &sb) == 0;
}

static long long dsize(hid_t f, const char *path)
{
    if (H5Lexists(f, path, H5P_DEFAULT) <= 0) return -1;
    hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
    hid_t sp = H5Dget_space(d);
    long long n = H5Sget_simple_extent_npoints(sp);
    H5Sclose(sp);
    H5Dclose(d);
    return n;
}

static void setup_dir(void) { mkdir("build", 0755); mkdir(DIR, 0755); }

/* Write DIR/name.ini from cfg, remove DIR/name.h5 and run it (extra: further arguments);
 * returns the exit status, first stderr line in e. */
static int run_config(const char *name, const char *cfg, const char *extra, char *e, size_t len)
{
    char ini[256], args[1024];
    setup_dir();
    snprintf(ini, sizeof ini, DIR "/%s.ini", name);
    write_file(ini, cfg);
    snprintf(args, sizeof args, DIR "/%s.h5", name);
    unlink(args);
    snprintf(args, sizeof args, "run %s --set output=" DIR "/%s.h5 %s", ini, name, extra);
    return run(args, e, len);
}

static void check_layout(const char *file, int walls)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    const char *need[] = {"/h5md", "/parameters", "/provenance", "/observables/strain/value",
                          "/observables/phi/value", "/observables/tau/value", "/observables/P_bottom/value",
                          "/observables/profiles/P/value", "/observables/profiles/P_force_balance/value",
                          "/particles/all/position/value", "/particles/all/radius",
                          "/particles/all/frictional/value", "/particles/all/box/edges/value"};
    for (size_t k = 0; k < sizeof need / sizeof need[0]; k++) {
        if (H5Lexists(f, need[k], H5P_DEFAULT) <= 0) fail_msg("%s: missing %s", file, need[k]);
    }
    long long n = dsize(f, "/observables/strain/value");
    assert_true(n >= 3);
    assert_int_equal(dsize(f, "/observables/strain/time"), n);
    assert_int_equal(dsize(f, "/observables/profiles/P/value") % n, 0);
    if (walls) assert_true(H5Lexists(f, "/observables/prep/phi/value", H5P_DEFAULT) > 0);
    assert_true(H5Aexists_by_name(f, "/provenance", "git", H5P_DEFAULT) > 0);
    assert_true(H5Aexists_by_name(f, "/observables/P_bottom/value", "unit", H5P_DEFAULT) > 0);
    H5Fclose(f);
    /* the python schema checker used by the plotting tools, when present */
    if (exists("tools/check_h5.py")) {
        char cmd[512];
        snprintf(cmd, sizeof cmd, "/usr/bin/python3 tools/check_h5.py %s >/dev/null", file);
        assert_int_equal(system(cmd), 0);
    }
}

static void test_wall_run_layout(void **state)
{
    (void)state;
    char e[512];
    int rc = run_config("wall", wall_cfg, "", e, sizeof e);
    if (rc) fail_msg("exit %d: %s", rc, e);
    check_layout(DIR "/wall.h5", 1);
    assert_true(exists(DIR "/wall.xdmf"));
}

static void test_le_run_layout(void **state)
{
    (void)state;
    char e[512];
    int rc = run_config("le", le_cfg, "", e, sizeof e);
    if (rc) fail_msg("exit %d: %s", rc, e);
    check_layout(DIR "/le.h5", 0);
    hid_t f = H5Fopen(DIR "/le.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(H5Aexists_by_name(f, "/observables/steady", "mu", H5P_DEFAULT) > 0);
    H5Fclose(f);
}

/* Every dataset of file a (the wall-clock solve_seconds and wall_time and /provenance left out)
 * is in file b
 * with the same size and bytes; returns the number of differences, naming the first in first. */
typedef struct cmp_ctx {
    hid_t b;
    int bad;
    char first[256];
} cmp_ctx;

static herr_t cmp_visit(hid_t a, const char *name, const H5O_info_t *info, void *op)
{
    cmp_ctx *c = op;
    if (info->type != H5O_TYPE_DATASET || strstr(name, "solve_seconds") ||
        strstr(name, "wall_time") || strstr(name, "provenance"))
        return 0;
    hid_t da = H5Dopen2(a, name, H5P_DEFAULT);
    hid_t db = H5Lexists(c->b, name, H5P_DEFAULT) > 0 ? H5Dopen2(c->b, name, H5P_DEFAULT) : -1;
    int same = 0;
    if (db >= 0) {
        hid_t ta = H5Dget_type(da), na = H5Tget_native_type(ta, H5T_DIR_ASCEND);
        hid_t sa = H5Dget_space(da), sb = H5Dget_space(db);
        hssize_t n = H5Sget_simple_extent_npoints(sa);
        size_t bytes = (size_t)n * H5Tget_size(na);
        if (n == H5Sget_simple_extent_npoints(sb)) {
            char *x = malloc(bytes + 1), *y = malloc(bytes + 1);
            same = H5Dread(da, na, H5S_ALL, H5S_ALL, H5P_DEFAULT, x) >= 0 &&
                   H5Dread(db, na, H5S_ALL, H5S_ALL, H5P_DEFAULT, y) >= 0 && memcmp(x, y, bytes) == 0;
            free(x);
            free(y);
        }
        H5Sclose(sa);
        H5Sclose(sb);
        H5Tclose(na);
        H5Tclose(ta);
        H5Dclose(db);
    }
    H5Dclose(da);
    if (!same && c->bad++ == 0) snprintf(c->first, sizeof c->first, "%s", name);
    return 0;
}

static int compare_files(const char *fa, const char *fb, char *first, size_t len)
{
    hid_t a = H5Fopen(fa, H5F_ACC_RDONLY, H5P_DEFAULT), b = H5Fopen(fb, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (a < 0 || b < 0) {
        snprintf(first, len, "cannot open %s", a < 0 ? fa : fb);
        return -1;
    }
    cmp_ctx c = {b, 0, ""};
    H5Ovisit(a, H5_INDEX_NAME, H5_ITER_INC, cmp_visit, &c);
    H5Fclose(a);
    H5Fclose(b);
    snprintf(first, len, "%s", c.first);
    return c.bad;
}

/* Interrupted after the K-th strain checkpoint (K = 1: in the preparation, K = 3: in the main
 * phase of wall_cfg), then restarted: every dataset identical to the uninterrupted run. */
static void restart_case(const char *name, const char *extra, int K)
{
    setup_dir();
    char ini[256], fa[256], fb[256], args[1024], e[512], first[256];
    snprintf(ini, sizeof ini, DIR "/%s.ini", name);
    write_file(ini, wall_cfg);
    snprintf(fa, sizeof fa, DIR "/%s_a.h5", name);
    snprintf(fb, sizeof fb, DIR "/%s_b.h5", name);
    snprintf(args, sizeof args, "run %s --set output=%s %s", ini, fa, extra);
    assert_int_equal(run(args, e, sizeof e), 0);
    snprintf(args, sizeof args, "run %s --set output=%s %s --abort-after-checkpoint=%d", ini, fb, extra, K);
    assert_int_equal(run(args, e, sizeof e), 0);
    /* the interrupted run file is readable and ends early; its checkpoint exists */
    hid_t f = H5Fopen(fb, H5F_ACC_RDONLY, H5P_DEFAULT), g = H5Fopen(fa, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0 && g >= 0);
    const char *ser = K == 1 ? "/observables/prep/strain/value" : "/observables/strain/value";
    assert_true(dsize(f, ser) < dsize(g, ser));
    H5Fclose(f);
    H5Fclose(g);
    snprintf(args, sizeof args, "%s.d/checkpoint.h5", fb);
    assert_true(exists(args));
    snprintf(args, sizeof args, "run --restart %s", fb);
    int rc = run(args, e, sizeof e);
    if (rc) fail_msg("restart exit %d: %s", rc, e);
    int bad = compare_files(fa, fb, first, sizeof first);
    if (bad) fail_msg("%s, K = %d: %d datasets differ after the restart, first %s", extra, K, bad, first);
    snprintf(args, sizeof args, "%s.d", fb);
    assert_false(exists(args)); /* finished: one self-contained file */
}

static void test_restart_bitwise(void **state)
{
    (void)state;
    restart_case("rs", "", 1);
    restart_case("rs", "", 3);
    /* a frictionless preparation (prep_mu_p) stays frictionless across a restart inside it */
    restart_case("rsmu", "--set P_hat=10 --set prep_mu_p=0", 1);
}

/* n values of the 1-D double dataset path of file into v (at most cap); -1 if absent */
static long read_series(const char *file, const char *path, double *v, long cap)
{
    hid_t f = H5Fopen(file, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0) return -1;
    long n = (long)dsize(f, path);
    if (n >= 0 && n <= cap) {
        hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
        if (H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0) n = -1;
        H5Dclose(d);
    } else {
        n = -1;
    }
    H5Fclose(f);
    return n;
}

/* protocol.prep_mu_p = 0 (docs/physics.md §8): at P_hat = 10, where friction acts, the
 * preparation of a mu_p = 0.5 run follows the mu_p = 0 run's exactly and departs from the plain
 * mu_p = 0.5 one; its main phase is frictional again (departs from the mu_p = 0 run's). */
static void test_prep_friction(void **state)
{
    (void)state;
    char e[512];
    const char *runs[3][2] = {{"pmu_a", "--set P_hat=10 --set prep_mu_p=0"},
                              {"pmu_b", "--set P_hat=10 --set mu_p=0"},
                              {"pmu_c", "--set P_hat=10"}};
    for (int k = 0; k < 3; k++) {
        int rc = run_config(runs[k][0], wall_cfg, runs[k][1], e, sizeof e);
        if (rc) fail_msg("%s: exit %d: %s", runs[k][0], rc, e);
    }
    enum { CAP = 4096 };
    static double pa[CAP], pb[CAP], pc[CAP];
    const char *prep = "/observables/prep/P_bottom/value", *mainp = "/observables/P_bottom/value";
    long na = read_series(DIR "/pmu_a.h5", prep, pa, CAP), nb = read_series(DIR "/pmu_b.h5", prep, pb, CAP),
         nc = read_series(DIR "/pmu_c.h5", prep, pc, CAP);
    assert_true(na > 2 && na == nb && nc > 2);
    assert_memory_equal(pa, pb, (size_t)na * sizeof(double));
    int differ = nc != na;
    for (long k = 0; !differ && k < na; k++) differ = pa[k] != pc[k];
    assert_true(differ);
    na = read_series(DIR "/pmu_a.h5", mainp, pa, CAP);
    nb = read_series(DIR "/pmu_b.h5", mainp, pb, CAP);
    assert_true(na > 2 && na == nb);
    double dmax = 0.0;
    for (long k = 0; k < na; k++) dmax = fmax(dmax, fabs(pa[k] - pb[k]) / fabs(pb[k]));
    if (!(dmax > 1e-3)) fail_msg("main phase with friction within %g of the frictionless one", dmax);
}

/* N = 600 (a PCG-sized system) on both solver paths, interrupted in the preparation and in the
 * main phase: PCG's warm start and fallback counter are in the checkpoint */
static void test_restart_bitwise_n600(void **state)
{
    (void)state;
    const char *solvers[] = {"pcg", "cholmod"};
    for (int k = 0; k < 2; k++) {
        char extra[256];
        snprintf(extra, sizeof extra, "--set n_particles=600 --set H=30 --set solver=%s", solvers[k]);
        restart_case("rs600", extra, 1);
        restart_case("rs600", extra, 3);
    }
}

/* SIGTERM: the step ends, a checkpoint is written, exit 143 naming the restart; the file is
 * readable with the status; the restarted run equals the uninterrupted one. A second SIGINT
 * exits at once (130). */
/* shell: wait (at most 60 s) until run NAME has sealed its first segment */
#define WAIT_SEGMENT(name)                                                                       \
    "for i in $(seq 3000); do [ -f " DIR "/" name ".h5.d/000001.h5 ] && break; sleep 0.02; done; "

static void test_signals(void **state)
{
    (void)state;
    setup_dir();
    write_file(DIR "/sg.ini", wall_cfg);
    const char *common = "--set n_particles=600 --set H=30 --set solver=pcg --set strain_end=0.05";
    char args[1024], e[512], first[256];
    snprintf(args, sizeof args, "run " DIR "/sg.ini --set output=" DIR "/sg_a.h5 %s", common);
    assert_int_equal(run(args, e, sizeof e), 0);
    system("rm -rf " DIR "/sg_b.h5 " DIR "/sg_b.h5.d");
    char cmd[2048];
    /* started in the background and stopped once its first strain checkpoint (the segment
     * 000001.h5, at 0.005 of the 0.06 strain) exists: mid-run whatever the machine's speed */
    snprintf(cmd, sizeof cmd, "OMP_NUM_THREADS=1 " BIN " run " DIR "/sg.ini --set output=" DIR
             "/sg_b.h5 %s >/dev/null 2>" DIR "/sg_err.txt & p=$!; " WAIT_SEGMENT("sg_b")
             "kill -TERM $p; wait $p", common);
    int stt = system(cmd);
    assert_int_equal(WEXITSTATUS(stt), 143);
    FILE *fe = fopen(DIR "/sg_err.txt", "r");
    assert_non_null(fe);
    char line[1024] = "";
    if (!fgets(line, sizeof line, fe)) line[0] = '\0';
    fclose(fe);
    if (!strstr(line, "SIGTERM") || !strstr(line, "--restart " DIR "/sg_b.h5")) fail_msg("message: %s", line);
    hid_t f = H5Fopen(DIR "/sg_b.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    H5Fclose(f);
    int rc = run("run --restart " DIR "/sg_b.h5", e, sizeof e);
    if (rc) fail_msg("restart exit %d: %s", rc, e);
    int bad = compare_files(DIR "/sg_a.h5", DIR "/sg_b.h5", first, sizeof first);
    if (bad) fail_msg("%d datasets differ after SIGTERM + restart, first %s", bad, first);
    /* two SIGINTs: the second one does not wait for the checkpoint */
    system("rm -rf " DIR "/sg_c.h5 " DIR "/sg_c.h5.d");
    snprintf(cmd, sizeof cmd, "OMP_NUM_THREADS=1 " BIN " run " DIR "/sg.ini --set output=" DIR
             "/sg_c.h5 %s >/dev/null 2>&1 & p=$!; " WAIT_SEGMENT("sg_c") "kill -INT $p; kill -INT $p; "
             "wait $p", common);
    stt = system(cmd);
    assert_int_equal(WEXITSTATUS(stt), 130);
}

/* the soak test, short: 5 random kills (SIGKILL / SIGTERM), every file readable after each, every
 * finished run bit for bit the uninterrupted one (tools/soak.sh; the long soak: README) */
static void test_soak_short(void **state)
{
    (void)state;
    assert_int_equal(system("DIR=" DIR "/soak sh tools/soak.sh 5 11 > " DIR "/soak.log 2>&1"), 0);
}

/* bad input: exit status 2, one line naming the key or file, no output file */
static void test_bad_input(void **state)
{
    (void)state;
    setup_dir();
    struct { const char *ini, *set, *word; } cases[] = {
        {"[system]\nbogus = 1\n", "", "bogus"},
        {"[system]\nn_particles = 0\n", "", "n_particles"},
        {"[system]\nn_particles = -5\n", "", "n_particles"},
        {"[system]\nphi = 1.2\n", "", "phi"},
        {"[system]\nphi = 0\n", "", "phi"},
        {"[physics]\nP_hat = 0\n", "", "P_hat"},
        {"[physics]\nP_hat = -1\n", "", "P_hat"},
        {"[physics]\nkn = -10\n", "", "kn"},
        {"[physics]\nmu_p = abc\n", "", "mu_p"},
        {"[physics]\nJ_i = 1e-3x\n", "", "J_i"},
        {"[solver]\nsolver = magic\n", "", "solver"},
        {"[physics]\nn_particles = 10\n", "", "n_particles"},
        {"no section line\n", "", "bad.ini"},
        {"", "--set delta=-1", "delta"},
        {"", "--set nothere=3", "nothere"},
        {"[system]\ngeometry = lees_edwards\n", "", "mode"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        write_file(DIR "/bad.ini", cases[k].ini);
        unlink(DIR "/bad.h5");
        char args[512], e[1024];
        snprintf(args, sizeof args, "run " DIR "/bad.ini --set output=" DIR "/bad.h5 %s", cases[k].set);
        int rc = run(args, e, sizeof e);
        if (rc != 2) fail_msg("case %zu (%s): exit %d", k, cases[k].word, rc);
        if (!strstr(e, cases[k].word)) fail_msg("case %zu: message '%s' does not name '%s'", k, e, cases[k].word);
        if (exists(DIR "/bad.h5")) fail_msg("case %zu wrote an output file", k);
        FILE *f = fopen(DIR "/stderr.txt", "r");
        int lines = 0, c;
        while ((c = fgetc(f)) != EOF) lines += c == '\n';
        fclose(f);
        assert_int_equal(lines, 1);
    }
    char e[1024];
    unlink(DIR "/bad.h5");
    assert_int_equal(run("run " DIR "/does_not_exist.ini --set output=" DIR "/bad.h5", e, sizeof e), 2);
    assert_non_null(strstr(e, "does_not_exist.ini"));
    assert_false(exists(DIR "/bad.h5"));
}

/* numerical failure: a soft spring under a high pressure gives a runaway overlap; exit 3, the
 * message names the step, strain and particle ids, and the file records the failure */
static void test_numerical_failure(void **state)
{
    (void)state;
    char e[1024];
    int rc = run_config("soft", wall_cfg, "--set kn=0.05 --set overlap_max=0.002 --set P_hat=100", e, sizeof e);
    assert_int_equal(rc, 3);
    assert_non_null(strstr(e, "step"));
    assert_non_null(strstr(e, "strain"));
    assert_non_null(strstr(e, "id"));
    hid_t f = H5Fopen(DIR "/soft.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    hid_t a = H5Aopen_by_name(f, "/observables", "status", H5P_DEFAULT, H5P_DEFAULT);
    assert_true(a >= 0);
    hid_t t = H5Aget_type(a);
    char buf[1024] = "";
    if (H5Tget_size(t) < sizeof buf) {
        hid_t mt = H5Tcopy(H5T_C_S1);
        H5Tset_size(mt, H5Tget_size(t));
        H5Aread(a, mt, buf);
        H5Tclose(mt);
    }
    H5Tclose(t);
    H5Aclose(a);
    H5Fclose(f);
    assert_non_null(strstr(buf, "failed"));
}

/* a PCG that cannot converge (pcg_maxit = 3) falls back to CHOLMOD: the run succeeds, stderr
 * names the reason once, and every output row carries the count and the reason (1: maxit) */
static void test_fallback_reported(void **state)
{
    (void)state;
    char e[1024];
    int rc = run_config("fb", wall_cfg, "--set solver=pcg --set pcg_maxit=3", e, sizeof e);
    if (rc) fail_msg("exit %d: %s", rc, e);
    assert_non_null(strstr(e, "fell back to CHOLMOD"));
    assert_non_null(strstr(e, "pcg_maxit"));
    hid_t f = H5Fopen(DIR "/fb.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    long long n = dsize(f, "/observables/solver_fallback_reason/value");
    assert_true(n >= 3);
    size_t m = n > 0 ? (size_t)n : 1;
    double *r = malloc(m * sizeof(double)), *c = malloc(m * sizeof(double));
    hid_t d = H5Dopen2(f, "/observables/solver_fallback_reason/value", H5P_DEFAULT);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, r);
    H5Dclose(d);
    d = H5Dopen2(f, "/observables/solver_fallbacks/value", H5P_DEFAULT);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, c);
    H5Dclose(d);
    H5Fclose(f);
    for (long long k = 0; k < n; k++) assert_true(r[k] == 1.0);
    assert_true(c[n - 1] >= (double)n);
    free(r);
    free(c);
}

/* A restart records itself: /provenance/invocations gets one group per invocation (kind,
 * command, overrides), /parameters holds the effective parameters, a longer strain_end is
 * accepted, and keys that define the system (n_particles) or the file (out_dgamma), or a shorter
 * strain_end, are refused with exit 2 and leave the checkpoint usable. wall_time never goes
 * back across the restart. */
static void test_restart_provenance(void **state)
{
    (void)state;
    setup_dir();
    char e[512];
    assert_int_equal(run_config("pv", wall_cfg, "--abort-after-checkpoint", e, sizeof e), 0);
    assert_int_equal(run("run --restart " DIR "/pv.h5 --set n_particles=99", e, sizeof e), 2);
    assert_non_null(strstr(e, "'n_particles'"));
    assert_int_equal(run("run --restart " DIR "/pv.h5 --set out_dgamma=0.003", e, sizeof e), 2);
    assert_non_null(strstr(e, "'out_dgamma'"));
    assert_int_equal(run("run --restart " DIR "/pv.h5 --set strain_end=0.011", e, sizeof e), 2);
    assert_non_null(strstr(e, "'strain_end'"));
    assert_int_equal(run("run --restart " DIR "/pv.h5 --set strain_end=0.014 --set kn=3000", e,
                         sizeof e), 0);
    hid_t f = H5Fopen(DIR "/pv.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    char buf[512];
    for (int k = 1; k <= 2; k++) {
        char g[64];
        snprintf(g, sizeof g, "/provenance/invocations/%03d", k);
        assert_true(H5Lexists(f, g, H5P_DEFAULT) > 0);
        hid_t a = H5Aopen_by_name(f, g, "kind", H5P_DEFAULT, H5P_DEFAULT);
        hid_t t = H5Aget_type(a);
        size_t n = H5Tget_size(t);
        assert_true(n < sizeof buf);
        H5Aread(a, t, buf);
        buf[n] = '\0';
        assert_string_equal(buf, k == 1 ? "new" : "restart");
        H5Tclose(t);
        H5Aclose(a);
    }
    assert_true(H5Lexists(f, "/provenance/invocations/003", H5P_DEFAULT) <= 0);
    hid_t a = H5Aopen_by_name(f, "/provenance/invocations/002", "overrides", H5P_DEFAULT,
                              H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    size_t n = H5Tget_size(t);
    H5Aread(a, t, buf);
    buf[n] = '\0';
    assert_string_equal(buf, "strain_end=0.014 kn=3000");
    H5Tclose(t);
    H5Aclose(a);
    double kn = 0.0, se = 0.0;
    a = H5Aopen_by_name(f, "/parameters", "kn", H5P_DEFAULT, H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, &kn);
    H5Aclose(a);
    a = H5Aopen_by_name(f, "/parameters", "strain_end", H5P_DEFAULT, H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_DOUBLE, &se);
    H5Aclose(a);
    assert_true(kn == 3000.0 && se == 0.014);
    long long nw = dsize(f, "/observables/wall_time/value");
    assert_true(nw > 2);
    double *w = malloc((size_t)(nw > 0 ? nw : 1) * sizeof *w);
    assert_non_null(w);
    hid_t d = H5Dopen2(f, "/observables/wall_time/value", H5P_DEFAULT);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, w);
    H5Dclose(d);
    for (long long k = 1; k < nw; k++) assert_true(w[k] >= w[k - 1]);
    free(w);
    H5Fclose(f);
}

/* A checkpoint written before a key existed (here: its pcg_force_norm deleted from /parameters)
 * still restarts: the key takes its default, a note on stderr names it, and the run finishes
 * with the key in its /parameters. A checkpoint without /parameters at all is refused (exit 2). */
static void test_restart_older_checkpoint(void **state)
{
    (void)state;
    setup_dir();
    char e[512];
    assert_int_equal(run_config("old", wall_cfg, "--abort-after-checkpoint", e, sizeof e), 0);
    const char *ck = DIR "/old.h5.d/checkpoint.h5";
    hid_t f = H5Fopen(ck, H5F_ACC_RDWR, H5P_DEFAULT);
    assert_true(f >= 0);
    assert_true(H5Adelete_by_name(f, "/parameters", "pcg_force_norm", H5P_DEFAULT) >= 0);
    H5Fclose(f);
    assert_int_equal(run("run --restart " DIR "/old.h5", e, sizeof e), 0);
    if (!strstr(e, "note:") || !strstr(e, "pcg_force_norm")) fail_msg("stderr: %s", e);
    f = H5Fopen(DIR "/old.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    assert_true(H5Aexists_by_name(f, "/parameters", "pcg_force_norm", H5P_DEFAULT) > 0);
    H5Fclose(f);
    /* no /parameters: not a checkpoint this code can continue */
    assert_int_equal(run_config("old2", wall_cfg, "--abort-after-checkpoint", e, sizeof e), 0);
    f = H5Fopen(DIR "/old2.h5.d/checkpoint.h5", H5F_ACC_RDWR, H5P_DEFAULT);
    assert_true(f >= 0);
    assert_true(H5Ldelete(f, "/parameters", H5P_DEFAULT) >= 0);
    H5Fclose(f);
    assert_int_equal(run("run --restart " DIR "/old2.h5", e, sizeof e), 2);
    assert_non_null(strstr(e, "parameters"));
}

/* the README's config-key table is the one the parameter table generates */
static void test_readme_params_current(void **state)
{
    (void)state;
    setup_dir();
    assert_int_equal(system("cp README.md " DIR "/README.md && cd " DIR " && sh ../../tools/readme_params.sh "
                            "../../" BIN " && cmp -s README.md ../../README.md"), 0);
}

int main(void)
{
    if (!exists(BIN)) {
        fprintf(stderr, "%s not built\n", BIN);
        return 1;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wall_run_layout),
        cmocka_unit_test(test_le_run_layout),
        cmocka_unit_test(test_restart_bitwise),
        cmocka_unit_test(test_restart_bitwise_n600),
        cmocka_unit_test(test_prep_friction),
        cmocka_unit_test(test_signals),
        cmocka_unit_test(test_soak_short),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_numerical_failure),
        cmocka_unit_test(test_fallback_reported),
        cmocka_unit_test(test_restart_provenance),
        cmocka_unit_test(test_restart_older_checkpoint),
        cmocka_unit_test(test_readme_params_current),
    };
    return cmocka_run_group_tests_name("run", tests, NULL, NULL);
}
