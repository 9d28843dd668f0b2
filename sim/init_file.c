/* Configuration files for system.init (see sim/init_file.h for the formats and checks). */
#include "sim/init_file.h"

#include <errno.h>
#include <hdf5.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/h5.h"
#include "sim/stack.h"

/* A configuration as read, in file order (index = particle id). */
typedef struct conf {
    int n, cap;
    double *x, *y, *a;
    int *kind;
    int *line;            /* text: line of particle k (1-based); NULL for HDF5 */
    double lx, ly, le_shift;
    int header_line, shift_given;
    long long frame;      /* HDF5: the frame read */
    const char *path;
    double stacked;       /* > 0: restacked to this gap (system.init_height); ids are new */
} conf;

static void conf_free(conf *c)
{
    free(c->x); free(c->y); free(c->a); free(c->kind); free(c->line);
}

static int conf_reserve(conf *c, int n, int lines)
{
    if (n <= c->cap) return 0;
    int cap = c->cap ? 2 * c->cap : 256;
    if (cap < n) cap = n;
    double *x = realloc(c->x, (size_t)cap * sizeof *x);
    if (x) c->x = x;
    double *y = realloc(c->y, (size_t)cap * sizeof *y);
    if (y) c->y = y;
    double *a = realloc(c->a, (size_t)cap * sizeof *a);
    if (a) c->a = a;
    int *k = realloc(c->kind, (size_t)cap * sizeof *k);
    if (k) c->kind = k;
    int *l = NULL;
    if (lines && (l = realloc(c->line, (size_t)cap * sizeof *l))) c->line = l;
    if (!x || !y || !a || !k || (lines && !l)) return SJ_ERR_NOMEM;
    c->cap = cap;
    return 0;
}

/* Where particle id k of the file is, for messages: "FILE:LINE" (text) or "FILE: dataset
 * /particles/all/position/value, frame F, particle id k" (HDF5). */
static void where(const conf *c, int k, char *buf, size_t len)
{
    if (c->stacked > 0.0)
        snprintf(buf, len, "%s restacked to init_height = %g: particle %d", c->path, c->stacked, k);
    else if (c->line) snprintf(buf, len, "%s:%d", c->path, c->line[k]);
    else snprintf(buf, len, "%s: dataset /particles/all/position/value, frame %lld, particle id %d",
                  c->path, c->frame, k);
}

/* ---------------------------------------------------------------- text files */

/* One number of column col at line ln; 0, or 2 with the message. */
static int parse_num(const conf *c, int ln, int col, const char *tok, double *v, sj_status *st)
{
    char *end = NULL;
    errno = 0;
    *v = strtod(tok, &end);
    if (end == tok || *end != '\0')
        return sj_fail(st, SJ_ERR_INPUT, "%s:%d: column %d '%s' is not a number", c->path, ln, col,
                       tok);
    if (!isfinite(*v) || errno == ERANGE)
        return sj_fail(st, SJ_ERR_INPUT, "%s:%d: column %d '%s' is not a finite number", c->path,
                       ln, col, tok);
    return SJ_OK;
}

/* Split a line into at most max whitespace tokens; the count (max + 1 when there are more). */
static int split(char *line, char **tok, int max)
{
    int nt = 0;
    char *save = NULL;
    for (char *t = strtok_r(line, " \t\r\n", &save); t; t = strtok_r(NULL, " \t\r\n", &save)) {
        if (nt == max) return max + 1;
        tok[nt++] = t;
    }
    return nt;
}

/* Append particle (x, y, radius a, kind) of line ln; SJ_ERR_INPUT for a radius <= 0 (message),
 * SJ_ERR_NOMEM (the caller names the file). */
static int conf_add(conf *c, int ln, double x, double y, double a, int kind, sj_status *st)
{
    if (a <= 0.0)
        return sj_fail(st, SJ_ERR_INPUT, "%s:%d: radius %g must be positive", c->path, ln, a);
    if (c->n == INT32_MAX || conf_reserve(c, c->n + 1, 1)) return SJ_ERR_NOMEM;
    c->x[c->n] = x;
    c->y[c->n] = y;
    c->a[c->n] = a;
    c->kind[c->n] = kind;
    c->line[c->n] = ln;
    c->n++;
    return SJ_OK;
}

