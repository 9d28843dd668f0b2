/* HDF5 writer (see io/h5.h). */
#include "io/h5.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static void quiet(void) { H5Eset_auto2(H5E_DEFAULT, NULL, NULL); }

int sj_h5_create(sj_h5 *f, const char *path, sj_status *st)
{
    quiet();
    memset(f, 0, sizeof *f);
    f->file = H5Fcreate(path, H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (f->file < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create HDF5 output file", path);
    snprintf(f->path, sizeof f->path, "%s", path);
    return sj_h5_h5md(f, st);
}

int sj_h5_h5md(sj_h5 *f, sj_status *st)
{
    hid_t g = sj_h5_group(f, "/h5md");
    if (g < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create group /h5md", f->path);
    int version[2] = {1, 1};
    hid_t sp = H5Screate_simple(1, (hsize_t[]){2}, NULL);
    hid_t a = H5Acreate2(g, "version", H5T_NATIVE_INT, sp, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT, version);
    H5Aclose(a);
    H5Sclose(sp);
    hid_t au = sj_h5_group(f, "/h5md/author");
    sj_h5_attr_str(au, "name", "shearjam");
    H5Gclose(au);
    hid_t cr = sj_h5_group(f, "/h5md/creator");
    sj_h5_attr_str(cr, "name", "shearjam");
    sj_h5_attr_str(cr, "version", sj_prov_git());
    H5Gclose(cr);
    H5Gclose(g);
    return SJ_OK;
}

void sj_h5_close(sj_h5 *f)
{
    if (f->file > 0) H5Fclose(f->file);
    f->file = -1;
}

hid_t sj_h5_group(sj_h5 *f, const char *path)
{
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t g;
    if (H5Lexists(f->file, path, H5P_DEFAULT) > 0) g = H5Gopen2(f->file, path, H5P_DEFAULT);
    else g = H5Gcreate2(f->file, path, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    return g;
}

static int attr_write(hid_t loc, const char *name, hid_t type, hid_t space, const void *v)
{
    if (H5Aexists(loc, name) > 0) H5Adelete(loc, name);
    hid_t a = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) return SJ_ERR_IO;
    herr_t rc = H5Awrite(a, type, v);
    H5Aclose(a);
    return rc < 0 ? SJ_ERR_IO : SJ_OK;
}

int sj_h5_attr_str(hid_t loc, const char *name, const char *v)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, strlen(v) + 1);
    hid_t sp = H5Screate(H5S_SCALAR);
    int rc = attr_write(loc, name, t, sp, v);
    H5Sclose(sp);
    H5Tclose(t);
    return rc;
}

int sj_h5_attr_strs(hid_t loc, const char *name, const char *const *v, size_t n)
{
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, H5T_VARIABLE);
    hid_t sp = H5Screate_simple(1, (hsize_t[]){(hsize_t)n}, NULL);
    int rc = attr_write(loc, name, t, sp, v);
    H5Sclose(sp);
    H5Tclose(t);
    return rc;
}

int sj_h5_attr_double(hid_t loc, const char *name, double v)
{
    hid_t sp = H5Screate(H5S_SCALAR);
    int rc = attr_write(loc, name, H5T_NATIVE_DOUBLE, sp, &v);
    H5Sclose(sp);
    return rc;
}

int sj_h5_attr_int(hid_t loc, const char *name, long long v)
{
    hid_t sp = H5Screate(H5S_SCALAR);
    int rc = attr_write(loc, name, H5T_NATIVE_LLONG, sp, &v);
    H5Sclose(sp);
    return rc;
}

int sj_h5_attr_doubles(hid_t loc, const char *name, const double *v, size_t n)
{
    hsize_t d = n;
    hid_t sp = H5Screate_simple(1, &d, NULL);
    int rc = attr_write(loc, name, H5T_NATIVE_DOUBLE, sp, v);
    H5Sclose(sp);
    return rc;
}

hid_t sj_h5_create_dataset(hid_t file, const char *path, hid_t type, hid_t space, hid_t dcpl)
{
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    if (H5Lexists(file, path, H5P_DEFAULT) > 0) H5Ldelete(file, path, H5P_DEFAULT);
    hid_t d = H5Dcreate2(file, path, type, space, lcpl, dcpl, H5P_DEFAULT);
    H5Pclose(lcpl);
    return d;
}

hid_t sj_h5_create_typed(sj_h5 *f, const char *path, hid_t type, int rank, const hsize_t *dims,
                         const char *unit)
{
    hid_t sp = H5Screate_simple(rank, dims, NULL);
    hid_t d = sj_h5_create_dataset(f->file, path, type, sp, H5P_DEFAULT);
    if (d >= 0 && unit && unit[0]) sj_h5_attr_str(d, "unit", unit);
    H5Sclose(sp);
    return d;
}

