/* Cell-list neighbour search and pair list with per-contact history (docs/physics.md §6).
 *
 *   sj_pairlist_build                              sj_pairlist_build_ref
 *   1 grid: cells of side >= rc_s (below)           for i < j: same predicate, same carry
 *   2 counting sort of particles into cells          (O(n^2), the test oracle)
 *     (head[] offsets, next[] = particles by cell, ascending index within a cell)
 *   3 for each i in index order: the cells that can hold a j whose minimum image (sj_box_sep)
 *     lies within rc_s of i; keep j > i with d < (ai + aj)(1 + h_cut/2) + skin; sort the row
 *   4 per row: carry the history fields (xi, contact: core/state.h) over from the previous
 *     list by merging the two sorted rows
 *   5 swap the new list's topology (i, j, xi, contact, start, built in c->scratch) with *pl's:
 *     both buffers persist, so a rebuild in steady operation allocates nothing; the per-step
 *     geometry arrays (nx, ny, dist, h, dvx_inf) exist once, in *pl (17 of 57 bytes per pair
 *     are double-buffered)
 *
 * Images. x is periodic (lx). Walls: y not periodic, the grid spans [min y, max y]. Lees–Edwards:
 * the image above (y + ly) is shifted by +le_shift in x, the one below by -le_shift, which is
 * what sj_box_sep (core/state.h, the single definition of the minimum image) applies; a row
 * reached across the top boundary is therefore searched around x_i - le_shift, one across the
 * bottom around x_i + le_shift. Search intervals are per particle, [c - rc_s, c + rc_s], so a
 * row holds at most 3 cells of the interval (cells are wider than rc_s), up to 4 cells of the
 * interval of the whole cell.
 *
 * Small boxes. With fewer than 3 cells per periodic direction a neighbour cell can be reached
 * twice. In x, an interval that covers >= ncx cells becomes the whole row (once). In y (Lees–
 * Edwards with ncy < 3) every row is searched around all three image centres x_i, x_i -+
 * le_shift and the candidate cells are deduplicated: a superset of the cells that can hold the
 * image sj_box_sep picks, each visited once. Pairs are always judged by sj_box_sep, so the list
 * is the minimum-image list even when the box is smaller than two list distances (the other
 * images are then not listed: the physics needs lx, ly > 2 rc_max).
 *
 * Rounding. rc_s exceeds the largest list distance by a relative 1e-9 of the box size, so that
 * a cell assignment rounded across a boundary can never hide a listed pair.
 */
#include "kernels/cells.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* The list predicate (docs/physics.md §6): shared by the cell path and the brute-force twin so that both
 * take identical floating-point decisions. */
static inline int pair_in_list(const sj_box *b, double xi, double yi, double ai, double xj,
                               double yj, double aj, double fac, double skin)
{
    double dx, dy, dv;
    sj_box_sep(b, xi, yi, xj, yj, 0.0, &dx, &dy, &dv);
    double rc = sj_list_distance(ai, aj, fac, skin);
    return dx * dx + dy * dy < rc * rc;
}

/* Is the previous list a usable CSR over n particles? (A list built for another n, or never
 * built, carries nothing.) */
static int old_list_usable(const sj_pairs *old, int n)
{
    return old->np > 0 && old->start && old->n_start >= n + 1 && old->start[n] == old->np &&
           old->i && old->j;
}

/* Row i of nw is nw->j[k0..k1), sorted; copy the history fields from row i of old where (i, j) is in
 * both lists. Both rows are sorted by j, so one merge pass replaces a binary search per pair. */