static int read_text(conf *c, sj_status *st)
{
    FILE *f = fopen(c->path, "r");
    if (!f)
        return sj_fail(st, SJ_ERR_INPUT, "%s: cannot open init file: %s", c->path, strerror(errno));
    char *buf = NULL;
    size_t cap = 0;
    int ln = 0, rc = SJ_OK, have_header = 0;
    while (rc == SJ_OK && getline(&buf, &cap, f) >= 0) {
        ln++;
        char *hash = strchr(buf, '#');
        if (hash) *hash = '\0';
        char *tok[5];
        int nt = split(buf, tok, 5);
        if (nt == 0) continue;
        double v[4];
        if (!have_header) {
            if (nt < 2 || nt > 3) {
                rc = sj_fail(st, SJ_ERR_INPUT, "%s:%d: header needs 'lx ly [le_shift]', found %d "
                             "columns", c->path, ln, nt);
                break;
            }
            for (int k = 0; k < nt && rc == SJ_OK; k++)
                rc = parse_num(c, ln, k + 1, tok[k], &v[k], st);
            if (rc) break;
            if (v[0] <= 0.0 || v[1] <= 0.0) {
                rc = sj_fail(st, SJ_ERR_INPUT, "%s:%d: box lx = %g, ly = %g must be positive",
                             c->path, ln, v[0], v[1]);
                break;
            }
            c->lx = v[0];
            c->ly = v[1];
            c->le_shift = nt == 3 ? v[2] : 0.0;
            c->shift_given = nt == 3;
            c->header_line = ln;
            have_header = 1;
            continue;
        }
        if (nt < 3 || nt > 4) {
            rc = sj_fail(st, SJ_ERR_INPUT, "%s:%d: particle line needs 'x y radius [kind]', found "
                         "%s columns", c->path, ln, nt > 4 ? "more than 4" : (nt == 1 ? "1" : "2"));
            break;
        }
        for (int k = 0; k < 3 && rc == SJ_OK; k++)
            rc = parse_num(c, ln, k + 1, tok[k], &v[k], st);
        if (rc) break;
        long kind = 0;
        if (nt == 4) {
            char *end = NULL;
            kind = strtol(tok[3], &end, 10);
            if (end == tok[3] || *end != '\0' || kind < 0 || kind > 2) {
                rc = sj_fail(st, SJ_ERR_INPUT, "%s:%d: column 4 (kind) '%s' is not 0 (mobile), 1 "
                             "(bottom wall) or 2 (top wall)", c->path, ln, tok[3]);
                break;
            }
        }
        if ((rc = conf_add(c, ln, v[0], v[1], v[2], (int)kind, st))) break;
    }
    if (rc == SJ_OK && ferror(f)) {
        rc = sj_fail(st, SJ_ERR_INPUT, "%s: read error after line %d", c->path, ln);
    }
    free(buf);
    fclose(f);
    if (rc == SJ_ERR_NOMEM) sj_fail(st, SJ_ERR_NOMEM, "%s: out of memory reading the init file",
                                    c->path);
    if (rc == SJ_OK && !have_header) {
        rc = sj_fail(st, SJ_ERR_INPUT, "%s: no header line 'lx ly [le_shift]' (empty init file)",
                     c->path);
    }
    if (rc == SJ_OK && c->n == 0) {
        rc = sj_fail(st, SJ_ERR_INPUT, "%s:%d: no particle lines after the header", c->path,
                     c->header_line);
    }
    return rc;
}

/* ---------------------------------------------------------------- LF_DEM files */

