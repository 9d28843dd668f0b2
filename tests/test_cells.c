/* Tests of the cell-list pair list (kernels/cells.c, docs/physics.md §6).
 *
 * Oracles: (1) the O(n^2) twin sj_pairlist_build_ref, which must give the identical list (same
 * pairs, order, CSR offsets, history); (2) an all-images distance computation written here
 * without sj_box_sep (images (x_j + k_y le_shift + k_x lx, y_j + k_y ly)), valid for boxes wider
 * and taller than two list distances, where the nearest image is unique within range.
 * Packings: random bidisperse (radii 1/1.2 and 1.4/1.2 in equal area), overlaps allowed —
 * the list does not care, and dense random placement gives many pairs near the cut-off.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "kernels/cells.h"

static const double SJ_PI = 3.14159265358979323846;
static const double A_S = 1.0, A_L = 1.4; /* a = the small radius (docs/physics.md §2) */
static const double H_CUT = 0.5, SKIN = 0.3;

static uint64_t rng_next(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double urand(uint64_t *s) { return (double)(rng_next(s) >> 11) * 0x1.0p-53; }

/* equal area: N_s a_s^2 = N_l a_l^2, so P(small) = 1.96 / 2.96 */
static double draw_radius(uint64_t *s) { return urand(s) < 1.96 / 2.96 ? A_S : A_L; }

static double rc_max(void) { return 2.0 * A_L * (1.0 + 0.5 * H_CUT) + SKIN; }

/* Lees–Edwards box of n mobile particles at area fraction phi (counted without overlaps) and
 * aspect ly / lx; positions uniform in [0, lx) x [0, ly). */
static void make_le(sj_particles *p, sj_box *b, int n, double phi, double aspect, double shift_frac,
                    uint64_t seed)
{
    assert_int_equal(sj_particles_alloc(p, n, NULL), 0);
    p->n_mob = n;
    double area = 0.0;
    for (int k = 0; k < n; k++) {
        p->a[k] = draw_radius(&seed);
        area += SJ_PI * p->a[k] * p->a[k];
    }
    memset(b, 0, sizeof *b);
    b->kind = SJ_GEOM_LE;
    b->lx = sqrt(area / phi / aspect);
    b->ly = aspect * b->lx;
    b->le_shift = shift_frac * b->lx;
    for (int k = 0; k < n; k++) {
        p->x[k] = urand(&seed) * b->lx;
        p->y[k] = urand(&seed) * b->ly;
    }
}

/* Walls box: n_mob mobile particles in [0, lx) x [0.5, H - 0.5], a rough row of wall particles
 * at y = 0 (kind 1) and one at y = H (kind 2), spaced 2 a_s along x, after the mobile ones. */
static void make_walls(sj_particles *p, sj_box *b, int n_mob, double lx, double H, uint64_t seed)
{
    int nw = (int)(lx / (2.0 * A_S));
    assert_int_equal(sj_particles_alloc(p, n_mob + 2 * nw, NULL), 0);
    p->n_mob = n_mob;
    memset(b, 0, sizeof *b);
    b->kind = SJ_GEOM_WALLS;
    b->lx = lx;
    b->y_bot = 0.0;
    b->y_top = H;
    for (int k = 0; k < n_mob; k++) {
        p->a[k] = draw_radius(&seed);
        p->x[k] = urand(&seed) * lx;
        p->y[k] = 0.5 + urand(&seed) * (H - 1.0);
    }
    for (int r = 0; r < 2; r++)
        for (int q = 0; q < nw; q++) {
            int k = n_mob + r * nw + q;
            p->a[k] = A_S;
            p->x[k] = (q + 0.5) * lx / nw;
            p->y[k] = r ? H : 0.0;
            p->kind[k] = r ? SJ_WALL_TOP : SJ_WALL_BOT;
        }
}

static void assert_lists_equal(const sj_pairs *A, const sj_pairs *B, int n)
{
    assert_int_equal(A->np, B->np);
    for (int k = 0; k <= n; k++) assert_int_equal(A->start[k], B->start[k]);
    for (int k = 0; k < A->np; k++) {
        assert_int_equal(A->i[k], B->i[k]);
        assert_int_equal(A->j[k], B->j[k]);
        assert_true(A->xi[k] == B->xi[k]);
        assert_int_equal(A->contact[k], B->contact[k]);
    }
}

/* CSR layout, i < j sorted within a row, no wall-wall pair, buffers sized for the geometry. */
static void assert_list_structure(const sj_pairs *pl, const sj_particles *p)
{
    assert_int_equal(pl->start[0], 0);
    assert_int_equal(pl->start[p->n], pl->np);
    assert_true(pl->cap >= pl->np);
    assert_non_null(pl->nx);
    assert_non_null(pl->ny);
    assert_non_null(pl->dist);
    assert_non_null(pl->h);
    assert_non_null(pl->dvx_inf);
    for (int i = 0; i < p->n; i++) {
        assert_true(pl->start[i + 1] >= pl->start[i]);
        for (int k = pl->start[i]; k < pl->start[i + 1]; k++) {
            assert_int_equal(pl->i[k], i);
            assert_true(pl->j[k] > i && pl->j[k] < p->n);
            if (k > pl->start[i]) assert_true(pl->j[k] > pl->j[k - 1]);
            assert_false(p->kind[i] != SJ_MOBILE && p->kind[pl->j[k]] != SJ_MOBILE);
        }
    }
}

static int find_pair(const sj_pairs *pl, int i, int j)
{
    int lo = pl->start[i], hi = pl->start[i + 1] - 1;
    while (lo <= hi) {
        int m = (lo + hi) / 2;
        if (pl->j[m] == j) return m;
        if (pl->j[m] < j) lo = m + 1;
        else hi = m - 1;
    }
    return -1;
}

/* All-images distance without sj_box_sep: images of j at (x_j + ky s + kx lx, y_j + ky ly). */
static double dist_all_images(const sj_box *b, double xi, double yi, double xj, double yj)
{
    double best = INFINITY;
    int ky_max = b->kind == SJ_GEOM_LE ? 1 : 0;
    for (int ky = -ky_max; ky <= ky_max; ky++)
        for (int kx = -2; kx <= 2; kx++) {
            double dx = xj + ky * b->le_shift + kx * b->lx - xi;
            double dy = yj + ky * b->ly - yi;
            double d = sqrt(dx * dx + dy * dy);
            best = d < best ? d : best;
        }
    return best;
}

/* Every pair inside the list distance is listed, every listed pair is inside it (relative
 * tolerance 1e-12 on the boundary, where the two computations may round differently). */
static void assert_matches_all_images(const sj_pairs *pl, const sj_particles *p, const sj_box *b)
{
    double fac = 1.0 + 0.5 * H_CUT;
    long inside = 0;
    for (int i = 0; i < p->n; i++)
        for (int j = i + 1; j < p->n; j++) {
            if (p->kind[i] != SJ_MOBILE && p->kind[j] != SJ_MOBILE) continue;
            double d = dist_all_images(b, p->x[i], p->y[i], p->x[j], p->y[j]);
            double rc = (p->a[i] + p->a[j]) * fac + SKIN;
            int listed = find_pair(pl, i, j) >= 0;
            if (d < rc * (1.0 - 1e-12)) {
                assert_true(listed);
                inside++;
            }
            if (listed) assert_true(d < rc * (1.0 + 1e-12));
        }
    assert_true(inside > 0);
    assert_true(labs(inside - pl->np) <= 2);
}

/* Fast list == reference list; optionally also == the all-images oracle. */
static void check_config(const sj_particles *p, const sj_box *b, int indep)
{
    sj_cells c;
    memset(&c, 0, sizeof c);
    sj_pairs fast, ref;
    memset(&fast, 0, sizeof fast);
    memset(&ref, 0, sizeof ref);
    assert_int_equal(sj_pairlist_build(&c, p, b, H_CUT, SKIN, &fast, NULL), 0);
    assert_int_equal(sj_pairlist_build_ref(p, b, H_CUT, SKIN, &ref, NULL), 0);
    assert_list_structure(&fast, p);
    assert_lists_equal(&fast, &ref, p->n);
    if (indep) assert_matches_all_images(&fast, p, b);
    sj_pairs_free(&fast);
    sj_pairs_free(&ref);
    sj_cells_free(&c);
}

/* (a) periodic-x box between two rough walls */
static void test_walls_box_matches_ref(void **state)
{
    (void)state;
    sj_particles p;
    sj_box b;
    make_walls(&p, &b, 2400, 60.0, 50.0, 11);
    check_config(&p, &b, 1);
    /* wall–mobile pairs are listed, wall–wall pairs are not (assert_list_structure) */
    sj_cells c;
    memset(&c, 0, sizeof c);
    sj_pairs pl;
    memset(&pl, 0, sizeof pl);
    assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
    int wall_mob = 0;
    for (int k = 0; k < pl.np; k++) wall_mob += p.kind[pl.i[k]] != 0 || p.kind[pl.j[k]] != 0;
    assert_true(wall_mob > 20);
    sj_pairs_free(&pl);
    sj_cells_free(&c);
    sj_particles_free(&p);
}

/* (b) Lees–Edwards, several image offsets, square / tall / wide boxes */
static void test_le_shifts_match_ref(void **state)
{
    (void)state;
    const double shifts[] = {0.0, 1.0 / 3.0, 0.5, 0.37, 0.999, 1.0 - 1e-12};
    const double aspects[] = {1.0, 8.0, 1.0 / 8.0};
    uint64_t seed = 100;
    for (size_t ia = 0; ia < sizeof aspects / sizeof aspects[0]; ia++)
        for (size_t is = 0; is < sizeof shifts / sizeof shifts[0]; is++) {
            sj_particles p;
            sj_box b;
            make_le(&p, &b, ia == 0 ? 1500 : 900, 0.8, aspects[ia], shifts[is], seed++);
            assert_true(b.le_shift < b.lx);
            check_config(&p, &b, 1);
            sj_particles_free(&p);
        }
}

/* (c) small boxes: 1, 2 or 3 cells per direction, walls and Lees–Edwards */
static void test_small_boxes_match_ref(void **state)
{
    (void)state;
    const double rc = rc_max();
    const double sizes[] = {0.7, 1.05, 1.6, 2.1, 2.6, 3.2};
    const double shifts[] = {0.0, 1.0 / 3.0, 0.71, 1.0 - 1e-12};
    uint64_t seed = 7;
    int n_pairs = 0;
    for (size_t ix = 0; ix < 6; ix++)
        for (size_t iy = 0; iy < 6; iy++)
            for (size_t is = 0; is < 4; is++) {
                sj_particles p;
                sj_box b;
                double lx = sizes[ix] * rc, ly = sizes[iy] * rc;
                int n = 4 + (int)(1.2 * lx * ly / (SJ_PI * 1.0));
                assert_int_equal(sj_particles_alloc(&p, n, NULL), 0);
                p.n_mob = n;
                memset(&b, 0, sizeof b);
                b.kind = SJ_GEOM_LE;
                b.lx = lx;
                b.ly = ly;
                b.le_shift = shifts[is] * lx;
                for (int k = 0; k < n; k++) {
                    p.a[k] = draw_radius(&seed);
                    p.x[k] = urand(&seed) * lx;
                    p.y[k] = urand(&seed) * ly;
                }
                /* the nearest image is unique within range only for boxes > 2 rc */
                check_config(&p, &b, lx > 2.0 * rc && ly > 2.0 * rc);
                sj_pairs pl;
                memset(&pl, 0, sizeof pl);
                assert_int_equal(sj_pairlist_build_ref(&p, &b, H_CUT, SKIN, &pl, NULL), 0);
                n_pairs += pl.np;
                sj_pairs_free(&pl);
                sj_particles_free(&p);
            }
    assert_true(n_pairs > 1000);
    for (size_t ix = 0; ix < 6; ix++)
        for (size_t iy = 0; iy < 6; iy++) {
            sj_particles p;
            sj_box b;
            make_walls(&p, &b, 3 + (int)(sizes[ix] * sizes[iy] * rc * rc / 3.0), sizes[ix] * rc,
                       sizes[iy] * rc, seed++);
            check_config(&p, &b, sizes[ix] > 2.1);
            sj_particles_free(&p);
        }
}

/* Hand-made Lees–Edwards case: the sign of the image shift. The image of particle 1 above
 * the box sits at (x1 + s, y1 + ly) = (7.2, 20.3), next to particle 0 at (7, 19.5); particle 2
 * would be next to particle 0 only with the opposite sign. */
static void test_le_image_sign(void **state)
{
    (void)state;
    sj_particles p;
    assert_int_equal(sj_particles_alloc(&p, 3, NULL), 0);
    p.n_mob = 3;
    sj_box b = {.kind = SJ_GEOM_LE, .lx = 20.0, .ly = 20.0, .le_shift = 5.0};
    const double xs[] = {7.0, 2.2, 11.8}, ys[] = {19.5, 0.3, 0.3};
    for (int k = 0; k < 3; k++) {
        p.x[k] = xs[k];
        p.y[k] = ys[k];
        p.a[k] = 1.0;
    }
    sj_cells c;
    memset(&c, 0, sizeof c);
    sj_pairs pl;
    memset(&pl, 0, sizeof pl);
    assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
    assert_int_equal(pl.np, 1);
    assert_int_equal(pl.i[0], 0);
    assert_int_equal(pl.j[0], 1);
    assert_int_equal(pl.start[1], 1);
    assert_int_equal(pl.start[3], 1);
    sj_pairs_free(&pl);
    sj_cells_free(&c);
    sj_particles_free(&p);
}

/* Two touching wall particles and a mobile one touching both: only the two wall–mobile pairs. */
static void test_wall_wall_excluded(void **state)
{
    (void)state;
    sj_particles p;
    assert_int_equal(sj_particles_alloc(&p, 3, NULL), 0);
    p.n_mob = 1;
    sj_box b = {.kind = SJ_GEOM_WALLS, .lx = 20.0, .y_bot = 0.0, .y_top = 10.0};
    const double xs[] = {2.0, 1.0, 3.0}, ys[] = {1.5, 0.0, 0.0};
    for (int k = 0; k < 3; k++) {
        p.x[k] = xs[k];
        p.y[k] = ys[k];
        p.a[k] = 1.0;
        p.kind[k] = k ? SJ_WALL_BOT : SJ_MOBILE;
    }
    sj_cells c;
    memset(&c, 0, sizeof c);
    sj_pairs pl;
    memset(&pl, 0, sizeof pl);
    assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
    assert_int_equal(pl.np, 2);
    assert_int_equal(pl.j[0], 1);
    assert_int_equal(pl.j[1], 2);
    /* periodic x: a mobile particle at x = 19.5 sees the wall particle at x = 1 across lx */
    p.x[0] = 19.5;
    p.y[0] = 1.0;
    assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
    assert_int_equal(pl.np, 1);
    assert_int_equal(pl.j[0], 1);
    sj_pairs_free(&pl);
    sj_cells_free(&c);
    sj_particles_free(&p);
}

static double code_of(int i, int j) { return 1.0 + i * 100003.0 + j; }

static void copy_pairs(sj_pairs *dst, const sj_pairs *src, int n)
{
    memset(dst, 0, sizeof *dst);
    assert_int_equal(sj_pairs_reserve(dst, src->np, n, NULL), 0);
    dst->np = src->np;
    memcpy(dst->start, src->start, (size_t)(n + 1) * sizeof(int));
    memcpy(dst->i, src->i, (size_t)src->np * sizeof(int));
    memcpy(dst->j, src->j, (size_t)src->np * sizeof(int));
    memcpy(dst->xi, src->xi, (size_t)src->np * sizeof(double));
    memcpy(dst->contact, src->contact, (size_t)src->np);
}

/* History: (xi, contact) follow (i, j) through a rebuild after small moves; new pairs start at
 * zero; cell and brute-force builds agree on the carried values too. */
static void history_case(sj_particles *p, const sj_box *b, uint64_t seed)
{
    const int n = p->n;
    sj_cells c;
    memset(&c, 0, sizeof c);
    sj_pairs pl;
    memset(&pl, 0, sizeof pl);
    assert_int_equal(sj_pairlist_build(&c, p, b, H_CUT, SKIN, &pl, NULL), 0);
    for (int k = 0; k < pl.np; k++) {
        pl.xi[k] = k % 3 ? 0.0 : code_of(pl.i[k], pl.j[k]);
        pl.contact[k] = k % 5 == 0;
    }
    sj_pairs old, pl_ref;
    copy_pairs(&old, &pl, n);
    copy_pairs(&pl_ref, &pl, n);
    for (int k = 0; k < p->n_mob; k++) {
        p->x[k] += 0.6 * (urand(&seed) - 0.5);
        p->y[k] += 0.6 * (urand(&seed) - 0.5);
        p->x[k] -= b->lx * floor(p->x[k] / b->lx);
        if (b->kind == SJ_GEOM_LE) p->y[k] -= b->ly * floor(p->y[k] / b->ly);
    }
    assert_int_equal(sj_pairlist_build(&c, p, b, H_CUT, SKIN, &pl, NULL), 0);
    assert_int_equal(sj_pairlist_build_ref(p, b, H_CUT, SKIN, &pl_ref, NULL), 0);
    assert_lists_equal(&pl, &pl_ref, n);
    int carried = 0, fresh = 0;
    for (int k = 0; k < pl.np; k++) {
        int o = find_pair(&old, pl.i[k], pl.j[k]);
        if (o >= 0) {
            assert_true(pl.xi[k] == old.xi[o]);
            assert_int_equal(pl.contact[k], old.contact[o]);
            if (old.xi[o] != 0.0) {
                assert_true(pl.xi[k] == code_of(pl.i[k], pl.j[k]));
                carried++;
            }
        } else {
            assert_true(pl.xi[k] == 0.0);
            assert_int_equal(pl.contact[k], 0);
            fresh++;
        }
    }
    int lost = 0;
    for (int k = 0; k < old.np; k++) lost += find_pair(&pl, old.i[k], old.j[k]) < 0;
    assert_true(carried > 100);
    assert_true(fresh > 10);
    assert_true(lost > 10);
    sj_pairs_free(&old);
    sj_pairs_free(&pl_ref);
    sj_pairs_free(&pl);
    sj_cells_free(&c);
}

static void test_history_carry_over(void **state)
{
    (void)state;
    sj_particles p;
    sj_box b;
    make_le(&p, &b, 1200, 0.8, 1.0, 1.0 / 3.0, 21);
    history_case(&p, &b, 22);
    sj_particles_free(&p);
    make_walls(&p, &b, 1200, 40.0, 40.0, 23);
    history_case(&p, &b, 24);
    sj_particles_free(&p);
}

/* Steady operation allocates nothing: rebuilds alternate between the two buffer sets, and a
 * rebuild of an unchanged configuration keeps every history value. */
static void test_rebuild_reuses_buffers(void **state)
{
    (void)state;
    sj_particles p;
    sj_box b;
    make_le(&p, &b, 800, 0.8, 1.0, 0.25, 31);
    sj_cells c;
    memset(&c, 0, sizeof c);
    sj_pairs pl;
    memset(&pl, 0, sizeof pl);
    assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
    for (int k = 0; k < pl.np; k++) pl.xi[k] = code_of(pl.i[k], pl.j[k]);
    const int np1 = pl.np;
    assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
    const void *i2 = pl.i, *xi2 = pl.xi, *s2 = pl.start, *nx2 = pl.nx, *h2 = c.head;
    assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
    assert_ptr_not_equal(pl.i, i2);
    assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
    assert_ptr_equal(pl.i, i2);
    assert_ptr_equal(pl.xi, xi2);
    assert_ptr_equal(pl.start, s2);
    assert_ptr_equal(pl.nx, nx2);
    assert_ptr_equal(c.head, h2);
    assert_int_equal(pl.np, np1);
    for (int k = 0; k < pl.np; k++) assert_true(pl.xi[k] == code_of(pl.i[k], pl.j[k]));
    sj_pairs_free(&pl);
    sj_cells_free(&c);
    sj_particles_free(&p);
}

/* Pairs of large particles placed just inside (1 - 1e-10) and just outside (1 + 1e-10) the
 * largest list distance, at random places and orientations (so many straddle cell boundaries
 * and the periodic images): the inside ones must all be found, the outside ones not. This is
 * what a cell side or search interval shorter than the list distance would break. */
static void cutoff_case(sj_box *b, double lx, double ly, uint64_t seed)
{
    const int npair = 600;
    const double rc = rc_max();
    sj_particles p;
    assert_int_equal(sj_particles_alloc(&p, 2 * npair, NULL), 0);
    p.n_mob = 2 * npair;
    for (int q = 0; q < npair; q++) {
        double th = 2.0 * SJ_PI * urand(&seed), d = rc * (q % 2 ? 1.0 + 1e-10 : 1.0 - 1e-10);
        double x0 = urand(&seed) * lx, y0 = (b->kind == SJ_GEOM_LE ? urand(&seed) : 0.5) * ly;
        double x1 = x0 + d * cos(th), y1 = y0 + d * sin(th);
        if (b->kind == SJ_GEOM_LE && y1 >= ly) { y1 -= ly; x1 -= b->le_shift; }
        if (b->kind == SJ_GEOM_LE && y1 < 0.0) { y1 += ly; x1 += b->le_shift; }
        x1 -= lx * floor(x1 / lx);
        p.x[2 * q] = x0; p.y[2 * q] = y0;
        p.x[2 * q + 1] = x1; p.y[2 * q + 1] = y1;
        p.a[2 * q] = p.a[2 * q + 1] = A_L;
    }
    sj_cells c;
    memset(&c, 0, sizeof c);
    sj_pairs pl;
    memset(&pl, 0, sizeof pl);
    assert_int_equal(sj_pairlist_build(&c, &p, b, H_CUT, SKIN, &pl, NULL), 0);
    for (int q = 0; q < npair; q++)
        assert_int_equal(find_pair(&pl, 2 * q, 2 * q + 1) >= 0, q % 2 == 0);
    check_config(&p, b, 0);
    sj_pairs_free(&pl);
    sj_cells_free(&c);
    sj_particles_free(&p);
}

static void test_pairs_at_cutoff(void **state)
{
    (void)state;
    const double rc = rc_max();
    sj_box b = {.kind = SJ_GEOM_LE, .lx = 40.0 * rc, .ly = 30.0 * rc, .le_shift = 0.3 * 40.0 * rc};
    cutoff_case(&b, b.lx, b.ly, 51);
    b.le_shift = 0.0;
    b.lx = 37.3;
    b.ly = 91.7;
    cutoff_case(&b, b.lx, b.ly, 52);
    sj_box w = {.kind = SJ_GEOM_WALLS, .lx = 30.0 * rc, .y_top = 1.0};
    cutoff_case(&w, w.lx, 1.0, 53);
}

/* Pairs at d = rc (1 - 1e-11) (rc the largest list distance) placed so that one particle sits
 * in the cell just beyond the end of the other's interval [x - rc, x + rc] when that interval
 * is rounded down: across an inner cell boundary in x and y, across the periodic x boundary and
 * across the Lees–Edwards y boundary. Box side 10.5 rc, so the grid is 10 x 10 cells of 1.05 rc
 * for any search radius in [rc, 1.05 rc); 40 filler particles keep the grid from coarsening. */
static void edge_case(const sj_box *b, double xi, double yi, double xj, double yj, uint64_t seed)
{
    const int nf = 40;
    for (int swap = 0; swap < 2; swap++) {
        sj_particles p;
        assert_int_equal(sj_particles_alloc(&p, nf + 2, NULL), 0);
        p.n_mob = nf + 2;
        for (int k = 0; k < nf + 2; k++) {
            p.a[k] = A_S;
            p.x[k] = urand(&seed) * b->lx;
            p.y[k] = urand(&seed) * b->ly;
        }
        int u = swap ? 1 : 0, v = swap ? 0 : 1;
        p.x[u] = xi; p.y[u] = yi; p.a[u] = A_L;
        p.x[v] = xj; p.y[v] = yj; p.a[v] = A_L;
        sj_cells c;
        memset(&c, 0, sizeof c);
        sj_pairs pl;
        memset(&pl, 0, sizeof pl);
        assert_int_equal(sj_pairlist_build(&c, &p, b, H_CUT, SKIN, &pl, NULL), 0);
        assert_int_equal(c.ncx, 10);
        assert_true(find_pair(&pl, 0, 1) >= 0);
        check_config(&p, b, 0);
        sj_pairs_free(&pl);
        sj_cells_free(&c);
        sj_particles_free(&p);
    }
}

static void test_cutoff_at_cell_edges(void **state)
{
    (void)state;
    const double rc = rc_max(), L = 10.5 * rc, cw = L / 10.0;
    const double d = rc * (1.0 - 1e-11), back = rc * (1.0 - 5e-11);
    sj_box b = {.kind = SJ_GEOM_LE, .lx = L, .ly = L, .le_shift = 0.3 * L};
    uint64_t seed = 61;
    double ym = 5.5 * cw, xm = 5.5 * cw;
    edge_case(&b, 2.0 * cw - back, ym, 2.0 * cw - back + d, ym, seed++);      /* inner, x */
    edge_case(&b, L - back, ym, L - back + d - L, ym, seed++);                /* periodic x */
    edge_case(&b, xm, 3.0 * cw - back, xm, 3.0 * cw - back + d, seed++);      /* inner, y */
    double xj = xm - b.le_shift;                                              /* LE y */
    edge_case(&b, xm, L - back, xj - L * floor(xj / L), L - back + d - L, seed++);
    sj_box w = {.kind = SJ_GEOM_WALLS, .lx = L, .ly = L, .y_top = L};
    edge_case(&w, 2.0 * cw - back, ym, 2.0 * cw - back + d, ym, seed++);
    edge_case(&w, L - back, ym, L - back + d - L, ym, seed++);
}

static void test_empty_and_single(void **state)
{
    (void)state;
    sj_particles p;
    sj_box b = {.kind = SJ_GEOM_WALLS, .lx = 10.0, .y_top = 5.0};
    sj_cells c;
    memset(&c, 0, sizeof c);
    sj_pairs pl;
    memset(&pl, 0, sizeof pl);
    for (int n = 0; n <= 1; n++) {
        assert_int_equal(sj_particles_alloc(&p, n, NULL), 0);
        p.n_mob = n;
        if (n) p.a[0] = 1.0;
        assert_int_equal(sj_pairlist_build(&c, &p, &b, H_CUT, SKIN, &pl, NULL), 0);
        assert_int_equal(pl.np, 0);
        assert_int_equal(pl.start[0], 0);
        assert_int_equal(pl.start[n], 0);
        assert_int_equal(sj_pairlist_build_ref(&p, &b, H_CUT, SKIN, &pl, NULL), 0);
        assert_int_equal(pl.np, 0);
        sj_particles_free(&p);
    }
    sj_pairs_free(&pl);
    sj_cells_free(&c);
}

/* Morton order: a permutation, walls in place, consecutive particles close in space, and the
 * list built on the reordered particles is again the brute-force list. */
static void test_morton_order(void **state)
{
    (void)state;
    sj_particles p;
    sj_box b;
    make_walls(&p, &b, 3000, 80.0, 50.0, 41);
    int *perm = malloc((size_t)p.n * sizeof(int));
    char *seen = calloc((size_t)p.n, 1);
    assert_non_null(perm);
    assert_non_null(seen);
    assert_int_equal(sj_cells_morton_order(&p, &b, rc_max(), perm, NULL), 0);
    for (int k = 0; k < p.n; k++) {
        assert_true(perm[k] >= 0 && perm[k] < p.n);
        assert_false(seen[perm[k]]);
        seen[perm[k]] = 1;
        if (k >= p.n_mob) assert_int_equal(perm[k], k);
    }
    double d_id = 0.0, d_z = 0.0;
    for (int k = 1; k < p.n_mob; k++) {
        d_id += hypot(p.x[k] - p.x[k - 1], p.y[k] - p.y[k - 1]);
        d_z += hypot(p.x[perm[k]] - p.x[perm[k - 1]], p.y[perm[k]] - p.y[perm[k - 1]]);
    }
    /* random order: ~0.5 box size between neighbours; Z order: about a cell */
    assert_true(d_z < 0.1 * d_id);
    assert_true(d_z / (p.n_mob - 1) < 2.0 * rc_max());
    sj_particles q;
    assert_int_equal(sj_particles_alloc(&q, p.n, NULL), 0);
    q.n_mob = p.n_mob;
    for (int k = 0; k < p.n; k++) {
        q.x[k] = p.x[perm[k]];
        q.y[k] = p.y[perm[k]];
        q.a[k] = p.a[perm[k]];
        q.kind[k] = p.kind[perm[k]];
    }
    check_config(&q, &b, 0);
    assert_int_equal(sj_cells_morton_order(&p, &b, 0.0, perm, NULL), SJ_ERR_INPUT);
    for (int k = 0; k < p.n; k++) assert_int_equal(perm[k], k);
    sj_particles_free(&q);
    free(perm);
    free(seen);
    sj_particles_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_walls_box_matches_ref),
        cmocka_unit_test(test_le_shifts_match_ref),
        cmocka_unit_test(test_small_boxes_match_ref),
        cmocka_unit_test(test_le_image_sign),
        cmocka_unit_test(test_wall_wall_excluded),
        cmocka_unit_test(test_history_carry_over),
        cmocka_unit_test(test_rebuild_reuses_buffers),
        cmocka_unit_test(test_pairs_at_cutoff),
        cmocka_unit_test(test_cutoff_at_cell_edges),
        cmocka_unit_test(test_empty_and_single),
        cmocka_unit_test(test_morton_order),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
