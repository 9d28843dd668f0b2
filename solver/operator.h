/* The lean matrix-free resistance operator y = R x (docs/physics.md §5 main path; docs/numerics.md "What
 * follows"): R = Stokes drag + the lubrication / dashpot pair blocks of kernels/lubrication.h,
 * the same operator as the assembled matrix of solver/resistance.h, recomputed from a few
 * scalars per pair at every apply instead of stored as 3x3 blocks.
 *
 * Unknowns x (n_dof = 3 n_mob + wall_dof): (vx', vy', w') of mobile particle k at 3k..3k+2,
 * then, with wall_dof = 1, x[3 n_mob] = v_y of the top wall (its basis vector moves every
 * top-wall particle up by one unit; docs/physics.md §5 (b)).
 *
 * Data (struct of arrays, rebuilt by sj_op_build once per step after sj_sim_geometry):
 *
 *   pair stream p (every listed pair with h < h_cut, and with sj_op_build_springs every
 *   implicit contact spring as one more entry right after its pair's; 64-byte aligned arrays)
 *   [0, np)         mobile-mobile, sorted by row i (CSR rowp[i]..rowp[i+1]); i < j
 *   [np, np + nw)   wall pairs, sorted by i; j = -1 fixed wall (bottom, or top without the
 *                   wall unknown: i's diagonal only), j = -2 top wall with the unknown
 *      i, j     int32   the two ends                          8 B
 *      nx, ny   double  unit vector i -> j                   16 B
 *      ginv, L  double  1/g and log(1/g), g = max(h,0)+delta 16 B
 *                       (a spring entry: its normal and tangential scales, dt and dt or 0)
 *      cls      uint8   size class (column of ktab)           1 B  -> 41 B per pair
 *   ktab[7][SJ_OPK_MAX_CLASS]  sj_lub_class prefactors per ordered radius pair actually present,
 *                   and the springs' columns (sj_op_build_springs); classes of mobile-mobile
 *                   entries first: 4 for a bidisperse packing, 8 with its springs
 *   drag[3k..3k+2] = (a_k, a_k, 4/3 a_k^3); drag_top = sum of a over top-wall particles
 *
 * Block action of pair (i, j), the lab-frame form of M = P^T K P (kernels/lubrication.h), with
 * k = ktab[., cls], dx = x_i - x_j (translations), w_i, w_j rotations:
 *   du = dx.n,  q = dx_x ny - dx_y nx                (q = (v_j - v_i).t, t = (-ny, nx); no
 *                                                    lever factor, SM3: docs/physics.md §4)
 *   fn = k.xa ginv du,  fq = L (k.ya q + k.b1 w_i + k.b2 w_j)
 *   F  = fn n + fq (ny, -nx)          y_i += (F, L (k.b1 q + k.c1 w_i + k.c12 w_j))
 *                                     y_j += (-F, L (k.b2 q + k.c12 w_i + k.c2 w_j))
 * A wall partner has x_j = 0 (fixed) or (0, v_y, 0) (top wall); the top-wall row receives -F_y.
 *
 * Byte model of one apply (sj_op_bytes_per_apply; each array element counted once, the
 * gathers of x and the read-modify-writes of y assumed to hit cache):
 *   41 B per pair (the stream above)                 <- the per-pair figure: 41 <= 64 B
 *   + 45 B per duplicated boundary pair (int32 index + its 41 B again)
 *   + 41 B per top-wall pair (read again for the wall row)
 *   + 72 B per mobile particle (x 24, drag 24, y 24 written) + 16 B (wall unknown, drag_top)
 *   + the class table (56 B per class); rowp is read at the partition bounds only.
 * Out of cache a plain store also reads y's line first (write-allocate): +24 B per particle on
 * the bus. At ~2.4 active pairs per particle this is ~80 B per pair in total, against ~290 B
 * for the stored 3x3 blocks of a block-CSR matrix (docs/numerics.md).
 *
 * Threading: row ownership, no atomics, no per-thread buffers (docs/numerics.md prototype).
 *
 *   rows    [r_0 ........ r_1) [r_1 ........ r_2)      partition t owns rows [r_t, r_t+1),
 *   pairs   [rowp[r_0] .. rowp[r_1]) [ ..... )         balanced on pairs + rows / 4
 *   partition t:  y_rows  = drag x_rows
 *                 boundary pairs (i < r_t <= j < r_t+1), increasing p: y_j += f_j only
 *                 own pairs [rowp[r_t], rowp[r_t+1]): y_i += f_i; y_j += f_j if j < r_t+1
 *                 (the j end of a pair leaving the block is added by j's owner, which
 *                 recomputes the pair as one of its boundary pairs: computed twice)
 *                 then the wall pairs of its rows (y_i), in stream order
 *   after the parallel region, serially: the top-wall row
 *                 y_w = drag_top x_w + sum over top pairs in stream order (fixed order).
 * Each partition writes only its own rows, so partitions run concurrently without races. The
 * adds into a row y_k arrive in the same order for every partition count (drag, pairs (i, k)
 * in increasing i, pairs (k, j) in increasing j, wall pairs), and a pair's block action does
 * not depend on which partition computes it; so the result is bitwise the same for every
 * thread count, not only reproducible for a fixed one (tests/test_fastpath.c asserts the
 * required 1e-12 across counts and bitwise repeats). The partition count is fixed at build
 * (sj_op_set_threads); a region that gets fewer threads runs several partitions per thread.
 *
 * Kernels: the pair loops are kernels/dispatch.h kernels (sj_op_pairs_ref here, the AVX2+FMA
 * twin in kernels/operator_avx2.c), picked by sj_dispatch(); SJ_FORCE_REF=1 forces the ref.
 *
 *   sj_op op = {0};  per step: sj_sim_geometry -> sj_op_build -> sj_op_diag_blocks ->
 *   sj_bjacobi3_build -> sj_pcg_solve(..., sj_op_apply, &op, sj_bjacobi3_apply, P, ...)
 *   end: sj_op_free(&op)
 * (sj_op is held by value like sj_resistance, so sj_op_free takes sj_op * and zeroes it.)
 */