/* Is the first line of path an LF_DEM header ('#' then names that include vf, lx, ly, lz)? */
static int is_lfdem(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f) return 0;
    char line[1024], *tok[40];
    int yes = 0;
    if (fgets(line, sizeof line, f) && line[0] == '#') {
        int nt = split(line + 1, tok, 39), have = 0;
        static const char *const need[4] = {"vf", "lx", "ly", "lz"};
        for (int k = 0; k < nt && k < 39; k++)
            for (int m = 0; m < 4; m++)
                if (strcmp(tok[k], need[m]) == 0) have |= 1 << m;
        yes = have == 15;
    }
    fclose(f);
    return yes;
}

/* An LF_DEM configuration (README "Starting from a configuration"): line 1 '# name ...', line 2
 * '# value ...' matched by position (lx, ly, lz, vf required; dispx or the older disp, the
 * Lees-Edwards offset, optional); then 'x y z radius' per particle. 2D only (ly = 0, every
 * y = 0): LF_DEM's x-z plane becomes our x-y plane, lengths are in small radii in both codes. */
static int read_lfdem(conf *c, sj_status *st)
{
    FILE *f = fopen(c->path, "r");
    if (!f)
        return sj_fail(st, SJ_ERR_INPUT, "%s: cannot open init file: %s", c->path, strerror(errno));
    char *buf = NULL, *names = NULL;
    size_t cap = 0;
    int ln = 0, rc = SJ_OK;
    enum { MAXH = 40 };
    char *ntok[MAXH + 1], *vtok[MAXH + 1];
    int nn = 0;
    double lx = NAN, ly = NAN, lz = NAN, vf = NAN, disp = 0.0;
    while (rc == SJ_OK && getline(&buf, &cap, f) >= 0) {
        ln++;
        if (ln == 1) {
            names = strdup(buf + 1);
            if (!names) { rc = SJ_ERR_NOMEM; break; }
            nn = split(names, ntok, MAXH);
            continue;
        }
        if (ln == 2) {
            int nv = buf[0] == '#' ? split(buf + 1, vtok, MAXH) : -1;
            if (nv != nn || nn > MAXH) {
                rc = sj_fail(st, SJ_ERR_INPUT, "%s:2: LF_DEM header values need '#' and %d values "
                             "(one per name of line 1), found %d", c->path, nn, nv < 0 ? 0 : nv);
                break;
            }
            for (int k = 0; k < nn && rc == SJ_OK; k++) {
                double v;
                const char *nm = ntok[k];
                int is_disp = strcmp(nm, "dispx") == 0 || strcmp(nm, "disp") == 0;
                double *dst = strcmp(nm, "lx") == 0   ? &lx
                              : strcmp(nm, "ly") == 0 ? &ly
                              : strcmp(nm, "lz") == 0 ? &lz
                              : strcmp(nm, "vf") == 0 ? &vf
                              : is_disp               ? &disp
                                                      : NULL;
                if (!dst) continue; /* np1 np2 vf1 vf2 dispy ...: not needed */
                rc = parse_num(c, ln, k + 1, vtok[k], &v, st);
                *dst = v;
            }
            if (rc) break;
            for (int k = 0; k < nn; k++)
                if (strcmp(ntok[k], "np_wall1") == 0 || strcmp(ntok[k], "radius_in") == 0) {
                    rc = sj_fail(st, SJ_ERR_INPUT, "%s:1: LF_DEM header with '%s': wall and "
                                 "Couette configurations are not read (Lees-Edwards ones only)",
                                 c->path, ntok[k]);
                    break;
                }
            if (rc) break;
            if (ly != 0.0) {
                rc = sj_fail(st, SJ_ERR_INPUT, "%s:2: LF_DEM ly = %g: only 2D configurations "
                             "(ly = 0, the x-z plane) are read", c->path, ly);
                break;
            }
            if (!(lx > 0.0) || !(lz > 0.0)) {
                rc = sj_fail(st, SJ_ERR_INPUT, "%s:2: LF_DEM box lx = %g, lz = %g must be positive",
                             c->path, lx, lz);
                break;
            }
            c->lx = lx;
            c->ly = lz;
            c->le_shift = disp;
            c->shift_given = 1;
            c->header_line = 2;
            continue;
        }
        char *tok[8];
        int nt = split(buf, tok, 7);
        if (nt == 0) continue;
        if (nt != 4) {
            rc = sj_fail(st, SJ_ERR_INPUT, "%s:%d: LF_DEM particle line needs 'x y z radius', found "
                         "%d%s columns", c->path, ln, nt > 7 ? 7 : nt, nt > 7 ? " or more" : "");
            break;
        }
        double v[4];
        for (int k = 0; k < 4 && rc == SJ_OK; k++) rc = parse_num(c, ln, k + 1, tok[k], &v[k], st);
        if (rc) break;
        if (v[1] != 0.0) {
            rc = sj_fail(st, SJ_ERR_INPUT, "%s:%d: LF_DEM y = %g: a 2D configuration has every "
                         "particle at y = 0", c->path, ln, v[1]);
            break;
        }
        /* LF_DEM's x-z plane is our x-y plane */
        if ((rc = conf_add(c, ln, v[0], v[2], v[3], SJ_MOBILE, st))) break;
    }
    if (rc == SJ_OK && ferror(f))
        rc = sj_fail(st, SJ_ERR_INPUT, "%s: read error after line %d", c->path, ln);
    free(buf);
    free(names);
    fclose(f);
    if (rc == SJ_ERR_NOMEM)
        sj_fail(st, SJ_ERR_NOMEM, "%s: out of memory reading the init file", c->path);
    if (rc == SJ_OK && ln < 2)
        rc = sj_fail(st, SJ_ERR_INPUT, "%s: LF_DEM header has no values line", c->path);
    if (rc == SJ_OK && c->n == 0)
        rc = sj_fail(st, SJ_ERR_INPUT, "%s:2: no particle lines after the LF_DEM header", c->path);
    return rc;
}