static void carry_row(const sj_pairs *old, int use_old, int i, sj_pairs *nw, int k0, int k1)
{
    int o = use_old ? old->start[i] : 0, o1 = use_old ? old->start[i + 1] : 0;
    for (int k = k0; k < k1; k++) {
        int j = nw->j[k];
        while (o < o1 && old->j[o] < j) o++;
        int hit = o < o1 && old->j[o] == j;
#define SJ_X(name, type, tag, width, orient, cls)                                                \
        if (SJ_PAIR_HISTORY_##cls)                                                               \
            for (int e = 0; e < (width); e++)                                                    \
                nw->name[(size_t)(width) * k + e] = hit ? old->name[(size_t)(width) * o + e] : (type)0;
        SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
    }
}

static double largest_radius(const sj_particles *p)
{
    double am = 0.0;
    for (int k = 0; k < p->n; k++) am = p->a[k] > am ? p->a[k] : am;
    return am;
}

/* Grid of cells of side >= rc_s; the number of cells is capped at O(n) (a dilute system gets
 * larger cells, which the per-particle search intervals handle unchanged). */
static void grid_setup(sj_cells *c, const sj_particles *p, const sj_box *b, double rc_s)
{
    double ext, fx = floor(b->lx / rc_s), fy;
    int ncx = fx < 1.0 ? 1 : (fx > 1e8 ? 100000000 : (int)fx), ncy;
    if (b->kind == SJ_GEOM_LE) {
        c->y0 = 0.0;
        ext = b->ly;
    } else {
        double ymin = 0.0, ymax = 0.0;
        if (p->n > 0) ymin = ymax = p->y[0];
        for (int k = 1; k < p->n; k++) {
            ymin = p->y[k] < ymin ? p->y[k] : ymin;
            ymax = p->y[k] > ymax ? p->y[k] : ymax;
        }
        c->y0 = ymin;
        ext = ymax - ymin;
    }
    fy = floor(ext / rc_s);
    ncy = fy < 1.0 ? 1 : (fy > 1e8 ? 100000000 : (int)fy);
    double cap = 4.0 * p->n + 64.0;
    if ((double)ncx * ncy > cap) {
        double f = sqrt((double)ncx * ncy / cap);
        ncx = (int)(ncx / f);
        ncy = (int)(ncy / f);
        if (ncx < 1) ncx = 1;
        if (ncy < 1) ncy = 1;
    }
    c->ncx = ncx;
    c->ncy = ncy;
    c->ncell = ncx * ncy;
    c->cw = b->lx / ncx;
    /* walls: a zero-height or very thin layer is one row of any height >= rc_s */
    c->ch = (b->kind == SJ_GEOM_LE || ext >= rc_s) ? ext / ncy : rc_s;
}

static int grid_reserve(sj_cells *c, int n)
{
    if (c->ncell + 1 > c->cap_head) {
        int *h = realloc(c->head, (size_t)(c->ncell + 1) * sizeof(int));
        if (!h) return SJ_ERR_NOMEM;
        c->head = h;
        c->cap_head = c->ncell + 1;
    }
    if (n > c->cap_part) {
        int *q = realloc(c->next, (size_t)n * sizeof(int));
        if (!q) return SJ_ERR_NOMEM;
        c->next = q;
        q = realloc(c->cell_of, (size_t)n * sizeof(int));
        if (!q) return SJ_ERR_NOMEM;
        c->cell_of = q;
        c->cap_part = n;
    }
    return SJ_OK;
}

static inline int cell_x(const sj_cells *c, double lx, double x)
{
    double xw = x - lx * floor(x / lx);
    int cx = (int)(xw / c->cw);
    return cx >= c->ncx ? c->ncx - 1 : (cx < 0 ? 0 : cx);
}

static inline int cell_y(const sj_cells *c, double y)
{
    double t = floor((y - c->y0) / c->ch);
    return t >= c->ncy ? c->ncy - 1 : (t < 0 ? 0 : (int)t);
}

/* Counting sort: head[cell] .. head[cell + 1] index next[], ascending particle index inside a
 * cell (the fill is in index order), which keeps the fast list's row build deterministic. */
static void grid_fill(sj_cells *c, const sj_particles *p, const sj_box *b)
{
    int *head = c->head, *next = c->next, *cell_of = c->cell_of, nce = c->ncell;
    memset(head, 0, (size_t)(nce + 1) * sizeof(int));
    for (int k = 0; k < p->n; k++) {
        int cc = cell_y(c, p->y[k]) * c->ncx + cell_x(c, b->lx, p->x[k]);
        cell_of[k] = cc;
        head[cc + 1]++;
    }
    for (int q = 1; q <= nce; q++) head[q] += head[q - 1];
    for (int k = 0; k < p->n; k++) next[head[cell_of[k]]++] = k;
    for (int q = nce - 1; q >= 1; q--) head[q] = head[q - 1];
    head[0] = 0;
}

enum { MAX_CAND = 32 };

/* Append the cells of row `row` covering [centre - rc_s, centre + rc_s] (periodic in x). */
static inline int add_interval(const sj_cells *c, int row, double centre, double rc_s,
                               int dedupe, int *cand, int nc)
{
    /* cell indices in double first: a degenerate box (fuzz/corpus/init) must not overflow int */
    double flo = floor((centre - rc_s) / c->cw), fhi = floor((centre + rc_s) / c->cw);
    int all = !(fhi - flo + 1.0 < (double)c->ncx); /* NaN: the whole row */
    int count = all ? c->ncx : (int)(fhi - flo) + 1;
    int cx = all ? 0 : (int)(flo - (double)c->ncx * floor(flo / (double)c->ncx));
    if (cx < 0 || cx >= c->ncx) cx = 0; /* rounding of a huge flo */
    for (int q = 0; q < count; q++) {
        int cc = row * c->ncx + cx;
        if (++cx == c->ncx) cx = 0;
        int dup = 0;
        if (dedupe)
            for (int m = 0; m < nc; m++) dup |= cand[m] == cc;
        if (!dup && nc < MAX_CAND) cand[nc++] = cc;
    }
    return nc;
}

/* The cells that can hold a neighbour of particle i (see the block comment at the top). */
static int candidate_cells(const sj_cells *c, const sj_box *b, double xi, double yi, double rc_s,
                           int *cand)
{
    int nc = 0;
    if (b->kind == SJ_GEOM_LE && c->ncy < 3) {
        double s = b->le_shift;
        for (int r = 0; r < c->ncy; r++) {
            nc = add_interval(c, r, xi, rc_s, 1, cand, nc);
            nc = add_interval(c, r, xi - s, rc_s, 1, cand, nc);
            nc = add_interval(c, r, xi + s, rc_s, 1, cand, nc);
        }
        return nc;
    }
    /* rows in double, clamped to [-ncy, 2 ncy) before the cast (degenerate boxes) */
    double frlo = fmax(-(double)c->ncy, floor((yi - c->y0 - rc_s) / c->ch));
    double frhi = fmin(2.0 * c->ncy - 1.0, floor((yi - c->y0 + rc_s) / c->ch));
    int rlo = frlo == frlo ? (int)frlo : 0, rhi = frhi == frhi ? (int)frhi : -1;
    if (b->kind == SJ_GEOM_LE) {
        /* ncy >= 3 and ch >= rc_s: rhi - rlo <= 2, the wrapped rows are distinct */
        for (int r = rlo; r <= rhi; r++) {
            if (r < 0)
                nc = add_interval(c, r + c->ncy, xi + b->le_shift, rc_s, 0, cand, nc);
            else if (r >= c->ncy)
                nc = add_interval(c, r - c->ncy, xi - b->le_shift, rc_s, 0, cand, nc);
            else
                nc = add_interval(c, r, xi, rc_s, 0, cand, nc);
        }
    } else {
        if (rlo < 0) rlo = 0;
        if (rhi > c->ncy - 1) rhi = c->ncy - 1;
        for (int r = rlo; r <= rhi; r++) nc = add_interval(c, r, xi, rc_s, 0, cand, nc);
    }
    return nc;
}

/* Search radius: the largest list distance, 2 a_max (1 + h_cut/2) + skin, plus the rounding
 * margin. */
static double search_radius(const sj_particles *p, const sj_box *b, double h_cut, double skin)
{
    const double am = largest_radius(p);
    double rc = sj_list_distance(am, am, sj_list_fac(h_cut), skin);
    double scale = rc + b->lx + (b->kind == SJ_GEOM_LE ? b->ly : 0.0);
    return rc + 1e-9 * scale;
}

/* Capacity for a list of about np pairs: lists change little between rebuilds. */
static int list_capacity(int np) { return np + np / 16 + 64; }

/* Exchange the topology (np, i, j, the history fields, start) of two lists; the geometry arrays
 * stay. */
static void swap_topology(sj_pairs *a, sj_pairs *b)
{
    sj_pairs t = *a;
    a->np = b->np; a->cap = b->cap; a->i = b->i; a->j = b->j;
    a->start = b->start; a->n_start = b->n_start;
    b->np = t.np; b->cap = t.cap; b->i = t.i; b->j = t.j;
    b->start = t.start; b->n_start = t.n_start;
#define SJ_X(name, type, tag, width, orient, cls) \
    if (SJ_PAIR_HISTORY_##cls) { a->name = b->name; b->name = t.name; }
    SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
}

/* sj_pairlist_build — cell-list pair list with history carry-over (docs/physics.md §6).
 *
 * Inputs:  c    work buffers, zero-initialised before the first call, reused afterwards
 *          p    particles (x any real: wrapped here; Lees–Edwards needs y in [0, ly), as
 *               sj_box_sep does)
 *          b    box (walls or Lees–Edwards with le_shift in [0, lx))
 *          h_cut, skin   list distance (ai + aj)(1 + h_cut/2) + skin
 *          pl   the previous list (np = 0 for none): its xi, contact are carried over
 * Output:  pl   the new list, sorted by (i, j), start[] with n + 1 entries; xi, contact carried
 *               over or zero; nx, ny, dist, h, dvx_inf allocated (capacity >= np), not filled.
 *               The old list's topology arrays move into c->scratch for the next build.
 * Errors:  SJ_ERR_NOMEM in st (pl is then left as it was).
 */
int sj_pairlist_build(sj_cells *c, const sj_particles *p, const sj_box *b, double h_cut,
                      double skin, sj_pairs *pl, sj_status *st)
{
    const int n = p->n;
    int rc;
    const double fac = sj_list_fac(h_cut);
    const double rc_s = search_radius(p, b, h_cut, skin);
    sj_pairs *nw = &c->scratch;

    grid_setup(c, p, b, rc_s);
    if (grid_reserve(c, n))
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the cell grid of %d particles", n);
    grid_fill(c, p, b);
    /* topology only (the geometry arrays stay with *pl); lists change little between
     * rebuilds, so the previous one sizes the next; a first build guesses 3 pairs per
     * particle (2.9 in a phi = 0.78 packing with the default h_cut and skin) and grows */
    const int want = pl->np > 0 ? list_capacity(pl->np) : 3 * n + 64;
    if ((rc = sj_pairs_reserve_topo(nw, want, n, st))) return rc;

    const double *restrict x = p->x, *restrict y = p->y, *restrict a = p->a;
    const unsigned char *restrict kind = p->kind;
    const int *restrict head = c->head, *restrict next = c->next;
    const int use_old = old_list_usable(pl, n);
    const sj_box box = *b; /* a local copy: the stores into the list cannot alias it */
    int np = 0;
    nw->np = 0;
    nw->start[0] = 0;
    for (int i = 0; i < n; i++) {
        int cand[MAX_CAND];
        int nc = candidate_cells(c, &box, x[i], y[i], rc_s, cand);
        int bound = 0;
        for (int q = 0; q < nc; q++) bound += head[cand[q] + 1] - head[cand[q]];
        if (np + bound > nw->cap) {
            nw->np = np;
            if ((rc = sj_pairs_reserve_topo(nw, np + bound, n, st))) return rc;
        }
        int *restrict out = nw->j;
        const double xi = x[i], yi = y[i], ai = a[i];
        const int wall_i = kind[i] != SJ_MOBILE;
        const int k0 = np;
        for (int q = 0; q < nc; q++) {
            /* next[] is ascending within a cell: walk it downwards and stop at j <= i */
            for (int m = head[cand[q] + 1] - 1, m0 = head[cand[q]]; m >= m0; m--) {
                int j = next[m];
                if (j <= i) break;
                if (wall_i && kind[j] != SJ_MOBILE) continue;
                out[np] = j;
                np += pair_in_list(&box, xi, yi, ai, x[j], y[j], a[j], fac, skin);
            }
        }
        /* rows are short (a few entries): insertion sort */
        for (int k = k0 + 1; k < np; k++) {
            int v = out[k], m = k - 1;
            while (m >= k0 && out[m] > v) {
                out[m + 1] = out[m];
                m--;
            }
            out[m + 1] = v;
        }
        for (int k = k0; k < np; k++) nw->i[k] = i;
        carry_row(pl, use_old, i, nw, k0, np);
        nw->start[i + 1] = np;
    }
    nw->np = np;
    /* geometry for the new pairs first, so that a failure leaves *pl as it was */
    if ((rc = sj_pairs_reserve_geom(pl, list_capacity(np), st))) return rc;
    swap_topology(nw, pl);
    return SJ_OK;
}

/* sj_pairlist_build_ref — brute-force O(n^2) twin of sj_pairlist_build (tests, oracle).
 * Same inputs, outputs and errors; allocates a fresh list and frees the old one. */
int sj_pairlist_build_ref(const sj_particles *p, const sj_box *b, double h_cut, double skin,
                          sj_pairs *pl, sj_status *st)
{
    const int n = p->n;
    int rc;
    const double fac = sj_list_fac(h_cut);
    sj_pairs nw;
    memset(&nw, 0, sizeof nw);
    if ((rc = sj_pairs_reserve(&nw, 16, n, st))) {
        sj_pairs_free(&nw);
        return rc;
    }
    const int use_old = old_list_usable(pl, n);
    int np = 0;
    nw.start[0] = 0;
    for (int i = 0; i < n; i++) {
        const int k0 = np;
        for (int j = i + 1; j < n; j++) {
            if (p->kind[i] != SJ_MOBILE && p->kind[j] != SJ_MOBILE) continue;
            if (!pair_in_list(b, p->x[i], p->y[i], p->a[i], p->x[j], p->y[j], p->a[j], fac, skin))
                continue;
            if (np + 1 > nw.cap) {
                nw.np = np;
                if ((rc = sj_pairs_reserve(&nw, np + 1, n, st))) {
                    sj_pairs_free(&nw);
                    return rc;
                }
            }
            nw.i[np] = i;
            nw.j[np] = j;
            np++;
        }
        carry_row(pl, use_old, i, &nw, k0, np);
        nw.start[i + 1] = np;
    }
    nw.np = np;
    sj_pairs_free(pl);
    *pl = nw;
    return SJ_OK;
}

void sj_cells_free(sj_cells *c)
{
    free(c->head);
    free(c->next);
    free(c->cell_of);
    sj_pairs_free(&c->scratch);
    memset(c, 0, sizeof *c);
}

/* Spread the low 32 bits of v over the even bits of a 64-bit word (Morton interleave). */
static uint64_t spread_bits(uint64_t v)
{
    v &= 0xffffffffULL;
    v = (v | (v << 16)) & 0x0000ffff0000ffffULL;
    v = (v | (v << 8)) & 0x00ff00ff00ff00ffULL;
    v = (v | (v << 4)) & 0x0f0f0f0f0f0f0f0fULL;
    v = (v | (v << 2)) & 0x3333333333333333ULL;
    v = (v | (v << 1)) & 0x5555555555555555ULL;
    return v;
}

typedef struct morton_key {
    uint64_t key;
    int idx;
} morton_key;

static int morton_cmp(const void *pa, const void *pb)
{
    const morton_key *ka = pa, *kb = pb;
    if (ka->key != kb->key) return ka->key < kb->key ? -1 : 1;
    return (ka->idx > kb->idx) - (ka->idx < kb->idx);
}

/* sj_cells_morton_order — Z-order permutation of the mobile particles (cache locality of the
 * pair loops once the particles are stored in this order).
 *
 * Inputs:  p, b   particles and box; x is wrapped into [0, lx), y taken from the lowest mobile
 *                 particle (walls) or from 0 (Lees–Edwards)
 *          cell   side of the Z-curve cells (> 0; e.g. the list distance)
 * Output:  perm[k] (k < n) = old index of the particle that goes to place k: the mobile
 *          particles [0, n_mob) sorted by Morton key of their cell (ties by index), walls fixed
 *          (perm[k] = k for k >= n_mob).
 * Errors:  SJ_ERR_NOMEM, or SJ_ERR_INPUT for cell <= 0 (in st); perm is then the identity.
 */
int sj_cells_morton_order(const sj_particles *p, const sj_box *b, double cell, int *perm,
                          sj_status *st)
{
    const int n = p->n, nm = p->n_mob;
    for (int k = 0; k < n; k++) perm[k] = k;
    if (nm <= 1) return SJ_OK;
    if (!(cell > 0.0))
        return sj_fail(st, SJ_ERR_INPUT, "Morton order: cell size %g is not positive", cell);
    morton_key *keys = malloc((size_t)nm * sizeof *keys);
    if (!keys) return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the Morton keys of %d particles",
                              nm);
    double y0 = 0.0;
    if (b->kind != SJ_GEOM_LE) {
        y0 = p->y[0];
        for (int k = 1; k < nm; k++) y0 = p->y[k] < y0 ? p->y[k] : y0;
    }
    for (int k = 0; k < nm; k++) {
        double xw = p->x[k] - b->lx * floor(p->x[k] / b->lx);
        double yw = p->y[k] - y0;
        if (b->kind == SJ_GEOM_LE) yw -= b->ly * floor(yw / b->ly);
        double fx = floor(xw / cell), fy = floor(yw / cell);
        uint64_t ix = fx < 0 ? 0 : (fx > 4294967295.0 ? 0xffffffffULL : (uint64_t)fx);
        uint64_t iy = fy < 0 ? 0 : (fy > 4294967295.0 ? 0xffffffffULL : (uint64_t)fy);
        keys[k].key = spread_bits(ix) | (spread_bits(iy) << 1);
        keys[k].idx = k;
    }
    qsort(keys, (size_t)nm, sizeof *keys, morton_cmp);
    for (int k = 0; k < nm; k++) perm[k] = keys[k].idx;
    free(keys);
    return SJ_OK;
}
