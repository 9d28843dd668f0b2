/* Morton reordering of the DEM state (sim/reorder.h): the physics does not depend on the memory
 * order. Frozen states (walls, Lees–Edwards) measure the same before and after a reorder, a
 * short trajectory with reorders in the middle follows the one without, every array is
 * permuted, and the remapped pair list is the list of the reordered particles with the history
 * carried (docs/physics.md §6, §7). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim/measure.h"
#include "sim/reorder.h"
#include "sim/sim.h"

static sj_sim *make_sim(const char *geometry, int n, double H, double phi, double f_rep, int seed)
{
    sj_params p;
    sj_params_defaults(&p);
    snprintf(p.geometry, sizeof p.geometry, "%s", geometry);
    if (strcmp(geometry, "lees_edwards") == 0) snprintf(p.mode, sizeof p.mode, "steady");
    p.n_particles = n;
    p.H = H;
    p.phi = phi;
    p.P_hat = 0.75;
    p.f_rep = f_rep;
    p.seed = seed;
    p.reorder = 0; /* the tests reorder by hand; D in trajectory_check switches it on */
    sj_sim *s = calloc(1, sizeof *s);
    sj_status st = SJ_STATUS_INIT;
    int rc = sj_sim_init(s, &p, &st);
    if (rc) fail_msg("init: %s", st.msg);
    return s;
}

static void free_sim(sj_sim *s)
{
    sj_sim_free(s);
    free(s);
}

/* Inflate the radii by 1 % (contacts with springs, dashpots and friction) and give the springs
 * a stretch of either sign. */
static void frozen_state(sj_sim *s)
{
    for (int k = 0; k < s->p.n_mob; k++) s->p.a[k] *= 1.01;
    assert_int_equal(sj_sim_update_pairs(s, 1, NULL), 0);
    for (int q = 0; q < s->pl.np; q++) s->pl.xi[q] = 2e-4 * ((q % 7) - 3);
}

static void solve_ok(sj_sim *s)
{
    sj_status st = SJ_STATUS_INIT;
    int rc = sj_sim_solve(s, &st);
    if (rc) fail_msg("solve: %s", st.msg);
}

static int reorder_ok(sj_sim *s, sj_reorder_work *w)
{
    assert_int_equal(sj_sim_reorder_ws(s, w, NULL), SJ_OK);
    return w->n_moved;
}

/* |a - b| <= tol * max(|a|, |b|, floor) */
static void near(double a, double b, double tol, double floor_, const char *what, int k)
{
    double sc = fmax(fmax(fabs(a), fabs(b)), floor_);
    if (!(fabs(a - b) <= tol * sc))
        fail_msg("%s[%d]: %.17g vs %.17g (rel %.3g, tol %.3g)", what, k, a, b, fabs(a - b) / sc, tol);
}

static double absmax(const double *v, int n)
{
    double m = 0.0;
    for (int k = 0; k < n; k++) m = fmax(m, fabs(v[k]));
    return m;
}

/* Index of each id in s (inverse of p.id). */
static int *where_of(const sj_sim *s)
{
    int *w = malloc((size_t)s->p.n * sizeof(int));
    for (int k = 0; k < s->p.n; k++) w[k] = -1;
    for (int k = 0; k < s->p.n; k++) {
        assert_true(s->p.id[k] >= 0 && s->p.id[k] < s->p.n);
        assert_int_equal(w[s->p.id[k]], -1); /* id is a permutation */
        w[s->p.id[k]] = k;
    }
    return w;
}

/* Pair list of s as (id_lo, id_hi, xi, contact) rows sorted by ids, for order-free comparison. */
typedef struct idpair {
    int a, b;
    double xi;
    int contact;
} idpair;

static int idpair_cmp(const void *pa, const void *pb)
{
    const idpair *x = pa, *y = pb;
    if (x->a != y->a) return x->a < y->a ? -1 : 1;
    return (x->b > y->b) - (x->b < y->b);
}