/* ---------------------------------------------------------------- HDF5 files */

/* Open dataset path with its rank and dims; < 0 (message) when missing or not a dataset. */
static hid_t open_dset(hid_t file, const conf *c, const char *path, int *rank, hsize_t *dims,
                       sj_status *st)
{
    hid_t d = -1;
    if (H5Lexists(file, "/particles", H5P_DEFAULT) > 0 &&
        H5Lexists(file, "/particles/all", H5P_DEFAULT) > 0 && H5Lexists(file, path, H5P_DEFAULT) > 0)
        d = H5Dopen2(file, path, H5P_DEFAULT);
    if (d < 0) {
        sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s missing (not a shearjam particle file?)", c->path,
                path);
        return -1;
    }
    hid_t sp = H5Dget_space(d);
    *rank = H5Sget_simple_extent_ndims(sp);
    if (*rank < 1 || *rank > 4) *rank = 0;
    else H5Sget_simple_extent_dims(sp, dims, NULL);
    H5Sclose(sp);
    return d;
}

/* Read row `row` of dataset path (shape [n_rows, tail...]) as doubles, or the whole dataset
 * when row < 0 (shape tail). want: elements expected per row. 0, or 2 with the message. */
static int read_row(hid_t file, const conf *c, const char *path, long long row, int want_rank,
                    hsize_t want, hid_t memtype, void *out, sj_status *st)
{
    int rank;
    hsize_t dims[4] = {0, 0, 0, 0};
    hid_t d = open_dset(file, c, path, &rank, dims, st);
    if (d < 0) return SJ_ERR_INPUT;
    /* the stored type must be an IEEE float (32 / 64 bit) or an integer of at most 64 bits: HDF5
     * converts exotic float layouts in software, slowly and with large buffers (fuzz/corpus/init) */
    hid_t ft = H5Dget_type(d);
    int ok_type = H5Tget_class(ft) == H5T_INTEGER ? H5Tget_size(ft) <= 8
                  : H5Tget_class(ft) == H5T_FLOAT
                      ? H5Tequal(ft, H5T_IEEE_F64LE) > 0 || H5Tequal(ft, H5T_IEEE_F64BE) > 0 ||
                            H5Tequal(ft, H5T_IEEE_F32LE) > 0 || H5Tequal(ft, H5T_IEEE_F32BE) > 0
                      : 0;
    H5Tclose(ft);
    if (!ok_type) {
        sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s: stored type is not a 32/64-bit IEEE float or "
                "an integer", c->path, path);
        H5Dclose(d);
        return SJ_ERR_INPUT;
    }
    /* the product of the dims, without wrapping round (a damaged file may declare any dims: a
     * product that wraps to `want` would let HDF5 read far past `out`) */
    hsize_t per = 1;
    int huge = 0;
    for (int k = row >= 0 ? 1 : 0; k < rank; k++) {
        if (dims[k] > ((hsize_t)1 << 31) || per > ((hsize_t)1 << 40) / (dims[k] ? dims[k] : 1)) huge = 1;
        else per *= dims[k];
    }
    if (huge) per = 0;
    if (rank != want_rank || per != want || (row >= 0 && (hsize_t)row >= dims[0])) {
        if (row >= 0 && rank == want_rank && per == want)
            sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s has %llu frames, frame %lld requested",
                    c->path, path, (unsigned long long)dims[0], row);
        else
            sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s: rank %d with %llu values per frame, "
                    "expected rank %d with %llu (N = %d particles)", c->path, path, rank,
                    (unsigned long long)per, want_rank, (unsigned long long)want, c->n);
        H5Dclose(d);
        return SJ_ERR_INPUT;
    }
    herr_t hr;
    if (row >= 0) {
        hsize_t start[4] = {(hsize_t)row, 0, 0, 0}, count[4] = {1, dims[1], dims[2], dims[3]};
        hid_t fs = H5Dget_space(d);
        H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
        hid_t ms = H5Screate_simple(1, &per, NULL);
        hr = H5Dread(d, memtype, ms, fs, H5P_DEFAULT, out);
        H5Sclose(ms);
        H5Sclose(fs);
    } else {
        hr = H5Dread(d, memtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, out);
    }
    H5Dclose(d);
    if (hr < 0)
        return sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s: read failed", c->path, path);
    return SJ_OK;
}

