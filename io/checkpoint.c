/* Checkpoint files (see io/checkpoint.h). */
#include "io/checkpoint.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "io/store.h"

int sj_ckpt_begin(sj_ckpt *c, const char *dst, sj_status *st)
{
    memset(c, 0, sizeof *c);
    snprintf(c->dst, sizeof c->dst, "%s", dst);
    snprintf(c->tmp, sizeof c->tmp, "%s.tmp", dst);
    return sj_h5_create(&c->f, c->tmp, st);
}

int sj_ckpt_end(sj_ckpt *c, sj_status *st)
{
    int rc = H5Fclose(c->f.file) < 0;
    c->f.file = -1;
    if (c->failed || rc) {
        unlink(c->tmp);
        return sj_fail(st, SJ_ERR_IO, "%s: cannot write the checkpoint%s%s", c->tmp,
                       c->failed ? " entry " : "", c->failed ? c->bad : "");
    }
    if ((rc = sj_file_commit(c->tmp, c->dst, st))) unlink(c->tmp);
    return rc;
}

static void put_failed(sj_ckpt *c, const char *name)
{
    if (!c->failed) snprintf(c->bad, sizeof c->bad, "%s", name);
    c->failed = 1;
}

void sj_ckpt_put(sj_ckpt *c, const char *name, double v)
{
    hid_t g = H5Gopen2(c->f.file, "/", H5P_DEFAULT);
    if (g < 0 || sj_h5_attr_double(g, name, v)) put_failed(c, name);
    if (g >= 0) H5Gclose(g);
}

static void put(sj_ckpt *c, const char *name, hid_t type, const void *v, size_t n)
{
    char path[160];
    snprintf(path, sizeof path, "/%s", name);
    hsize_t d = n;
    if (sj_h5_write_typed(&c->f, path, type, 1, &d, v, NULL, NULL)) put_failed(c, name);
}

void sj_ckpt_put_f64(sj_ckpt *c, const char *n, const double *v, size_t k) { put(c, n, H5T_NATIVE_DOUBLE, v, k); }
void sj_ckpt_put_i32(sj_ckpt *c, const char *n, const int *v, size_t k) { put(c, n, H5T_NATIVE_INT, v, k); }
void sj_ckpt_put_u8(sj_ckpt *c, const char *n, const unsigned char *v, size_t k) { put(c, n, H5T_NATIVE_UCHAR, v, k); }
void sj_ckpt_put_i64(sj_ckpt *c, const char *n, const long long *v, size_t k) { put(c, n, H5T_NATIVE_LLONG, v, k); }
void sj_ckpt_put_u64(sj_ckpt *c, const char *n, const uint64_t *v, size_t k) { put(c, n, H5T_NATIVE_UINT64, v, k); }

int sj_ckpt_open(sj_ckpt *c, const char *path, sj_status *st)
{
    memset(c, 0, sizeof *c);
    snprintf(c->dst, sizeof c->dst, "%s", path);
    return sj_h5_open_ro(&c->f, path, st);
}

void sj_ckpt_close(sj_ckpt *c)
{
    if (c->f.file >= 0) sj_h5_close(&c->f);
}

int sj_ckpt_get(sj_ckpt *c, const char *name, double *v)
{
    return sj_h5_read_attr_double(&c->f, "/", name, v, NULL);
}

long long sj_ckpt_len(sj_ckpt *c, const char *name)
{
    char path[160];
    snprintf(path, sizeof path, "/%s", name);
    long long n;
    sj_h5_dataset_size(&c->f, path, &n, NULL);
    return n;
}

static int get(sj_ckpt *c, const char *name, hid_t type, void *v, size_t n)
{
    char path[160];
    snprintf(path, sizeof path, "/%s", name);
    return sj_h5_read_typed(&c->f, path, type, v, n, NULL);
}

int sj_ckpt_get_f64(sj_ckpt *c, const char *n, double *v, size_t k) { return get(c, n, H5T_NATIVE_DOUBLE, v, k); }
int sj_ckpt_get_i32(sj_ckpt *c, const char *n, int *v, size_t k) { return get(c, n, H5T_NATIVE_INT, v, k); }
int sj_ckpt_get_u8(sj_ckpt *c, const char *n, unsigned char *v, size_t k) { return get(c, n, H5T_NATIVE_UCHAR, v, k); }
int sj_ckpt_get_i64(sj_ckpt *c, const char *n, long long *v, size_t k) { return get(c, n, H5T_NATIVE_LLONG, v, k); }
int sj_ckpt_get_u64(sj_ckpt *c, const char *n, uint64_t *v, size_t k) { return get(c, n, H5T_NATIVE_UINT64, v, k); }