#ifndef SJ_OPERATOR_H
#define SJ_OPERATOR_H
#include <stddef.h>
#include <stdint.h>

#include "kernels/contact.h"
#include "kernels/dispatch.h"
#include "kernels/lubrication.h"
#include "core/state.h"

/* Distinct radii handled (mobile and wall particles together): classes are ordered pairs. */
#define SJ_OP_MAX_RADII 8
/* Largest partition (thread) count. */
#define SJ_OP_MAX_THREADS 64
/* From this many mobile particles on, the SIMD pair kernel prefetches the scattered x_j, y_j
 * rows (kernels/dispatch.h sj_opk.prefetch): x and y then outgrow the core's L2 and the gathers
 * wait on L3 / DRAM. bench/bench_kernels (make bench of 2026-12-14T02:44Z), one thread, ns per
 * pair without / with: 3.37 / 3.67 at N = 2 000, 4.03 / 4.55 at 20 000, 7.69 / 5.59 at 200 000;
 * a scan at distance 32 gave 3.5 / 3.8 at 50 000 and 11.2 / 6.7 at 100 000. */
#define SJ_OP_PREFETCH_MIN 60000
/* Below this many mobile-mobile pairs the apply runs on one thread (fork/join costs more). */
#define SJ_OP_PAR_MIN 1024