static int finite_all(const conf *c, const char *path, const double *v, int n, int per, sj_status *st)
{
    for (int k = 0; k < n * per; k++)
        if (!isfinite(v[k]))
            return sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s, frame %lld: non-finite value at "
                           "particle id %d", c->path, path, c->frame, k / per);
    return SJ_OK;
}

static int read_h5(conf *c, long long frame_req, int walls, sj_status *st)
{
    sj_h5 f;
    if (sj_h5_open_ro(&f, c->path, st)) return SJ_ERR_INPUT;
    const char *P = "/particles/all/position/value";
    int rank, rc = SJ_OK;
    hsize_t dims[4] = {0, 0, 0, 0};
    hid_t d = open_dset(f.file, c, P, &rank, dims, st);
    if (d < 0) { sj_h5_close(&f); return SJ_ERR_INPUT; }
    H5Dclose(d);
    if (rank != 3 || dims[2] != 2 || dims[1] < 1 || dims[1] > INT32_MAX) {
        sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s must be [n_frames, N, 2]", c->path, P);
        sj_h5_close(&f);
        return SJ_ERR_INPUT;
    }
    long long nf = (long long)dims[0];
    c->frame = frame_req < 0 ? nf + frame_req : frame_req;
    if (c->frame < 0 || c->frame >= nf) {
        sj_fail(st, SJ_ERR_INPUT, "%s: init_frame = %lld is out of range: dataset %s has %lld "
                "frames", c->path, frame_req, P, nf);
        sj_h5_close(&f);
        return SJ_ERR_INPUT;
    }
    int n = (int)dims[1];
    double *xy = malloc((size_t)2 * n * sizeof(double));
    if (!xy || conf_reserve(c, n, 0)) {
        free(xy);
        sj_h5_close(&f);
        return sj_fail(st, SJ_ERR_NOMEM, "%s: out of memory reading the init file", c->path);
    }
    c->n = n;
    const char *R = "/particles/all/radius", *K = "/particles/all/kind";
    const char *E = "/particles/all/box/edges/value", *W = "/particles/all/box/wall_top/value";
    const char *S = "/particles/all/box/le_shift/value";
    double edges[2] = {0, 0}, wtop = 0.0, shift = 0.0;
    rc = read_row(f.file, c, P, c->frame, 3, (hsize_t)2 * n, H5T_NATIVE_DOUBLE, xy, st);
    if (!rc) rc = finite_all(c, P, xy, n, 2, st);
    if (!rc) rc = read_row(f.file, c, R, -1, 1, (hsize_t)n, H5T_NATIVE_DOUBLE, c->a, st);
    if (!rc) rc = read_row(f.file, c, K, -1, 1, (hsize_t)n, H5T_NATIVE_INT, c->kind, st);
    if (!rc) rc = read_row(f.file, c, E, c->frame, 2, 2, H5T_NATIVE_DOUBLE, edges, st);
    if (!rc && walls) rc = read_row(f.file, c, W, c->frame, 1, 1, H5T_NATIVE_DOUBLE, &wtop, st);
    if (!rc && !walls) rc = read_row(f.file, c, S, c->frame, 1, 1, H5T_NATIVE_DOUBLE, &shift, st);
    sj_h5_close(&f);
    for (int k = 0; !rc && k < n; k++) {
        c->x[k] = xy[2 * k];
        c->y[k] = xy[2 * k + 1];
        if (!(c->a[k] > 0.0) || !isfinite(c->a[k])) {
            rc = sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s: particle id %d has radius %g (must be "
                         "positive and finite)", c->path, R, k, c->a[k]);
        } else if (c->kind[k] < 0 || c->kind[k] > 2) {
            rc = sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s: particle id %d has kind %d (not 0, 1 "
                         "or 2)", c->path, K, k, c->kind[k]);
        }
    }
    free(xy);
    if (rc) return rc;
    if (!isfinite(edges[0]) || !isfinite(edges[1]) || !(edges[0] > 0.0) || !(edges[1] > 0.0))
        return sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s, frame %lld: box edges %g, %g must be "
                       "positive", c->path, E, c->frame, edges[0], edges[1]);
    c->lx = edges[0];
    c->ly = edges[1];
    if (walls) {
        /* the bottom wall line is y = 0 (sim/sim.c), so the gap is the top wall's height */
        if (!isfinite(wtop) || fabs(wtop - edges[1]) > 1e-9 * edges[1])
            return sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s, frame %lld: top wall at %g, but the "
                           "gap in %s is %g (the bottom wall line must be y = 0)", c->path, W,
                           c->frame, wtop, E, edges[1]);
        c->ly = wtop;
    } else {
        if (!isfinite(shift))
            return sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s, frame %lld: non-finite offset",
                           c->path, S, c->frame);
        c->le_shift = shift;
    }
    return SJ_OK;
}

