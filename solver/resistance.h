/* The resistance matrix R of the mobile particles (+ the top-wall unknown), assembled on a fixed
 * sparsity pattern, and its CHOLMOD reference solve (docs/physics.md §5).
 *
 * Unknowns x: 3 per mobile particle k at 3k..3k+2 = (vx', vy', w') non-affine velocity; with
 * walls and the augmented form one more, x[3 n_mob] = v_y of the top wall, whose basis vector
 * moves every top-wall particle up by one unit (the Galerkin projection of R onto it is SPD).
 *
 * Storage: upper triangle, compressed columns (CHOLMOD stype = 1), rows sorted. Column 3j+b:
 *     [ 3 rows for each mobile neighbour i < j, in increasing i ] [ rows 3j .. 3j+b ]
 * column 3 n_mob (top wall): [ 3 rows for each mobile i touching the top wall ] [ itself ].
 * The pattern holds every listed pair (within cutoff + skin), so it changes only when the pair
 * list is rebuilt; CHOLMOD's symbolic analysis is redone only then.
 *
 *   sj_res_pattern  -> (per step) sj_res_zero, sj_res_add_* -> sj_res_factor_solve
 */
#ifndef SJ_RESISTANCE_H
#define SJ_RESISTANCE_H
#include <cholmod.h>

#include "core/state.h"

typedef struct sj_resistance {
    int n_mob, n_dof, wall_dof;  /* wall_dof: 1 if x[3 n_mob] is the top-wall v_y */
    int nnz, cap_nnz, cap_col, cap_pair, cap_mob;
    int *colp, *rowi;            /* n_dof + 1 column pointers, nnz row indices */
    double *val;                 /* nnz values */
    int *nlow;                   /* per mobile j: number of mobile neighbours i < j */
    int *pair_slot;              /* per pair: rank of i in j's column list (mobile-mobile),
                                    rank of i in the top-wall column (mobile-top wall), or -1 */
    int *top_rank;               /* per mobile i: rank in the top-wall column or -1 */
    int n_top_rows;              /* mobile particles coupled to the top wall */

    cholmod_common cm;
    cholmod_sparse A, Abb;       /* headers over colp/rowi/val: full and without the last dof */
    cholmod_factor *L, *Lbb;
    int started, need_analyze, mode_auto;
    double t_analyze, t_factor, t_solve;  /* seconds of the last call of each phase */
    long n_analyze, n_factor;
    int not_posdef_dof;          /* first failing column when not positive definite, else -1 */
} sj_resistance;

/* Build the pattern from the pair list (pairs must be sorted by (i, j), mobile particles first).
 * wall_dof = 1 adds the top-wall unknown. Returns SJ_OK or SJ_ERR_NOMEM (st). */
int sj_res_pattern(sj_resistance *r, const sj_particles *p, const sj_pairs *pl, int wall_dof,
                   sj_status *st);

/* CHOLMOD factorisation kind: "auto", "simplicial" or "supernodal" (parameter cholmod_mode).
 * Debian's CHOLMOD runs parts of the supernodal factorisation on a fixed 4 OpenMP threads; on 2
 * cores and small systems the simplicial one is faster (README benchmark table). */
void sj_res_set_mode(sj_resistance *r, const char *mode);

/* Set all values to zero (pattern kept). */
void sj_res_zero(sj_resistance *r);

/* Add the 3x3 symmetric block D (row-major) to the diagonal block of mobile k. */
void sj_res_add_diag(sj_resistance *r, int k, const double *D);

/* Add the 6x6 pair block M (row-major, order dofs of i then of j) of listed pair `pair`
 * (i < j). kind_j is the kind of j: mobile (both blocks and the coupling), bottom wall (only
 * M_ii), top wall (M_ii, coupling of i with v_y through column 4 = vy_j, and M[4][4] to the
 * v_y diagonal; without the wall dof only M_ii). */
void sj_res_add_pair(sj_resistance *r, int pair, int i, int j, int kind_j, const double *M);

/* Add v to the (v_y, v_y) entry. */
void sj_res_add_wall_diag(sj_resistance *r, double v);

/* y = R x with the assembled matrix (symmetric apply from the upper triangle). */
void sj_res_apply(const sj_resistance *r, const double *x, double *y);

/* Factorise (analysing first when the pattern changed) and solve R x = b with CHOLMOD.
 * schur = 1 (walls only): factor the mobile block alone and get v_y from the SM3 Schur formula
 * with two right-hand sides. Returns SJ_OK, or in st SJ_ERR_NUMERIC (not positive definite:
 * r->not_posdef_dof is the unknown, else -1 for another CHOLMOD failure) or SJ_ERR_NOMEM. */
int sj_res_factor_solve(sj_resistance *r, const double *b, double *x, int schur, sj_status *st);

void sj_res_free(sj_resistance *r);

#endif