typedef struct sj_op {
    int n_mob, n_dof, wall_dof;
    int np, nw, n_top;          /* mobile-mobile pairs, wall pairs, of which top-wall (-2) */
    int cap;                    /* capacity of the pair stream */
    int32_t *i, *j;
    double *nx, *ny, *ginv, *L;
    uint8_t *cls;
    double *ktab;               /* SJ_OPK_NCOEF x SJ_OPK_MAX_CLASS */
    int n_cls, n_cls_mm;        /* classes in use; of them used by mobile-mobile pairs */
    int n_rad;
    double rad[SJ_OP_MAX_RADII];
    double *drag;               /* 3 n_mob */
    double drag_top;
    int *rowp;                  /* n_mob + 1 */
    int *fill;                  /* n_mob + 1 (build scratch: counting sort) */
    uint8_t *rcls;              /* radius index per particle (build scratch) */
    int cap_mob, cap_part;
    /* row-ownership partition */
    int nt, nt_req;             /* partitions; requested (0: omp_get_max_threads at build) */
    int prow[SJ_OP_MAX_THREADS + 1];  /* row boundaries */
    int bptr[SJ_OP_MAX_THREADS + 1];  /* boundary pairs of partition t: bnd[bptr[t]..) */
    int32_t *bnd;
    int n_bnd, cap_bnd;
    int par_min;                /* SJ_OP_PAR_MIN unless changed (tests force threading) */
    int csr_build;              /* -1: the serial build for any pair order even for a CSR list
                                   (tests: both builds give the same stream) */
    int built_csr;              /* the last build took the CSR path (1) or the serial one (0) */
    int pf_mode;                /* prefetch: 0 auto (SJ_OP_PREFETCH_MIN), 1 on, -1 off */
    int n_spr;                  /* implicit spring entries among the np + nw (sj_op_build_springs) */
} sj_op;

/* The linearly implicit contact springs of a step (kernels/contact.h sj_contact_stiffness;
 * docs/physics.md §6), for sj_op_build_springs: list pair q carries a spring block when on[q]
 * is nonzero, with contact state state[q] (SJ_CT_*), the stiffnesses of cp and the step dt. */
typedef struct sj_op_springs {
    const unsigned char *on, *state;
    const sj_contact_params *cp;
    double dt;
} sj_op_springs;

/* sj_op_build -- (re)build the operator of the current geometry.
 *   op        zero-initialised before the first build; buffers are reused and grown
 *   p, pl     particles and pair list after sj_sim_geometry (nx, ny, dist, h current)
 *   delta     lubrication regularisation (> 0), h_cut the cutoff: pairs with h < h_cut enter
 *   wall_dof  1: top-wall pairs couple to the unknown x[3 n_mob]; 0: walls are fixed
 * Returns SJ_OK, or in st SJ_ERR_NOMEM, SJ_ERR_LIMIT (more than SJ_OP_MAX_RADII distinct radii
 * or SJ_OPK_MAX_CLASS classes; op unusable) or SJ_ERR_INPUT (bad argument). Pairs may be in
 * any order and orientation; a pair of two wall particles is ignored. O(n + pairs): a list in
 * its CSR form (core/state.h: sorted by i, i < j, start[] valid, as sj_pairlist_build leaves
 * it) is built in parallel, row chunks per thread (from SJ_OP_PAR_MIN pairs); any other order
 * serially by a counting sort; both give the same stream, classes numbered in a fixed order. */
int sj_op_build(sj_op *op, const sj_particles *p, const sj_pairs *pl, double delta,
                double h_cut, int wall_dof, sj_status *st);

/* sj_op_build_gap -- the same with the gap functions of the step already at hand: gig[q] = 1/g
 * and gL[q] = log(1/g) of list pair q (kernels/pairs.h sj_pairs_gap, as sim/sim.c computes them
 * once per step for the right-hand side), so the build does not take a logarithm per pair again.
 * Both NULL: computed here with libm (sj_op_build). One NULL and not the other: SJ_ERR_INPUT. */
int sj_op_build_gap(sj_op *op, const sj_particles *p, const sj_pairs *pl, const double *gig,
                    const double *gL, double delta, double h_cut, int wall_dof, sj_status *st);