int sj_h5_write_typed(sj_h5 *f, const char *path, hid_t type, int rank, const hsize_t *dims,
                      const void *v, const char *unit, sj_status *st)
{
    hid_t d = sj_h5_create_typed(f, path, type, rank, dims, unit);
    if (d < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create dataset %s", f->path, path);
    hssize_t n = 1;
    for (int k = 0; k < rank; k++) n *= (hssize_t)dims[k];
    const int bad = n > 0 && H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0;
    H5Dclose(d);
    return bad ? sj_fail(st, SJ_ERR_IO, "%s: cannot write dataset %s", f->path, path) : SJ_OK;
}

int sj_h5_write_array(sj_h5 *f, const char *path, const double *v, int rank, const hsize_t *dims,
                      const char *unit, sj_status *st)
{
    return sj_h5_write_typed(f, path, H5T_NATIVE_DOUBLE, rank, dims, v, unit, st);
}

int sj_h5_write_int_array(sj_h5 *f, const char *path, const int *v, int rank, const hsize_t *dims,
                          sj_status *st)
{
    return sj_h5_write_typed(f, path, H5T_NATIVE_INT, rank, dims, v, NULL, st);
}

int sj_h5_write_param_table(sj_h5 *f, const sj_params *p, sj_status *st)
{
    hid_t g = sj_h5_group(f, "/parameters");
    if (g < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create group /parameters", f->path);
    for (int k = 0; k < sj_params_count(); k++) {
        const sj_param_info *r = sj_params_row(k);
        const char *base = (const char *)p + r->offset;
        if (r->type == SJ_PT_DOUBLE) sj_h5_attr_double(g, r->key, *(const double *)base);
        else if (r->type == SJ_PT_INT) sj_h5_attr_int(g, r->key, *(const int *)base);
        else sj_h5_attr_str(g, r->key, base);
    }
    H5Gclose(g);
    return SJ_OK;
}

int sj_h5_add_invocation(sj_h5 *f, const char *kind, const char *cmdline, const char *overrides,
                         sj_status *st)
{
    hid_t g = sj_h5_group(f, "/provenance/invocations");
    if (g < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create /provenance/invocations", f->path);
    H5G_info_t info;
    int rc = H5Gget_info(g, &info) < 0 ? SJ_ERR_IO : SJ_OK;
    H5Gclose(g);
    if (rc) return sj_fail(st, rc, "%s: cannot read /provenance/invocations", f->path);
    char path[96], host[256], date[64];
    snprintf(path, sizeof path, "/provenance/invocations/%03llu", (unsigned long long)info.nlinks + 1);
    hid_t e = sj_h5_group(f, path);
    if (e < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create %s", f->path, path);
    sj_prov_host(host, sizeof host);
    sj_prov_date(date, sizeof date);
    rc = sj_h5_attr_str(e, "kind", kind) | sj_h5_attr_str(e, "command", cmdline ? cmdline : "") |
         sj_h5_attr_str(e, "overrides", overrides ? overrides : "") |
         sj_h5_attr_str(e, "date", date) | sj_h5_attr_str(e, "git", sj_prov_git()) |
         sj_h5_attr_str(e, "host", host);
    H5Gclose(e);
    return rc ? sj_fail(st, SJ_ERR_IO, "%s: cannot write %s", f->path, path) : SJ_OK;
}

int sj_h5_write_params(sj_h5 *f, const sj_params *p, const char *cmdline, sj_status *st)
{
    char buf[SJ_STR_MAX + 32];
    int rc0 = sj_h5_write_param_table(f, p, st);
    if (rc0) return rc0;
    hid_t pv = sj_h5_group(f, "/provenance");
    if (pv < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create group /provenance", f->path);
    sj_h5_attr_str(pv, "git", sj_prov_git());
    sj_h5_attr_str(pv, "compiler", sj_prov_compiler());
    sj_h5_attr_str(pv, "flags", sj_prov_flags());
    char host[256], date[64];
    sj_prov_host(host, sizeof host);
    sj_prov_date(date, sizeof date);
    sj_h5_attr_str(pv, "host", host);
    sj_h5_attr_str(pv, "date", date);
    unsigned maj, min, rel;
    H5get_libversion(&maj, &min, &rel);
    snprintf(buf, sizeof buf, "%u.%u.%u", maj, min, rel);
    sj_h5_attr_str(pv, "hdf5", buf);
    if (cmdline) sj_h5_attr_str(pv, "command", cmdline);
    sj_h5_attr_str(pv, "units", "length a (small radius), force F_u, time t0 = 6 pi eta0 a^2 / F_u, "
                                "stress F_u/a; P_rep = f_rep / (6 pi a), J = eta0 gdot a / P");
    H5Gclose(pv);
    return SJ_OK;
}

static hid_t create_ext(sj_h5 *f, const char *path, hid_t type, int rank, const hsize_t *dims)
{
    hsize_t cur[4], max[4], chunk[4];
    size_t row = 1;
    for (int k = 0; k < rank; k++) {
        cur[k] = k ? dims[k] : 0;
        max[k] = k ? dims[k] : H5S_UNLIMITED;
        if (k) row *= dims[k];
    }
    /* chunks of about 64 KiB along the growing dimension */
    size_t nrows = row ? 8192 / row : 64;
    chunk[0] = nrows < 1 ? 1 : (nrows > 4096 ? 4096 : nrows);
    for (int k = 1; k < rank; k++) chunk[k] = dims[k] ? dims[k] : 1;
    hid_t sp = H5Screate_simple(rank, cur, max);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, rank, chunk);
    hid_t d = sj_h5_create_dataset(f->file, path, type, sp, dcpl);
    H5Pclose(dcpl);
    H5Sclose(sp);
    return d;
}

int sj_h5_series_create(sj_h5 *f, const char *path, int nextra, const hsize_t *extra,
                        const char *unit, sj_h5_series *s, sj_status *st)
{
    char p[1200];
    memset(s, 0, sizeof *s);
    s->rank = 1 + nextra;
    for (int k = 0; k < nextra; k++) s->dims[k + 1] = extra[k];
    hsize_t one = 0;
    snprintf(p, sizeof p, "%s/step", path);
    s->step = create_ext(f, p, H5T_NATIVE_LLONG, 1, &one);
    snprintf(p, sizeof p, "%s/time", path);
    s->time = create_ext(f, p, H5T_NATIVE_DOUBLE, 1, &one);
    snprintf(p, sizeof p, "%s/value", path);
    s->value = create_ext(f, p, H5T_NATIVE_DOUBLE, s->rank, s->dims);
    if (s->step < 0 || s->time < 0 || s->value < 0)
        return sj_fail(st, SJ_ERR_IO, "%s: cannot create the series %s", f->path, path);
    sj_h5_attr_str(s->time, "unit", "t0");
    if (unit) sj_h5_attr_str(s->value, "unit", unit);
    return SJ_OK;
}

static int append_rows(hid_t d, hid_t type, int rank, const hsize_t *dims_after, const void *v)
{
    if (H5Dset_extent(d, dims_after) < 0) return SJ_ERR_IO;
    hid_t fs = H5Dget_space(d);
    hsize_t start[4] = {dims_after[0] - 1, 0, 0, 0}, count[4];
    count[0] = 1;
    for (int k = 1; k < rank; k++) count[k] = dims_after[k];
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, start, NULL, count, NULL);
    hid_t ms = H5Screate_simple(rank, count, NULL);
    herr_t rc = H5Dwrite(d, type, ms, fs, H5P_DEFAULT, v);
    H5Sclose(ms);
    H5Sclose(fs);
    return rc < 0 ? SJ_ERR_IO : SJ_OK;
}

int sj_h5_series_append(sj_h5_series *s, long long step, double time, const double *v,
                        sj_status *st)
{
    s->dims[0] += 1;
    hsize_t n = s->dims[0];
    if (append_rows(s->step, H5T_NATIVE_LLONG, 1, &n, &step) ||
        append_rows(s->time, H5T_NATIVE_DOUBLE, 1, &n, &time) ||
        append_rows(s->value, H5T_NATIVE_DOUBLE, s->rank, s->dims, v))
        return sj_fail(st, SJ_ERR_IO, "cannot append row %llu to a series", (unsigned long long)n);
    return SJ_OK;
}

void sj_h5_series_close(sj_h5_series *s)
{
    if (s->value > 0) H5Dclose(s->value);
    if (s->step > 0) H5Dclose(s->step);
    if (s->time > 0) H5Dclose(s->time);
    s->value = s->step = s->time = -1;
}

/* ---------------------------------------------------------------- reading */

int sj_h5_open_ro(sj_h5 *f, const char *path, sj_status *st)
{
    quiet();
    memset(f, 0, sizeof *f);
    f->file = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f->file < 0) return sj_fail(st, SJ_ERR_INPUT, "%s: cannot open HDF5 file", path);
    snprintf(f->path, sizeof f->path, "%s", path);
    return SJ_OK;
}

int sj_h5_dataset_size(sj_h5 *f, const char *path, long long *n, sj_status *st)
{
    *n = -1;
    if (H5Lexists(f->file, path, H5P_DEFAULT) <= 0)
        return sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s missing", f->path, path);
    hid_t d = H5Dopen2(f->file, path, H5P_DEFAULT);
    if (d < 0) return sj_fail(st, SJ_ERR_INPUT, "%s: %s is not a readable dataset", f->path, path);
    hid_t sp = H5Dget_space(d);
    *n = (long long)H5Sget_simple_extent_npoints(sp);
    H5Sclose(sp);
    H5Dclose(d);
    return SJ_OK;
}

int sj_h5_read_typed(sj_h5 *f, const char *path, hid_t type, void *v, size_t n, sj_status *st)
{
    long long have;
    int rc = sj_h5_dataset_size(f, path, &have, st);
    if (rc) return rc;
    if (have != (long long)n)
        return sj_fail(st, SJ_ERR_INPUT, "%s: dataset %s has %lld elements, expected %zu", f->path,
                       path, have, n);
    if (!n) return SJ_OK;
    hid_t d = H5Dopen2(f->file, path, H5P_DEFAULT);
    herr_t r = d < 0 ? -1 : H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
    if (d >= 0) H5Dclose(d);
    return r < 0 ? sj_fail(st, SJ_ERR_INPUT, "%s: cannot read dataset %s", f->path, path) : SJ_OK;
}

int sj_h5_read_doubles(sj_h5 *f, const char *path, double *v, size_t n, sj_status *st)
{
    return sj_h5_read_typed(f, path, H5T_NATIVE_DOUBLE, v, n, st);
}

int sj_h5_read_attr_double(sj_h5 *f, const char *obj, const char *name, double *v, sj_status *st)
{
    if (H5Aexists_by_name(f->file, obj, name, H5P_DEFAULT) <= 0)
        return sj_fail(st, SJ_ERR_INPUT, "%s: attribute '%s' missing from %s", f->path, name, obj);
    hid_t a = H5Aopen_by_name(f->file, obj, name, H5P_DEFAULT, H5P_DEFAULT);
    herr_t r = a < 0 ? -1 : H5Aread(a, H5T_NATIVE_DOUBLE, v);
    if (a >= 0) H5Aclose(a);
    return r < 0 ? sj_fail(st, SJ_ERR_INPUT, "%s: attribute '%s' of %s is not a number", f->path,
                           name, obj)
                 : SJ_OK;
}

int sj_h5_read_attr_str(sj_h5 *f, const char *obj, const char *name, char *buf, size_t len,
                        sj_status *st)
{
    if (H5Aexists_by_name(f->file, obj, name, H5P_DEFAULT) <= 0)
        return sj_fail(st, SJ_ERR_INPUT, "%s: attribute '%s' missing from %s", f->path, name, obj);
    hid_t a = H5Aopen_by_name(f->file, obj, name, H5P_DEFAULT, H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    size_t sz = H5Tget_size(t);
    int bad = 1;
    if (sz < len) {
        hid_t mt = H5Tcopy(H5T_C_S1);
        H5Tset_size(mt, sz);
        bad = H5Aread(a, mt, buf) < 0;
        buf[sz] = '\0';
        H5Tclose(mt);
    }
    H5Tclose(t);
    H5Aclose(a);
    return bad ? sj_fail(st, SJ_ERR_INPUT, "%s: attribute '%s' of %s is not a string of fewer "
                         "than %zu bytes", f->path, name, obj, len)
               : SJ_OK;
}

int sj_h5_read_params(sj_h5 *f, sj_params *p, char *missing, size_t len, sj_status *st)
{
    sj_params_defaults(p);
    if (missing && len) missing[0] = '\0';
    for (int k = 0; k < sj_params_count(); k++) {
        const sj_param_info *r = sj_params_row(k);
        char *base = (char *)p + r->offset;
        double v;
        int rc;
        if (missing && H5Aexists_by_name(f->file, "/parameters", r->key, H5P_DEFAULT) == 0) {
            size_t l = strlen(missing);
            if (l + strlen(r->key) + 2 < len)
                snprintf(missing + l, len - l, "%s%s", l ? " " : "", r->key);
            continue;
        }
        if (r->type == SJ_PT_STRING)
            rc = sj_h5_read_attr_str(f, "/parameters", r->key, base, SJ_STR_MAX, st);
        else {
            rc = sj_h5_read_attr_double(f, "/parameters", r->key, &v, st);
            /* an integer parameter must be a whole number of int range before the cast (a
             * damaged file may hold anything; the ranges are checked by sj_params_check) */
            if (!rc && r->type == SJ_PT_INT && !(v >= -2147483648.0 && v <= 2147483647.0 && v == floor(v)))
                return sj_fail(st, SJ_ERR_INPUT, "%s: parameter '%s' in /parameters is %g, not an "
                               "integer", f->path, r->key, v);
            if (!rc && r->type == SJ_PT_INT) *(int *)base = (int)v;
            else if (!rc) *(double *)base = v;
        }
        if (rc) return rc;
    }
    return SJ_OK;
}
