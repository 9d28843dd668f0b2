/* Tests of the fast path: the lean matrix-free resistance operator (solver/operator.h), its
 * AVX2 kernel and the dispatch table (kernels/dispatch.h), on frozen states from sj_sim_init
 * (walls with the top-wall unknown, Lees–Edwards; with radii inflated by 1 % so contacts and
 * dashpots exist), compared with the assembled CHOLMOD-path matrix of the same state
 * (docs/style.md practice 7: the matrix-free apply equals the assembled matrix, symmetry, positivity,
 * PCG recovers the direct solution; practice 8: one tolerance for ref, SIMD and threads).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kernels/dispatch.h"
#include "sim/sim.h"
#include "solver/operator.h"
#include "solver/pcg.h"
#include "solver/pcg_op.h"
#include "solver/ssor.h"

/* ---- helpers -------------------------------------------------------------------------------- */

static uint64_t rng_next(uint64_t *s) /* splitmix64 */
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
static void vrand(int n, double *v, uint64_t *s)
{
    for (int i = 0; i < n; i++) v[i] = 2.0 * ((double)(rng_next(s) >> 11) * 0x1.0p-53) - 1.0;
}
static double *vec(int n)
{
    double *v = calloc((size_t)(n > 0 ? n : 1), sizeof *v);
    assert_non_null(v);
    return v;
}
static double dot(int n, const double *a, const double *b)
{
    double s = 0;
    for (int i = 0; i < n; i++) s += a[i] * b[i];
    return s;
}
static double rel_diff(int n, const double *a, const double *b)
{
    double d = 0;
    for (int i = 0; i < n; i++) d += (a[i] - b[i]) * (a[i] - b[i]);
    return sqrt(d / dot(n, b, b));
}

enum { ST_WALLS, ST_LE, ST_WALLS_CONTACT, ST_LE_CONTACT, ST_LE_MANY_CLASSES, ST_COUNT };
static const char *st_name[ST_COUNT] = {"walls", "lees_edwards", "walls+contacts",
                                        "lees_edwards+contacts", "lees_edwards, 36 classes"};

/* Morton order of the mobile particles, as the run keeps them (solver.reorder): contiguous
 * row blocks are then compact regions and few pairs cross a partition boundary. Frozen state:
 * the list is rebuilt without history. */
static void morton_reorder(sj_sim *s)
{
    sj_particles *p = &s->p;
    int n = p->n, nm = p->n_mob;
    int *perm = malloc((size_t)n * sizeof *perm);
    double *tmp = malloc((size_t)n * sizeof *tmp);
    int *itmp = malloc((size_t)n * sizeof *itmp);
    assert_true(perm && tmp && itmp);
    assert_int_equal(sj_cells_morton_order(p, &s->box, 3.0, perm, NULL), 0);
    double *f[3] = {p->x, p->y, p->a};
    for (int c = 0; c < 3; c++) {
        for (int k = 0; k < nm; k++) tmp[k] = f[c][perm[k]];
        memcpy(f[c], tmp, (size_t)nm * sizeof *tmp);
    }
    for (int k = 0; k < nm; k++) itmp[k] = p->id[perm[k]];
    memcpy(p->id, itmp, (size_t)nm * sizeof *itmp);
    s->pl.np = 0;
    assert_int_equal(sj_sim_update_pairs(s, 1, NULL), 0);
    free(perm); free(tmp); free(itmp);
}

/* A frozen state after sj_sim_solve (which assembles s->sol.res and solves s->x = R^-1 s->w.b);
 * Morton-ordered unless the random insertion order is asked for (random = 1). */
static sj_sim *make_state_order(int kind, int n, int random)
{
    sj_params p;
    sj_params_defaults(&p);
    snprintf(p.solver, sizeof p.solver, "cholmod"); /* these tests read the assembled s->sol.res */
    int le = kind != ST_WALLS && kind != ST_WALLS_CONTACT;
    snprintf(p.geometry, sizeof p.geometry, "%s", le ? "lees_edwards" : "walls");
    if (le) snprintf(p.mode, sizeof p.mode, "steady");
    p.n_particles = n;
    p.H = 16;
    p.phi = 0.78;
    p.seed = 11;
    sj_sim *s = calloc(1, sizeof *s);
    assert_non_null(s);
    sj_status st = SJ_STATUS_INIT;
    if (sj_sim_init(s, &p, &st)) fail_msg("init: %s", st.msg);
    if (kind == ST_WALLS_CONTACT || kind == ST_LE_CONTACT) {
        for (int k = 0; k < s->p.n_mob; k++) s->p.a[k] *= 1.01;
        assert_int_equal(sj_sim_update_pairs(s, 1, NULL), 0);
    } else if (kind == ST_LE_MANY_CLASSES) { /* 6 mobile radii: 36 classes, the gather path */
        for (int k = 0; k < s->p.n_mob; k++) s->p.a[k] *= 1.0 + 1e-3 * (k % 3);
        assert_int_equal(sj_sim_update_pairs(s, 1, NULL), 0);
    }
    if (!random) morton_reorder(s);
    if (sj_sim_solve(s, &st)) fail_msg("solve: %s", st.msg);
    return s;
}
static sj_sim *make_state(int kind, int n) { return make_state_order(kind, n, 0); }
static void free_state(sj_sim *s) { sj_sim_free(s); free(s); }
static int wall_dof_of(const sj_sim *s) { return s->box.kind == SJ_GEOM_WALLS; }

static void build(sj_op *op, const sj_sim *s)
{
    assert_int_equal(sj_op_build(op, &s->p, &s->pl, s->prm.delta, s->prm.h_cut, wall_dof_of(s), NULL),
                     SJ_OK);
    assert_int_equal(op->n_dof, s->sol.res.n_dof);
}

/* ---- the operator equals the assembled matrix --------------------------------------------- */

static void ref_matches_assembled(int kind)
{
    sj_sim *s = make_state(kind, 200);
    sj_op op = {0};
    build(&op, s);
    /* every listed pair with h < h_cut is in the stream, and contacts exist where expected */
    int active = 0, contacts = 0;
    for (int q = 0; q < s->pl.np; q++) {
        active += s->pl.h[q] < s->prm.h_cut;
        contacts += s->pl.h[q] <= 0.0;
    }
    assert_int_equal(op.np + op.nw, active);
    if (kind == ST_WALLS_CONTACT || kind == ST_LE_CONTACT) assert_true(contacts > 10);
    if (wall_dof_of(s)) assert_true(op.n_top > 0 && op.nw > op.n_top);
    else assert_int_equal(op.nw, 0);
    int nd = op.n_dof;
    double *x = vec(nd), *ya = vec(nd), *yo = vec(nd);
    uint64_t rs = 42;
    double worst = 0.0;
    for (int rep = 0; rep < 4; rep++) {
        vrand(nd, x, &rs);
        sj_res_apply(&s->sol.res, x, ya);
        sj_op_apply_ref(&op, x, yo);
        worst = fmax(worst, rel_diff(nd, yo, ya));
    }
    print_message("  %s: %d pairs (%d wall), %d contacts, |R_op x - R x| / |R x| = %.2e\n",
                  st_name[kind], op.np + op.nw, op.nw, contacts, worst);
    assert_true(worst <= 1e-13);
    free(x); free(ya); free(yo);
    sj_op_free(&op);
    free_state(s);
}
static void test_ref_matches_assembled_walls(void **state)
{
    (void)state;
    ref_matches_assembled(ST_WALLS);
}
static void test_ref_matches_assembled_le(void **state) { (void)state; ref_matches_assembled(ST_LE); }
static void test_ref_matches_assembled_walls_contacts(void **state)
{
    (void)state;
    ref_matches_assembled(ST_WALLS_CONTACT);
}
static void test_ref_matches_assembled_le_contacts(void **state)
{
    (void)state;
    ref_matches_assembled(ST_LE_CONTACT);
}
static void test_ref_matches_assembled_many_classes(void **state)
{
    (void)state;
    ref_matches_assembled(ST_LE_MANY_CLASSES);
}

