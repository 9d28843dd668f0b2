/* The fast path's PCG in one parallel region: block-Jacobi CG on the matrix-free resistance
 * operator, each CG cycle one OpenMP region with barriers instead of the four fork/joins per
 * iteration of the generic sj_pcg_solve (solver/pcg.h), which stays the readable reference.
 *
 *   per iteration, every thread:  q = R p on its row partitions (sj_op_apply_team)   barrier
 *                                 its part of p.q                                   barrier
 *                                 x += a p, r -= a q, z = B^-1 r, its r.r, r.z      barrier
 *                                 p = z + b p on its blocks                         barrier
 * The scalars are summed from per-thread partials in thread order by every thread, so all
 * threads take the same branch; results are deterministic for a fixed thread count (as the
 * generic solver's). Cycle boundaries (the warm start's residual, the true-residual check after
 * the recurrence converged, restarts) run outside the region with sj_op_apply, so the stopping
 * rule and the reasons are those of sj_pcg_solve.
 */
#ifndef SJ_PCG_OP_H
#define SJ_PCG_OP_H
#include "solver/operator.h"
#include "solver/pcg.h"

/* sj_pcg_solve_op -- R x = b with R = op, preconditioner P (sj_bjacobi3 of op's diagonal blocks;
 * P->n == op->n_dof). Arguments, result and reasons as sj_pcg_solve (o->hist is written; w->r
 * holds the true residual on return). */
sj_pcg_reason sj_pcg_solve_op(const sj_pcg_opts *o, const sj_op *op, const sj_bjacobi3 *P,
                              const double *b, double *x, sj_pcg_result *res, sj_pcg_work *w);

#endif