static idpair *pairs_by_id(const sj_sim *s)
{
    idpair *r = malloc((size_t)(s->pl.np + 1) * sizeof *r);
    for (int q = 0; q < s->pl.np; q++) {
        int a = s->p.id[s->pl.i[q]], b = s->p.id[s->pl.j[q]];
        r[q] = (idpair){a < b ? a : b, a < b ? b : a, s->pl.xi[q], s->pl.contact[q]};
    }
    qsort(r, (size_t)s->pl.np, sizeof *r, idpair_cmp);
    return r;
}

/* Same pairs and the same history (xi to tol relative to the largest |xi|). */
static int same_history(const sj_sim *A, const sj_sim *B, double tol)
{
    assert_int_equal(A->pl.np, B->pl.np);
    idpair *pa = pairs_by_id(A), *pb = pairs_by_id(B);
    double sc = 0.0;
    int nz = 0;
    for (int q = 0; q < A->pl.np; q++) sc = fmax(sc, fabs(pa[q].xi));
    for (int q = 0; q < A->pl.np; q++) {
        assert_int_equal(pa[q].a, pb[q].a);
        assert_int_equal(pa[q].b, pb[q].b);
        assert_int_equal(pa[q].contact, pb[q].contact);
        near(pa[q].xi, pb[q].xi, tol, sc, "xi by id", q);
        nz += pa[q].xi != 0.0;
    }
    free(pa);
    free(pb);
    return nz;
}