/* sj_op_build_springs -- the same with the implicit contact-spring blocks of the step in the
 * stream (sp NULL: none). A spring block has the structure of a lubrication block with its own
 * size class: the column sj_contact_stiffness(cp, ai, aj, SJ_CT_STICK, 1) (normal 2 kn/(ai+aj),
 * tangential kt, -ai kt, ... per ordered radius pair) and two per-entry scalars in place of
 * 1/g and log(1/g), kernels/contact.h sj_contact_stiffness_scales (dt and dt, or dt and 0 off
 * the sticking state). So the pair kernels apply it unchanged: pair q's spring entry follows
 * its lubrication entry in the stream (or stands alone when h >= h_cut), in the rows and the
 * row partitions like any pair, and the apply stays bitwise the same for every thread count. */
int sj_op_build_springs(sj_op *op, const sj_particles *p, const sj_pairs *pl, const double *gig,
                        const double *gL, double delta, double h_cut, int wall_dof,
                        const sj_op_springs *sp, sj_status *st);

/* sj_op_set_threads -- partition the rows for nt threads (nt <= 0: omp_get_max_threads(),
 * capped at SJ_OP_MAX_THREADS), now and at later builds. Returns SJ_OK or SJ_ERR_NOMEM (st). */
int sj_op_set_threads(sj_op *op, int nt, sj_status *st);

/* sj_op_set_prefetch -- mode 0: prefetch from SJ_OP_PREFETCH_MIN particles on (the default);
 * 1: always; -1: never (benchmarks, tests: the result is the same bit for bit). */
void sj_op_set_prefetch(sj_op *op, int mode);

/* sj_op_apply -- y = R x (sj_apply_fn signature: ctx is the sj_op); n_dof entries; x and y
 * must not alias. OpenMP inside (call from serial code); kernels from sj_dispatch(). */
void sj_op_apply(void *op, const double *x, double *y);

/* sj_op_apply_team -- y = R x called by every thread of an enclosing parallel region (the
 * one-region PCG of solver/pcg_op.c): the row partitions shared out over the team, a barrier,
 * then the top-wall row by one thread; returns after a barrier. The same adds as sj_op_apply:
 * y is bitwise the same for every team size. */
void sj_op_apply_team(const sj_op *op, const double *x, double *y);

/* sj_op_apply_partition -- rows [prow[t], prow[t + 1]) of y = R x (drag, pair stream with its
 * implicit spring entries, wall pairs), without synchronisation: row ownership makes them complete
 * when the partition is done. Every mobile row is then R x's; the top-wall row (wall_dof) is
 * not, sj_op_apply_team adds it serially. */
void sj_op_apply_partition(const sj_op *op, int t, const double *x, double *y);

/* sj_op_apply_with -- the same with an explicit kernel table (sj_dispatch_ref/_avx2). */
void sj_op_apply_with(const sj_op *op, const sj_kernels *k, const double *x, double *y);

/* sj_op_apply_ref -- y = R x, the readable serial twin and test oracle: every stored pair
 * through sj_lub_coef_from_class + sj_lub_pair_apply_ref (kernels/lubrication.c). */
void sj_op_apply_ref(void *op, const double *x, double *y);

/* sj_op_diag_blocks -- the diagonal 3x3 blocks of R (drag + the i or j block of every pair),
 * row-major, 9 per mobile particle, and *wall_diag = R[3 n_mob][3 n_mob] (0 without the wall
 * unknown; wall_diag may be NULL). For sj_bjacobi3_build. Returns SJ_OK or SJ_ERR_INPUT (st). */
int sj_op_diag_blocks(const sj_op *op, double *blocks9, double *wall_diag, sj_status *st);

/* sj_op_pair_coef -- the lubrication (and dashpot) coefficients of stream pair p (0 <= p < np + nw)
 * from the class table and the stored gap functions, as the apply uses them. */
void sj_op_pair_coef(const sj_op *op, int p, sj_lub_coef *c);

/* sj_op_bytes_per_apply -- bytes one apply moves under the byte model above. */
size_t sj_op_bytes_per_apply(const sj_op *op);

/* sj_op_free -- release the buffers and zero *op. */
void sj_op_free(sj_op *op);

#endif