/* ---------------------------------------------------------------- checks and set-up */

/* Geometry checks of a configuration read (both formats); snaps wall rows onto their lines. */
static int check_geometry(conf *c, int walls, sj_status *st)
{
    char at[1200];
    const char *what = c->line ? "" : " (dataset /particles/all/kind)";
    int nk[3] = {0, 0, 0};
    for (int k = 0; k < c->n; k++) nk[c->kind[k]]++;
    if (nk[SJ_MOBILE] == 0)
        return sj_fail(st, SJ_ERR_INPUT, "%s: no mobile (kind 0) particles%s", c->path, what);
    if (walls && (nk[SJ_WALL_BOT] == 0 || nk[SJ_WALL_TOP] == 0))
        return sj_fail(st, SJ_ERR_INPUT, "%s: geometry = walls needs bottom-wall (kind 1) and "
                       "top-wall (kind 2) particles; the file has %d and %d%s", c->path, nk[1],
                       nk[2], what);
    if (!walls && (nk[SJ_WALL_BOT] || nk[SJ_WALL_TOP])) {
        for (int k = 0; k < c->n; k++)
            if (c->kind[k] != SJ_MOBILE) {
                where(c, k, at, sizeof at);
                return sj_fail(st, SJ_ERR_INPUT, "%s: wall particle (kind %d) in a geometry = "
                               "lees_edwards configuration%s", at, c->kind[k], what);
            }
    }
    if (walls && c->shift_given && c->le_shift != 0.0)
        return sj_fail(st, SJ_ERR_INPUT, "%s:%d: le_shift = %g given for geometry = walls (must "
                       "be absent or 0)", c->path, c->header_line, c->le_shift);
    double tol = 1e-9 * c->ly;
    for (int k = 0; k < c->n; k++) {
        double x = c->x[k], y = c->y[k];
        where(c, k, at, sizeof at);
        if (!(x >= 0.0 && x <= c->lx))
            return sj_fail(st, SJ_ERR_INPUT, "%s: x = %.17g outside the box [0, lx = %.17g]", at, x,
                           c->lx);
        if (!walls && !(y >= 0.0 && y <= c->ly))
            return sj_fail(st, SJ_ERR_INPUT, "%s: y = %.17g outside the box [0, ly = %.17g]", at, y,
                           c->ly);
        /* the periodic images must not interact with each other: a disc at most a quarter of
         * l_x (and of l_y, Lees-Edwards; half the gap, walls) across (fuzz/corpus/init) */
        double amax = 0.25 * (walls ? fmin(c->lx, 2.0 * c->ly) : fmin(c->lx, c->ly));
        if (!(c->a[k] <= amax))
            return sj_fail(st, SJ_ERR_INPUT, "%s: radius %.17g is too large for the box (lx = "
                           "%.17g, ly = %.17g: at most %.17g)", at, c->a[k], c->lx, c->ly, amax);
        if (!walls) continue;
        if (c->kind[k] == SJ_WALL_BOT) {
            if (fabs(y) > tol)
                return sj_fail(st, SJ_ERR_INPUT, "%s: bottom-wall particle at y = %.17g, off the "
                               "bottom wall line y = 0", at, y);
            c->y[k] = 0.0;
        } else if (c->kind[k] == SJ_WALL_TOP) {
            if (fabs(y - c->ly) > tol)
                return sj_fail(st, SJ_ERR_INPUT, "%s: top-wall particle at y = %.17g, off the top "
                               "wall line y = ly = %.17g (the gap between the wall centre lines)",
                               at, y, c->ly);
            c->y[k] = c->ly;
        } else if (!(y > 0.0 && y < c->ly)) {
            return sj_fail(st, SJ_ERR_INPUT, "%s: mobile particle at y = %.17g is %s the %s wall "
                           "(walls at y = 0 and y = %.17g)", at, y, y <= 0.0 ? "below" : "above",
                           y <= 0.0 ? "bottom" : "top", c->ly);
        }
    }
    return SJ_OK;
}