/* ---- kernels (threaded, dispatched path) equal the readable twin --------------------------- */

static double kernels_vs_ref(const sj_kernels *kern, int kind)
{
    sj_sim *s = make_state(kind, 300);
    sj_op op = {0};
    build(&op, s);
    if (kind == ST_LE_MANY_CLASSES) assert_true(op.n_cls_mm > 4);
    else assert_int_equal(op.n_cls_mm, 4);
    int nd = op.n_dof;
    double *x = vec(nd), *yr = vec(nd), *yk = vec(nd);
    uint64_t rs = 7;
    double worst = 0.0;
    for (int rep = 0; rep < 3; rep++) {
        vrand(nd, x, &rs);
        sj_op_apply_ref(&op, x, yr);
        sj_op_apply_with(&op, kern, x, yk);
        worst = fmax(worst, rel_diff(nd, yk, yr));
    }
    free(x); free(yr); free(yk);
    sj_op_free(&op);
    free_state(s);
    return worst;
}

static void test_ref_kernels_match_ref(void **state)
{
    (void)state;
    for (int kind = 0; kind < ST_COUNT; kind++) {
        double d = kernels_vs_ref(sj_dispatch_ref(), kind);
        print_message("  ref kernels, %s: rel diff %.2e\n", st_name[kind], d);
        assert_true(d <= 1e-13);
    }
}

static void test_avx2_matches_ref(void **state)
{
    (void)state;
    const sj_kernels *k = sj_dispatch_avx2();
    if (!k) {
        print_message("  CPU lacks AVX2/FMA: AVX2 kernel not tested\n");
        skip();
    }
    for (int kind = 0; kind < ST_COUNT; kind++) {
        double d = kernels_vs_ref(k, kind);
        print_message("  avx2 kernels, %s: rel diff %.2e\n", st_name[kind], d);
        assert_true(d <= 1e-13);
    }
}

/* The software prefetch of the AVX2 pair kernel (on from SJ_OP_PREFETCH_MIN particles) is a
 * hint: forced on for a small state, the apply is the same bit for bit as with it off. */
static void test_avx2_prefetch_bitwise(void **state)
{
    (void)state;
    const sj_kernels *k = sj_dispatch_avx2();
    if (!k) {
        print_message("  CPU lacks AVX2/FMA: AVX2 kernel not tested\n");
        skip();
    }
    for (int kind = 0; kind < ST_COUNT; kind++) {
        sj_sim *s = make_state(kind, 300);
        sj_op op = {0};
        build(&op, s);
        int nd = op.n_dof;
        double *x = vec(nd), *y0 = vec(nd), *y1 = vec(nd);
        uint64_t rs = 11;
        vrand(nd, x, &rs);
        sj_op_set_prefetch(&op, -1);
        sj_op_apply_with(&op, k, x, y0);
        sj_op_set_prefetch(&op, 1);
        sj_op_apply_with(&op, k, x, y1);
        assert_memory_equal(y0, y1, (size_t)nd * sizeof(double));
        free(x); free(y0); free(y1);
        sj_op_free(&op);
        free_state(s);
    }
}

/* ---- algebra: symmetry and positivity ------------------------------------------------------ */

static void test_symmetric_positive(void **state)
{
    (void)state;
    const int kinds[2] = {ST_WALLS_CONTACT, ST_LE_CONTACT};
    for (int c = 0; c < 2; c++) {
        sj_sim *s = make_state(kinds[c], 200);
        sj_op op = {0};
        build(&op, s);
        int nd = op.n_dof, nm = op.n_mob;
        double *x = vec(nd), *y = vec(nd), *Ax = vec(nd), *Ay = vec(nd);
        uint64_t rs = 99;
        for (int rep = 0; rep < 10; rep++) {
            vrand(nd, x, &rs);
            vrand(nd, y, &rs);
            sj_op_apply(&op, x, Ax);
            sj_op_apply(&op, y, Ay);
            double xAy = dot(nd, x, Ay), yAx = dot(nd, y, Ax);
            double scale = sqrt(dot(nd, x, x) * dot(nd, Ay, Ay));
            assert_true(fabs(xAy - yAx) <= 1e-13 * scale);
            /* R = D + sum of PSD pair blocks, so x'Rx >= x'Dx > 0 (D the Stokes drag) */
            double xDx = 0.0;
            for (int e = 0; e < 3 * nm; e++) xDx += op.drag[e] * x[e] * x[e];
            if (op.wall_dof) xDx += op.drag_top * x[3 * nm] * x[3 * nm];
            double xAx = dot(nd, x, Ax);
            assert_true(xDx > 0.0);
            assert_true(xAx >= xDx * (1.0 - 1e-12));
        }
        free(x); free(y); free(Ax); free(Ay);
        sj_op_free(&op);
        free_state(s);
    }
}

/* ---- block-Jacobi blocks equal the assembled diagonal -------------------------------------- */

static void test_diag_blocks_match_assembled(void **state)
{
    (void)state;
    const int kinds[2] = {ST_WALLS_CONTACT, ST_LE_CONTACT};
    for (int c = 0; c < 2; c++) {
        sj_sim *s = make_state(kinds[c], 200);
        sj_op op = {0};
        build(&op, s);
        const sj_resistance *r = &s->sol.res;
        int nm = op.n_mob;
        double *B = vec(9 * nm), wd = -1.0;
        assert_int_equal(sj_op_diag_blocks(&op, B, &wd, NULL), SJ_OK);
        double worst = 0.0;
        for (int k = 0; k < nm; k++) {
            double scale = 0.0, d = 0.0;
            for (int e = 0; e < 9; e++) scale = fmax(scale, fabs(B[9 * k + e]));
            /* upper triangle of column 3k+b: rows 3k..3k+b after the 3 nlow neighbour rows */
            for (int b = 0; b < 3; b++)
                for (int a = 0; a <= b; a++) {
                    double v = r->val[r->colp[3 * k + b] + 3 * r->nlow[k] + a];
                    assert_int_equal(r->rowi[r->colp[3 * k + b] + 3 * r->nlow[k] + a], 3 * k + a);
                    d = fmax(d, fabs(B[9 * k + 3 * a + b] - v));
                    d = fmax(d, fabs(B[9 * k + 3 * b + a] - v));
                }
            worst = fmax(worst, d / scale);
        }
        assert_true(worst <= 1e-13);
        if (op.wall_dof) {
            double v = r->val[r->nnz - 1];
            assert_true(fabs(wd - v) <= 1e-13 * fabs(v));
        } else {
            assert_true(wd == 0.0);
        }
        free(B);
        sj_op_free(&op);
        free_state(s);
    }
}

/* ---- threads: 1 vs 2 agree, repeats are bitwise ------------------------------------------- */

