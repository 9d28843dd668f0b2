/* The 3D H5MD view of a run's particle frames: io/h5md_view.h. */
#include "io/h5md_view.h"

#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io/h5.h"
#include "io/store.h"

void sj_h5md_view_path(const char *run_path, char *out, size_t len)
{
    size_t n = strlen(run_path);
    if (n >= 3 && strcmp(run_path + n - 3, ".h5") == 0)
        snprintf(out, len, "%.*s.h5md", (int)(n - 3), run_path);
    else
        snprintf(out, len, "%s.h5md", run_path);
}

/* How a per-particle element of the run file appears in the view. */
enum { V_SAME, V_XY, V_Z };
static const struct {
    const char *name;
    int map;
} view_elems[] = {
    {"position", V_XY},         {"velocity", V_XY},        {"nonaffine_velocity", V_XY},
    {"angular_velocity", V_Z},  {"nonaffine_omega", V_Z},  {"angle", V_SAME},
    {"frictional", V_SAME},
};

static int exists(hid_t file, const char *path)
{
    return H5Lexists(file, path, H5P_DEFAULT) > 0 && H5Oexists_by_name(file, path, H5P_DEFAULT) > 0;
}

/* A virtual dataset dst of the view over src of the run file (named src_file relative to the
 * view): the source's whole extent into the view's [.., col0 : col0 + ncol] when the view has
 * one dimension more (ncol columns of the last one), or onto the same shape. The rest reads as
 * zero. SJ_OK or SJ_ERR_IO. */
static int vds(hid_t view, hid_t run, const char *src_file, const char *src, const char *dst,
               int ncol_view, int col0)
{
    hid_t d = H5Dopen2(run, src, H5P_DEFAULT);
    if (d < 0) return SJ_ERR_IO;
    hid_t type = H5Dget_type(d), ssp = H5Dget_space(d);
    H5Dclose(d);
    hsize_t sd[4] = {0}, vd[4] = {0};
    int rank = H5Sget_simple_extent_ndims(ssp);
    int vrank = rank;
    int rc = rank < 1 || rank > 3;
    if (!rc) {
        H5Sget_simple_extent_dims(ssp, sd, NULL);
        memcpy(vd, sd, sizeof sd);
        if (ncol_view > 0) {
            /* a 2-vector widened to 3 columns, or a scalar given a last dimension of 3 */
            if (col0 + (rank == 3 ? (int)sd[2] : 1) > ncol_view) rc = 1;
            if (rank == 2) vrank = 3;
            vd[vrank - 1] = (hsize_t)ncol_view;
        }
    }
    hid_t vsp = rc ? -1 : H5Screate_simple(vrank, vd, NULL);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_layout(dcpl, H5D_VIRTUAL);
    long long zero[2] = {0, 0}; /* all-zero bytes: 0 for the integer and the double types */
    if (H5Tget_size(type) <= sizeof zero) H5Pset_fill_value(dcpl, type, zero);
    hsize_t n = 1;
    for (int k = 0; k < rank; k++) n *= sd[k];
    if (!rc && n > 0) {
        if (ncol_view > 0) {
            hsize_t start[4] = {0, 0, 0, 0}, count[4];
            memcpy(count, sd, sizeof count);
            start[vrank - 1] = (hsize_t)col0;
            count[vrank - 1] = rank == vrank ? sd[rank - 1] : 1;
            H5Sselect_hyperslab(vsp, H5S_SELECT_SET, start, NULL, count, NULL);
        }
        rc = H5Pset_virtual(dcpl, vsp, src_file, src, ssp) < 0;
        H5Sselect_all(vsp);
    }
    hid_t out = rc ? -1 : sj_h5_create_dataset(view, dst, type, vsp, dcpl);
    if (out >= 0) H5Dclose(out);
    H5Pclose(dcpl);
    if (vsp >= 0) H5Sclose(vsp);
    H5Sclose(ssp);
    H5Tclose(type);
    return out < 0 ? SJ_ERR_IO : SJ_OK;
}

/* The box: dimension 3, boundary, and the diagonal edges [T, 3, 3] from the run's [T, 2] with
 * l_z = 2 a_max; its step and time are virtual. */