/* All observables and profiles of two measurements of the same state. */
static void same_measurement(const sj_sim *s, const sj_meas *a, const sj_meas *b, double tol)
{
    double fscale = s->box.kind == SJ_GEOM_WALLS ? s->P_ext * s->box.lx : 1.0;
    double pscale = fmax(fabs(a->P_mean), fabs(a->tau_layer));
#define SJ_X(name, unit, help)                                                                \
    if (strcmp(#name, "solve_seconds") && strcmp(#name, "solver_residual") &&                  \
        strcmp(#name, "wall_force_residual") && strcmp(#name, "wall_velocity"))               \
        near(a->name, b->name, tol, 1e-300, #name, 0);
    SJ_OBSERVABLES(SJ_X)
#undef SJ_X
    /* quantities that are zero up to solver precision: compare on their natural scales */
    assert_true(a->solver_residual < 1e-12 && b->solver_residual < 1e-12);
    near(a->wall_force_residual, b->wall_force_residual, tol, fscale, "wall_force_residual", 0);
    near(a->wall_velocity, b->wall_velocity, tol, 1e-12 + fabs(a->wall_velocity), "wall_velocity", 0);
    for (int k = 0; k < a->n_bins; k++) {
        near(a->prof.y_centre[k], b->prof.y_centre[k], tol, 1.0, "y_centre", k);
        near(a->prof.P[k], b->prof.P[k], tol, pscale, "P", k);
        near(a->prof.sigma_xy[k], b->prof.sigma_xy[k], tol, pscale, "sigma_xy", k);
        near(a->prof.phi[k], b->prof.phi[k], tol, 1.0, "phi", k);
        near(a->prof.frictional_fraction[k], b->prof.frictional_fraction[k], tol, 1.0, "ff", k);
        if (s->box.kind == SJ_GEOM_WALLS)
            near(a->prof.P_force_balance[k], b->prof.P_force_balance[k], tol, pscale, "P_fb", k);
    }
}

/* ---------------------------------------------------------------- (1), (2) frozen states */

static void frozen_check(const char *geom, int n, double H, double phi)
{
    sj_sim *A = make_sim(geom, n, H, phi, 0.2, 11), *B = make_sim(geom, n, H, phi, 0.2, 11);
    frozen_state(A);
    frozen_state(B);
    assert_memory_equal(A->p.x, B->p.x, (size_t)A->p.n * sizeof(double)); /* same packing */
    sj_reorder_work w;
    memset(&w, 0, sizeof w);
    solve_ok(A);
    solve_ok(B);
    assert_true(reorder_ok(B, &w) > n / 2); /* the insertion order is far from Morton */
    assert_true(w.n_flipped > B->pl.np / 10);
    assert_int_equal(B->sol.pattern_dirty, 1);

    /* the remapped geometry and pair forces are those of the new order: recompute and compare */
    int np = B->pl.np;
    double *keep = malloc((size_t)9 * np * sizeof(double));
    memcpy(keep, B->pl.nx, np * sizeof(double));
    memcpy(keep + np, B->pl.ny, np * sizeof(double));
    memcpy(keep + 2 * np, B->pl.dist, np * sizeof(double));
    memcpy(keep + 3 * np, B->pl.h, np * sizeof(double));
    memcpy(keep + 4 * np, B->pl.dvx_inf, np * sizeof(double));
    memcpy(keep + 5 * np, B->w.pf, 2 * np * sizeof(double));
    memcpy(keep + 7 * np, B->w.pfs, 2 * np * sizeof(double));
    unsigned char *pst = malloc((size_t)np);
    memcpy(pst, B->w.pst, (size_t)np);
    double *fs = malloc((size_t)3 * B->p.n * sizeof(double));
    memcpy(fs, B->w.fs, (size_t)3 * B->p.n * sizeof(double));
    double fmax_ = absmax(B->w.pf, 2 * np);

    sj_meas ma, mb;
    assert_int_equal(sj_meas_alloc(&ma, 6, NULL), 0);
    assert_int_equal(sj_meas_alloc(&mb, 6, NULL), 0);
    sj_measure(A, &ma);
    solve_ok(B);
    sj_measure(B, &mb);
    same_measurement(A, &ma, &mb, 1e-10);
    int n_img = 0;
    for (int q = 0; q < np; q++) {
        near(keep[q], B->pl.nx[q], 1e-13, 1.0, "nx", q);
        near(keep[np + q], B->pl.ny[q], 1e-13, 1.0, "ny", q);
        near(keep[2 * np + q], B->pl.dist[q], 1e-13, 1.0, "dist", q);
        near(keep[3 * np + q], B->pl.h[q], 1e-12, 1.0, "h", q);
        near(keep[4 * np + q], B->pl.dvx_inf[q], 1e-13, fabs(B->gdot) * 100.0, "dvx_inf", q);
        near(keep[5 * np + 2 * q], B->w.pf[2 * q], 1e-10, fmax_, "pf x", q);
        near(keep[5 * np + 2 * q + 1], B->w.pf[2 * q + 1], 1e-10, fmax_, "pf y", q);
        near(keep[7 * np + 2 * q], B->w.pfs[2 * q], 1e-12, fmax_, "pfs x", q);
        near(keep[7 * np + 2 * q + 1], B->w.pfs[2 * q + 1], 1e-12, fmax_, "pfs y", q);
        assert_int_equal(pst[q], B->w.pst[q]);
        n_img += B->pl.dvx_inf[q] != 0.0;
    }
    for (int k = 0; k < 3 * B->p.n; k++) near(fs[k], B->w.fs[k], 1e-12, 1.0, "fs", k);
    if (strcmp(geom, "lees_edwards") == 0) assert_true(n_img > 0); /* images across y present */

    /* velocities per id, and the spring history per id pair (after the critical-load rule) */
    double vs = fmax(absmax(A->p.vx, A->p.n), absmax(A->p.vy, A->p.n));
    double ws = absmax(A->p.w, A->p.n);
    for (int k = 0; k < B->p.n; k++) {
        int id = B->p.id[k]; /* A was never reordered: index = id */
        near(A->p.vx[id], B->p.vx[k], 1e-10, vs, "vx", id);
        near(A->p.vy[id], B->p.vy[k], 1e-10, vs, "vy", id);
        near(A->p.w[id], B->p.w[k], 1e-10, ws, "w", id);
    }
    assert_true(same_history(A, B, 0.0) > 0);
    assert_true(ma.frictional_fraction > 0.0);

    sj_meas_free(&ma);
    sj_meas_free(&mb);
    free(keep);
    free(pst);
    free(fs);
    sj_reorder_work_free(&w);
    free_sim(A);
    free_sim(B);
}

static void test_frozen_walls(void **state) { frozen_check("walls", 220, 16, 0.78); }
static void test_frozen_lees_edwards(void **state) { frozen_check("lees_edwards", 200, 10, 0.78); }

/* ---------------------------------------------------------------- (3) trajectory */

/* 30 steps; rebuild_at: forced pair-list rebuild before that step's solve, preceded by a reorder
 * when reorder_rebuild (the lead's call order in sj_sim_update_pairs); plain_at: a reorder of the
 * live list (solved x, fs, pf present) without a rebuild. Returns the particles moved. */
static int run_steps(sj_sim *s, int n_steps, int rebuild_at, int reorder_rebuild, int plain_at,
                     sj_reorder_work *w)
{
    sj_status st = SJ_STATUS_INIT;
    int moved = 0;
    for (int step = 0; step < n_steps; step++) {
        if (step == rebuild_at) {
            if (reorder_rebuild) moved += reorder_ok(s, w);
            assert_int_equal(sj_sim_update_pairs(s, 1, NULL), 0);
        }
        if (step == plain_at) moved += reorder_ok(s, w);
        solve_ok(s);
        double dt = sj_sim_dt(s, 1e30);
        int rc = sj_sim_advance(s, dt, &st);
        if (rc) fail_msg("advance: %s", st.msg);
    }
    return moved;
}

/* Positions, rotations, walls / shift, strain and the history per id of B against A. */
static void same_trajectory(const sj_sim *A, const sj_sim *B)
{
    assert_int_equal(A->n_rebuild, B->n_rebuild);
    near(A->strain, B->strain, 1e-10, 0.0, "strain", 0);
    near(A->time, B->time, 1e-10, 0.0, "time", 0);
    if (A->box.kind == SJ_GEOM_WALLS) near(A->box.y_top, B->box.y_top, 1e-12, 1.0, "y_top", 0);
    else near(A->box.le_shift, B->box.le_shift, 1e-12, A->box.lx, "le_shift", 0);
    int *wb = where_of(B);
    double lx = A->box.lx, turned = 0.0;
    for (int id = 0; id < A->p.n; id++) {
        int k = wb[id];
        double dx = B->p.x[k] - A->p.x[id];
        dx -= lx * floor(dx / lx + 0.5);
        double dy = B->p.y[k] - A->p.y[id];
        if (A->box.kind == SJ_GEOM_LE) dy -= A->box.ly * floor(dy / A->box.ly + 0.5);
        if (!(fabs(dx) <= 1e-9 && fabs(dy) <= 1e-9))
            fail_msg("position of id %d: dx %.3g dy %.3g", id, dx, dy);
        near(A->p.theta[id], B->p.theta[k], 1e-9, 1.0, "theta", id);
        turned = fmax(turned, fabs(A->p.theta[id]));
    }
    assert_true(turned > 1e-6); /* the particles did rotate: the comparison is not trivial */
    assert_true(same_history(A, B, 1e-9) > 0); /* xi to 1e-9 of the largest stretch */
    free(wb);
}

static void trajectory_check(const char *geom, int n, double H, double phi)
{
    sj_sim *A = make_sim(geom, n, H, phi, 0.2, 5), *B = make_sim(geom, n, H, phi, 0.2, 5);
    sj_sim *C = make_sim(geom, n, H, phi, 0.2, 5), *D = make_sim(geom, n, H, phi, 0.2, 5);
    frozen_state(A);
    frozen_state(B);
    frozen_state(C);
    frozen_state(D);
    D->prm.reorder = 1; /* D: sj_sim_update_pairs reorders by itself at every rebuild */
    sj_reorder_work w;
    memset(&w, 0, sizeof w);
    /* A: forced rebuild at step 10, memory never reordered.
     * B: reordered before the first solve (s->x, s->w.fs not yet allocated), reorder + rebuild at
     *    10, a plain reorder at 20 (these two move few particles: the order is nearly Morton).
     * C: insertion order until a plain reorder of the live list at step 5, rebuild at 10. */
    assert_true(reorder_ok(B, &w) > n / 2);
    assert_null(B->x);
    run_steps(A, 30, 10, 0, -1, &w);
    run_steps(B, 30, 10, 1, 20, &w);
    assert_true(run_steps(C, 30, 10, 0, 5, &w) > n / 2);
    run_steps(D, 30, 10, 0, -1, &w);
    same_trajectory(A, B);
    same_trajectory(A, C);
    same_trajectory(A, D);
    sj_reorder_work_free(&w);
    free_sim(A);
    free_sim(B);
    free_sim(C);
    free_sim(D);
}

static void test_trajectory_walls(void **state) { trajectory_check("walls", 150, 14, 0.78); }
static void test_trajectory_lees_edwards(void **state) { trajectory_check("lees_edwards", 150, 10, 0.78); }

/* ---------------------------------------------------------------- (4) every array */

static void test_every_array(void **state)
{
    sj_sim *s = make_sim("walls", 160, 14, 0.78, 0.2, 3);
    frozen_state(s);
    solve_ok(s);
    sj_particles *p = &s->p;
    int n = p->n, nm = p->n_mob, nd = s->sol.res.n_dof;
    /* give every per-particle array distinct values per id */
    for (int k = 0; k < n; k++) {
        p->theta[k] = 0.1 * k;
        p->dxa[k] = 1e-3 * k;
        p->dya[k] = -1e-3 * k;
    }
    sj_particles old;
    assert_int_equal(sj_particles_alloc(&old, n, NULL), 0);
    old.n_mob = nm;
    double *src[] = {p->x, p->y, p->a, p->theta, p->vx, p->vy, p->w, p->dxa, p->dya};
    double *dst[] = {old.x, old.y, old.a, old.theta, old.vx, old.vy, old.w, old.dxa, old.dya};
    for (int c = 0; c < 9; c++) memcpy(dst[c], src[c], (size_t)n * sizeof(double));
    memcpy(old.kind, p->kind, (size_t)n);
    memcpy(old.id, p->id, (size_t)n * sizeof(int));
    double *x0 = malloc((size_t)nd * sizeof(double)), *fs0 = malloc((size_t)3 * n * sizeof(double));
    memcpy(x0, s->x, (size_t)nd * sizeof(double));
    memcpy(fs0, s->w.fs, (size_t)3 * n * sizeof(double));

    int *perm = malloc((size_t)n * sizeof(int));
    double amax = 0.0;
    for (int k = 0; k < n; k++) amax = fmax(amax, p->a[k]);
    assert_int_equal(sj_cells_morton_order(p, &s->box,
                                           2.0 * amax * (1.0 + 0.5 * s->prm.h_cut) + s->prm.skin, perm, NULL), 0);
    assert_int_equal(sj_sim_reorder(s, NULL), SJ_OK);

    int *wh = where_of(s);
    for (int k = 0; k < n; k++) {
        int o = old.id[perm[k]]; /* the id that should now sit at k (ids were 0..n-1 in order) */
        assert_int_equal(p->id[k], o);
        for (int c = 0; c < 9; c++) assert_true(src[c][k] == dst[c][o]);
        assert_int_equal(p->kind[k], old.kind[o]);
        for (int c = 0; c < 3; c++) assert_true(s->w.fs[3 * k + c] == fs0[3 * o + c]);
        if (k < nm)
            for (int c = 0; c < 3; c++) assert_true(s->x[3 * k + c] == x0[3 * o + c]);
        if (k >= nm) assert_int_equal(p->id[k], k); /* walls keep their indices */
        assert_int_equal(wh[p->id[k]], k);
    }
    assert_true(s->x[3 * nm] == x0[3 * nm]); /* the top-wall unknown stays last */
    assert_true(s->x[3 * nm] != 0.0);

    /* Morton order is a fixed point: a second reorder moves nothing and changes no bit */
    double *x1 = malloc((size_t)n * sizeof(double));
    memcpy(x1, p->x, (size_t)n * sizeof(double));
    sj_reorder_work w;
    memset(&w, 0, sizeof w);
    assert_int_equal(sj_sim_reorder_ws(s, &w, NULL), SJ_OK);
    assert_int_equal(w.n_moved, 0);
    assert_memory_equal(x1, p->x, (size_t)n * sizeof(double));

    /* a broken pair list is refused and the state is left alone */
    int keep = s->pl.start[n];
    s->pl.start[n] = keep + 1;
    assert_int_equal(sj_sim_reorder(s, NULL), SJ_ERR_INPUT);
    s->pl.start[n] = keep;
    assert_memory_equal(x1, p->x, (size_t)n * sizeof(double));

    sj_reorder_work_free(&w);
    free(x1);
    free(wh);
    free(perm);
    free(x0);
    free(fs0);
    sj_particles_free(&old);
    free_sim(s);
}

/* ---------------------------------------------------------------- (5) the list itself */

static void list_check(const char *geom, int n, double H, double phi)
{
    sj_sim *s = make_sim(geom, n, H, phi, 0.2, 9);
    frozen_state(s);
    solve_ok(s); /* critical-load rule: some xi reset, some kept */
    idpair *before = pairs_by_id(s);
    int np0 = s->pl.np;
    assert_int_equal(sj_sim_reorder(s, NULL), SJ_OK);
    const sj_pairs *pl = &s->pl;
    /* sorted CSR */
    assert_int_equal(pl->start[0], 0);
    assert_int_equal(pl->start[s->p.n], pl->np);
    for (int r = 0; r < s->p.n; r++)
        for (int q = pl->start[r]; q < pl->start[r + 1]; q++) {
            assert_int_equal(pl->i[q], r);
            assert_true(pl->j[q] > r);
            if (q > pl->start[r]) assert_true(pl->j[q] > pl->j[q - 1]);
        }
    /* the brute-force list of the reordered particles, carrying from the remapped one */
    sj_pairs ref;
    memset(&ref, 0, sizeof ref);
    assert_int_equal(sj_pairs_reserve(&ref, pl->np + 1, s->p.n, NULL), 0);
    ref.np = pl->np;
    memcpy(ref.i, pl->i, (size_t)pl->np * sizeof(int));
    memcpy(ref.j, pl->j, (size_t)pl->np * sizeof(int));
    memcpy(ref.xi, pl->xi, (size_t)pl->np * sizeof(double));
    memcpy(ref.contact, pl->contact, (size_t)pl->np);
    memcpy(ref.start, pl->start, (size_t)(s->p.n + 1) * sizeof(int));
    assert_int_equal(sj_pairlist_build_ref(&s->p, &s->box, s->prm.h_cut, s->prm.skin, &ref, NULL), 0);
    assert_int_equal(ref.np, pl->np);
    assert_int_equal(np0, pl->np);
    assert_memory_equal(ref.i, pl->i, (size_t)pl->np * sizeof(int));
    assert_memory_equal(ref.j, pl->j, (size_t)pl->np * sizeof(int));
    assert_memory_equal(ref.start, pl->start, (size_t)(s->p.n + 1) * sizeof(int));
    assert_memory_equal(ref.xi, pl->xi, (size_t)pl->np * sizeof(double));
    assert_memory_equal(ref.contact, pl->contact, (size_t)pl->np);
    /* and the history is that of the same id pairs as before */
    idpair *after = pairs_by_id(s);
    int nz = 0;
    for (int q = 0; q < np0; q++) {
        assert_int_equal(before[q].a, after[q].a);
        assert_int_equal(before[q].b, after[q].b);
        assert_true(before[q].xi == after[q].xi);
        assert_int_equal(before[q].contact, after[q].contact);
        nz += after[q].xi != 0.0;
    }
    assert_true(nz > 0);
    /* the fast rebuild of the lead's call order carries the same history */
    assert_int_equal(sj_sim_update_pairs(s, 1, NULL), 0);
    assert_int_equal(s->pl.np, ref.np);
    assert_memory_equal(ref.j, s->pl.j, (size_t)ref.np * sizeof(int));
    assert_memory_equal(ref.xi, s->pl.xi, (size_t)ref.np * sizeof(double));
    sj_pairs_free(&ref);
    free(before);
    free(after);
    free_sim(s);
}

static void test_list_walls(void **state) { list_check("walls", 200, 16, 0.78); }
static void test_list_lees_edwards(void **state) { list_check("lees_edwards", 200, 10, 0.78); }

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frozen_walls),
        cmocka_unit_test(test_frozen_lees_edwards),
        cmocka_unit_test(test_trajectory_walls),
        cmocka_unit_test(test_trajectory_lees_edwards),
        cmocka_unit_test(test_every_array),
        cmocka_unit_test(test_list_walls),
        cmocka_unit_test(test_list_lees_edwards),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