static void threads_agree_and_repeat(int random)
{
    sj_sim *s = make_state_order(ST_LE_CONTACT, 800, random);
    sj_op op = {0};
    build(&op, s);
    op.par_min = 1; /* thread even this small operator */
    int nd = op.n_dof;
    double *x = vec(nd), *y1 = vec(nd), *y2 = vec(nd), *y3 = vec(nd), *yr = vec(nd);
    uint64_t rs = 5;
    vrand(nd, x, &rs);
    sj_op_apply_ref(&op, x, yr);
    const sj_kernels *tabs[2] = {sj_dispatch_ref(), sj_dispatch_avx2()};
    for (int kt = 0; kt < 2; kt++) {
        if (!tabs[kt]) continue;
        assert_int_equal(sj_op_set_threads(&op, 1, NULL), SJ_OK);
        assert_int_equal(op.n_bnd, 0);
        sj_op_apply_with(&op, tabs[kt], x, y1);
        assert_int_equal(sj_op_set_threads(&op, 2, NULL), SJ_OK);
        assert_int_equal(op.nt, 2);
        assert_true(op.prow[0] == 0 && op.prow[1] > 0 && op.prow[1] < op.n_mob &&
                    op.prow[2] == op.n_mob);
        assert_true(op.n_bnd > 0); /* the boundary path is exercised */
        sj_op_apply_with(&op, tabs[kt], x, y2);
        double d12 = rel_diff(nd, y2, y1);
        print_message("  %s, %s order: 1 vs 2 threads rel diff %.2e (%d boundary pairs of %d)\n",
                      tabs[kt]->name, random ? "random" : "Morton", d12, op.n_bnd, op.np);
        assert_true(d12 <= 1e-12);
        assert_true(rel_diff(nd, y2, yr) <= 1e-13);
        for (int rep = 0; rep < 5; rep++) {
            sj_op_apply_with(&op, tabs[kt], x, y3);
            assert_memory_equal(y3, y2, (size_t)nd * sizeof(double));
        }
        /* more partitions than threads: each thread runs several */
        assert_int_equal(sj_op_set_threads(&op, 5, NULL), SJ_OK);
        sj_op_apply_with(&op, tabs[kt], x, y3);
        assert_true(rel_diff(nd, y3, y1) <= 1e-12);
    }
    free(x); free(y1); free(y2); free(y3); free(yr);
    sj_op_free(&op);
    free_state(s);
}

static void test_threads_agree_and_repeat(void **state)
{
    (void)state;
    threads_agree_and_repeat(0);
    threads_agree_and_repeat(1); /* random order: ~half the pairs cross the boundary */
}

/* ---- PCG on the operator recovers the CHOLMOD solution ------------------------------------ */

static void pcg_recovers_cholmod(int kind)
{
    sj_sim *s = make_state(kind, 300);
    sj_op op = {0};
    build(&op, s);
    int nd = op.n_dof, nm = op.n_mob;
    double *B = vec(9 * nm), wd = 0.0, *x = vec(nd);
    assert_int_equal(sj_op_diag_blocks(&op, B, &wd, NULL), SJ_OK);
    sj_bjacobi3 *P = sj_bjacobi3_alloc(nm, op.wall_dof);
    assert_non_null(P);
    assert_int_equal(sj_bjacobi3_build(P, B, wd, NULL), SJ_OK);
    sj_pcg_work *w = sj_pcg_work_alloc(nd);
    assert_non_null(w);
    sj_pcg_opts o = sj_pcg_defaults();
    /* |x - x*| / |x*| <= kappa |r| / |b| with kappa ~ 1.4 / delta = 1.4e3 (docs/numerics.md) */
    o.tol = 1e-12;
    o.maxit = 20000;
    sj_pcg_result res;
    assert_int_equal(sj_pcg_solve(&o, nd, sj_op_apply, &op, sj_bjacobi3_apply, P, s->w.b, x, &res, w),
                     SJ_PCG_CONVERGED);
    double e = rel_diff(nd, x, s->x);
    print_message("  %s: PCG %d iterations, |x - x_cholmod| / |x_cholmod| = %.2e\n", st_name[kind],
                  res.iterations, e);
    assert_true(e <= 1e-8);
    sj_pcg_work_free(&w);
    sj_bjacobi3_free(&P);
    free(B); free(x);
    sj_op_free(&op);
    free_state(s);
}
/* ---- SSOR and Eisenstat's trick (solver/ssor.h) ------------------------------------------- */

/* The spring time step of the tests: the normal spring block dt 2 kn / (ai + aj) is 40 for two
 * small particles (as large as the near-contact lubrication of delta = 1e-2 and more). */
static double test_spring_dt(const sj_sim *s) { return 40.0 / s->cp.kn; }

/* The operator of state s with implicit spring blocks (solver/operator.h sj_op_build_springs) on
 * every third listed pair with a mobile end, contact or not, in the states sticking,
 * frictionless and sliding in turn (*on, *state: the per-pair arrays, freed by the caller). */
static void build_springs(sj_op *op, const sj_sim *s, unsigned char **on, unsigned char **state)
{
    const sj_pairs *pl = &s->pl;
    *on = calloc((size_t)pl->np + 1, 1);
    *state = calloc((size_t)pl->np + 1, 1);
    assert_non_null(*on);
    assert_non_null(*state);
    const unsigned char kinds[3] = {SJ_CT_STICK, SJ_CT_FRICTIONLESS, SJ_CT_SLIDE};
    for (int q = 0; q < pl->np; q += 3) {
        if (pl->i[q] >= s->p.n_mob) continue;
        (*on)[q] = 1;
        (*state)[q] = kinds[(q / 3) % 3];
    }
    const sj_op_springs sp = {*on, *state, &s->cp, test_spring_dt(s)};
    sj_status st = SJ_STATUS_INIT;
    if (sj_op_build_springs(op, &s->p, pl, NULL, NULL, s->prm.delta, s->prm.h_cut,
                            wall_dof_of(s), &sp, &st))
        fail_msg("%s", st.msg);
}

/* The operator of state s, with the implicit spring blocks of build_springs when asked, the top
 * wall included; D, P its diagonal. */
typedef struct ssor_case {
    sj_sim *s;
    sj_op op;
    unsigned char *on, *state;
    double *D, wd;
    sj_bjacobi3 *P;
    sj_ssor S;
} ssor_case;

static void ssor_case_make(ssor_case *c, int kind, int n, int contacts, sj_ssor_order order)
{
    memset(c, 0, sizeof *c);
    c->s = make_state(kind, n);
    build(&c->op, c->s);
    const sj_sim *s = c->s;
    if (contacts) build_springs(&c->op, s, &c->on, &c->state);
    int nm = c->op.n_mob;
    c->D = vec(9 * nm);
    assert_int_equal(sj_op_diag_blocks(&c->op, c->D, &c->wd, NULL), SJ_OK);
    c->P = sj_bjacobi3_alloc(nm, c->op.wall_dof);
    assert_int_equal(sj_bjacobi3_build(c->P, c->D, c->wd, NULL), SJ_OK);
    sj_status st = SJ_STATUS_INIT;
    if (sj_ssor_build(&c->S, &c->op, c->D, c->wd, c->P, order, &st)) fail_msg("%s", st.msg);
}

static void ssor_case_free(ssor_case *c)
{
    free(c->on); free(c->state);
    sj_ssor_free(&c->S);
    sj_bjacobi3_free(&c->P);
    free(c->D);
    sj_op_free(&c->op);
    free_state(c->s);
}

/* The algebra: the sweeps invert Lt and Lt^T, the stored blocks are those of the operator
 * (Rh v by Eisenstat equals Lt^-1 (R (Lt^-T v)) with the matrix-free R), and the SSOR
 * preconditioner is symmetric positive definite. Walls (top-wall unknown) and Lees-Edwards, with
 * and without implicit contact blocks, in the natural and the multicolour order; for the latter
 * also that the colouring is proper (no stored block inside a colour) and that every block sits
 * in the sweep rows of both its particles. */
