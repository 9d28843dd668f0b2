/* Pieces shared by the CG solvers over 3x3 blocks (solver/pcg.c, solver/pcg_op.c,
 * solver/ssor.c); private to solver/. The packing is sj_bjacobi3's (solver/pcg.h). */
#ifndef SJ_PCG_BLOCKS_H
#define SJ_PCG_BLOCKS_H
#include <stddef.h>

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
 * *rr = |r|^2, *rz = r . z over those blocks, one chain per block lane added as (0 + 1) + 2. */
static inline void sj_update_bj3_range(int k0, int k1, double alpha, const double *restrict inv,
                                       const double *restrict p, const double *restrict q,
                                       double *restrict x, double *restrict r,
                                       double *restrict z, double *rr, double *rz)
{
    double sr[3] = {0, 0, 0}, sz[3] = {0, 0, 0};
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
    }
    *rr = (sr[0] + sr[1]) + sr[2];
    *rz = (sz[0] + sz[1]) + sz[2];
}

#endif
