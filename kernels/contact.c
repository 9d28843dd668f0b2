/* Reference Cundall–Strack contact springs with critical-load friction (docs/physics.md §4, SM3; Mari et
 * al. 2014). Conventions in kernels/contact.h. */
#include "kernels/contact.h"

#include <math.h>

int sj_contact_spring_ref(const sj_contact_params *cp, double ai, double aj, double h, double nx,
                          double ny, double *xi, double *fi, double *fj)
{
    for (int k = 0; k < 3; k++) {
        fi[k] = 0.0;
        fj[k] = 0.0;
    }
    if (h > 0.0) {
        *xi = 0.0;
        return SJ_CT_NONE;
    }
    double kn, kt;
    sj_contact_k(cp, ai, aj, &kn, &kt);
    /* Normal spring kn xi^n with xi^n = h n (SM3): h < 0 pushes i along -n, away from j. */
    double fn = kn * h;
    double fn_abs = fabs(fn);
    int state;
    if (fn_abs <= cp->f_rep) {
        /* Critical load (Mari 2014): below f_rep the repulsion keeps the surfaces apart, the
         * contact is frictionless and carries no tangential memory. */
        *xi = 0.0;
        state = SJ_CT_FRICTIONLESS;
    } else {
        double bound = cp->mu_p * (fn_abs - cp->f_rep);
        double ft_abs = fabs(kt * *xi);
        if (ft_abs >= bound * (1.0 - 1e-12)) {
            /* Coulomb sliding: project the stretch back onto the cone, keeping its sign. A stretch
             * already on the cone (to rounding) stays sliding, so that applying the rule again
             * to a projected spring gives the same state (idempotent labels). */
            double xs = (kt > 0.0) ? bound / kt : 0.0;
            *xi = (*xi < 0.0) ? -xs : xs;
            state = SJ_CT_SLIDE;
        } else {
            state = SJ_CT_STICK;
        }
    }
    double ft = kt * *xi;
    double tx = -ny, ty = nx;
    fi[0] = fn * nx + ft * tx;
    fi[1] = fn * ny + ft * ty;
    fj[0] = -fi[0];
    fj[1] = -fi[1];
    /* Torque a_i n x f on i, and (-a_j n) x (-f) on j: n x t = +1, so both a kt xi. */
    fi[2] = ai * ft;
    fj[2] = aj * ft;
    return state;
}

double sj_contact_vt(double nx, double ny, double ai, double aj, const double *vi,
                     const double *vj)
{
    /* Surface velocities at the contact point along t = ez x n: i's is v_i.t + ai w_i, j's
     * (at -aj n from its centre) is v_j.t - aj w_j. */
    double tx = -ny, ty = nx;
    return (vj[0] - vi[0]) * tx + (vj[1] - vi[1]) * ty - (ai * vi[2] + aj * vj[2]);
}

void sj_contact_stiffness(const sj_contact_params *cp, double ai, double aj, int state, double dt,
                          sj_lub_coef *c)
{
    double sn, st;
    sj_contact_stiffness_scales(state, dt, &sn, &st);
    double kn, kt;
    sj_contact_k(cp, ai, aj, &kn, &kt);
    /* the dt = 1 column (sticking), times the scales */
    const double xa = 2.0 * kn / (ai + aj);
    *c = (sj_lub_coef){xa * sn, kt * st, (-ai * kt) * st, (-aj * kt) * st,
                       (ai * ai * kt) * st, (aj * aj * kt) * st, (ai * aj * kt) * st};
}