/* Particles into *s: mobile first (file order), then the walls (file order); id = file index. */
static int fill(sj_sim *s, const conf *c, sj_status *st)
{
    int rc = sj_particles_alloc(&s->p, c->n, st);
    if (rc) return rc;
    int m = 0;
    for (int pass = 0; pass < 2; pass++)
        for (int k = 0; k < c->n; k++) {
            if ((c->kind[k] == SJ_MOBILE) != (pass == 0)) continue;
            s->p.x[m] = c->x[k];
            s->p.y[m] = c->y[k];
            s->p.a[m] = c->a[k];
            s->p.kind[m] = (unsigned char)c->kind[k];
            s->p.id[m] = k;
            m++;
        }
    int nm = 0;
    for (int k = 0; k < c->n; k++) nm += c->kind[k] == SJ_MOBILE;
    s->p.n_mob = nm;
    return SJ_OK;
}

/* The largest reduced overlap over the pair list (every overlapping mobile pair is listed). */
static int check_overlaps(sj_sim *s, const conf *c, sj_status *st)
{
    sj_sim_geometry(s);
    int qmin = -1;
    double hmin = 0.0;
    for (int q = 0; q < s->pl.np; q++)
        if (s->pl.h[q] < hmin) { hmin = s->pl.h[q]; qmin = q; }
    if (qmin < 0 || -hmin <= s->prm.overlap_max) return SJ_OK;
    int a = s->p.id[s->pl.i[qmin]], b = s->p.id[s->pl.j[qmin]];
    if (a > b) { int t = a; a = b; b = t; }
    char at[1200];
    where(c, a, at, sizeof at);
    if (c->line)
        return sj_fail(st, SJ_ERR_INPUT, "%s: particle overlaps the one of line %d by -h = %.4g > "
                       "overlap_max = %g", at, c->line[b], -hmin, s->prm.overlap_max);
    return sj_fail(st, SJ_ERR_INPUT, "%s overlaps particle id %d by -h = %.4g > overlap_max = %g",
                   at, b, -hmin, s->prm.overlap_max);
}

