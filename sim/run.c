/* Protocol driver, crash-safe output, checkpoints, restart and signals (see sim/run.h). */
#include "sim/run.h"

#include <math.h>
#include <omp.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "io/checkpoint.h"
#include "io/h5.h"
#include "io/h5md_view.h"
#include "io/store.h"
#include "io/units.h"
#include "sim/checkpoint.h"
#include "sim/measure.h"
#include "sim/sim.h"

enum {
#define SJ_X(name, unit, help) OBS_##name,
    SJ_OBSERVABLES(SJ_X)
#undef SJ_X
    NOBS
};
enum {
#define SJ_X(name, unit, help) PROF_##name,
    SJ_PROFILES(SJ_X)
#undef SJ_X
    NPROF
};
static const char *obs_name[] = {
#define SJ_X(name, unit, help) #name,
    SJ_OBSERVABLES(SJ_X)
#undef SJ_X
};
static const char *obs_unit[] = {
#define SJ_X(name, unit, help) unit,
    SJ_OBSERVABLES(SJ_X)
#undef SJ_X
};
static const char *prof_name[] = {
#define SJ_X(name, unit, help) #name,
    SJ_PROFILES(SJ_X)
#undef SJ_X
};
static const char *prof_unit[] = {
#define SJ_X(name, unit, help) unit,
    SJ_PROFILES(SJ_X)
#undef SJ_X
};

/* store series indices of one observable group */
typedef struct obs_set {
    int s[NOBS], p[NPROF];
} obs_set;

/* The particle frames (H5MD): X(field, path, extra dims per particle, unit). */
enum { FR_pos, FR_vel, FR_ang, FR_fric, FR_edges, FR_wtop, FR_shift, FR_omega, FR_nav, FR_naw,
       NFRAME };

typedef struct run_ctx {
    sj_sim sim;
    sj_meas meas;
    sj_store store;
    sj_h5 *f;                  /* the static part of the run file (io/store.h) */
    obs_set main, prep;
    int fr[NFRAME];            /* store series of the particle frames */
    int phase;                 /* 0 preparation, 1 main */
    long k_out, k_snap, k_ckpt, k_prep_out;
    double *sched;
    long nsched;
    double *prep_g, *prep_phi, *prep_pb; /* preparation: strain, phi_bulk, P_bottom / P_ext */
    long n_prep, cap_prep;
    double t_start, t_progress, t_ckpt;
    int view_warned;           /* the H5MD view's failure was reported */
    double wall0;              /* wall seconds of the run's earlier processes (restarts) */
    long long step_progress;   /* step_total and strain at the last progress line */
    double strain_progress;
    int tty;                   /* stderr is a terminal: progress rewrites one line */
    int n_ckpt_strain;         /* strain-triggered checkpoints written by this process */
    unsigned fb_seen;          /* fallback reasons already reported on stderr (bit per reason) */
    const sj_run_opts *opts;
    int transient;
} run_ctx;

/* The wall seconds of the run so far, every process of it. */
static double wall_seconds(const run_ctx *c) { return c->wall0 + omp_get_wtime() - c->t_start; }

/* ---------------------------------------------------------------- signals */

static volatile sig_atomic_t stop_signal;

/* SIGINT / SIGTERM: finish the step, checkpoint, exit (run_phase); a second SIGINT exits now. */
static void on_signal(int sig)
{
    if (stop_signal && sig == SIGINT) _exit(130);
    stop_signal = sig;
}

int sj_run_signal(void) { return stop_signal; }

/* ---------------------------------------------------------------- output sets */

static int obs_register(run_ctx *c, const char *grp, obs_set *o, sj_status *st)
{
    char path[256];
    hsize_t d = (hsize_t)c->sim.prm.n_bins;
    int rc = SJ_OK;
    for (int k = 0; !rc && k < NOBS; k++) {
        snprintf(path, sizeof path, "%s/%s", grp, obs_name[k]);
        rc = sj_store_series_add(&c->store, path, 0, NULL, obs_unit[k], &o->s[k], st);
    }
    for (int k = 0; !rc && k < NPROF; k++) {
        snprintf(path, sizeof path, "%s/profiles/%s", grp, prof_name[k]);
        rc = sj_store_series_add(&c->store, path, 1, &d, prof_unit[k], &o->p[k], st);
    }
    return rc;
}

static int obs_append(run_ctx *c, const obs_set *o, sj_status *st)
{
    const sj_sim *s = &c->sim;
    const sj_meas *m = &c->meas;
    const double *v = &m->strain; /* the observables are the leading doubles of sj_meas */
    int rc = SJ_OK;
    for (int k = 0; !rc && k < NOBS; k++)
        rc = sj_store_append(&c->store, o->s[k], s->step, s->time, &v[k], st);
    double *pr[] = {
#define SJ_X(name, unit, help) m->prof.name,
        SJ_PROFILES(SJ_X)
#undef SJ_X
    };
    for (int k = 0; !rc && k < NPROF; k++)
        rc = sj_store_append(&c->store, o->p[k], s->step, s->time, pr[k], st);
    return rc;
}

/* Every series of the run, in a fixed order (a restart registers them again the same way). */
static int register_series(run_ctx *c, sj_status *st)
{
    hsize_t n = (hsize_t)c->sim.p.n, d2[2] = {n, 2}, two = 2;
    struct { const char *path; int nx; const hsize_t *ex; const char *unit; } fr[NFRAME] = {
        {"/particles/all/position", 2, d2, "a"},       {"/particles/all/velocity", 2, d2, "a/t0"},
        {"/particles/all/angle", 1, &n, "rad"},        {"/particles/all/frictional", 1, &n, "1"},
        {"/particles/all/box/edges", 1, &two, "a"},    {"/particles/all/box/wall_top", 0, NULL, "a"},
        {"/particles/all/box/le_shift", 0, NULL, "a"}, {"/particles/all/angular_velocity", 1, &n, "1/t0"},
        {"/particles/all/nonaffine_velocity", 2, d2, "a/t0"},
        {"/particles/all/nonaffine_omega", 1, &n, "1/t0"}};
    int rc = obs_register(c, "/observables", &c->main, st);
    if (!rc && c->transient) rc = obs_register(c, "/observables/prep", &c->prep, st);
    for (int k = 0; !rc && k < NFRAME; k++)
        rc = sj_store_series_add(&c->store, fr[k].path, fr[k].nx, fr[k].ex, fr[k].unit, &c->fr[k],
                                 st);
    return rc;
}

/* ---------------------------------------------------------------- particles (H5MD) */

