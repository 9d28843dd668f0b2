/* Crash-safe run file: sealed segments, a static part in memory, atomic publication (see
 * io/store.h). */
#include "io/store.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---------------------------------------------------------------- files */

static int fsync_path(const char *path, int dir, sj_status *st)
{
    int fd = open(path, O_RDONLY | (dir ? O_DIRECTORY : 0));
    int rc = fd < 0 || fsync(fd);
    if (rc) rc = sj_fail(st, SJ_ERR_IO, "%s: cannot fsync (%s)", path, strerror(errno));
    if (fd >= 0) close(fd);
    return rc;
}

int sj_file_commit(const char *tmp, const char *dst, sj_status *st)
{
    int rc = fsync_path(tmp, 0, st);
    if (rc) return rc;
    if (rename(tmp, dst))
        return sj_fail(st, SJ_ERR_IO, "cannot rename %s to %s (%s)", tmp, dst, strerror(errno));
    char d[1100];
    snprintf(d, sizeof d, "%s", dst);
    char *slash = strrchr(d, '/');
    if (slash) *slash = '\0';
    else snprintf(d, sizeof d, ".");
    return fsync_path(d, 1, st);
}

/* Name of segment s (0-based) inside the directory, and its path. */
static void seg_name(int s, char *buf, size_t len) { snprintf(buf, len, "%06d.h5", s + 1); }
static void seg_path(const sj_store *sto, int s, char *buf, size_t len)
{
    char nm[32];
    seg_name(s, nm, sizeof nm);
    snprintf(buf, len, "%s/%s", sto->dir, nm);
}

/* Remove from dir every segment numbered above nseg and every temporary file (keep == 1), or
 * every file (keep == 0). */
static void clean_dir(const char *dir, int nseg, int keep)
{
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    char p[1400];
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        int num = 0;
        size_t l = strlen(e->d_name);
        int is_seg = l == 9 && sscanf(e->d_name, "%6d.h5", &num) == 1;
        int is_tmp = l > 4 && strcmp(e->d_name + l - 4, ".tmp") == 0;
        if (!keep || is_tmp || (is_seg && num > nseg)) {
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            unlink(p);
        }
    }
    closedir(d);
}

/* ---------------------------------------------------------------- static part */

static hid_t core_fapl(void)
{
    hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    H5Pset_fapl_core(fapl, 1 << 20, 0); /* in memory, no backing store */
    return fapl;
}

static int static_create(sj_store *sto)
{
    hid_t fapl = core_fapl();
    char nm[1200];
    snprintf(nm, sizeof nm, "%s.static", sto->path);
    sto->stat.file = H5Fcreate(nm, H5F_ACC_TRUNC, H5P_DEFAULT, fapl);
    H5Pclose(fapl);
    snprintf(sto->stat.path, sizeof sto->stat.path, "%s", sto->path);
    return sto->stat.file < 0 ? SJ_ERR_IO : sj_h5_h5md(&sto->stat, NULL);
}

static int static_open_image(sj_store *sto, const void *image, size_t len)
{
    hid_t fapl = core_fapl();
    H5Pset_file_image(fapl, (void *)image, len);
    char nm[1200];
    snprintf(nm, sizeof nm, "%s.static", sto->path);
    sto->stat.file = H5Fopen(nm, H5F_ACC_RDWR, fapl);
    H5Pclose(fapl);
    snprintf(sto->stat.path, sizeof sto->stat.path, "%s", sto->path);
    return sto->stat.file < 0 ? SJ_ERR_INPUT : SJ_OK;
}

sj_h5 *sj_store_static(sj_store *sto) { return &sto->stat; }

int sj_store_static_image(sj_store *sto, void **image, size_t *len, sj_status *st)
{
    *image = NULL;
    ssize_t n = H5Fflush(sto->stat.file, H5F_SCOPE_LOCAL) < 0
                    ? -1 : H5Fget_file_image(sto->stat.file, NULL, 0);
    if (n > 0 && !(*image = malloc((size_t)n)))
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the run file's static part (%zd bytes)",
                       n);
    if (n <= 0 || H5Fget_file_image(sto->stat.file, *image, (size_t)n) != n) {
        free(*image);
        *image = NULL;
        return sj_fail(st, SJ_ERR_IO, "%s: cannot take the image of the static part", sto->path);
    }
    *len = (size_t)n;
    return SJ_OK;
}

/* Write the static image to path (a new file): image (len bytes) when the caller has it, else
 * taken from the static part here. */