/* system.init_height: the configuration restacked (sim/stack.h); its arrays replaced. */
static int restack(conf *c, sj_sim *s, double height, sj_status *st)
{
    sj_layer in = {c->n, c->x, c->y, c->a, c->kind, c->lx, c->ly}, out;
    sj_stack_info info;
    int rc = sj_stack_layer(&in, height, s->rng, &out, &info, st);
    if (rc == SJ_ERR_INPUT) return sj_status_wrap(st, rc, "%s", c->path);
    if (rc) return rc;
    conf_free(c);
    c->x = out.x; c->y = out.y; c->a = out.a; c->kind = out.kind;
    c->line = NULL;
    c->n = c->cap = out.n;
    c->ly = out.gap;
    c->stacked = height;
    s->init_pieces = info.pieces;
    s->init_worst = info.worst;
    return SJ_OK;
}

int sj_sim_init_from_file(sj_sim *s, const sj_params *prm, sj_status *st)
{
    memset(s, 0, sizeof *s);
    s->prm = *prm;
    sj_sim_derive(s);
    sj_rng_seed(s->rng, (uint64_t)prm->seed);
    int walls = strcmp(prm->geometry, "walls") == 0;
    s->box.kind = walls ? SJ_GEOM_WALLS : SJ_GEOM_LE;
    if (prm->tile > 1)
        return sj_fail(st, SJ_ERR_INPUT, "key 'tile' = %d: tiling does not apply to a "
                       "configuration read from init = %s", prm->tile, prm->init);
    conf c;
    memset(&c, 0, sizeof c);
    c.path = prm->init;
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    FILE *probe = fopen(prm->init, "rb");
    if (!probe)
        return sj_fail(st, SJ_ERR_INPUT, "%s: cannot open init file: %s", prm->init,
                       strerror(errno));
    fclose(probe);
    int rc = H5Fis_hdf5(prm->init) > 0 ? read_h5(&c, prm->init_frame, walls, st)
             : is_lfdem(prm->init)       ? read_lfdem(&c, st)
                                         : read_text(&c, st);
    if (!rc) rc = check_geometry(&c, walls, st);
    if (!rc && prm->init_height > 0.0) {
        rc = walls ? restack(&c, s, prm->init_height, st)
                   : sj_fail(st, SJ_ERR_INPUT, "key 'init_height' = %g applies to geometry = "
                             "walls only", prm->init_height);
    }
    if (!rc) rc = fill(s, &c, st);
    if (!rc) {
        s->box.lx = c.lx;
        if (walls) {
            s->box.y_bot = 0.0;
            s->box.y_top = c.ly;
        } else {
            s->box.ly = c.ly;
            s->box.le_shift = c.le_shift - c.lx * floor(c.le_shift / c.lx);
        }
        sj_sim_set_initial_rate(s);
        s->prm.n_particles = s->p.n_mob;
        rc = sj_sim_update_pairs(s, 1, st);
    }
    if (rc == SJ_ERR_NOMEM) sj_status_wrap(st, rc, "%s: setting up the configuration", prm->init);
    if (!rc) rc = check_overlaps(s, &c, st);
    conf_free(&c);
    return rc;
}
