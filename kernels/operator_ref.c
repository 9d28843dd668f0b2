/* The operator kernels' portable entries of the dispatch table (kernels/dispatch.h), the
 * readable twins of kernels/operator_avx2.c: the block action of one pair is
 * sj_op_pair_action_ref (kernels/dispatch.h), the formula of solver/operator.h. */
#include <stddef.h>
#include <stdint.h>

#include "kernels/dispatch.h"

void sj_op_pairs_ref(const sj_opk *k, int p0, int p1, int jlim, const double *restrict x,
                     double *restrict y)
{
    for (int p = p0; p < p1; p++) {
        const int i = k->i[p], j = k->j[p];
        double Fx, Fy, Ti, Tj;
        sj_op_pair_action_ref(k, p, x + 3 * (size_t)i, x + 3 * (size_t)j, &Fx, &Fy, &Ti, &Tj);
        double *yi = y + 3 * (size_t)i;
        yi[0] += Fx;
        yi[1] += Fy;
        yi[2] += Ti;
        if (j < jlim) {
            double *yj = y + 3 * (size_t)j;
            yj[0] -= Fx;
            yj[1] -= Fy;
            yj[2] += Tj;
        }
    }
}

void sj_op_pairs_j_ref(const sj_opk *k, const int32_t *restrict idx, int n,
                       const double *restrict x, double *restrict y)
{
    for (int m = 0; m < n; m++) {
        const int p = idx[m], i = k->i[p], j = k->j[p];
        double Fx, Fy, Ti, Tj;
        sj_op_pair_action_ref(k, p, x + 3 * (size_t)i, x + 3 * (size_t)j, &Fx, &Fy, &Ti, &Tj);
        double *yj = y + 3 * (size_t)j;
        yj[0] -= Fx;
        yj[1] -= Fy;
        yj[2] += Tj;
    }
}
