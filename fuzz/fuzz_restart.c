/* Fuzz harness: the restart reader (`shearjam run --restart OUT.h5` loading OUT.h5.d/checkpoint.h5:
 * parameters, DEM state, protocol counters, segment table, the run file's static part as an
 * in-memory HDF5 image; sim/run.c restore, sim/checkpoint.c).
 *
 * Structure-aware: the input is an edit script applied to a valid checkpoint, so the HDF5
 * container stays well formed and the fuzzer exercises what shearjam does with the values it
 * reads (sizes, indices, counts, ranges, the image), not the HDF5 library's parser (raw byte
 * mutations of the container mostly reach HDF5's own defects on damaged files: README
 * "Fuzzing"). The base checkpoint is made once per process by a tiny walls run stopped after its
 * first strain checkpoint (sj_fuzz_restart_base). Each 10-byte record of the input is
 *   byte 0   which entry: the root attributes, the datasets, then the /parameters attributes
 *            (index modulo their number)
 *   byte 1   operation: 0 set the scalar, 1 set one element (index from the value's bits), 2
 *            delete the entry, 3 resize the dataset (length from the value's bits), 4 set the
 *            scalar to a special value (0, -1, 2^31, 2^53, NaN, Inf, -0.5, 1e300 by byte 2)
 *   bytes 2-9  the value (a double, little endian)
 * then the edited checkpoint is loaded (sj_run_restore_check) and released. An input without
 * a whole record must load without error (the harness checks its own base). */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz/fuzz_common.h"
#include "io/h5.h"
#include "io/params.h"
#include "io/store.h"
#include "sim/run.h"
#include "sim/sim.h"

static char fz_base[600]; /* the base run's directory (segments + checkpoint), made once */

static int copy_file(const char *from, const char *to)
{
    FILE *a = fopen(from, "rb"), *b = fopen(to, "wb");
    int rc = !a || !b;
    char buf[65536];
    size_t n;
    while (!rc && (n = fread(buf, 1, sizeof buf, a)) > 0) rc = fwrite(buf, 1, n, b) != n;
    if (a) fclose(a);
    if (b && fclose(b)) rc = 1;
    return rc ? -1 : 0;
}

/* A tiny walls transient (N = 20) stopped after its first checkpoint in the preparation. */
static int sj_fuzz_restart_base(void)
{
    if (fz_base[0]) return 0;
    const char *dir = getenv("SJ_FUZZ_DIR");
    char out[200];
    snprintf(out, sizeof out, "%s/sj_fuzz_%ld_base.h5", dir && *dir ? dir : "/tmp", (long)getpid());
    sj_params p;
    sj_params_defaults(&p);
    sj_status st = SJ_STATUS_INIT;
    const char *sets[] = {"geometry=walls", "n_particles=20", "H=10", "mode=transient", "J_i=1e-3",
                          "J_f=0.1", "P_hat=0.75", "prep_strain_min=0.004", "prep_strain_max=0.01",
                          "prep_window=0.002", "strain_end=0.01", "out_dgamma=0.002",
                          "snap_dgamma=0.004", "checkpoint_dgamma=0.003", "n_bins=4", "progress=0"};
    for (size_t k = 0; k < sizeof sets / sizeof sets[0]; k++)
        if (sj_params_set(&p, sets[k], &st)) return -1;
    snprintf(p.output, sizeof p.output, "%s", out);
    sj_run_opts o = {NULL, NULL, 1, 1};
    if (sj_run(&p, &o, NULL, 0, &st) != SJ_STOP_ABORTED) return -1;
    snprintf(fz_base, sizeof fz_base, "%s.d", out);
    return 0;
}

typedef struct fz_list {
    char name[64][80];
    int kind[64]; /* 0 root attribute, 1 dataset (the /parameters attributes are counted apart) */
    int n;
} fz_list;

static herr_t fz_attr(hid_t loc, const char *name, const H5A_info_t *info, void *op)
{
    fz_list *l = op;
    (void)loc;
    (void)info;
    if (l->n < 64) {
        snprintf(l->name[l->n], sizeof l->name[0], "%s", name);
        l->kind[l->n++] = 0;
    }
    return 0;
}

static herr_t fz_link(hid_t g, const char *name, const H5L_info_t *info, void *op)
{
    fz_list *l = op;
    (void)info;
    H5O_info_t oi;
    if (H5Oget_info_by_name(g, name, &oi, H5P_DEFAULT) >= 0 && oi.type == H5O_TYPE_DATASET && l->n < 64) {
        snprintf(l->name[l->n], sizeof l->name[0], "%s", name);
        l->kind[l->n++] = 1;
    }
    return 0;
}

static double special(uint8_t b)
{
    const double v[8] = {0.0, -1.0, 2147483648.0, 9007199254740992.0, NAN, INFINITY, -0.5, 1e300};
    return v[b & 7];
}