static void test_ssor_algebra(void **state)
{
    (void)state;
    const int kinds[2] = {ST_WALLS_CONTACT, ST_LE_CONTACT};
    for (int u = 0; u < 8; u++) {
        ssor_case c;
        const sj_ssor_order order = u < 4 ? SJ_SSOR_NATURAL : SJ_SSOR_COLOUR;
        ssor_case_make(&c, kinds[u % 2], 300, (u / 2) % 2, order);
        const int nd = c.op.n_dof;
        double *x = vec(nd), *v = vec(nd), *y = vec(nd), *z = vec(nd), *t = vec(nd);
        uint64_t rs = 17 + (uint64_t)u;
        vrand(nd, x, &rs);
        vrand(nd, v, &rs);
        sj_ssor_upper_mul(&c.S, x, y);
        sj_ssor_backward(&c.S, y, z);
        double e1 = rel_diff(nd, z, x); /* Lt^-T Lt^T x = x */
        sj_ssor_backward(&c.S, v, t);
        sj_op_apply(&c.op, t, y);
        sj_ssor_forward(&c.S, y, z); /* Lt^-1 R Lt^-T v, the long way */
        sj_ssor_eisenstat_apply(&c.S, v, y);
        double e2 = rel_diff(nd, y, z);
        sj_ssor_apply_ref(&c.S, x, y);
        sj_ssor_apply_ref(&c.S, v, z);
        double vMx = dot(nd, v, y), xMv = dot(nd, x, z), xMx = dot(nd, x, y);
        double e3 = fabs(vMx - xMv) / fabs(xMx);
        print_message("  %s%s, %s order: %d blocks; Lt^-T Lt^T %.1e, Eisenstat vs explicit "
                      "%.1e, M^-1 asymmetry %.1e\n", st_name[kinds[u % 2]],
                      (u / 2) % 2 ? " + springs" : "", order ? "colour" : "natural",
                      c.S.np, e1, e2, e3);
        assert_true(e1 <= 1e-12);
        assert_true(e2 <= 1e-11);
        assert_true(e3 <= 1e-11);
        assert_true(xMx > 0.0);
        if (order == SJ_SSOR_COLOUR) {
            const sj_ssor *S = &c.S;
            int seen = 0;
            for (int q = 0; q < S->nm; q++) {
                const int i = S->ord[q];
                assert_true(q == 0 || S->colour[S->ord[q - 1]] <= S->colour[i]);
                for (int k = S->frow[q]; k < S->frow[q + 1]; k++) {
                    const int j = S->ord[S->fcol[k]];
                    assert_int_not_equal(S->colour[j], S->colour[i]);
                    assert_true((S->colour[j] < S->colour[i]) == (k < S->fmid[q]));
                }
                seen += S->frow[q + 1] - S->frow[q];
            }
            assert_int_equal(seen, 2 * S->np);
            print_message("    %d colours\n", S->ncol);
        }
        free(x); free(v); free(y); free(z); free(t);
        ssor_case_free(&c);
    }
}

/* The multicolour build keeps its colouring while the block graph is unchanged (a rebuild on
 * the same operator: one colouring, the same apply bitwise) and makes a new one when it changed
 * (the operator of another state: the apply then equals a fresh build's bitwise). */
static void test_ssor_colour_reuse(void **state)
{
    (void)state;
    ssor_case a, b;
    ssor_case_make(&a, ST_LE_CONTACT, 300, 1, SJ_SSOR_COLOUR);
    ssor_case_make(&b, ST_WALLS_CONTACT, 300, 1, SJ_SSOR_COLOUR);
    sj_status st = SJ_STATUS_INIT;
    int nd = a.op.n_dof;
    double *v = vec(nd + 1), *y1 = vec(nd + 1), *y2 = vec(nd + 1);
    uint64_t rs = 9;
    vrand(nd, v, &rs);
    sj_ssor_eisenstat_apply(&a.S, v, y1);
    assert_int_equal(sj_ssor_build(&a.S, &a.op, a.D, a.wd, a.P, SJ_SSOR_COLOUR, &st), SJ_OK);
    assert_int_equal(a.S.n_colourings, 1);
    sj_ssor_eisenstat_apply(&a.S, v, y2);
    assert_memory_equal(y1, y2, (size_t)nd * sizeof(double));
    /* a's solver object on b's operator: recoloured, and as b's own */
    assert_int_equal(sj_ssor_build(&a.S, &b.op, b.D, b.wd, b.P, SJ_SSOR_COLOUR, &st), SJ_OK);
    assert_int_equal(a.S.n_colourings, 2);
    nd = b.op.n_dof;
    double *w = vec(nd), *z1 = vec(nd), *z2 = vec(nd);
    vrand(nd, w, &rs);
    sj_ssor_eisenstat_apply(&a.S, w, z1);
    sj_ssor_eisenstat_apply(&b.S, w, z2);
    assert_memory_equal(z1, z2, (size_t)nd * sizeof(double));
    print_message("  colourings: %lld after a rebuild on the same graph and one on another\n",
                  a.S.n_colourings);
    /* the pair list as the superset: one colouring per generation, the apply the same as with
     * the blocks' own colouring up to the other order's rounding; a superset that misses the
     * blocks (no edges) is caught and the blocks coloured instead */
    const sj_pairs *pl = &b.s->pl;
    sj_ssor_set_superset(&a.S, pl->np, pl->i, pl->j, 7);
    const long long n0 = a.S.n_colourings;
    assert_int_equal(sj_ssor_build(&a.S, &b.op, b.D, b.wd, b.P, SJ_SSOR_COLOUR, &st), SJ_OK);
    assert_int_equal(sj_ssor_build(&a.S, &b.op, b.D, b.wd, b.P, SJ_SSOR_COLOUR, &st), SJ_OK);
    assert_int_equal(a.S.n_colourings, n0 + 1);
    assert_int_equal(a.S.col_gen, 7);
    const int ncol_sup = a.S.ncol;
    double *z3 = vec(nd), *xt = vec(nd), *yt = vec(nd);
    sj_ssor_backward(&a.S, w, xt); /* Lt^-T w, then Lt^T back: w again */
    sj_ssor_upper_mul(&a.S, xt, yt);
    assert_true(rel_diff(nd, yt, w) <= 1e-12);
    sj_ssor_set_superset(&a.S, 0, pl->i, pl->j, 8); /* no edges: every particle colour 0 */
    assert_int_equal(sj_ssor_build(&a.S, &b.op, b.D, b.wd, b.P, SJ_SSOR_COLOUR, &st), SJ_OK);
    assert_int_equal(a.S.col_gen, -1);
    sj_ssor_eisenstat_apply(&a.S, w, z3);
    assert_true(rel_diff(nd, z3, z2) <= 1e-13);
    print_message("  the pair list as superset: %d colours (the blocks' own: %d); an empty one "
                  "caught\n", ncol_sup, a.S.ncol);
    free(z3); free(xt); free(yt);
    free(v); free(y1); free(y2); free(w); free(z1); free(z2);
    ssor_case_free(&a);
    ssor_case_free(&b);
}

/* The multicolour sweeps on 1 and 2 threads: each row is computed by one thread from the same
 * values whatever the split, so Lees-Edwards (no wall row) is bitwise the same; the walls' wall
 * row sums the threads' shares, so it agrees to rounding; the whole solve converges on both to
 * the same solution. N = 1600 (the threaded size). */