static int write_image(sj_store *sto, const char *path, const void *image, size_t len,
                       sj_status *st)
{
    void *own = NULL;
    int rc = image ? SJ_OK : sj_store_static_image(sto, &own, &len, st);
    if (rc) return rc;
    FILE *f = fopen(path, "wb");
    int bad = !f || fwrite(image ? image : own, 1, len, f) != len;
    if (f && fclose(f)) bad = 1;
    free(own);
    return bad ? sj_fail(st, SJ_ERR_IO, "%s: cannot write (%s)", path, strerror(errno)) : SJ_OK;
}

/* ---------------------------------------------------------------- set-up */

void sj_store_checkpoint_path(const char *path, char *buf, size_t len)
{
    snprintf(buf, len, "%s.d/checkpoint.h5", path);
}

static void set_paths(sj_store *sto, const char *path)
{
    memset(sto, 0, sizeof *sto);
    sto->stat.file = -1;
    snprintf(sto->path, sizeof sto->path, "%s", path);
    snprintf(sto->dir, sizeof sto->dir, "%s.d", path);
}

int sj_store_create(sj_store *sto, const char *path, sj_status *st)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    set_paths(sto, path);
    if (mkdir(sto->dir, 0777) && errno != EEXIST)
        return sj_fail(st, SJ_ERR_IO, "%s: cannot create the segment directory (%s)", sto->dir,
                       strerror(errno));
    clean_dir(sto->dir, 0, 0);
    if (static_create(sto))
        return sj_fail(st, SJ_ERR_IO, "%s: cannot create the in-memory HDF5 file", path);
    return SJ_OK;
}

int sj_store_resume(sj_store *sto, const char *path, const void *image, size_t len, int nseg,
                    int width, const long long *seg_rows, sj_status *st)
{
    H5Eset_auto2(H5E_DEFAULT, NULL, NULL);
    set_paths(sto, path);
    char p[1200];
    for (int s = 0; s < nseg; s++) {
        seg_path(sto, s, p, sizeof p);
        if (access(p, R_OK))
            return sj_fail(st, SJ_ERR_INPUT, "%s: segment missing, cannot restart", p);
    }
    clean_dir(sto->dir, nseg, 1);
    if (static_open_image(sto, image, len))
        return sj_fail(st, SJ_ERR_INPUT, "%s: the checkpoint's static part does not open", path);
    sto->nseg = sto->capseg = nseg;
    sto->seg_rows = malloc(((size_t)nseg * width + 1) * sizeof(long long));
    if (!sto->seg_rows)
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for a table of %d segments", nseg);
    if (nseg) memcpy(sto->seg_rows, seg_rows, (size_t)nseg * width * sizeof(long long));
    sto->width = width;
    return SJ_OK;
}

int sj_store_check_resume(const sj_store *sto, int nser_ckpt, sj_status *st)
{
    if (sto->nser == nser_ckpt && (sto->width == 0 || sto->width == nser_ckpt)) return SJ_OK;
    return sj_fail(st, SJ_ERR_INPUT, "%s: the checkpoint has %d series, this build writes %d",
                   sto->path, nser_ckpt, sto->nser);
}

void sj_store_free(sj_store *sto)
{
    for (int k = 0; k < sto->nser; k++) {
        free(sto->ser[k].bstep);
        free(sto->ser[k].btime);
        free(sto->ser[k].bvalue);
    }
    free(sto->ser);
    free(sto->seg_rows);
    if (sto->stat.file >= 0) H5Fclose(sto->stat.file);
    memset(sto, 0, sizeof *sto);
    sto->stat.file = -1;
}

/* ---------------------------------------------------------------- series */