/* The fixed particle data of the static part (radius, kind, id in id order; box attributes). */
static int particles_static(run_ctx *c, sj_status *st)
{
    sj_sim *s = &c->sim;
    int n = s->p.n;
    /* per-particle data in id order: the memory order changes with the Morton reordering */
    hsize_t dn = (hsize_t)n;
    double *rad = malloc((size_t)n * sizeof(double));
    int *kind = malloc((size_t)n * sizeof(int)), *ids = malloc((size_t)n * sizeof(int));
    if (!rad || !kind || !ids) {
        free(rad); free(kind); free(ids);
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the particle table of %d particles", n);
    }
    for (int k = 0; k < n; k++) {
        int id = s->p.id[k];
        rad[id] = s->p.a[k];
        kind[id] = s->p.kind[k];
        ids[id] = id;
    }
    int rc = sj_h5_write_array(c->f, "/particles/all/radius", rad, 1, &dn, "a", st);
    if (!rc) rc = sj_h5_write_int_array(c->f, "/particles/all/kind", kind, 1, &dn, st);
    if (!rc) rc = sj_h5_write_int_array(c->f, "/particles/all/id", ids, 1, &dn, st);
    free(rad);
    free(kind);
    free(ids);
    if (rc) return rc;
    hid_t g = sj_h5_group(c->f, "/particles/all/box");
    if (g < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create /particles/all/box", c->f->path);
    sj_h5_attr_int(g, "dimension", 2);
    /* H5MD: one string per dimension (Lees-Edwards: periodic in y with the shifted images) */
    const char *bnd[2] = {"periodic", s->box.kind == SJ_GEOM_WALLS ? "none" : "periodic"};
    sj_h5_attr_strs(g, "boundary", bnd, 2);
    sj_h5_attr_str(g, "geometry", s->prm.geometry);
    H5Gclose(g);
    return SJ_OK;
}

/* Non-affine velocity V' = V - V_inf (2 per particle) and spin w - w_inf of memory particle k:
 * mobile particles from the solution s->x; walls against their own background, the top wall
 * translating with gdot y_top, the bottom one at rest, both with w_inf = -gdot/2 (they do not
 * spin, so w' = gdot/2). */
static void nonaffine(const sj_sim *s, int k, double *u, double *w)
{
    const sj_particles *p = &s->p;
    if (k < p->n_mob) {
        u[0] = s->x[3 * k];
        u[1] = s->x[3 * k + 1];
        *w = s->x[3 * k + 2];
        return;
    }
    double vinf = p->kind[k] == SJ_WALL_TOP ? s->gdot * s->box.y_top : 0.0;
    u[0] = p->vx[k] - vinf;
    u[1] = p->vy[k];
    *w = p->w[k] + 0.5 * s->gdot;
}

static int snapshot(run_ctx *c, sj_status *st)
{
    sj_sim *s = &c->sim;
    int n = s->p.n;
    /* calloc: gcc cannot see that the id permutation fills buf (-Wmaybe-uninitialized) */
    double *buf = calloc((size_t)2 * n, sizeof(double)), *fr = calloc((size_t)n, sizeof(double));
    if (!buf || !fr) {
        free(buf); free(fr);
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for a frame of %d particles", n);
    }
    long long step = s->step;
    double t = s->time;
    int rc = SJ_OK;
    sj_store *so = &c->store;
    /* frames are written in id order (H5MD: row k is particle id k in every frame) */
    const int *id = s->p.id;
    for (int k = 0; k < n; k++) { buf[2 * id[k]] = s->p.x[k]; buf[2 * id[k] + 1] = s->p.y[k]; }
    if (!rc) rc = sj_store_append(so, c->fr[FR_pos], step, t, buf, st);
    for (int k = 0; k < n; k++) { buf[2 * id[k]] = s->p.vx[k]; buf[2 * id[k] + 1] = s->p.vy[k]; }
    if (!rc) rc = sj_store_append(so, c->fr[FR_vel], step, t, buf, st);
    for (int k = 0; k < n; k++) buf[id[k]] = s->p.theta[k];
    if (!rc) rc = sj_store_append(so, c->fr[FR_ang], step, t, buf, st);
    for (int k = 0; k < n; k++) buf[id[k]] = s->p.w[k];
    if (!rc) rc = sj_store_append(so, c->fr[FR_omega], step, t, buf, st);
    /* the non-affine motion V' = V - V_inf, w' = w - w_inf (the unknowns of the solve) */
    for (int k = 0; k < n; k++) {
        double w;
        nonaffine(s, k, buf + 2 * (size_t)id[k], &w);
    }
    if (!rc) rc = sj_store_append(so, c->fr[FR_nav], step, t, buf, st);
    for (int k = 0; k < n; k++) {
        double u[2];
        nonaffine(s, k, u, buf + id[k]);
    }
    if (!rc) rc = sj_store_append(so, c->fr[FR_naw], step, t, buf, st);
    /* 0 no contact, 1 contacts all frictionless, 2 at least one frictional contact */
    for (int q = 0; q < s->pl.np; q++) {
        int v = s->w.pst[q] == SJ_CT_NONE ? 0 : (s->w.pst[q] == SJ_CT_FRICTIONLESS ? 1 : 2);
        int i = id[s->pl.i[q]], j = id[s->pl.j[q]];
        fr[i] = fmax(fr[i], v);
        fr[j] = fmax(fr[j], v);
    }
    if (!rc) rc = sj_store_append(so, c->fr[FR_fric], step, t, fr, st);
    double e[2] = {s->box.lx, sj_sim_gap(s)};
    if (!rc) rc = sj_store_append(so, c->fr[FR_edges], step, t, e, st);
    if (!rc) rc = sj_store_append(so, c->fr[FR_wtop], step, t, &s->box.y_top, st);
    if (!rc) rc = sj_store_append(so, c->fr[FR_shift], step, t, &s->box.le_shift, st);
    free(buf);
    free(fr);
    c->k_snap++;
    return rc;
}

/* XDMF sidecar so ParaView opens the particle frames (Polyvertex + attributes); replaced
 * atomically like the run file. */
static void write_xdmf(const run_ctx *c)
{
    char path[1100], tmp[1120];
    snprintf(path, sizeof path, "%s", c->store.path);
    char *dot = strrchr(path, '.');
    if (dot && strcmp(dot, ".h5") == 0) strcpy(dot, ".xdmf");
    else strcat(path, ".xdmf");
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *x = fopen(tmp, "w");
    if (!x) return;
    const char *h5 = strrchr(c->store.path, '/');
    h5 = h5 ? h5 + 1 : c->store.path;
    long nf = (long)sj_store_rows(&c->store, c->fr[FR_pos]);
    int n = c->sim.p.n;
    fprintf(x, "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n <Domain>\n"
               "  <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n");
    for (long k = 0; k < nf; k++) {
        fprintf(x, "   <Grid Name=\"frame%ld\" GridType=\"Uniform\">\n", k);
        fprintf(x, "    <Time Value=\"%ld\"/>\n", k);
        fprintf(x, "    <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"%d\"/>\n", n);
        fprintf(x, "    <Geometry GeometryType=\"XY\">\n     <DataItem ItemType=\"HyperSlab\" "
                   "Dimensions=\"%d 2\">\n      <DataItem Dimensions=\"3 3\" Format=\"XML\">%ld 0 0 1 1 1 1 %d 2"
                   "</DataItem>\n      <DataItem Dimensions=\"%ld %d 2\" NumberType=\"Float\" "
                   "Precision=\"8\" Format=\"HDF\">%s:/particles/all/position/value</DataItem>\n"
                   "     </DataItem>\n    </Geometry>\n", n, k, n, nf, n, h5);
        /* 2-vector attributes: lab and non-affine velocity */
        const char *vec[] = {"velocity", "nonaffine_velocity"};
        for (int a = 0; a < 2; a++)
            fprintf(x, "    <Attribute Name=\"%s\" Center=\"Node\" AttributeType=\"Vector\">\n"
                       "     <DataItem ItemType=\"HyperSlab\" Dimensions=\"%d 2\">\n"
                       "      <DataItem Dimensions=\"3 3\" Format=\"XML\">%ld 0 0 1 1 1 1 %d 2</DataItem>\n"
                       "      <DataItem Dimensions=\"%ld %d 2\" NumberType=\"Float\" Precision=\"8\" "
                       "Format=\"HDF\">%s:/particles/all/%s/value</DataItem>\n     </DataItem>\n"
                       "    </Attribute>\n", vec[a], n, k, n, nf, n, h5, vec[a]);
        const char *attr[] = {"frictional", "angle", "angular_velocity", "nonaffine_omega"};
        for (int a = 0; a < 4; a++)
            fprintf(x, "    <Attribute Name=\"%s\" Center=\"Node\">\n     <DataItem ItemType=\"HyperSlab\" "
                       "Dimensions=\"%d\">\n      <DataItem Dimensions=\"3 2\" Format=\"XML\">%ld 0 1 1 1 %d"
                       "</DataItem>\n      <DataItem Dimensions=\"%ld %d\" NumberType=\"Float\" Precision=\"8\" "
                       "Format=\"HDF\">%s:/particles/all/%s/value</DataItem>\n     </DataItem>\n    </Attribute>\n",
                    attr[a], n, k, n, nf, n, h5, attr[a]);
        fprintf(x, "    <Attribute Name=\"radius\" Center=\"Node\">\n     <DataItem Dimensions=\"%d\" "
                   "NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">%s:/particles/all/radius</DataItem>\n"
                   "    </Attribute>\n   </Grid>\n", n, h5);
    }
    fprintf(x, "  </Grid>\n </Domain>\n</Xdmf>\n");
    /* best effort: the XDMF is a viewer's convenience, rebuilt at every commit */
    if (fclose(x) || sj_file_commit(tmp, path, NULL)) unlink(tmp);
}

/* The viewers' files beside the run file, after each publication: the XDMF for ParaView and
 * the 3D H5MD view for MDAnalysis (io/h5md_view.h). Best effort: a failure is a warning, the
 * run file itself is already safe. */
static void write_views(run_ctx *c)
{
    write_xdmf(c);
    sj_status vs = {0};
    if (sj_h5md_view_write(c->store.path, &vs) && !c->view_warned) {
        fprintf(stderr, "shearjam: warning: %s (the run goes on)\n", vs.msg);
        c->view_warned = 1;
    }
}

static void set_status(run_ctx *c, const char *status)
{
    hid_t g = sj_h5_group(c->f, "/observables");
    if (g < 0) return;
    sj_h5_attr_str(g, "status", status);
    H5Gclose(g);
}

/* ---------------------------------------------------------------- checkpoint */

/* The protocol's counters: X(name, lvalue). */
#define RUN_CKPT_SCALARS(X)                                                                      \
    X(phase, c->phase) X(k_out, c->k_out) X(k_snap, c->k_snap) X(k_ckpt, c->k_ckpt)               \
    X(k_prep_out, c->k_prep_out) X(n_prep, c->n_prep)

/* A checkpoint (README "Crash safety"): seal the buffered rows as a segment, write the state
 * with the segment table and the static part to OUT.h5.d/checkpoint.h5 (temporary name, fsync,
 * rename), then publish the run file and its XDMF. A kill between any two of these leaves the
 * previous checkpoint or this one, and a readable run file. */
static int checkpoint(run_ctx *c, sj_status *st)
{
    sj_sim *s = &c->sim;
    int rc = sj_store_seal(&c->store, st);
    if (rc) return rc;
    char path[1200];
    sj_store_checkpoint_path(c->store.path, path, sizeof path);
    sj_ckpt k;
    if ((rc = sj_ckpt_begin(&k, path, st))) return rc;
    if (sj_h5_write_params(&k.f, &s->prm, c->opts->cmdline, NULL)) k.failed = 1;
    sj_sim_ckpt_write(&k, s);
#define X(name, lv) sj_ckpt_put(&k, "run_" #name, (double)(lv));
    RUN_CKPT_SCALARS(X)
#undef X
    sj_ckpt_put_f64(&k, "prep_strain", c->prep_g, (size_t)c->n_prep);
    sj_ckpt_put_f64(&k, "prep_phi_bulk", c->prep_phi, (size_t)c->n_prep);
    sj_ckpt_put_f64(&k, "prep_pb", c->prep_pb, (size_t)c->n_prep);
    sj_ckpt_put(&k, "run_wall_seconds", wall_seconds(c));
    sj_ckpt_put(&k, "store_nseg", c->store.nseg);
    sj_ckpt_put(&k, "store_width", c->store.width);
    sj_ckpt_put(&k, "store_nser", c->store.nser);
    sj_ckpt_put_i64(&k, "store_seg_rows", c->store.seg_rows, (size_t)c->store.nseg * c->store.width);
    /* the static part's image, once: into the checkpoint and into the published run file */
    void *img = NULL;
    size_t len = 0;
    if (sj_store_static_image(&c->store, &img, &len, NULL)) k.failed = 1;
    else sj_ckpt_put_u8(&k, "store_static", img, len);
    if ((rc = sj_ckpt_end(&k, st))) {
        free(img);
        return sj_status_wrap(st, rc, "checkpoint at step %lld", s->step);
    }
    rc = sj_store_publish(&c->store, img, len, st);
    free(img);
    if (rc) return rc;
    write_views(c);
    c->t_ckpt = omp_get_wtime();
    return SJ_OK;
}

/* Keys a restart may not change: they make the system (its size, geometry, packing) or the
 * run file's layout and output schedule that the checkpoint's counters index into. strain_end
 * may grow (the schedule's prefix stays); solver, tolerance, threads, progress, checkpoint
 * keys and the physics may change (the invocation is recorded in /provenance). */
static const char *const restart_fixed[] = {
    "geometry", "n_particles", "H", "phi", "phi_insert", "aspect", "size_ratio", "seed", "init",
    "init_frame", "tile", "mode", "n_bins", "out_dgamma", "out_log_start", "out_log_per_decade",
    "snap_dgamma", "output"};

/* The first key of restart_fixed whose value differs between a and b, or NULL. */
static const char *fixed_changed(const sj_params *a, const sj_params *b)
{
    for (size_t q = 0; q < sizeof restart_fixed / sizeof *restart_fixed; q++)
        for (int k = 0; k < sj_params_count(); k++) {
            const sj_param_info *r = sj_params_row(k);
            if (strcmp(r->key, restart_fixed[q])) continue;
            char va[SJ_STR_MAX + 32], vb[SJ_STR_MAX + 32];
            sj_params_value_text(a, r, va, sizeof va);
            sj_params_value_text(b, r, vb, sizeof vb);
            if (strcmp(va, vb)) return r->key;
        }
    return NULL;
}

/* Continue from OUT.h5.d/checkpoint.h5: parameters (with the --set overrides), state, counters,
 * the run file's segments and static part. */
static int restore(run_ctx *c, const char *file, char **sets, int n_sets, sj_status *st)
{
    sj_sim *s = &c->sim;
    char path[1200];
    sj_store_checkpoint_path(file, path, sizeof path);
    sj_ckpt k;
    if (access(path, R_OK))
        return sj_fail(st, SJ_ERR_INPUT, "%s: no checkpoint %s (a finished run has none)", file,
                       path);
    int rc = sj_ckpt_open(&k, path, st);
    if (rc) return rc;
    void *img = NULL;
    long long *rows = NULL;
    sj_params prm;
    char absent[512];
    if ((rc = sj_h5_read_params(&k.f, &prm, absent, sizeof absent, st))) goto out;
    if (absent[0]) /* a checkpoint of an older version: keys added since take their defaults */
        fprintf(stderr, "shearjam: note: %s has no parameter %s (written before it existed): the "
                "default is used (--set to choose)\n", path, absent);
    const sj_params prm_ckpt = prm;
    for (int q = 0; q < n_sets; q++)
        if ((rc = sj_params_set(&prm, sets[q], st))) goto out;
    if ((rc = sj_params_check(&prm, st))) goto out;
    if (prm.strain_end < prm_ckpt.strain_end) {
        rc = sj_fail(st, SJ_ERR_INPUT, "%s: key 'strain_end' = %g: a restart may extend the run "
                     "(was %g), not shorten it", file, prm.strain_end, prm_ckpt.strain_end);
        goto out;
    }
    const char *fixed = fixed_changed(&prm_ckpt, &prm);
    if (fixed) {
        rc = sj_fail(st, SJ_ERR_INPUT, "%s: key '%s' cannot change at a restart (it defines the "
                     "system or the run file of the checkpoint)", file, fixed);
        goto out;
    }
    /* the run continues into the file it was writing, wherever it was started from */
    snprintf(prm.output, sizeof prm.output, "%s", file);
    memset(s, 0, sizeof *s);
    s->prm = prm;
    sj_sim_derive(s);
    if ((rc = sj_sim_ckpt_read(&k, s, st))) goto out;
    double v, nseg, width, nser;
#define X(name, lv)                                                                              \
    if (sj_ckpt_get(&k, "run_" #name, &v) ||                                                     \
        !sj_ckpt_whole(v, 0, sizeof(lv) < 8 ? 2147483647.0 : 1e15))                             \
        goto missing;                                                                            \
    lv = (__typeof__(lv))v;
    RUN_CKPT_SCALARS(X)
#undef X
    if (c->phase > 1 || sj_ckpt_len(&k, "prep_strain") != c->n_prep) goto missing;
    c->cap_prep = c->n_prep + 64;
    c->prep_g = malloc((size_t)c->cap_prep * sizeof(double));
    c->prep_phi = malloc((size_t)c->cap_prep * sizeof(double));
    c->prep_pb = malloc((size_t)c->cap_prep * sizeof(double));
    if (!c->prep_g || !c->prep_phi || !c->prep_pb) {
        rc = sj_fail(st, SJ_ERR_NOMEM, "out of memory for the preparation series");
        goto out;
    }
    if (sj_ckpt_get_f64(&k, "prep_strain", c->prep_g, (size_t)c->n_prep) ||
        sj_ckpt_get_f64(&k, "prep_phi_bulk", c->prep_phi, (size_t)c->n_prep) ||
        sj_ckpt_get_f64(&k, "prep_pb", c->prep_pb, (size_t)c->n_prep) ||
        sj_ckpt_get(&k, "run_wall_seconds", &c->wall0) || !(c->wall0 >= 0.0 && c->wall0 < 1e12) ||
        sj_ckpt_get(&k, "store_nseg", &nseg) || sj_ckpt_get(&k, "store_width", &width) ||
        sj_ckpt_get(&k, "store_nser", &nser))
        goto missing;
    /* the segment table: whole counts, at most 10^6 segments of 10^4 series */
    if (!sj_ckpt_whole(nseg, 0, 1e6) || !sj_ckpt_whole(nser, 0, 1e4) || !(width == 0 || width == nser))
        goto missing;
    long long ns = sj_ckpt_len(&k, "store_static");
    size_t nrows = (size_t)nseg * (size_t)width;
    if (ns <= 0 || ns > (1LL << 31) || sj_ckpt_len(&k, "store_seg_rows") != (long long)nrows) goto missing;
    img = malloc((size_t)(ns > 0 ? ns : 1));
    rows = malloc((nrows + 1) * sizeof(long long));
    if (!img || !rows) {
        rc = sj_fail(st, SJ_ERR_NOMEM, "out of memory for the checkpoint's segment table");
        goto out;
    }
    if (ns <= 0 || sj_ckpt_get_u8(&k, "store_static", img, (size_t)ns) ||
        sj_ckpt_get_i64(&k, "store_seg_rows", rows, nrows))
        goto missing;
    for (size_t q = 0; q < nrows; q++)
        if (rows[q] < 0 || rows[q] > (1LL << 40)) goto missing;
    if ((rc = sj_store_resume(&c->store, file, img, (size_t)ns, (int)nseg, (int)width, rows, st)))
        goto out;
    c->f = sj_store_static(&c->store);
    c->transient = strcmp(prm.mode, "transient") == 0;
    if ((rc = register_series(c, st))) goto out;
    if ((rc = sj_store_check_resume(&c->store, (int)nser, st))) goto out;
    /* the effective parameters, and this invocation with its overrides */
    char over[2048] = "";
    for (int q = 0; q < n_sets; q++) {
        size_t l = strlen(over);
        snprintf(over + l, sizeof over - l, "%s%s", q ? " " : "", sets[q]);
    }
    if ((rc = sj_h5_write_param_table(c->f, &prm, st))) goto out;
    rc = sj_h5_add_invocation(c->f, "restart", c->opts->cmdline, over, st);
    goto out;
missing:
    rc = sj_fail(st, SJ_ERR_INPUT, "%s: incomplete checkpoint", path);
out:
    free(img);
    free(rows);
    sj_ckpt_close(&k);
    return rc;
}

int sj_run_restore_check(const char *file, sj_status *st)
{
    run_ctx *c = calloc(1, sizeof *c);
    if (!c) return sj_fail(st, SJ_ERR_NOMEM, "out of memory");
    sj_run_opts o = {NULL, file, 0, 1};
    c->opts = &o;
    c->store.stat.file = -1;
    int rc = restore(c, file, NULL, 0, st);
    sj_store_free(&c->store);
    free(c->prep_g);
    free(c->prep_phi);
    free(c->prep_pb);
    sj_sim_free(&c->sim);
    free(c);
    return rc;
}

/* ---------------------------------------------------------------- schedule and progress */

static int build_schedule(run_ctx *c, sj_status *st)
{
    const sj_params *p = &c->sim.prm;
    long cap = (long)(p->strain_end / p->out_dgamma) + 8 + 20L * p->out_log_per_decade;
    c->sched = malloc((size_t)cap * sizeof(double));
    if (!c->sched)
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for an output schedule of %ld strains",
                       cap);
    long n = 0;
    c->sched[n++] = 0.0;
    double g = 0.0;
    if (c->transient) {
        for (int k = 0;; k++) {
            double gl = p->out_log_start * pow(10.0, (double)k / p->out_log_per_decade);
            if (gl >= p->strain_end || gl - g > p->out_dgamma || n >= cap - 2) break;
            c->sched[n++] = g = gl;
        }
    }
    for (long m = 1;; m++) {
        double gr = g + m * p->out_dgamma;
        if (gr > p->strain_end * (1.0 + 1e-12) || n >= cap - 1) break;
        c->sched[n++] = gr;
    }
    if (c->sched[n - 1] < p->strain_end * (1.0 - 1e-12)) c->sched[n++] = p->strain_end;
    c->nsched = n;
    return SJ_OK;
}

/* Progress on stderr: on a terminal one line rewritten every 2 s; else (a log file, a batch
 * job) one newline-terminated line every progress_interval seconds. Rates are over the interval
 * since the last line; force: a last line now (the end of a phase). */
static void progress(run_ctx *c, double target, int force)
{
    if (!c->sim.prm.progress) return;
    const double now = omp_get_wtime(), every = c->tty ? 2.0 : c->sim.prm.progress_interval;
    if (!force && now - c->t_progress < every) return;
    const sj_sim *s = &c->sim;
    const double dtw = fmax(now - c->t_progress, 1e-9);
    double dg = s->strain - c->strain_progress;
    if (dg < 0.0) dg = s->strain; /* the main phase restarted the strain at 0 */
    const double rate = (double)(s->step_total - c->step_progress) / dtw, grate = dg / dtw;
    const double eta = grate > 0.0 ? fmax(0.0, target - s->strain) / grate : 0.0;
    c->t_progress = now;
    c->step_progress = s->step_total;
    c->strain_progress = s->strain;
    if (c->tty) {
        fprintf(stderr, "\r[%s] strain %.4g / %.4g  steps %lld  %.0f steps/s  dt %.3g  ETA %.0f s   ",
                c->phase ? "main" : "prep", s->strain, target, s->step, rate, s->dt, eta);
        if (force) fputc('\n', stderr);
    } else {
        fprintf(stderr, "[%s] strain %.4g / %.4g  steps %lld  %.0f steps/s  dt %.3g  ETA %.0f s  "
                "wall %.0f s\n", c->phase ? "main" : "prep", s->strain, target, s->step, rate,
                s->dt, eta, wall_seconds(c));
    }
}

static int near(double a, double b) { return a >= b - 1e-10 * fmax(fabs(b), 1e-4) - 1e-14; }

/* The preparation is steady (docs/physics.md §8) when, over the last two windows of prep_window
 * strain, the mean phi_bulk changed by less than prep_tol phi_bulk (the bulk has stopped
 * compacting or dilating) and the last window's mean P_bottom / P_ext is within prep_ptol of 1
 * (no Darcy back-flow left: a thick layer that still compacts carries a pressure gradient). */
static int prep_steady(const run_ctx *c)
{
    const sj_params *p = &c->sim.prm;
    double g = c->sim.strain, w = p->prep_window;
    if (g < p->prep_strain_min || g < 2.0 * w) return 0;
    double s1 = 0, s2 = 0, pb = 0;
    long n1 = 0, n2 = 0;
    for (long k = 0; k < c->n_prep; k++) {
        if (c->prep_g[k] > g - w) { s1 += c->prep_phi[k]; pb += c->prep_pb[k]; n1++; }
        else if (c->prep_g[k] > g - 2 * w) { s2 += c->prep_phi[k]; n2++; }
    }
    if (n1 < 2 || n2 < 2) return 0;
    return fabs(s1 / n1 - s2 / n2) < p->prep_tol * (s1 / n1) && fabs(pb / n1 - 1.0) < p->prep_ptol;
}

/* threads = auto: below this many mobile particles a second thread is not faster (measured on
 * the 2-core machine, 2026-12-17, bench_step Lees-Edwards, ms per step 1 / 2 threads: N = 2000
 * frictionless 2.51 / 2.27, frictional 4.41 / 4.66; N = 5000 9.18 / 7.58 and 15.5 / 12.8). */
#define SJ_AUTO_THREADS_MIN 5000

/* The thread count of a run: the key's number, or for auto OMP_NUM_THREADS when it is set (a job
 * script's choice), else 1 below SJ_AUTO_THREADS_MIN mobile particles and all cores above. */
static int run_threads(const sj_params *p, int n_mob)
{
    if (strcmp(p->threads, "auto") != 0) return atoi(p->threads);
    const char *env = getenv("OMP_NUM_THREADS");
    if (env && atoi(env) > 0) return atoi(env);
    return n_mob < SJ_AUTO_THREADS_MIN ? 1 : omp_get_num_procs();
}

/* ---------------------------------------------------------------- phases */

static double next_output(const run_ctx *c)
{
    if (c->phase == 1) return c->k_out < c->nsched ? c->sched[c->k_out] : INFINITY;
    return c->k_prep_out * c->sim.prm.out_dgamma;
}

/* The step observer (sj_sim_step): outputs of the solved state, the end of the phase, and the
 * step cap that lands on the next output or snapshot strain. */
static int observe(void *vc, sj_sim *s, double *dt_cap, sj_status *st)
{
    run_ctx *c = vc;
    const sj_params *p = &s->prm;
    int main_phase = c->phase == 1;
    double target = main_phase ? p->strain_end : p->prep_strain_max;
    /* a PCG fallback is named once per reason (all are counted and named in the outputs) */
    if (s->fallback_reason && s->fallback_reason < 32 && !(c->fb_seen & (1u << s->fallback_reason))) {
        c->fb_seen |= 1u << s->fallback_reason;
        fprintf(stderr, "shearjam: step %lld (strain %.6g): PCG fell back to CHOLMOD: %s (reason %d: "
                "%s; every fallback is in /observables/solver_fallbacks and "
                "solver_fallback_reason)\n", s->step, s->strain,
                sj_fallback_name(s->fallback_reason), s->fallback_reason, s->fallback_detail.msg);
    }
    double next = next_output(c);
    int rc;
    if (near(s->strain, next)) {
        sj_measure(s, &c->meas);
        c->meas.wall_time = wall_seconds(c);
        if ((rc = obs_append(c, main_phase ? &c->main : &c->prep, st))) goto io;
        if (main_phase) c->k_out++;
        else {
            c->k_prep_out++;
            if (c->n_prep == c->cap_prep) {
                c->cap_prep = 2 * c->cap_prep + 64;
                double *g = realloc(c->prep_g, (size_t)c->cap_prep * sizeof(double));
                if (g) c->prep_g = g;
                double *f = realloc(c->prep_phi, (size_t)c->cap_prep * sizeof(double));
                if (f) c->prep_phi = f;
                double *b = realloc(c->prep_pb, (size_t)c->cap_prep * sizeof(double));
                if (b) c->prep_pb = b;
                if (!g || !f || !b)
                    return sj_fail(st, SJ_ERR_NOMEM, "out of memory for %ld preparation rows",
                                   c->cap_prep);
            }
            c->prep_g[c->n_prep] = s->strain;
            c->prep_phi[c->n_prep] = c->meas.phi_bulk;
            c->prep_pb[c->n_prep++] = s->P_ext > 0.0 ? c->meas.P_bottom / s->P_ext : 1.0;
            if (prep_steady(c)) return SJ_STOPPED;
        }
        next = next_output(c);
    }
    if (main_phase && near(s->strain, c->k_snap * p->snap_dgamma))
        if ((rc = snapshot(c, st))) goto io;
    if (near(s->strain, target)) return SJ_STOPPED;
    double cap = (isfinite(next) && s->gdot > 0) ? (next - s->strain) / s->gdot : INFINITY;
    if (main_phase) {
        double gs = c->k_snap * p->snap_dgamma;
        if (gs > s->strain && s->gdot > 0) cap = fmin(cap, (gs - s->strain) / s->gdot);
    }
    *dt_cap = fmin(*dt_cap, cap > 0 ? cap : INFINITY);
    return SJ_OK;
io:
    return sj_status_wrap(st, rc, "%s: output at step %lld", c->store.path, s->step);
}

static int run_phase(run_ctx *c, sj_status *st)
{
    sj_sim *s = &c->sim;
    const sj_params *p = &s->prm;
    double target = c->phase == 1 ? p->strain_end : p->prep_strain_max;
    for (;;) {
        int rc = sj_sim_step(s, INFINITY, observe, c, st);
        if (rc == SJ_STOPPED) break;
        if (rc) return rc;
        /* checkpoints: every checkpoint_dgamma of strain, every checkpoint_seconds of wall time,
         * and on SIGINT / SIGTERM (then the run stops) */
        int by_strain = p->checkpoint_dgamma > 0 && near(s->strain, c->k_ckpt * p->checkpoint_dgamma) &&
                        !near(s->strain, target);
        int by_time = p->checkpoint_seconds > 0 && omp_get_wtime() - c->t_ckpt >= p->checkpoint_seconds;
        if (by_strain || by_time || stop_signal) {
            if (by_strain) {
                c->k_ckpt = (long)floor(s->strain / p->checkpoint_dgamma + 1e-9) + 1;
                c->n_ckpt_strain++;
            }
            if (stop_signal) {
                char why[128];
                snprintf(why, sizeof why, "interrupted by %s after a checkpoint",
                         stop_signal == SIGINT ? "SIGINT" : "SIGTERM");
                set_status(c, why);
            }
            if ((rc = checkpoint(c, st))) return rc;
            if (stop_signal) return SJ_STOP_SIGNAL;
            if (by_strain && c->opts->abort_after_checkpoint > 0 &&
                c->n_ckpt_strain >= c->opts->abort_after_checkpoint)
                return SJ_STOP_ABORTED;
        }
        progress(c, target, 0);
    }
    progress(c, target, 1);
    return SJ_OK;
}

/* averages of the main series over strain >= steady_from * strain_end, from the finished file */
static void steady_averages(run_ctx *c, sj_h5 *f)
{
    const sj_params *p = &c->sim.prm;
    long n = (long)sj_store_rows(&c->store, c->main.s[OBS_strain]);
    if (n < 1) return;
    double *g = malloc((size_t)n * sizeof(double)), *v = malloc((size_t)n * sizeof(double));
    if (!g || !v) { free(g); free(v); return; }
    sj_h5_read_doubles(f, "/observables/strain/value", g, (size_t)n, NULL);
    hid_t grp = sj_h5_group(f, "/observables/steady");
    const char *names[] = {"phi", "phi_bulk", "mu", "tau", "tau_layer", "P_mean", "P_bottom", "frictional_fraction",
                           "contacts_per_particle"};
    const int walls = c->sim.box.kind == SJ_GEOM_WALLS;
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++) {
        /* Lees-Edwards has no walls: no bottom-wall pressure, no wall margin */
        if (!walls && (!strcmp(names[k], "P_bottom") || !strcmp(names[k], "phi_bulk"))) continue;
        char path[128];
        snprintf(path, sizeof path, "/observables/%s/value", names[k]);
        sj_h5_read_doubles(f, path, v, (size_t)n, NULL);
        double sum = 0, sum2 = 0;
        long m = 0;
        for (long i = 0; i < n; i++)
            if (g[i] >= p->steady_from * p->strain_end) { sum += v[i]; sum2 += v[i] * v[i]; m++; }
        double mean = m ? sum / m : NAN, sd = m > 1 ? sqrt(fmax(0, sum2 / m - mean * mean)) : NAN;
        sj_h5_attr_double(grp, names[k], mean);
        char sdn[64];
        snprintf(sdn, sizeof sdn, "%s_std", names[k]);
        sj_h5_attr_double(grp, sdn, sd);
        if (!c->opts->quiet) printf("steady %-22s %.6g  (std %.3g, %ld samples)\n", names[k], mean, sd, m);
    }
    H5Gclose(grp);
    free(g);
    free(v);
}