static void test_ssor_colour_threads(void **state)
{
    (void)state;
    const int kinds[2] = {ST_LE_CONTACT, ST_WALLS_CONTACT};
    for (int u = 0; u < 2; u++) {
        ssor_case c;
        ssor_case_make(&c, kinds[u], 1600, 1, SJ_SSOR_COLOUR);
        const int nd = c.op.n_dof;
        double *v = vec(nd), *y1 = vec(nd), *y2 = vec(nd);
        uint64_t rs = 5;
        vrand(nd, v, &rs);
        const int T0 = omp_get_max_threads();
        omp_set_num_threads(1);
        sj_ssor_eisenstat_apply(&c.S, v, y1);
        omp_set_num_threads(2);
        sj_ssor_eisenstat_apply(&c.S, v, y2);
        omp_set_num_threads(T0);
        const double e = rel_diff(nd, y1, y2);
        print_message("  %s: %d colours, Eisenstat apply 1 vs 2 threads %.1e\n", st_name[kinds[u]],
                      c.S.ncol, e);
        if (kinds[u] == ST_LE_CONTACT) assert_memory_equal(y1, y2, (size_t)nd * sizeof(double));
        else assert_true(e <= 1e-14);
        /* the whole solve on 1 and 2 threads: converged, the same solution to the tolerance */
        sj_pcg_work *w = sj_pcg_work_alloc(nd);
        sj_pcg_opts o = sj_pcg_defaults();
        o.tol = 1e-10;
        o.maxit = 20000;
        sj_pcg_result r1, r2;
        memset(y1, 0, (size_t)nd * sizeof(double));
        memset(y2, 0, (size_t)nd * sizeof(double));
        omp_set_num_threads(1);
        assert_int_equal(sj_ssor_solve(&c.S, &c.op, &o, c.s->w.b, y1, &r1, w), SJ_PCG_CONVERGED);
        omp_set_num_threads(2);
        assert_int_equal(sj_ssor_solve(&c.S, &c.op, &o, c.s->w.b, y2, &r2, w), SJ_PCG_CONVERGED);
        omp_set_num_threads(T0);
        print_message("    solve: %d / %d iterations on 1 / 2 threads, solutions differ by %.1e\n",
                      r1.iterations, r2.iterations, rel_diff(nd, y1, y2));
        assert_true(r1.relres < o.tol && r2.relres < o.tol);
        assert_true(rel_diff(nd, y1, y2) < 1e-8);
        sj_pcg_work_free(&w);
        free(v); free(y1); free(y2);
        ssor_case_free(&c);
    }
}

/* Eisenstat-SSOR CG recovers the CHOLMOD solution in fewer iterations than block-Jacobi, and its
 * readable twin (plain SSOR as the preconditioner of the matrix-free R) takes the same path. */
static void ssor_recovers_cholmod(int kind, sj_ssor_order order)
{
    ssor_case c;
    ssor_case_make(&c, kind, 300, 0, order);
    const int nd = c.op.n_dof;
    sj_pcg_work *w = sj_pcg_work_alloc(nd);
    sj_pcg_opts o = sj_pcg_defaults();
    o.tol = 1e-12;
    o.maxit = 20000;
    double *x = vec(nd), *xr = vec(nd), *xb = vec(nd);
    sj_pcg_result res, rref, rbj;
    assert_int_equal(sj_ssor_solve(&c.S, &c.op, &o, c.s->w.b, x, &res, w), SJ_PCG_CONVERGED);
    assert_int_equal(sj_pcg_solve(&o, nd, sj_op_apply, &c.op, sj_ssor_apply_ref, &c.S, c.s->w.b,
                                  xr, &rref, w), SJ_PCG_CONVERGED);
    assert_int_equal(sj_pcg_solve(&o, nd, sj_op_apply, &c.op, sj_bjacobi3_apply, c.P, c.s->w.b,
                                  xb, &rbj, w), SJ_PCG_CONVERGED);
    double e = rel_diff(nd, x, c.s->x), er = rel_diff(nd, xr, c.s->x);
    print_message("  %s, %s order: Eisenstat-SSOR %d iterations (true residual %.1e), SSOR twin "
                  "%d, block-Jacobi %d; |x - x_cholmod| / |x_cholmod| = %.1e, twin %.1e\n",
                  st_name[kind], order ? "colour" : "natural", res.iterations, res.relres,
                  rref.iterations, rbj.iterations, e, er);
    assert_true(res.relres < o.tol);
    assert_true(e <= 1e-8 && er <= 1e-8);
    assert_true(res.iterations < rbj.iterations);
    assert_true(abs(res.iterations - rref.iterations) <= 3 + rref.iterations / 20);
    /* a warm start from the solution converges at once */
    assert_int_equal(sj_ssor_solve(&c.S, &c.op, &o, c.s->w.b, x, &res, w), SJ_PCG_CONVERGED);
    assert_true(res.iterations <= 2);
    sj_pcg_work_free(&w);
    free(x); free(xr); free(xb);
    ssor_case_free(&c);
}

static void test_ssor_recovers_cholmod_walls(void **state)
{
    (void)state;
    ssor_recovers_cholmod(ST_WALLS_CONTACT, SJ_SSOR_NATURAL);
    ssor_recovers_cholmod(ST_WALLS_CONTACT, SJ_SSOR_COLOUR);
}

static void test_ssor_recovers_cholmod_le(void **state)
{
    (void)state;
    ssor_recovers_cholmod(ST_LE_CONTACT, SJ_SSOR_NATURAL);
    ssor_recovers_cholmod(ST_LE_CONTACT, SJ_SSOR_COLOUR);
}

/* The implicit spring blocks in the stream (sj_op_build_springs), checked three ways: the apply
 * is bitwise the same on 1 and 2 partitions (each row gets the same adds in the same order); it
 * agrees with its readable twin sj_op_apply_ref; and it equals the operator without springs
 * plus every spring block as kernels/contact.h sj_contact_stiffness writes it, applied pair by
 * pair with kernels/lubrication.h sj_lub_pair_apply_ref (the form the right-hand side and the
 * CHOLMOD assembly use), walls (the top-wall unknown) and Lees-Edwards. */