int sj_store_series_add(sj_store *sto, const char *path, int nextra, const hsize_t *extra,
                        const char *unit, int *index, sj_status *st)
{
    /* on resume the table's width is the checkpoint's: the series come back in their order */
    if (nextra > 3)
        return sj_fail(st, SJ_ERR_INPUT, "series %s: %d extra dimensions (at most 3)", path,
                       nextra);
    if (sto->width && sto->nser >= sto->width)
        return sj_fail(st, SJ_ERR_INPUT, "%s: series %s is one more than the checkpoint's %d",
                       sto->path, path, sto->width);
    if (sto->nser == sto->cap_ser) {
        int cap = sto->cap_ser + 16;
        sj_store_series *q = realloc(sto->ser, (size_t)cap * sizeof *q);
        if (!q) return sj_fail(st, SJ_ERR_NOMEM, "out of memory registering series %s", path);
        sto->ser = q;
        sto->cap_ser = cap;
    }
    sj_store_series *s = &sto->ser[sto->nser];
    memset(s, 0, sizeof *s);
    snprintf(s->path, sizeof s->path, "%s", path);
    snprintf(s->unit, sizeof s->unit, "%s", unit ? unit : "");
    s->rank = 1 + nextra;
    s->row = 1;
    for (int k = 0; k < nextra; k++) {
        s->dims[k + 1] = extra[k];
        s->row *= (size_t)extra[k];
    }
    int k = sto->nser++;
    for (int g = 0; g < sto->nseg; g++) s->n_sealed += sto->seg_rows[(size_t)g * sto->width + k];
    *index = k;
    return SJ_OK;
}

int sj_store_append(sj_store *sto, int k, long long step, double time, const double *v,
                    sj_status *st)
{
    sj_store_series *s = &sto->ser[k];
    if (s->nbuf == s->capbuf) {
        long long cap = 2 * s->capbuf + 16;
        long long *a = realloc(s->bstep, (size_t)cap * sizeof(long long));
        if (a) s->bstep = a;
        double *b = a ? realloc(s->btime, (size_t)cap * sizeof(double)) : NULL;
        if (b) s->btime = b;
        double *c = b ? realloc(s->bvalue, (size_t)cap * s->row * sizeof(double)) : NULL;
        if (!c)
            return sj_fail(st, SJ_ERR_NOMEM, "out of memory buffering %lld rows of series %s", cap,
                           s->path);
        s->bvalue = c;
        s->capbuf = cap;
    }
    s->bstep[s->nbuf] = step;
    s->btime[s->nbuf] = time;
    memcpy(s->bvalue + (size_t)s->nbuf * s->row, v, s->row * sizeof(double));
    s->nbuf++;
    return SJ_OK;
}

long long sj_store_rows(const sj_store *sto, int k) { return sto->ser[k].n_sealed + sto->ser[k].nbuf; }

/* ---------------------------------------------------------------- writing */