/* ---------------------------------------------------------------- mode = solve */

/* An int dataset [n] with a unit attribute (sj_h5_write_int_array writes none). */
static int write_ints_unit(sj_h5 *f, const char *path, const int *v, hsize_t n, const char *unit,
                           sj_status *st)
{
    int rc = sj_h5_write_int_array(f, path, v, 1, &n, st);
    if (rc) return rc;
    hid_t d = H5Dopen2(f->file, path, H5P_DEFAULT);
    rc = d < 0 ? SJ_ERR_IO : sj_h5_attr_str(d, "unit", unit);
    if (d >= 0) H5Dclose(d);
    return rc ? sj_fail(st, rc, "%s: cannot write the unit of %s", f->path, path) : SJ_OK;
}

/* A [2, 2] stress dataset with its unit and definition. */
static int write_stress(sj_h5 *f, const char *name, const double sg[4], const char *definition,
                        sj_status *st)
{
    char path[128];
    snprintf(path, sizeof path, "/solve/stress/%s", name);
    hsize_t d2[2] = {2, 2};
    int rc = sj_h5_write_array(f, path, sg, 2, d2, "F_u/a", st);
    if (rc) return rc;
    hid_t d = H5Dopen2(f->file, path, H5P_DEFAULT);
    rc = d < 0 ? SJ_ERR_IO : sj_h5_attr_str(d, "definition", definition);
    if (d >= 0) H5Dclose(d);
    return rc ? sj_fail(st, rc, "%s: cannot write the definition of %s", f->path, path) : SJ_OK;
}