static void test_stiff_rows_partitioned(void **state)
{
    (void)state;
    const int kinds[2] = {ST_WALLS_CONTACT, ST_LE_CONTACT};
    for (int u = 0; u < 2; u++) {
        ssor_case c;
        ssor_case_make(&c, kinds[u], 1600, 1, SJ_SSOR_NATURAL);
        assert_true(c.op.n_spr > 0);
        const int nd = c.op.n_dof;
        double *x = vec(nd), *y1 = vec(nd), *y2 = vec(nd), *yr = vec(nd), *yb = vec(nd);
        uint64_t rs = 23;
        vrand(nd, x, &rs);
        const int T0 = omp_get_max_threads();
        omp_set_num_threads(1);
        sj_op_set_threads(&c.op, 1, NULL);
        sj_op_apply(&c.op, x, y1);
        omp_set_num_threads(2);
        sj_op_set_threads(&c.op, 2, NULL);
        c.op.par_min = 1;
        sj_op_apply(&c.op, x, y2);
        omp_set_num_threads(T0);
        sj_op_apply_ref(&c.op, x, yr);
        /* the springs one by one on top of the lubrication-only operator */
        const sj_sim *s = c.s;
        const sj_pairs *pl = &s->pl;
        const int nm = s->p.n_mob;
        sj_op bare = {0};
        build(&bare, s);
        sj_op_apply(&bare, x, yb);
        int top_springs = 0;
        for (int q = 0; q < pl->np; q++) {
            if (!c.on[q]) continue;
            const int i = pl->i[q], j = pl->j[q], kj = s->p.kind[j];
            sj_lub_coef k;
            sj_contact_stiffness(&s->cp, s->p.a[i], s->p.a[j], c.state[q], test_spring_dt(s), &k);
            const double wv[3] = {0.0, c.op.wall_dof ? x[3 * nm] : 0.0, 0.0}, z[3] = {0, 0, 0};
            const double *vj = kj == SJ_MOBILE ? x + 3 * j : (kj == SJ_WALL_TOP ? wv : z);
            double fi[3] = {0, 0, 0}, fj[3] = {0, 0, 0};
            sj_lub_pair_apply_ref(&k, pl->nx[q], pl->ny[q], x + 3 * i, vj, fi, fj);
            for (int a = 0; a < 3; a++) yb[3 * i + a] += fi[a];
            if (kj == SJ_MOBILE)
                for (int a = 0; a < 3; a++) yb[3 * j + a] += fj[a];
            else if (kj == SJ_WALL_TOP && c.op.wall_dof) {
                yb[3 * nm] += fj[1];
                top_springs++;
            }
        }
        double eb = rel_diff(nd, y1, yb);
        print_message("  %s: %d spring entries (%d on the top wall), %d wall entries; 1 vs 2 "
                      "partitions bitwise, against the readable twin %.1e, against lubrication + "
                      "sj_contact_stiffness blocks %.1e\n", st_name[kinds[u]], c.op.n_spr,
                      top_springs, c.op.nw, rel_diff(nd, y1, yr), eb);
        assert_memory_equal(y1, y2, (size_t)nd * sizeof(double));
        assert_true(rel_diff(nd, y1, yr) <= 1e-13);
        assert_true(eb <= 1e-13);
        /* 4 lubrication + 4 spring classes between mobile particles: the AVX2 kernel's
         * eight-class permute path, against the readable twin */
        assert_true(c.op.n_cls_mm > 4 && c.op.n_cls_mm <= 8);
        const sj_kernels *tabs[2] = {sj_dispatch_ref(), sj_dispatch_avx2()};
        for (int t = 0; t < 2; t++) {
            if (!tabs[t]) continue;
            sj_op_apply_with(&c.op, tabs[t], x, y2);
            print_message("    %s kernels with %d mobile classes: %.1e\n", tabs[t]->name,
                          c.op.n_cls_mm, rel_diff(nd, y2, yr));
            assert_true(rel_diff(nd, y2, yr) <= 1e-13);
        }
        if (u == 0) assert_true(top_springs > 0);
        sj_op_free(&bare);
        free(x); free(y1); free(y2); free(yr); free(yb);
        ssor_case_free(&c);
    }
}

/* The one-region PCG (solver/pcg_op.h) against the generic sj_pcg_solve on the same operator and
 * preconditioner: the same stopping rule, the same iterations to within one (the partial sums
 * are added in another order), solutions within the tolerance; and its own result the same on
 * 1 and 2 threads up to that summation order, bitwise on a repeat. */
static void test_pcg_one_region(void **state)
{
    (void)state;
    /* with implicit contact blocks (the apply's serial part), and Lees-Edwards without them:
     * then the threads' blocks are their partitions' rows (the path with three barriers) */
    const int kinds[3] = {ST_WALLS_CONTACT, ST_LE_CONTACT, ST_LE_CONTACT};
    for (int u = 0; u < 3; u++) {
        ssor_case c;
        ssor_case_make(&c, kinds[u], 1600, u < 2, SJ_SSOR_NATURAL);
        const int nd = c.op.n_dof;
        sj_pcg_work *w = sj_pcg_work_alloc(nd);
        sj_pcg_opts o = sj_pcg_defaults();
        o.tol = 1e-10;
        o.maxit = 20000;
        double *xg = vec(nd), *x1 = vec(nd), *x2 = vec(nd), *x3 = vec(nd);
        sj_pcg_result rg, r1, r2, r3;
        assert_int_equal(sj_pcg_solve(&o, nd, sj_op_apply, &c.op, sj_bjacobi3_apply, c.P,
                                      c.s->w.b, xg, &rg, w), SJ_PCG_CONVERGED);
        const int T0 = omp_get_max_threads();
        omp_set_num_threads(1);
        assert_int_equal(sj_pcg_solve_op(&o, &c.op, c.P, c.s->w.b, x1, &r1, w), SJ_PCG_CONVERGED);
        omp_set_num_threads(2);
        sj_op_set_threads(&c.op, 2, NULL);
        c.op.par_min = 1; /* force the partitioned apply */
        assert_int_equal(sj_pcg_solve_op(&o, &c.op, c.P, c.s->w.b, x2, &r2, w), SJ_PCG_CONVERGED);
        assert_int_equal(sj_pcg_solve_op(&o, &c.op, c.P, c.s->w.b, x3, &r3, w), SJ_PCG_CONVERGED);
        omp_set_num_threads(T0);
        print_message("  %s%s: generic %d iterations, one region 1 thread %d, 2 threads %d "
                      "(true residuals %.1e %.1e %.1e)\n", st_name[kinds[u]],
                      u < 2 ? " + springs" : "", rg.iterations,
                      r1.iterations, r2.iterations, rg.relres, r1.relres, r2.relres);
        assert_true(abs(r1.iterations - rg.iterations) <= 1);
        assert_true(abs(r2.iterations - rg.iterations) <= 1);
        assert_true(r1.relres < o.tol && r2.relres < o.tol);
        double e1 = rel_diff(nd, x1, xg), e2 = rel_diff(nd, x2, xg);
        assert_true(e1 < 1e-6 && e2 < 1e-6);
        assert_memory_equal(x2, x3, (size_t)nd * sizeof(double)); /* repeatable */
        free(xg); free(x1); free(x2); free(x3);
        sj_pcg_work_free(&w);
        ssor_case_free(&c);
    }
}

/* The per-body stopping test (solver/pcg.h force_bound): the generic and the one-region CG stop
 * on it with every body's true residual below its bound, at the same iteration on 1 and 2
 * threads, no later than the 2-norm test at that bound (which implies it) and earlier on these
 * states; a bound out of reach gives maxit, options that do not fit the system a bad argument. */