int sj_store_seal(sj_store *sto, sj_status *st)
{
    long long any = 0;
    for (int k = 0; k < sto->nser; k++) any += sto->ser[k].nbuf;
    if (!any) return SJ_OK;
    if (!sto->width) sto->width = sto->nser;
    if (sto->nseg == sto->capseg || !sto->seg_rows) {
        int cap = 2 * sto->capseg + 8;
        long long *q = realloc(sto->seg_rows, (size_t)cap * sto->width * sizeof(long long));
        if (!q) return sj_fail(st, SJ_ERR_NOMEM, "out of memory for a table of %d segments", cap);
        sto->seg_rows = q;
        sto->capseg = cap;
    }
    char dst[1200], tmp[1300], p[400];
    seg_path(sto, sto->nseg, dst, sizeof dst);
    snprintf(tmp, sizeof tmp, "%s.tmp", dst);
    hid_t f = H5Fcreate(tmp, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    sj_h5 h = {f, ""};
    int rc = f < 0;
    for (int k = 0; !rc && k < sto->nser; k++) {
        sj_store_series *s = &sto->ser[k];
        if (!s->nbuf) continue;
        hsize_t d[4] = {(hsize_t)s->nbuf, s->dims[1], s->dims[2], s->dims[3]}, n = d[0];
        snprintf(p, sizeof p, "%s/step", s->path);
        rc |= sj_h5_write_typed(&h, p, H5T_NATIVE_LLONG, 1, &n, s->bstep, NULL, NULL);
        snprintf(p, sizeof p, "%s/time", s->path);
        rc |= sj_h5_write_typed(&h, p, H5T_NATIVE_DOUBLE, 1, &n, s->btime, NULL, NULL);
        snprintf(p, sizeof p, "%s/value", s->path);
        rc |= sj_h5_write_typed(&h, p, H5T_NATIVE_DOUBLE, s->rank, d, s->bvalue, NULL, NULL);
    }
    if (f >= 0 && H5Fclose(f) < 0) rc = 1;
    if (rc) {
        unlink(tmp);
        return sj_fail(st, SJ_ERR_IO, "%s: cannot write the segment", tmp);
    }
    if ((rc = sj_file_commit(tmp, dst, st))) {
        unlink(tmp);
        return rc;
    }
    long long *row = sto->seg_rows + (size_t)sto->nseg * sto->width;
    for (int k = 0; k < sto->width; k++) row[k] = k < sto->nser ? sto->ser[k].nbuf : 0;
    for (int k = 0; k < sto->nser; k++) {
        sto->ser[k].n_sealed += sto->ser[k].nbuf;
        sto->ser[k].nbuf = 0;
    }
    sto->nseg++;
    return SJ_OK;
}

/* A virtual dataset over the sealed segments: series k, member ("step", "time", "value"). */
static int vds_create(sj_store *sto, hid_t file, int k, const char *member, hid_t type, int rank)
{
    const sj_store_series *s = &sto->ser[k];
    hsize_t tot[4] = {(hsize_t)s->n_sealed, s->dims[1], s->dims[2], s->dims[3]};
    char dpath[400], src[64], rel[1200];
    snprintf(dpath, sizeof dpath, "%s/%s", s->path, member);
    const char *base = strrchr(sto->dir, '/');
    base = base ? base + 1 : sto->dir;
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE), vsp = H5Screate_simple(rank, tot, NULL);
    hsize_t off = 0;
    int rc = 0;
    for (int g = 0; g < sto->nseg && !rc; g++) {
        long long r = sto->seg_rows[(size_t)g * sto->width + k];
        if (r <= 0) continue;
        hsize_t sd[4] = {(hsize_t)r, tot[1], tot[2], tot[3]}, start[4] = {off, 0, 0, 0};
        hid_t ssp = H5Screate_simple(rank, sd, NULL);
        H5Sselect_hyperslab(vsp, H5S_SELECT_SET, start, NULL, sd, NULL);
        seg_name(g, src, sizeof src);
        snprintf(rel, sizeof rel, "%s/%s", base, src); /* relative to the run file's directory */
        rc = H5Pset_virtual(dcpl, vsp, rel, dpath, ssp) < 0;
        H5Sclose(ssp);
        off += (hsize_t)r;
    }
    H5Sselect_all(vsp);
    hid_t d = rc ? -1 : sj_h5_create_dataset(file, dpath, type, vsp, dcpl);
    if (d >= 0) {
        if (strcmp(member, "time") == 0) sj_h5_attr_str(d, "unit", "t0");
        if (strcmp(member, "value") == 0 && s->unit[0]) sj_h5_attr_str(d, "unit", s->unit);
        H5Dclose(d);
    }
    H5Sclose(vsp);
    H5Pclose(dcpl);
    return d < 0 ? SJ_ERR_IO : SJ_OK;
}

int sj_store_publish(sj_store *sto, const void *image, size_t len, sj_status *st)
{
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp", sto->path);
    int rc = write_image(sto, tmp, image, len, st);
    if (rc) return rc;
    hid_t f = H5Fopen(tmp, H5F_ACC_RDWR, H5P_DEFAULT);
    rc = f < 0;
    sj_h5 h = {f, ""};
    snprintf(h.path, sizeof h.path, "%s", sto->path);
    for (int k = 0; !rc && k < sto->nser; k++) {
        sj_store_series *s = &sto->ser[k];
        if (s->n_sealed == 0) {
            sj_h5_series e;
            rc = sj_h5_series_create(&h, s->path, s->rank - 1, s->dims + 1, s->unit, &e, NULL);
            sj_h5_series_close(&e);
        } else {
            rc = vds_create(sto, f, k, "step", H5T_NATIVE_LLONG, 1) ||
                 vds_create(sto, f, k, "time", H5T_NATIVE_DOUBLE, 1) ||
                 vds_create(sto, f, k, "value", H5T_NATIVE_DOUBLE, s->rank);
        }
    }
    if (f >= 0 && H5Fclose(f) < 0) rc = 1;
    if (rc) {
        unlink(tmp);
        return sj_fail(st, SJ_ERR_IO, "%s: cannot publish the run file", sto->path);
    }
    if ((rc = sj_file_commit(tmp, sto->path, st))) unlink(tmp);
    return rc;
}