/* /solve/pairs: every interacting pair (h < h_cut), ordered by (id_i, id_j) with id_i < id_j;
 * the normal points from i to j and the forces act on i (on j: minus them). */
static int write_solve_pairs(run_ctx *c, sj_status *st)
{
    sj_sim *s = &c->sim;
    const sj_pairs *pl = &s->pl;
    const int *id = s->p.id;
    int m = 0;
    for (int q = 0; q < pl->np; q++) m += pl->h[q] < s->prm.h_cut;
    size_t cnt = (size_t)(m ? m : 1);
    int *ord = malloc(cnt * sizeof(int)), *ii = malloc(cnt * sizeof(int)), *jj = malloc(cnt * sizeof(int));
    int *cst = malloc(cnt * sizeof(int)), *key_start = calloc((size_t)s->p.n + 1, sizeof(int));
    double *h = malloc(cnt * sizeof(double)), *dist = malloc(cnt * sizeof(double));
    double *nrm = malloc(2 * cnt * sizeof(double)), *ft = malloc(2 * cnt * sizeof(double));
    double *fs = malloc(2 * cnt * sizeof(double));
    int rc = SJ_OK;
    if (!ord || !ii || !jj || !cst || !key_start || !h || !dist || !nrm || !ft || !fs)
        rc = sj_fail(st, SJ_ERR_NOMEM, "out of memory for the table of %d pairs", m);
    if (!rc) {
        /* counting sort on the smaller id, then insertion sort of each (short) row on the other */
        for (int q = 0; q < pl->np; q++) {
            if (pl->h[q] >= s->prm.h_cut) continue;
            int a = id[pl->i[q]], b = id[pl->j[q]];
            key_start[(a < b ? a : b) + 1]++;
        }
        for (int k = 0; k < s->p.n; k++) key_start[k + 1] += key_start[k];
        for (int q = 0; q < pl->np; q++) {
            if (pl->h[q] >= s->prm.h_cut) continue;
            int a = id[pl->i[q]], b = id[pl->j[q]];
            ord[key_start[a < b ? a : b]++] = q;
        }
        for (int r = 0; r < m; r++) {
            int q = ord[r], flip = id[pl->i[q]] > id[pl->j[q]];
            double sg = flip ? -1.0 : 1.0;
            ii[r] = flip ? id[pl->j[q]] : id[pl->i[q]];
            jj[r] = flip ? id[pl->i[q]] : id[pl->j[q]];
            cst[r] = s->w.pst[q];
            h[r] = pl->h[q];
            dist[r] = pl->dist[q];
            nrm[2 * r] = sg * pl->nx[q];
            nrm[2 * r + 1] = sg * pl->ny[q];
            /* the force on the listed i: on the memory j it is minus the force on memory i */
            ft[2 * r] = sg * s->w.pf[2 * q];
            ft[2 * r + 1] = sg * s->w.pf[2 * q + 1];
            fs[2 * r] = sg * s->w.pfs[2 * q];
            fs[2 * r + 1] = sg * s->w.pfs[2 * q + 1];
        }
        for (int r = 1; r < m; r++) { /* rows of equal i are contiguous: sort them on j */
            int k = r;
            while (k > 0 && ii[k - 1] == ii[k] && jj[k - 1] > jj[k]) {
#define SWAP(T, A, x, y) do { T t_ = A[x]; A[x] = A[y]; A[y] = t_; } while (0)
                SWAP(int, ii, k, k - 1); SWAP(int, jj, k, k - 1); SWAP(int, cst, k, k - 1);
                SWAP(double, h, k, k - 1); SWAP(double, dist, k, k - 1);
                for (int e = 0; e < 2; e++) {
                    SWAP(double, nrm, 2 * k + e, 2 * k - 2 + e);
                    SWAP(double, ft, 2 * k + e, 2 * k - 2 + e);
                    SWAP(double, fs, 2 * k + e, 2 * k - 2 + e);
                }
#undef SWAP
                k--;
            }
        }
        hsize_t n1 = (hsize_t)m, d2[2] = {(hsize_t)m, 2};
        sj_h5 *f = c->f;
        rc = write_ints_unit(f, "/solve/pairs/i", ii, n1, "1", st);
        if (!rc) rc = write_ints_unit(f, "/solve/pairs/j", jj, n1, "1", st);
        if (!rc) rc = write_ints_unit(f, "/solve/pairs/contact_state", cst, n1, "1", st);
        if (!rc) rc = sj_h5_write_array(f, "/solve/pairs/h", h, 1, &n1, "1", st);
        if (!rc) rc = sj_h5_write_array(f, "/solve/pairs/dist", dist, 1, &n1, "a", st);
        if (!rc) rc = sj_h5_write_array(f, "/solve/pairs/normal", nrm, 2, d2, "1", st);
        if (!rc) rc = sj_h5_write_array(f, "/solve/pairs/force_total", ft, 2, d2, "F_u", st);
        if (!rc) rc = sj_h5_write_array(f, "/solve/pairs/force_spring", fs, 2, d2, "F_u", st);
        hid_t g = rc ? -1 : sj_h5_group(f, "/solve/pairs");
        if (!rc && g < 0) rc = sj_fail(st, SJ_ERR_IO, "%s: cannot create /solve/pairs", f->path);
        if (g >= 0) {
            sj_h5_attr_str(g, "description",
                           "interacting pairs (h < h_cut) by (i, j), ids, i < j; normal n from i to "
                           "j; h = 2 (dist - a_i - a_j) / (a_i + a_j); force_total = springs + "
                           "lubrication (h > 0) or dashpot (h <= 0) on i, force_spring = the "
                           "contact springs on i (on j: minus); contact_state 0 none, 1 "
                           "frictionless, 2 stick, 3 slide");
            H5Gclose(g);
        }
    }
    free(ord); free(ii); free(jj); free(cst); free(key_start);
    free(h); free(dist); free(nrm); free(ft); free(fs);
    return rc;
}