static void test_pcg_body_test(void **state)
{
    (void)state;
    const int kinds[2] = {ST_WALLS_CONTACT, ST_LE_CONTACT};
    for (int u = 0; u < 2; u++) {
        ssor_case c;
        ssor_case_make(&c, kinds[u], 1600, 1, SJ_SSOR_NATURAL);
        const int nd = c.op.n_dof, nm = c.op.n_mob, tail = nd - 3 * nm;
        const double *b = c.s->w.b;
        double fm = 0.0, bb = 0.0;
        for (int k = 0; k < nm; k++) fm = fmax(fm, hypot(b[3 * k], b[3 * k + 1]));
        for (int k = 0; k < nd; k++) bb += b[k] * b[k];
        sj_pcg_work *w = sj_pcg_work_alloc(nd);
        sj_pcg_opts o = sj_pcg_defaults();
        o.maxit = 20000;
        o.force_bound = 1e-6 * fm;
        o.tail_bound = tail ? fmax(o.force_bound, 1e-6 * fabs(b[nd - 1])) : 0.0;
        o.force_nb = nm;
        sj_pcg_opts o2 = o; /* the 2-norm at the same bound */
        o2.force_bound = 0.0;
        o2.tol = o.force_bound / sqrt(bb);
        double *xg = vec(nd), *x1 = vec(nd), *x2 = vec(nd), *xt = vec(nd);
        sj_pcg_result rg, r1, r2, rt;
        assert_int_equal(sj_pcg_solve(&o, nd, sj_op_apply, &c.op, sj_bjacobi3_apply, c.P, b, xg,
                                      &rg, w), SJ_PCG_CONVERGED);
        const double eg = sj_pcg_body_excess(w->r, nm, tail, o.force_bound, o.tail_bound);
        const int T0 = omp_get_max_threads();
        omp_set_num_threads(1);
        assert_int_equal(sj_pcg_solve_op(&o, &c.op, c.P, b, x1, &r1, w), SJ_PCG_CONVERGED);
        const double e1 = sj_pcg_body_excess(w->r, nm, tail, o.force_bound, o.tail_bound);
        omp_set_num_threads(2);
        sj_op_set_threads(&c.op, 2, NULL);
        c.op.par_min = 1;
        assert_int_equal(sj_pcg_solve_op(&o, &c.op, c.P, b, x2, &r2, w), SJ_PCG_CONVERGED);
        const double e2 = sj_pcg_body_excess(w->r, nm, tail, o.force_bound, o.tail_bound);
        omp_set_num_threads(T0);
        assert_int_equal(sj_pcg_solve(&o2, nd, sj_op_apply, &c.op, sj_bjacobi3_apply, c.P, b, xt,
                                      &rt, w), SJ_PCG_CONVERGED);
        print_message("  %s: per-body test %d / %d / %d iterations (generic, 1 and 2 threads), "
                      "excess %.2f %.2f %.2f; 2-norm at the bound %d\n", st_name[kinds[u]],
                      rg.iterations, r1.iterations, r2.iterations, eg, e1, e2, rt.iterations);
        assert_true(eg < 1.0 && e1 < 1.0 && e2 < 1.0);
        assert_true(eg > 0.0 && e1 > 0.0 && e2 > 0.0);
        assert_true(abs(r1.iterations - rg.iterations) <= 1);
        assert_true(abs(r2.iterations - rg.iterations) <= 1);
        assert_true(rg.iterations < rt.iterations);
        /* out of reach in 3 iterations: maxit, with the measure still above its bound */
        memset(x1, 0, (size_t)nd * sizeof *x1);
        sj_pcg_opts o3 = o;
        o3.maxit = 3;
        assert_int_equal(sj_pcg_solve_op(&o3, &c.op, c.P, b, x1, &r1, w), SJ_PCG_MAXIT);
        assert_true(sj_pcg_body_excess(w->r, nm, tail, o.force_bound, o.tail_bound) >= 1.0);
        memset(x1, 0, (size_t)nd * sizeof *x1);
        assert_int_equal(sj_pcg_solve(&o3, nd, sj_op_apply, &c.op, sj_bjacobi3_apply, c.P, b, x1,
                                      &r1, w), SJ_PCG_MAXIT);
        /* options that do not fit: blocks for another size, a tail without its bound */
        o3 = o;
        o3.force_nb = nm - 1;
        assert_int_equal(sj_pcg_solve_op(&o3, &c.op, c.P, b, x1, &r1, w), SJ_PCG_BADARG);
        assert_int_equal(sj_pcg_solve(&o3, nd, sj_op_apply, &c.op, sj_bjacobi3_apply, c.P, b, x1,
                                      &r1, w), SJ_PCG_BADARG);
        if (tail) {
            o3 = o;
            o3.tail_bound = 0.0;
            assert_int_equal(sj_pcg_solve_op(&o3, &c.op, c.P, b, x1, &r1, w), SJ_PCG_BADARG);
        }
        free(xg); free(x1); free(x2); free(xt);
        sj_pcg_work_free(&w);
        ssor_case_free(&c);
    }
}

static void test_pcg_recovers_cholmod_walls(void **state)
{
    (void)state;
    pcg_recovers_cholmod(ST_WALLS_CONTACT);
}
static void test_pcg_recovers_cholmod_le(void **state)
{
    (void)state;
    pcg_recovers_cholmod(ST_LE_CONTACT);
}

/* ---- build: buffer reuse, errors, byte model ---------------------------------------------- */

static void test_build_reuse_and_errors(void **state)
{
    (void)state;
    sj_sim *a = make_state(ST_LE_CONTACT, 300), *b = make_state(ST_WALLS, 150);
    sj_op fresh = {0}, reused = {0};
    build(&fresh, a);
    build(&reused, b);
    build(&reused, a); /* smaller-to-larger and back: buffers reused or grown */
    int nd = fresh.n_dof;
    double *x = vec(nd), *y1 = vec(nd), *y2 = vec(nd);
    uint64_t rs = 3;
    vrand(nd, x, &rs);
    sj_op_apply(&fresh, x, y1);
    sj_op_apply(&reused, x, y2);
    assert_memory_equal(y1, y2, (size_t)nd * sizeof(double));
    /* the byte model: 41 B per pair in the stream, and the total stays lean */
    size_t bytes = sj_op_bytes_per_apply(&fresh);
    size_t expect = 41 * (size_t)(fresh.np + fresh.nw + fresh.n_top) + 45 * (size_t)fresh.n_bnd +
                    72 * (size_t)fresh.n_mob + 56 * (size_t)fresh.n_cls;
    assert_int_equal(bytes, expect);
    assert_true((double)bytes / (fresh.np + fresh.nw) < 100.0);
    /* errors: bad delta; more distinct radii than the class table holds */
    sj_status st = SJ_STATUS_INIT;
    assert_int_equal(sj_op_build(&reused, &a->p, &a->pl, 0.0, 0.5, 0, &st), SJ_ERR_INPUT);
    assert_non_null(strstr(st.msg, "delta"));
    for (int k = 0; k < a->p.n_mob; k++) a->p.a[k] *= 1.0 + 1e-6 * k;
    assert_int_equal(sj_op_build(&reused, &a->p, &a->pl, a->prm.delta, a->prm.h_cut, 0, &st),
                     SJ_ERR_LIMIT);
    assert_non_null(strstr(st.msg, "distinct radii"));
    assert_non_null(strstr(st.file, "solver/operator.c"));
    free(x); free(y1); free(y2);
    sj_op_free(&fresh);
    sj_op_free(&reused);
    assert_null(reused.i);
    free_state(a);
    free_state(b);
}

/* The parallel build of a list in CSR form (row chunks per thread) gives the stream of the serial
 * build for any pair order, entry for entry, on 1 and 2 threads, with and without springs,
 * walls (the top-wall unknown) and Lees-Edwards; and a list out of CSR form (one pair turned
 * round) falls back to the serial build, which still gives the same operator. */
static int same_stream(const sj_op *a, const sj_op *b)
{
    const size_t e = (size_t)a->np + a->nw;
    return a->np == b->np && a->nw == b->nw && a->n_spr == b->n_spr && a->n_top == b->n_top &&
           a->n_cls == b->n_cls && a->n_cls_mm == b->n_cls_mm &&
           !memcmp(a->i, b->i, e * sizeof(int32_t)) && !memcmp(a->j, b->j, e * sizeof(int32_t)) &&
           !memcmp(a->nx, b->nx, e * sizeof(double)) && !memcmp(a->ny, b->ny, e * sizeof(double)) &&
           !memcmp(a->ginv, b->ginv, e * sizeof(double)) && !memcmp(a->L, b->L, e * sizeof(double)) &&
           !memcmp(a->cls, b->cls, e) &&
           !memcmp(a->rowp, b->rowp, ((size_t)a->n_mob + 1) * sizeof(int)) &&
           !memcmp(a->ktab, b->ktab, (size_t)SJ_OPK_NCOEF * SJ_OPK_MAX_CLASS * sizeof(double));
}