/* Apply one record to the open checkpoint file f. */
static void fz_edit(hid_t f, const fz_list *l, const uint8_t *r, int nparam)
{
    int total = l->n + nparam;
    if (total <= 0) return;
    int e = r[0] % total;
    double v;
    memcpy(&v, r + 2, sizeof v);
    int op = r[1] % 5;
    if (op == 4) v = special(r[2]);
    if (e >= l->n) { /* a /parameters attribute: set or delete */
        hid_t g = H5Gopen2(f, "/parameters", H5P_DEFAULT);
        char name[256] = "";
        if (g >= 0 && H5Aget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, (hsize_t)(e - l->n),
                                         name, sizeof name, H5P_DEFAULT) > 0) {
            hid_t a = H5Aopen(g, name, H5P_DEFAULT);
            hid_t t = a >= 0 ? H5Aget_type(a) : -1;
            int numeric = t >= 0 && H5Tget_class(t) != H5T_STRING;
            if (t >= 0) H5Tclose(t);
            if (a >= 0) H5Aclose(a);
            if (op == 2) H5Adelete(g, name);
            else if (numeric) sj_h5_attr_double(g, name, v);
        }
        if (g >= 0) H5Gclose(g);
        return;
    }
    const char *name = l->name[e];
    if (l->kind[e] == 0) { /* a root scalar */
        hid_t g = H5Gopen2(f, "/", H5P_DEFAULT);
        if (op == 2) H5Adelete(g, name);
        else sj_h5_attr_double(g, name, v);
        H5Gclose(g);
        return;
    }
    if (op == 2) { H5Ldelete(f, name, H5P_DEFAULT); return; }
    hid_t d = H5Dopen2(f, name, H5P_DEFAULT);
    if (d < 0) return;
    hid_t sp = H5Dget_space(d), t = H5Dget_type(d), nt = H5Tget_native_type(t, H5T_DIR_ASCEND);
    hssize_t n = H5Sget_simple_extent_npoints(sp);
    size_t es = H5Tget_size(nt);
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    size_t keep = (size_t)(n > 0 ? n : 0);
    size_t len = op == 3 ? (size_t)(bits % (2 * keep + 2)) : keep;
    unsigned char *buf = calloc(len * es + es + 8, 1);
    if (buf && n > 0) {
        unsigned char *old = malloc((size_t)n * es);
        if (old && H5Dread(d, nt, H5S_ALL, H5S_ALL, H5P_DEFAULT, old) >= 0)
            memcpy(buf, old, (len < keep ? len : keep) * es);
        free(old);
    }
    if (buf && len > 0 && op != 3) { /* one element, written in the dataset's own type */
        size_t at = (size_t)(bits % len);
        if (H5Tequal(nt, H5T_NATIVE_DOUBLE) > 0) memcpy(buf + at * es, &v, es);
        else if (H5Tget_class(nt) == H5T_INTEGER) {
            long long iv = isfinite(v) && fabs(v) < 9e18 ? (long long)v : (long long)bits;
            memcpy(buf + at * es, &iv, es < sizeof iv ? es : sizeof iv);
        }
    }
    H5Sclose(sp);
    H5Dclose(d);
    if (buf) { /* rewrite the dataset with its (possibly new) length */
        H5Ldelete(f, name, H5P_DEFAULT);
        hsize_t dl = len;
        hid_t s2 = H5Screate_simple(1, &dl, NULL);
        hid_t d2 = H5Dcreate2(f, name, nt, s2, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
        if (d2 >= 0 && len) H5Dwrite(d2, nt, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf);
        if (d2 >= 0) H5Dclose(d2);
        H5Sclose(s2);
    }
    free(buf);
    H5Tclose(nt);
    H5Tclose(t);
}

int sj_fuzz_restart(const uint8_t *data, size_t size)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    if (sj_fuzz_restart_base()) {
        fprintf(stderr, "fuzz_restart: cannot make the base checkpoint\n");
        abort();
    }
    char run_file[512], dir[560], ckpt[600];
    sj_status st = SJ_STATUS_INIT;
    const char *base = getenv("SJ_FUZZ_DIR");
    snprintf(run_file, sizeof run_file, "%s/sj_fuzz_%ld_restart.h5", base && *base ? base : "/tmp",
             (long)getpid());
    snprintf(dir, sizeof dir, "%s.d", run_file);
    mkdir(dir, 0777);
    /* a fresh copy of the base run's files: a restart removes the segments its checkpoint does
     * not list, and an edited segment count may be smaller */
    char from[700], to[700];
    for (int k = 1; k <= 8; k++) {
        snprintf(from, sizeof from, "%s/%06d.h5", fz_base, k);
        snprintf(to, sizeof to, "%s/%06d.h5", dir, k);
        if (access(from, R_OK) == 0 && copy_file(from, to)) return 0;
    }
    snprintf(from, sizeof from, "%s/checkpoint.h5", fz_base);
    sj_store_checkpoint_path(run_file, ckpt, sizeof ckpt);
    if (copy_file(from, ckpt)) return 0;
    hid_t f = H5Fopen(ckpt, H5F_ACC_RDWR, H5P_DEFAULT);
    if (f < 0) return 0;
    fz_list l;
    memset(&l, 0, sizeof l);
    H5Aiterate2(f, H5_INDEX_NAME, H5_ITER_INC, NULL, fz_attr, &l);
    H5Literate(f, H5_INDEX_NAME, H5_ITER_INC, NULL, fz_link, &l);
    H5O_info_t pi;
    int nparam = H5Oget_info_by_name(f, "/parameters", &pi, H5P_DEFAULT) >= 0 ? (int)pi.num_attrs : 0;
    for (size_t k = 0; k + 10 <= size && k < 10 * 32; k += 10) fz_edit(f, &l, data + k, nparam);
    H5Fclose(f);
    int rc = sj_run_restore_check(run_file, &st);
    if (size < 10 && rc != SJ_OK) { /* no edit: the base checkpoint itself must load */
        fprintf(stderr, "fuzz_restart: the unedited checkpoint does not load: %s\n", st.msg);
        abort();
    }
    unlink(ckpt);
    sj_fuzz_no_open_hdf5("fuzz_restart");
    return 0;
}

#ifdef SJ_LIBFUZZER
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return sj_fuzz_restart(data, size); }
#endif
