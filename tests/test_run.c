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

static double *read_all(hid_t f, const char *path, long long *n)
{
    *n = dsize(f, path);
    if (*n <= 0) return NULL;
    double *v = malloc((size_t)*n * sizeof(double));
    hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    H5Dclose(d);
    return v;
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

static void test_wall_run_layout(void **st)
{
    (void)st;
    char e[512];
    int rc = run_config("wall", wall_cfg, "", e, sizeof e);
    if (rc) fail_msg("exit %d: %s", rc, e);
    check_layout(DIR "/wall.h5", 1);
    assert_true(exists(DIR "/wall.xdmf"));
}

static void test_le_run_layout(void **st)
{
    (void)st;
    char e[512];
    int rc = run_config("le", le_cfg, "", e, sizeof e);
    if (rc) fail_msg("exit %d: %s", rc, e);
    check_layout(DIR "/le.h5", 0);
    hid_t f = H5Fopen(DIR "/le.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(H5Aexists_by_name(f, "/observables/steady", "mu", H5P_DEFAULT) > 0);
    H5Fclose(f);
}

/* interrupted after the first checkpoint, then restarted: identical to the uninterrupted run */
static void test_restart_bitwise(void **st)
{
    (void)st;
    setup_dir();
    write_file(DIR "/rs.ini", wall_cfg);
    unlink(DIR "/rs_a.h5");
    unlink(DIR "/rs_b.h5");
    char e[512];
    assert_int_equal(run("run " DIR "/rs.ini --set output=" DIR "/rs_a.h5", e, sizeof e), 0);
    assert_int_equal(run("run " DIR "/rs.ini --set output=" DIR "/rs_b.h5 --abort-after-checkpoint", e, sizeof e), 0);
    /* the interrupted file ends early */
    hid_t fb = H5Fopen(DIR "/rs_b.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t fa = H5Fopen(DIR "/rs_a.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    long long nb0 = dsize(fb, "/observables/strain/value"), na = dsize(fa, "/observables/strain/value");
    H5Fclose(fb);
    assert_true(nb0 < na);
    int rc = run("run --restart " DIR "/rs_b.h5", e, sizeof e);
    if (rc) fail_msg("restart exit %d: %s", rc, e);
    fb = H5Fopen(DIR "/rs_b.h5", H5F_ACC_RDONLY, H5P_DEFAULT);
    const char *cmp[] = {"/observables/strain/value", "/observables/P_bottom/value", "/observables/tau/value",
                         "/observables/wall_position/value", "/observables/profiles/P/value",
                         "/particles/all/position/value", "/particles/all/velocity/value"};
    for (size_t k = 0; k < sizeof cmp / sizeof cmp[0]; k++) {
        long long n1, n2;
        double *a = read_all(fa, cmp[k], &n1), *b = read_all(fb, cmp[k], &n2);
        if (n1 != n2) fail_msg("%s: %lld vs %lld entries", cmp[k], n1, n2);
        if (memcmp(a, b, (size_t)n1 * sizeof(double)) != 0) fail_msg("%s differs after restart", cmp[k]);
        free(a);
        free(b);
    }
    H5Fclose(fa);
    H5Fclose(fb);
}

/* bad input: exit status 2, one line naming the key or file, no output file */
static void test_bad_input(void **st)
{
    (void)st;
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
static void test_numerical_failure(void **st)
{
    (void)st;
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

/* the README's config-key table is the one the parameter table generates */
static void test_readme_params_current(void **st)
{
    (void)st;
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
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_numerical_failure),
        cmocka_unit_test(test_readme_params_current),
    };
    return cmocka_run_group_tests_name("run", tests, NULL, NULL);
}