static int view_box(sj_h5 *v, sj_h5 *r, const char *base, sj_status *st)
{
    long long nf = 0, n = 0;
    int rc = sj_h5_dataset_size(r, "/particles/all/box/edges/value", &nf, st);
    if (!rc) rc = sj_h5_dataset_size(r, "/particles/all/radius", &n, st);
    if (rc) return rc;
    nf /= 2;
    double *e = malloc((size_t)(nf > 0 ? 2 * nf : 1) * sizeof(double));
    double *box = calloc((size_t)(nf > 0 ? 9 * nf : 1), sizeof(double));
    double *rad = malloc((size_t)(n > 0 ? n : 1) * sizeof(double));
    if (!e || !box || !rad)
        rc = sj_fail(st, SJ_ERR_NOMEM, "%s: out of memory for the box", v->path);
    if (!rc && nf > 0)
        rc = sj_h5_read_doubles(r, "/particles/all/box/edges/value", e, (size_t)(2 * nf), st);
    if (!rc && n > 0) rc = sj_h5_read_doubles(r, "/particles/all/radius", rad, (size_t)n, st);
    double amax = 0.0;
    for (long long k = 0; !rc && k < n; k++)
        if (rad[k] > amax) amax = rad[k];
    for (long long k = 0; !rc && k < nf; k++) {
        box[9 * k] = e[2 * k];
        box[9 * k + 4] = e[2 * k + 1];
        box[9 * k + 8] = 2.0 * amax;
    }
    hsize_t dims[3] = {(hsize_t)nf, 3, 3};
    if (!rc) rc = sj_h5_write_array(v, "/particles/all/box/edges/value", box, 3, dims, "", st);
    free(e);
    free(box);
    free(rad);
    if (rc) return rc;
    const char *es = "/particles/all/box/edges/step", *et = "/particles/all/box/edges/time";
    if (vds(v->file, r->file, base, es, es, 0, 0) || vds(v->file, r->file, base, et, et, 0, 0))
        return sj_fail(st, SJ_ERR_IO, "%s: cannot map the box series", v->path);
    char geom[64] = "";
    sj_h5_read_attr_str(r, "/particles/all/box", "geometry", geom, sizeof geom, NULL);
    hid_t g = sj_h5_group(v, "/particles/all/box");
    if (g < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create the box group", v->path);
    sj_h5_attr_int(g, "dimension", 3);
    /* H5MD: one string per dimension; Lees-Edwards images are periodic in y with a shift */
    const char *bnd[3] = {"periodic", strcmp(geom, "walls") == 0 ? "none" : "periodic", "none"};
    int bad = sj_h5_attr_strs(g, "boundary", bnd, 3) != SJ_OK;
    if (geom[0]) sj_h5_attr_str(g, "geometry", geom);
    sj_h5_attr_double(g, "l_z", 2.0 * amax);
    H5Gclose(g);
    return bad ? sj_fail(st, SJ_ERR_IO, "%s: cannot write the box boundary", v->path) : SJ_OK;
}

int sj_h5md_view_write(const char *run_path, sj_status *st)
{
    char path[1100], tmp[1120];
    sj_h5md_view_path(run_path, path, sizeof path);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    const char *base = strrchr(run_path, '/');
    base = base ? base + 1 : run_path;
    sj_h5 r, v;
    int rc = sj_h5_open_ro(&r, run_path, st);
    if (rc) return sj_status_wrap(st, SJ_ERR_IO, "H5MD view");
    if ((rc = sj_h5_create(&v, tmp, st))) {
        sj_h5_close(&r);
        return rc;
    }
    hid_t g = sj_h5_group(&v, "/particles/all");
    if (g >= 0) {
        sj_h5_attr_str(g, "view_of", base);
        H5Gclose(g);
    }
    char src[256];
    for (size_t k = 0; !rc && k < sizeof view_elems / sizeof view_elems[0]; k++) {
        snprintf(src, sizeof src, "/particles/all/%s/value", view_elems[k].name);
        if (!exists(r.file, src)) continue; /* a file from before the element existed */
        int m = view_elems[k].map;
        rc = vds(v.file, r.file, base, src, src, m == V_SAME ? 0 : 3, m == V_Z ? 2 : 0);
        const char *mem[2] = {"step", "time"};
        for (int j = 0; !rc && j < 2; j++) {
            snprintf(src, sizeof src, "/particles/all/%s/%s", view_elems[k].name, mem[j]);
            rc = vds(v.file, r.file, base, src, src, 0, 0);
        }
        if (rc) rc = sj_fail(st, SJ_ERR_IO, "%s: cannot map %s", v.path, src);
    }
    const char *fixed[3] = {"/particles/all/radius", "/particles/all/id", "/particles/all/kind"};
    for (int k = 0; !rc && k < 3; k++)
        if (exists(r.file, fixed[k]) && vds(v.file, r.file, base, fixed[k], fixed[k], 0, 0))
            rc = sj_fail(st, SJ_ERR_IO, "%s: cannot map %s", v.path, fixed[k]);
    if (!rc) rc = view_box(&v, &r, base, st);
    sj_h5_close(&r);
    sj_h5_close(&v);
    if (!rc) rc = sj_file_commit(tmp, path, st);
    if (rc) unlink(tmp);
    return rc;
}