/* Copy member of series k from segment file g (rows r at offset off) into d. */
static int copy_rows(hid_t seg, const char *path, const char *member, hid_t d, hid_t type,
                     int rank, const hsize_t *dims, hsize_t off, size_t row, size_t esz)
{
    char p[400];
    snprintf(p, sizeof p, "%s/%s", path, member);
    void *buf = malloc((size_t)dims[0] * row * esz + 1);
    hid_t sd = H5Dopen2(seg, p, H5P_DEFAULT);
    int rc = !buf || sd < 0 || H5Dread(sd, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0;
    if (!rc) {
        hid_t fs = H5Dget_space(d), ms = H5Screate_simple(rank, dims, NULL);
        hsize_t start[4] = {off, 0, 0, 0};
        H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, dims, NULL);
        rc = H5Dwrite(d, type, ms, fs, H5P_DEFAULT, buf) < 0;
        H5Sclose(ms);
        H5Sclose(fs);
    }
    if (sd >= 0) H5Dclose(sd);
    free(buf);
    return rc ? SJ_ERR_IO : SJ_OK;
}

int sj_store_finish_begin(sj_store *sto, sj_h5 *out, sj_status *st)
{
    int rc = sj_store_seal(sto, st);
    if (rc) return rc;
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp", sto->path);
    memset(out, 0, sizeof *out);
    rc = write_image(sto, tmp, NULL, 0, st);
    if (rc) return rc;
    out->file = H5Fopen(tmp, H5F_ACC_RDWR, H5P_DEFAULT);
    snprintf(out->path, sizeof out->path, "%s", sto->path);
    rc |= out->file < 0;
    /* contiguous datasets of the final size: a finished file is as small as its data */
    sj_h5_series *es = calloc((size_t)sto->nser + 1, sizeof *es);
    rc |= !es;
    for (int k = 0; !rc && k < sto->nser; k++) {
        sj_store_series *s = &sto->ser[k];
        hsize_t tot[4] = {(hsize_t)s->n_sealed, s->dims[1], s->dims[2], s->dims[3]};
        char p[400];
        snprintf(p, sizeof p, "%s/step", s->path);
        es[k].step = sj_h5_create_typed(out, p, H5T_NATIVE_LLONG, 1, tot, NULL);
        snprintf(p, sizeof p, "%s/time", s->path);
        es[k].time = sj_h5_create_typed(out, p, H5T_NATIVE_DOUBLE, 1, tot, "t0");
        snprintf(p, sizeof p, "%s/value", s->path);
        es[k].value = sj_h5_create_typed(out, p, H5T_NATIVE_DOUBLE, s->rank, tot, s->unit);
        rc = es[k].step < 0 || es[k].time < 0 || es[k].value < 0;
    }
    hsize_t *off = calloc((size_t)sto->nser + 1, sizeof *off);
    rc |= !off;
    char p[1200];
    for (int g = 0; !rc && g < sto->nseg; g++) {
        seg_path(sto, g, p, sizeof p);
        hid_t seg = H5Fopen(p, H5F_ACC_RDONLY, H5P_DEFAULT);
        rc = seg < 0;
        for (int k = 0; !rc && k < sto->nser; k++) {
            sj_store_series *s = &sto->ser[k];
            long long r = sto->seg_rows[(size_t)g * sto->width + k];
            if (r <= 0) continue;
            hsize_t d[4] = {(hsize_t)r, s->dims[1], s->dims[2], s->dims[3]};
            rc = copy_rows(seg, s->path, "step", es[k].step, H5T_NATIVE_LLONG, 1, d, off[k], 1,
                           sizeof(long long)) ||
                 copy_rows(seg, s->path, "time", es[k].time, H5T_NATIVE_DOUBLE, 1, d, off[k], 1,
                           sizeof(double)) ||
                 copy_rows(seg, s->path, "value", es[k].value, H5T_NATIVE_DOUBLE, s->rank, d,
                           off[k], s->row, sizeof(double));
            off[k] += (hsize_t)r;
        }
        if (seg >= 0) H5Fclose(seg);
    }
    for (int k = 0; es && k < sto->nser; k++) sj_h5_series_close(&es[k]);
    free(es);
    free(off);
    if (rc) {
        if (out->file >= 0) H5Fclose(out->file);
        out->file = -1;
        unlink(tmp);
        return sj_fail(st, SJ_ERR_IO, "%s: cannot write the finished run file", sto->path);
    }
    return SJ_OK;
}

int sj_store_finish_end(sj_store *sto, sj_h5 *out, sj_status *st)
{
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp", sto->path);
    int rc = out->file >= 0 && H5Fclose(out->file) < 0;
    out->file = -1;
    if (rc) return sj_fail(st, SJ_ERR_IO, "%s: cannot close the finished run file", tmp);
    if ((rc = sj_file_commit(tmp, sto->path, st))) return rc;
    clean_dir(sto->dir, 0, 0);
    rmdir(sto->dir);
    return SJ_OK;
}
