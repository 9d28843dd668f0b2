/* Memory order of the mobile particles: Morton (Z-curve) reordering of the whole state
 * (docs/style.md "particles (aligned SoA, reorder)", docs/physics.md §6 neighbour lists).
 *
 *   perm  = sj_cells_morton_order(p, box, list distance)     perm[new] = old, walls fixed
 *   inv   = perm^-1                                           inv[old]  = new
 *
 *   per particle, gathered through perm (new k <- old perm[k]):
 *     p.x y a theta vx vy w dxa dya kind id      (id is the stable original id: it moves too)
 *     s->w.fs [3 n]       (if allocated)
 *     s->x, s->w.b [3 per mobile, + the top-wall entry 3 n_mob which stays last] (if allocated)
 *   per pair, old pair q = (i, j) becomes (inv[i], inv[j]); when inv[i] > inv[j] the pair is
 *   turned round (i <-> j) and every oriented quantity flips:
 *     nx, ny (unit vector i -> j)     -> -nx, -ny
 *     dvx_inf (image velocity of j relative to i) -> -dvx_inf
 *     pf, pfs (force on i; forces are equal and opposite, lubrication included) -> minus
 *     xi  unchanged: xi is the tangential displacement of j's surface relative to i's projected
 *         on t = (-ny, nx) (kernels/contact.h); turning the pair round negates both the relative
 *         displacement and t, so the projection is the same (equivalently sj_contact_vt is
 *         symmetric in (i, j) and the spring force kt xi t' on the new i, t' = -t, is the old
 *         force on j)
 *     contact, pst, dist, h   unchanged (symmetric)
 *   then the pairs are re-sorted by (i, j) (counting sort on i, insertion sort of the short
 *   rows on j) and start[] is rebuilt, so the list is again the CSR that sj_pairlist_build
 *   expects as its "previous list" (history carry-over) and sj_res_pattern expects as input.
 *   s->sol.pattern_dirty = 1: the sparsity pattern and CHOLMOD's analysis refer to the old order.
 *
 * Pair-wall pairs keep i mobile (walls stay at [n_mob, n), above every mobile index), so only
 * mobile-mobile pairs can be turned round.
 */
#ifndef SJ_REORDER_H
#define SJ_REORDER_H
#include <stddef.h>
#include "core/status.h"

/* Only the tag: sim/sim.h may embed an sj_reorder_work in sj_sim without a circular include. */
struct sj_sim;

/* Scratch buffers of a reorder, kept by a caller that wants allocation-free steady operation
 * (zero-initialise before the first use, release with sj_reorder_work_free). */
typedef struct sj_reorder_work {
    int *perm, *inv;        /* [n] Morton permutation (new -> old) and its inverse */
    int cap_n;
    int *order;             /* [np] new pair slot -> old pair */
    unsigned char *flip;    /* [np] 1 where the pair was turned round */
    int cap_np;
    void *buf;              /* gather scratch, max(n, np) doubles (one component at a time) */
    size_t cap_buf;
    /* statistics of the last call */
    int n_moved;            /* mobile particles whose index changed */
    int n_flipped;          /* pairs turned round */
    double seconds;         /* wall-clock time of the last call */
} sj_reorder_work;

/* sj_sim_reorder — put the mobile particles in Morton order and remap everything that refers
 * to particle indices (see the block at the top of this file).
 *
 * Inputs:  s   a sim after sj_sim_init (s->x, s->w.fs, s->w.pf... may still be unallocated: they
 *              are permuted only when present); s->pl any valid CSR list over s->p.n (empty is
 *              fine), typically the list about to be replaced by sj_pairlist_build
 * Output:  s   the same physical state in the new memory order; pattern_dirty = 1 (left as it
 *              was when the particles are already in Morton order: then nothing changes)
 * Errors:  in st: SJ_ERR_NOMEM (the state is then unchanged: all scratch is allocated first),
 *          SJ_ERR_INPUT if the pair list is not a CSR over s->p.n (state unchanged).
 * Allocates its scratch per call (reordering happens only at pair-list rebuilds). The fresh
 * pages cost about as much as the reorder itself (1 thread, 2-core VM: 7 vs 3 ms at N = 2e4,
 * 60 vs 32 ms at N = 2e5), so a caller that reorders at every rebuild should keep an
 * sj_reorder_work and call sj_sim_reorder_ws. */
int sj_sim_reorder(struct sj_sim *s, sj_status *st);

/* sj_sim_reorder_ws — as sj_sim_reorder, with the scratch in *w (grown as needed, kept).
 * Allocation-free once w has grown to the system size, except for the key array that
 * sj_cells_morton_order allocates internally. Fills w->n_moved, n_flipped, seconds. */
int sj_sim_reorder_ws(struct sj_sim *s, sj_reorder_work *w, sj_status *st);

void sj_reorder_work_free(sj_reorder_work *w);

#endif
