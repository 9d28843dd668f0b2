/* Reference batch pair kernels over struct-of-arrays (kernels/pairs.h): the readable physics
 * and the oracle of the AVX2 twins (kernels/pairs_avx2.c). */
#include "kernels/pairs.h"

#include <math.h>
#include <stddef.h>

#include "kernels/lubrication.h"

void sj_pairs_gap_ref(int n, const double *restrict h, double delta, double h_cut,
                      double *restrict ig, double *restrict L)
{
    for (int p = 0; p < n; p++) {
        if (h[p] >= h_cut) {
            /* beyond the cutoff: no lubrication (docs/physics.md §4), a zero coefficient */
            ig[p] = 0.0;
            L[p] = 0.0;
            continue;
        }
        /* contact (h <= 0) freezes the lubrication at h = 0: the dashpots (docs/physics.md §4); the same
         * g, 1/g and log(1/g) as sj_lub_coef_ref */
        double g = sj_lub_gap(h[p], delta);
        double r = 1.0 / g;
        ig[p] = r;
        L[p] = log(r);
    }
}

void sj_pairs_spring_ref(int n, const int *restrict pi, const int *restrict pj,
                         const double *restrict a, const double *restrict h,
                         const double *restrict nx, const double *restrict ny,
                         double *restrict xi, const sj_contact_params *cp,
                         unsigned char *restrict state, double *restrict fi,
                         double *restrict tj)
{
    /* The rule of sj_contact_spring_ref (kernels/contact.c), coded again over the arrays, same
     * operations in the same order: tests/test_simd.c checks the two codings agree bitwise. */
    const double mu_p = cp->mu_p, f_rep = cp->f_rep;
    for (int p = 0; p < n; p++) {
        double kn, kt;
        sj_contact_k(cp, a[pi[p]], a[pj[p]], &kn, &kt);
        double *f = fi + 3 * (size_t)p;
        if (h[p] > 0.0) {
            /* separated: no spring, no tangential memory */
            xi[p] = 0.0;
            state[p] = SJ_CT_NONE;
            f[0] = f[1] = f[2] = 0.0;
            tj[p] = 0.0;
            continue;
        }
        /* normal spring kn h n on i (SM3): h < 0 pushes i away from j */
        double fn = kn * h[p];
        double fn_abs = fabs(fn);
        int st;
        if (fn_abs <= f_rep) {
            /* critical load (Mari 2014): frictionless below f_rep, no tangential memory */
            xi[p] = 0.0;
            st = SJ_CT_FRICTIONLESS;
        } else {
            double bound = mu_p * (fn_abs - f_rep);
            /* on the Coulomb cone to rounding counts as sliding (idempotent labels) */
            if (fabs(kt * xi[p]) >= bound * (1.0 - 1e-12)) {
                double xs = (kt > 0.0) ? bound / kt : 0.0;
                xi[p] = (xi[p] < 0.0) ? -xs : xs;
                st = SJ_CT_SLIDE;
            } else {
                st = SJ_CT_STICK;
            }
        }
        double ft = kt * xi[p];
        /* t = (-ny, nx); torques a_i kt xi on i and a_j kt xi on j (n x t = +1) */
        f[0] = fn * nx[p] + ft * -ny[p];
        f[1] = fn * ny[p] + ft * nx[p];
        f[2] = a[pi[p]] * ft;
        tj[p] = a[pj[p]] * ft;
        state[p] = (unsigned char)st;
    }
}