/* /solve/stress: the 2x2 stress tensors sigma[a][b] (row a: component of r, column b: of f), per
 * unit area A = l_x * gap (sim/measure.h convention, sigma = (1/A) sum_pairs r (x) f with r =
 * r_j - r_i and f the force on i), split by origin, and the drag moment
 *   sigma_drag = -(1/A) sum_k (r_k - r_ref) (x) F_drag,k,  F_drag,k = -a_k (v_k - v_inf,k)
 * over every particle (V' = nonaffine_velocity: zero for the bottom wall, (0, v_y) for the top
 * wall), r_ref the box centre (l_x / 2, gap / 2). The rotational drag (a torque) is not in it.
 * (docs/physics.md §7) */
static int write_solve_stress(run_ctx *c, sj_status *st)
{
    const sj_sim *s = &c->sim;
    const sj_pairs *pl = &s->pl;
    const sj_particles *p = &s->p;
    double A = sj_sim_area(s), sc[4] = {0}, sl[4] = {0}, sd[4] = {0}, sp[4] = {0}, sg[4] = {0};
    for (int q = 0; q < pl->np; q++) {
        double r[2] = {pl->dist[q] * pl->nx[q], pl->dist[q] * pl->ny[q]};
        const double *ft = s->w.pf + 2 * q, *fs = s->w.pfs + 2 * q;
        double *hyd = pl->h[q] > 0.0 ? sl : sd;
        for (int a = 0; a < 2; a++)
            for (int b = 0; b < 2; b++) {
                sc[2 * a + b] += r[a] * fs[b] / A;
                hyd[2 * a + b] += r[a] * (ft[b] - fs[b]) / A;
            }
    }
    double ref[2] = {0.5 * s->box.lx, s->box.kind == SJ_GEOM_WALLS
                                          ? 0.5 * (s->box.y_bot + s->box.y_top) : 0.5 * s->box.ly};
    for (int k = 0; k < p->n; k++) {
        double u[2], w, r[2] = {p->x[k] - ref[0], p->y[k] - ref[1]};
        nonaffine(s, k, u, &w);
        for (int a = 0; a < 2; a++)
            for (int b = 0; b < 2; b++) sg[2 * a + b] -= r[a] * (-p->a[k] * u[b]) / A;
    }
    for (int k = 0; k < 4; k++) sp[k] = sc[k] + sl[k] + sd[k];
    sj_h5 *f = (sj_h5 *)c->f;
    int rc = write_stress(f, "contact", sc, "(1/A) sum_pairs r (x) f_spring (Cundall-Strack springs)", st);
    if (!rc)
        rc = write_stress(f, "lubrication", sl, "(1/A) sum_{pairs, h > 0} r (x) (f_total - f_spring)", st);
    if (!rc)
        rc = write_stress(f, "dashpot", sd, "(1/A) sum_{pairs, h <= 0} r (x) (f_total - f_spring)", st);
    if (!rc)
        rc = write_stress(f, "pairs", sp, "contact + lubrication + dashpot = (1/A) sum_pairs r (x) "
                          "f_total", st);
    if (!rc)
        rc = write_stress(f, "drag", sg, "-(1/A) sum_k (r_k - r_ref) (x) F_drag,k, F_drag,k = -a_k "
                          "(v_k - v_inf,k), r_ref = box centre", st);
    if (rc) return rc;
    hid_t g = sj_h5_group(f, "/solve/stress");
    if (g < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create /solve/stress", f->path);
    sj_h5_attr_str(g, "convention", "sigma[a][b] = (1/A) sum r_a f_b, r = r_j - r_i, f the force on i "
                                    "(sim/measure.h); P = -sigma_yy, tau = (sigma_xy + sigma_yx) / 2");
    sj_h5_attr_double(g, "area", A);
    sj_h5_attr_doubles(g, "r_ref", ref, 2);
    H5Gclose(g);
    return SJ_OK;
}

/* mode = solve: one resistance solve of the initial configuration (packing or init) at the
 * steady rate (walls: J at P_hat, Lees–Edwards: rate), written as one row of /observables, one
 * particle frame with the non-affine velocities, the pair table, the stress split and the
 * solver statistics (/solve); docs/physics.md §5, §8. */
static int run_solve_mode(run_ctx *c, sj_status *st)
{
    sj_sim *s = &c->sim;
    const sj_params *p = &s->prm;
    /* the rate is the steady one already: sj_sim_set_initial_rate at set-up */
    int rc = sj_sim_solve(s, st);
    if (rc) return rc;
    sj_measure(s, &c->meas);
    c->meas.wall_time = wall_seconds(c);
    if ((rc = obs_append(c, &c->main, st)) || (rc = snapshot(c, st)) ||
        (rc = write_solve_pairs(c, st)) || (rc = write_solve_stress(c, st)))
        return sj_status_wrap(st, rc, "mode = solve");
    hid_t g = sj_h5_group(c->f, "/solve");
    if (g < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create /solve", c->f->path);
    sj_h5_attr_str(g, "solver", p->solver);
    sj_h5_attr_str(g, "solver_path", s->solve_path == SJ_PATH_PCG ? "pcg" : "cholmod");
    sj_h5_attr_int(g, "solver_iterations", s->solve_iters);
    sj_h5_attr_double(g, "solver_residual", s->solve_resid);
    sj_h5_attr_double(g, "solve_seconds", s->solve_seconds);
    sj_h5_attr_int(g, "solver_fallbacks", s->n_fallback);
    sj_h5_attr_double(g, "gdot", s->gdot);
    sj_h5_attr_double(g, "P_ext", s->P_ext);
    sj_h5_attr_double(g, "wall_velocity", s->box.vy_top);
    sj_h5_attr_str(g, "units", "gdot 1/t0, P_ext F_u/a, wall_velocity a/t0, solve_seconds s, "
                               "the rest 1");
    H5Gclose(g);
    if (!c->opts->quiet)
        printf("solve: %s path, %d iterations, relative residual %.3g, %.3g s, %ld fallbacks; "
               "gdot %.6g, tau %.6g, P_mean %.6g\n", s->solve_path == SJ_PATH_PCG ? "pcg" : "cholmod",
               s->solve_iters, s->solve_resid, s->solve_seconds, s->n_fallback, s->gdot,
               c->meas.tau, c->meas.P_mean);
    return SJ_OK;
}

/* The first values of P_bottom in the finished file: the 0+ response after the step. */
static void p_bottom_0plus(run_ctx *c, sj_h5 *f)
{
    if (sj_store_rows(&c->store, c->main.s[OBS_P_bottom]) < 2) return;
    double v2[2];
    hid_t d = H5Dopen2(f->file, "/observables/P_bottom/value", H5P_DEFAULT);
    if (d < 0) return;
    hid_t fs = H5Dget_space(d);
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, (hsize_t[]){0}, NULL, (hsize_t[]){2}, NULL);
    hid_t ms = H5Screate_simple(1, (hsize_t[]){2}, NULL);
    herr_t hr = H5Dread(d, H5T_NATIVE_DOUBLE, ms, fs, H5P_DEFAULT, v2);
    H5Sclose(ms);
    H5Sclose(fs);
    H5Dclose(d);
    if (hr < 0) return;
    hid_t g = sj_h5_group(f, "/observables");
    sj_h5_attr_double(g, "P_bottom_0plus", v2[1]);
    H5Gclose(g);
    if (!c->opts->quiet)
        printf("P_bottom(0+) / P_rep = %.6g at strain %.3g\n", sj_units_P_hat(v2[1], c->sim.prm.f_rep),
               c->sched[1]);
}

/* A new run: the packing (or system.init), the static part of the run file, the series. */
static int setup_new(run_ctx *c, const sj_params *prm_in, sj_status *st)
{
    sj_sim *s = &c->sim;
    int rc = sj_sim_init(s, prm_in, st);
    if (rc) return rc;
    if (prm_in->init[0] && !c->opts->quiet)
        printf("init: %s: %d mobile and %d wall particles (system.n_particles ignored)\n",
               prm_in->init, s->p.n_mob, s->p.n - s->p.n_mob);
    if (s->init_pieces && !c->opts->quiet)
        printf("init: restacked to wall gap %g in %d pieces; largest seam overlap left -h = %.3g\n",
               prm_in->init_height, s->init_pieces, s->init_worst);
    if ((rc = sj_store_create(&c->store, prm_in->output, st))) return rc;
    c->f = sj_store_static(&c->store);
    const sj_params *p = &s->prm;
    c->transient = strcmp(p->mode, "transient") == 0;
    /* s->prm: n_particles of an init file */
    if ((rc = sj_h5_write_params(c->f, p, c->opts->cmdline, st))) return rc;
    if ((rc = sj_h5_add_invocation(c->f, "new", c->opts->cmdline, "", st))) return rc;
    hid_t g = sj_h5_group(c->f, "/observables");
    if (g < 0) return sj_fail(st, SJ_ERR_IO, "%s: cannot create /observables", p->output);
    sj_h5_attr_str(g, "source", "dem");
    /* the stress scales of docs/physics.md §2, for the plotting tools */
    sj_h5_attr_double(g, "P_rep", sj_units_P_rep(p->f_rep));
    sj_h5_attr_double(g, "P_ext", s->P_ext);
    sj_h5_attr_str(g, "status", "running");
    H5Gclose(g);
    if ((rc = particles_static(c, st)) || (rc = register_series(c, st))) return rc;
    c->phase = c->transient ? 0 : 1;
    c->k_ckpt = 1;
    c->k_prep_out = (long)floor(s->strain / p->out_dgamma + 1e-9);
    return SJ_OK;
}

/* The friction coefficient of the current phase: prep_mu_p (when not negative) in a transient
 * run's preparation, mu_p otherwise (docs/physics.md §8, a preparation on stiffer springs). */
static void phase_friction(run_ctx *c)
{
    sj_sim *s = &c->sim;
    const sj_params *p = &s->prm;
    s->cp.mu_p = c->transient && c->phase == 0 && p->prep_mu_p >= 0.0 ? p->prep_mu_p : p->mu_p;
}

/* The preparation has ended: its summary, then the step J_i -> J_f at strain 0. */
static void start_main_phase(run_ctx *c)
{
    sj_sim *s = &c->sim;
    hid_t gp = sj_h5_group(c->f, "/observables/prep");
    sj_h5_attr_double(gp, "strain_reached", s->strain);
    sj_h5_attr_int(gp, "steady", prep_steady(c));
    H5Gclose(gp);
    sj_sim_set_J(s, s->prm.J_f);
    s->strain = 0.0;
    s->time = 0.0;
    s->step = 0;
    c->phase = 1;
    c->k_ckpt = 1;
    phase_friction(c);
}

int sj_run(const sj_params *prm_in, const sj_run_opts *o, char **sets, int n_sets, sj_status *st)
{
    run_ctx *c = calloc(1, sizeof *c);
    if (!c) return sj_fail(st, SJ_ERR_NOMEM, "out of memory");
    c->opts = o;
    c->store.stat.file = -1;
    sj_sim *s = &c->sim;
    stop_signal = 0;
    struct sigaction sa, old_int, old_term;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    int live = 0; /* the run file exists and its store is complete */
    int rc = o->restart ? restore(c, o->restart, sets, n_sets, st)
                        : setup_new(c, prm_in, st);
    if (rc) goto done;
    live = 1;
    phase_friction(c);
    if (o->restart) set_status(c, "running");
    const sj_params *p = &s->prm;
    int solve = strcmp(p->mode, "solve") == 0;
    if ((rc = sj_meas_alloc(&c->meas, p->n_bins, st)) || (rc = build_schedule(c, st))) goto done;
    omp_set_num_threads(run_threads(p, s->p.n_mob));
    c->t_start = c->t_ckpt = c->t_progress = omp_get_wtime();
    c->step_progress = s->step_total;
    c->strain_progress = s->strain;
    c->tty = isatty(fileno(stderr));
    /* a first checkpoint at once: the packing is restartable, the run file exists */
    if (!o->restart && !solve && (rc = checkpoint(c, st))) goto done;
    if (!solve && c->transient && c->phase == 0) {
        if ((rc = run_phase(c, st))) goto done;
        start_main_phase(c);
    }
    rc = solve ? run_solve_mode(c, st) : run_phase(c, st);
    if (rc) goto done;
    /* finished: one self-contained file */
    set_status(c, "complete");
    sj_h5 out;
    if ((rc = sj_store_finish_begin(&c->store, &out, st))) goto done;
    if (!solve && !c->transient) steady_averages(c, &out);
    else if (c->transient) p_bottom_0plus(c, &out);
    if ((rc = sj_store_finish_end(&c->store, &out, st))) goto done;
    write_views(c);
    live = 0;
done:
    if (live && rc != SJ_STOP_ABORTED && rc != SJ_STOP_SIGNAL) {
        /* a failure: what was measured up to it is published with the reason (the checkpoint
         * stays the last good one: its segment table does not list this last segment) */
        char why[sizeof st->msg + 16];
        snprintf(why, sizeof why, "failed: %s", st ? st->msg : sj_code_name(rc));
        set_status(c, why);
        if (!sj_store_seal(&c->store, NULL) && !sj_store_publish(&c->store, NULL, 0, NULL))
            write_views(c);
    }
    if (rc == SJ_STOP_SIGNAL)
        sj_fail(st, rc, "%s at step %lld (strain %.6g, %s phase): checkpoint written; continue "
                "with: shearjam run --restart %s", stop_signal == SIGINT ? "SIGINT" : "SIGTERM",
                s->step, s->strain, c->phase ? "main" : "preparation", c->store.path);
    if (!o->quiet && rc == SJ_OK)
        printf("done: %lld steps, %d list rebuilds, %.2f s wall, output %s\n", s->step_total,
               s->n_rebuild, omp_get_wtime() - c->t_start, s->prm.output);
    sigaction(SIGINT, &old_int, NULL);
    sigaction(SIGTERM, &old_term, NULL);
    sj_store_free(&c->store);
    sj_meas_free(&c->meas);
    free(c->sched);
    free(c->prep_g);
    free(c->prep_phi);
    free(c->prep_pb);
    sj_sim_free(s);
    free(c);
    return rc;
}
