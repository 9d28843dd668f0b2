/* Morton reordering of the DEM state (see sim/reorder.h for what moves and what flips).
 *
 * Serial on purpose: the work is a handful of memory-bound gathers plus a counting sort, run
 * once per pair-list rebuild, and costs less than the (serial) rebuild itself; on the 2-core
 * target, with the other core busy, OpenMP regions over these loops measured 4-6x slower than
 * serial. Each gather writes only its destination slot, so threading it later is a pragma per
 * loop.
 */
#include "sim/reorder.h"

#include "sim/sim.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

void sj_reorder_work_free(sj_reorder_work *w)
{
    free(w->perm); free(w->inv);
    free(w->order); free(w->flip);
    free(w->buf);
    memset(w, 0, sizeof *w);
}

static int work_reserve(sj_reorder_work *w, int n, int np)
{
    if (n > w->cap_n) {
        free(w->perm); free(w->inv);
        w->perm = malloc((size_t)n * sizeof(int));
        w->inv = malloc((size_t)n * sizeof(int));
        w->cap_n = (w->perm && w->inv) ? n : 0;
        if (!w->cap_n) return SJ_ERR_NOMEM;
    }
    if (np > w->cap_np) {
        int cap = np + np / 4 + 64;
        free(w->order); free(w->flip);
        w->order = malloc((size_t)cap * sizeof(int));
        w->flip = malloc((size_t)cap);
        w->cap_np = (w->order && w->flip) ? cap : 0;
        if (!w->cap_np) return SJ_ERR_NOMEM;
    }
    size_t need = (size_t)(n > np ? n : np) * sizeof(double);
    if (need < 64) need = 64;
    if (need > w->cap_buf) {
        free(w->buf);
        w->buf = malloc(need + need / 4);
        w->cap_buf = w->buf ? need + need / 4 : 0;
        if (!w->buf) return SJ_ERR_NOMEM;
    }
    return SJ_OK;
}

/* v[k] <- v[perm[k]] for k < m, blocks of `stride` doubles. One component at a time: a
 * component's entries are all read before any is written back, so the scratch tmp needs only
 * m doubles (half the resident scratch for pf, a third for fs). */
static void gather_d(double *restrict v, const int *restrict perm, int m, int stride,
                     double *restrict tmp)
{
    for (int c = 0; c < stride; c++) {
        for (int k = 0; k < m; k++) tmp[k] = v[(size_t)stride * perm[k] + c];
        for (int k = 0; k < m; k++) v[(size_t)stride * k + c] = tmp[k];
    }
}

static void gather_f64(double *restrict v, const int *restrict perm, int m, void *tmp)
{
    gather_d(v, perm, m, 1, tmp);
}

static void gather_i32(int *restrict v, const int *restrict perm, int m, int *restrict tmp)
{
    for (int k = 0; k < m; k++) tmp[k] = v[perm[k]];
    memcpy(v, tmp, (size_t)m * sizeof(int));
}

static void gather_u8(unsigned char *restrict v, const int *restrict perm, int m,
                      unsigned char *restrict tmp)
{
    for (int k = 0; k < m; k++) tmp[k] = v[perm[k]];
    memcpy(v, tmp, (size_t)m);
}

/* Per-pair gather of a byte field (no sign: flags and states are symmetric). */
static void gather_pair_u8(unsigned char *restrict v, const int *restrict order,
                           const unsigned char *restrict flip, int np, int stride, int flip_sign,
                           void *tmp)
{
    (void)flip;
    (void)flip_sign;
    (void)stride; /* byte fields are one value per pair (core/state.h) */
    gather_u8(v, order, np, tmp);
}

/* Per-pair gather v[k] <- sign * v[order[k]], sign = -1 where the pair was turned round
 * (flip_sign = 1) or +1 (flip_sign = 0); blocks of `stride` doubles. */
static void gather_pair_f64(double *restrict v, const int *restrict order,
                          const unsigned char *restrict flip, int np, int stride, int flip_sign,
                          double *restrict tmp)
{
    for (int c = 0; c < stride; c++) {
        for (int k = 0; k < np; k++) {
            int q = order[k];
            double sg = (flip_sign && flip[q]) ? -1.0 : 1.0;
            tmp[k] = sg * v[(size_t)stride * q + c];
        }
        for (int k = 0; k < np; k++) v[(size_t)stride * k + c] = tmp[k];
    }
}

/* Is pl a CSR list over n particles that can be remapped? */
static int list_ok(const sj_pairs *pl, int n)
{
    if (pl->np == 0) return 1;
    int ok = pl->start && pl->n_start >= n + 1 && pl->start[n] == pl->np && pl->i && pl->j;
#define SJ_X(name, type, tag, width, orient, cls) ok = ok && pl->name;
    SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
    return ok;
}

