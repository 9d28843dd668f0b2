/* Cell-list neighbour search and pair list with per-contact history (docs/physics.md §6).
 *
 * sj_pairlist_build() lists every pair (i < j) whose minimum-image centre distance is below
 * (ai + aj)(1 + h_cut/2) + skin, except pairs of two wall particles (kind != 0 for both).
 * Boxes: periodic in x (lx); Lees–Edwards: also periodic in y with the sheared image offset
 * box->le_shift (sj_box_sep in core/state.h); walls: not periodic in y.
 * The new list is sorted by (i, j) with start[] the CSR offsets per particle (n + 1 entries).
 * The per-pair history (xi, contact) of the previous list is carried over for pairs present in
 * both lists; new pairs start with xi = 0, contact = 0.
 * Cost O(n) with cells of side >= the largest list distance; the work buffers live in sj_cells.
 */
#ifndef SJ_CELLS_H
#define SJ_CELLS_H
#include "core/state.h"

typedef struct sj_cells {
    int ncx, ncy, ncell;
    double cw, ch;           /* cell width, height */
    double y0;               /* lower y of the grid */
    int *head, *next;        /* (counting sort) cell start offsets, particle order */
    int *cell_of;            /* cell of each particle */
    int cap_head, cap_part;
    sj_pairs scratch;        /* new list under construction, swapped in */
} sj_cells;

/* Build pl from the particles. Returns SJ_OK, or SJ_ERR_NOMEM in st (pl unchanged). */
int sj_pairlist_build(sj_cells *c, const sj_particles *p, const sj_box *b, double h_cut,
                      double skin, sj_pairs *pl, sj_status *st);

/* Brute-force O(n^2) twin, for tests: same list, same order, same history carry-over. */
int sj_pairlist_build_ref(const sj_particles *p, const sj_box *b, double h_cut, double skin,
                          sj_pairs *pl, sj_status *st);

/* Z-order (Morton) permutation of the mobile particles for cache locality: perm[k] (k < n) is
 * the old index of the particle that goes to place k; mobile particles [0, n_mob) sorted along a
 * Z curve of cells of side `cell`, walls fixed (perm[k] = k, k >= n_mob). Returns SJ_OK, or
 * SJ_ERR_NOMEM / SJ_ERR_INPUT (cell <= 0) in st (perm is then the identity). A caller that
 * applies it must also remap (or rebuild, losing history) the pair list: pair indices refer to
 * the old order. */
int sj_cells_morton_order(const sj_particles *p, const sj_box *b, double cell, int *perm,
                          sj_status *st);

void sj_cells_free(sj_cells *c);

#endif