/* Pair q of the list turned round: (j, i) with the normal negated, the same pair. */
static void turn_round(sj_pairs *pl, int q)
{
    const int t = pl->i[q];
    pl->i[q] = pl->j[q];
    pl->j[q] = t;
    pl->nx[q] = -pl->nx[q];
    pl->ny[q] = -pl->ny[q];
}

static void test_build_csr_matches_any(void **state)
{
    (void)state;
    const int kinds[2] = {ST_WALLS_CONTACT, ST_LE_CONTACT};
    const int T0 = omp_get_max_threads();
    for (int u = 0; u < 4; u++) {
        ssor_case c;
        ssor_case_make(&c, kinds[u % 2], 1600, u / 2, SJ_SSOR_NATURAL);
        const sj_sim *s = c.s;
        const sj_op_springs sp = {c.on, c.state, &s->cp, test_spring_dt(s)};
        const sj_op_springs *spp = u / 2 ? &sp : NULL;
        sj_op any = {0}, csr = {0};
        any.csr_build = -1;
        assert_int_equal(sj_op_build_springs(&any, &s->p, &s->pl, NULL, NULL, s->prm.delta,
                                             s->prm.h_cut, wall_dof_of(s), spp, NULL), SJ_OK);
        assert_int_equal(any.built_csr, 0);
        for (int T = 1; T <= 2; T++) {
            omp_set_num_threads(T);
            csr.par_min = 1;
            assert_int_equal(sj_op_build_springs(&csr, &s->p, &s->pl, NULL, NULL, s->prm.delta,
                                                 s->prm.h_cut, wall_dof_of(s), spp, NULL), SJ_OK);
            assert_int_equal(csr.built_csr, 1);
            assert_true(same_stream(&any, &csr));
        }
        omp_set_num_threads(T0);
        print_message("  %s%s: %d + %d entries, CSR build on 1 and 2 threads = serial build\n",
                      st_name[kinds[u % 2]], u / 2 ? " + springs" : "", any.np, any.nw);
        /* turned round: (j, i) with the normal negated is the same pair, not the CSR form */
        sj_pairs *pl = &c.s->pl;
        const int q = pl->np / 2;
        turn_round(pl, q);
        if (pl->i[q] < s->p.n_mob) { /* a mobile-mobile pair: the same operator */
            omp_set_num_threads(2);
            assert_int_equal(sj_op_build_springs(&csr, &s->p, pl, NULL, NULL, s->prm.delta,
                                                 s->prm.h_cut, wall_dof_of(s), spp, NULL), SJ_OK);
            omp_set_num_threads(T0);
            assert_int_equal(csr.built_csr, 0);
            assert_true(same_stream(&any, &csr));
        }
        turn_round(pl, q);
        sj_op_free(&any);
        sj_op_free(&csr);
        ssor_case_free(&c);
    }
}

/* sj_op_build_gap with the step's gap functions (the dispatched batch kernel, as sim/sim.c
 * passes them) gives the operator of sj_op_build (libm logs, NULL) to rounding, walls and LE. */
static void test_build_with_step_gaps(void **state)
{
    (void)state;
    const int kinds[2] = {ST_WALLS_CONTACT, ST_LE_CONTACT};
    for (int u = 0; u < 2; u++) {
        sj_sim *s = make_state(kinds[u], 300);
        const sj_pairs *pl = &s->pl;
        double *ig = vec(pl->np), *L = vec(pl->np);
        sj_dispatch()->pairs_gap(pl->np, pl->h, s->prm.delta, s->prm.h_cut, ig, L);
        sj_op a = {0}, b = {0};
        build(&a, s);
        assert_int_equal(sj_op_build_gap(&b, &s->p, pl, ig, L, s->prm.delta, s->prm.h_cut,
                                         wall_dof_of(s), NULL), SJ_OK);
        assert_int_equal(a.np, b.np);
        assert_int_equal(a.nw, b.nw);
        int nd = a.n_dof;
        double *x = vec(nd), *ya = vec(nd), *yb = vec(nd);
        uint64_t rs = 5;
        vrand(nd, x, &rs);
        sj_op_apply(&a, x, ya);
        sj_op_apply(&b, x, yb);
        double d = rel_diff(nd, yb, ya);
        print_message("  %s: step gaps vs libm: rel diff %.2e\n", st_name[kinds[u]], d);
        assert_true(d <= 1e-14);
        assert_int_equal(sj_op_build_gap(&b, &s->p, pl, ig, NULL, s->prm.delta, s->prm.h_cut,
                                         wall_dof_of(s), NULL), SJ_ERR_INPUT);
        free(x); free(ya); free(yb); free(ig); free(L);
        sj_op_free(&a);
        sj_op_free(&b);
        free_state(s);
    }
}

static void test_dispatch(void **state)
{
    (void)state;
    sj_dispatch_init();
    const sj_kernels *k1 = sj_dispatch();
    sj_dispatch_init(); /* idempotent */
    assert_ptr_equal(sj_dispatch(), k1);
    assert_non_null(k1->op_pairs);
    assert_non_null(k1->op_pairs_j);
    const char *force = getenv("SJ_FORCE_REF");
    int forced = force && strcmp(force, "1") == 0;
    const char *want = (!forced && sj_dispatch_avx2()) ? "avx2" : "ref";
    assert_string_equal(sj_dispatch_name(), want);
    assert_string_equal(sj_dispatch_ref()->name, "ref");
    assert_ptr_equal(sj_dispatch_ref()->op_pairs, sj_op_pairs_ref);
    print_message("  dispatch: %s (SJ_FORCE_REF=%s)\n", sj_dispatch_name(), force ? force : "");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dispatch),
        cmocka_unit_test(test_ref_matches_assembled_walls),
        cmocka_unit_test(test_ref_matches_assembled_le),
        cmocka_unit_test(test_ref_matches_assembled_walls_contacts),
        cmocka_unit_test(test_ref_matches_assembled_le_contacts),
        cmocka_unit_test(test_ref_matches_assembled_many_classes),
        cmocka_unit_test(test_ref_kernels_match_ref),
        cmocka_unit_test(test_avx2_matches_ref),
        cmocka_unit_test(test_avx2_prefetch_bitwise),
        cmocka_unit_test(test_build_with_step_gaps),
        cmocka_unit_test(test_symmetric_positive),
        cmocka_unit_test(test_diag_blocks_match_assembled),
        cmocka_unit_test(test_threads_agree_and_repeat),
        cmocka_unit_test(test_pcg_recovers_cholmod_walls),
        cmocka_unit_test(test_pcg_recovers_cholmod_le),
        cmocka_unit_test(test_ssor_algebra),
        cmocka_unit_test(test_ssor_colour_threads),
        cmocka_unit_test(test_ssor_colour_reuse),
        cmocka_unit_test(test_stiff_rows_partitioned),
        cmocka_unit_test(test_build_csr_matches_any),
        cmocka_unit_test(test_pcg_one_region),
        cmocka_unit_test(test_pcg_body_test),
        cmocka_unit_test(test_ssor_recovers_cholmod_walls),
        cmocka_unit_test(test_ssor_recovers_cholmod_le),
        cmocka_unit_test(test_build_reuse_and_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