int sj_sim_reorder_ws(sj_sim *s, sj_reorder_work *w, sj_status *st)
{
    double t0 = omp_get_wtime();
    sj_particles *p = &s->p;
    sj_pairs *pl = &s->pl;
    const int n = p->n, nm = p->n_mob, np = pl->np;
    w->n_moved = w->n_flipped = 0;
    if (!list_ok(pl, n))
        return sj_fail(st, SJ_ERR_INPUT, "reorder: the pair list is not a CSR list over %d "
                       "particles", n);
    if (work_reserve(w, n, np))
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the reorder scratch (%d particles, %d "
                       "pairs)", n, np);

    /* Z-curve cells of the largest list distance (docs/physics.md §6): a cell holds a few particles, and
     * the neighbours of a particle lie in its own or an adjacent cell. */
    double amax = 0.0;
    for (int k = 0; k < n; k++) amax = fmax(amax, p->a[k]);
    double cell = sj_list_distance(amax, amax, sj_list_fac(s->prm.h_cut), s->prm.skin);
    if (!(cell > 0.0)) cell = 1.0;
    int *perm = w->perm, *inv = w->inv;
    int rc = sj_cells_morton_order(p, &s->box, cell, perm, st);
    if (rc) return rc;
    for (int k = 0; k < n; k++) inv[perm[k]] = k;
    for (int k = 0; k < nm; k++) w->n_moved += perm[k] != k;
    if (w->n_moved == 0) { /* already in order: nothing moves, nothing to re-analyse */
        w->seconds = omp_get_wtime() - t0;
        return SJ_OK;
    }

    /* ---- per particle (walls are fixed points of perm: gathering [0, n_mob) suffices) */
    double *tmp = w->buf;
#define SJ_X(name, type, tag, persist) gather_##tag(p->name, perm, nm, w->buf);
    SJ_PARTICLE_FIELDS(SJ_X)
#undef SJ_X
    if (s->w.fs) gather_d(s->w.fs, perm, nm, 3, tmp);
    /* solution / rhs: 3 per mobile particle, the top-wall entry 3 n_mob stays in place */
    if (s->x && s->cap_dof >= 3 * nm) gather_d(s->x, perm, nm, 3, tmp);
    if (s->w.b && s->cap_dof >= 3 * nm) gather_d(s->w.b, perm, nm, 3, tmp);

    /* ---- per pair: new ends, orientation, counting sort by the new i */
    if (np > 0) {
        /* the new ends overwrite pl->i, pl->j in the old pair order; gathered below */
        int *ti = pl->i, *tj = pl->j, *order = w->order, *start = pl->start;
        unsigned char *flip = w->flip;
        int nf = 0;
        for (int q = 0; q < np; q++) {
            int a = inv[ti[q]], b = inv[tj[q]];
            int f = a > b;
            ti[q] = f ? b : a;
            tj[q] = f ? a : b;
            flip[q] = (unsigned char)f;
            nf += f;
        }
        w->n_flipped = nf;
        memset(start, 0, (size_t)(n + 1) * sizeof(int));
        for (int q = 0; q < np; q++) start[ti[q] + 1]++;
        for (int k = 1; k <= n; k++) start[k] += start[k - 1];
        /* scatter in old pair order using start[] as the fill cursor, then shift it back */
        for (int q = 0; q < np; q++) order[start[ti[q]]++] = q;
        for (int k = n; k >= 1; k--) start[k] = start[k - 1];
        start[0] = 0;
        /* rows are short (a few pairs): insertion sort on the new j */
        for (int r = 0; r < n; r++)
            for (int k = start[r] + 1; k < start[r + 1]; k++) {
                int v = order[k], m = k - 1;
                while (m >= start[r] && tj[order[m]] > tj[v]) {
                    order[m + 1] = order[m];
                    m--;
                }
                order[m + 1] = v;
            }
        gather_i32(pl->i, order, np, w->buf);
        gather_i32(pl->j, order, np, w->buf);
        /* every field of the table, negated where odd (xi is even: see reorder.h) */
#define SJ_X(name, type, tag, width, orient, cls) \
        gather_pair_##tag(pl->name, order, flip, np, width, SJ_PAIR_SIGN_##orient < 0, w->buf);
        SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
        if (s->w.cap_pair >= np) { /* the sim's per-pair work arrays of the current list */
            if (s->w.pf) gather_pair_f64(s->w.pf, order, flip, np, 2, 1, tmp);
            if (s->w.pfs) gather_pair_f64(s->w.pfs, order, flip, np, 2, 1, tmp);
            if (s->w.pst) gather_u8(s->w.pst, order, np, w->buf);
        }
    }
    s->sol.pattern_dirty = 1;
    w->seconds = omp_get_wtime() - t0;
    return SJ_OK;
}

int sj_sim_reorder(sj_sim *s, sj_status *st)
{
    sj_reorder_work w;
    memset(&w, 0, sizeof w);
    int rc = sj_sim_reorder_ws(s, &w, st);
    sj_reorder_work_free(&w);
    return rc;
}
