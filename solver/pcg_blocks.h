/* Pieces shared by the CG solvers over 3x3 blocks (solver/pcg.c, solver/pcg_op.c,
 * solver/ssor.c); private to solver/. The packing is sj_bjacobi3's (solver/pcg.h). */
#ifndef SJ_PCG_BLOCKS_H
#define SJ_PCG_BLOCKS_H
#include <math.h>
#include <stddef.h>

#include "solver/pcg.h"

typedef struct { double v[8]; } sj_padded; /* one cache line per thread: no false sharing */

/* The threads' partial sums part[0..nt) added in thread order (deterministic for a fixed nt). */
static inline double sj_partials_sum(const sj_padded *part, int nt)
{
    double s = 0.0;
    for (int t = 0; t < nt; t++) s += part[t].v[0];
    return s;
}

/* z = m r with m a packed symmetric 3x3 (00, 01, 02, 11, 12, 22). */
static inline void sj_sym3(const double *restrict m, const double *restrict r,
                           double *restrict z)
{
    const double r0 = r[0], r1 = r[1], r2 = r[2];
    z[0] = m[0] * r0 + m[1] * r1 + m[2] * r2;
    z[1] = m[1] * r0 + m[3] * r1 + m[4] * r2;
    z[2] = m[2] * r0 + m[4] * r1 + m[5] * r2;
}

/* The CG update fused with the block-Jacobi preconditioner over the blocks [k0, k1):
 * x += alpha p, r -= alpha q, z = B_k^-1 r (inv packed per block), and the partial sums
 * *rr = |r|^2, *rz = r . z over those blocks, one chain per block lane added as (0 + 1) + 2;
 * *rm2 = max_k |r_k|^2 (the per-body stopping test, solver/pcg.h force_bound). */
static inline void sj_update_bj3_range(int k0, int k1, double alpha, const double *restrict inv,
                                       const double *restrict p, const double *restrict q,
                                       double *restrict x, double *restrict r,
                                       double *restrict z, double *rr, double *rz, double *rm2)
{
    double sr[3] = {0, 0, 0}, sz[3] = {0, 0, 0}, m2 = 0.0;
    for (int k = k0; k < k1; k++) {
        const size_t e = 3 * (size_t)k;
        double rv[3];
        for (int l = 0; l < 3; l++) {
            x[e + l] += alpha * p[e + l];
            rv[l] = r[e + l] - alpha * q[e + l];
            r[e + l] = rv[l];
        }
        sj_sym3(inv + 6 * (size_t)k, rv, z + e);
        for (int l = 0; l < 3; l++) {
            sr[l] += rv[l] * rv[l];
            sz[l] += rv[l] * z[e + l];
        }
        m2 = fmax(m2, rv[0] * rv[0] + rv[1] * rv[1] + rv[2] * rv[2]);
    }
    *rr = (sr[0] + sr[1]) + sr[2];
    *rz = (sz[0] + sz[1]) + sz[2];
    *rm2 = m2;
}

/* The per-body test's options fit a system of n unknowns (solver/pcg.h force_bound). */
static inline int sj_pcg_body_test_ok(const sj_pcg_opts *o, int n)
{
    if (!(o->force_bound > 0.0)) return o->force_bound == 0.0;
    const int tail = n - 3 * o->force_nb;
    return o->force_nb >= 0 && (tail == 0 || (tail == 1 && o->tail_bound > 0.0));
}

/* The per-body stopping measure of r (n = 3 nb + tail entries): max over the blocks of
 * |r_k| / force_bound and, with a tail, |r_tail| / tail_bound; < 1 means the test is met. */
static inline double sj_body_excess(const double *r, int nb, int tail, double force_bound,
                                    double tail_bound)
{
    double m2 = 0.0;
    for (int k = 0; k < nb; k++) {
        const double *v = r + 3 * (size_t)k;
        m2 = fmax(m2, v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    }
    double e = sqrt(m2) / force_bound;
    if (tail) e = fmax(e, fabs(r[3 * (size_t)nb]) / tail_bound);
    return e;
}

/* The stopping test on residual r with |r| / |b| = rel: the per-body one when o asks for it,
 * else rel < o->tol. */
static inline int sj_pcg_met(const sj_pcg_opts *o, int n, const double *r, double rel)
{
    if (!(o->force_bound > 0.0)) return rel < o->tol;
    return sj_body_excess(r, o->force_nb, n - 3 * o->force_nb, o->force_bound, o->tail_bound) <
           1.0;
}

#endif
