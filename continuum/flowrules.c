/* Wyart–Cates steady flow rules (see continuum/flowrules.h, docs/physics.md §9, paper SM2). */
#include "continuum/flowrules.h"

#include <math.h>

void sj_flowrule_defaults(sj_flowrule *fr)
{
    *fr = (sj_flowrule){
        .phi0 = 0.843, .k0 = 0.55, .beta0 = 0.5,
        .phi1 = 0.809, .k1 = 0.68, .beta1 = 0.44,
        .A = 4.5,
        .mu_J0 = 0.10, .mu_k0 = 1.0, .mu_alpha0 = 0.5,
        .mu_J1 = 0.35, .mu_k1 = 1.0, .mu_alpha1 = 0.5,
        .frictionless = 0,
    };
}

void sj_flowrule_from_params(const sj_params *p, sj_flowrule *fr)
{
    *fr = (sj_flowrule){
        .phi0 = p->phi0, .k0 = p->k0, .beta0 = p->beta0,
        .phi1 = p->phi1, .k1 = p->k1, .beta1 = p->beta1,
        .A = p->A,
        .mu_J0 = p->mu_J0, .mu_k0 = p->mu_k0, .mu_alpha0 = p->mu_alpha0,
        .mu_J1 = p->mu_J1, .mu_k1 = p->mu_k1, .mu_alpha1 = p->mu_alpha1,
        .frictionless = p->frictionless,
    };
}

double sj_flowrule_frac(const sj_flowrule *fr, double P_hat, double *df)
{
    if (fr->frictionless || !(P_hat > 0.0)) {
        if (df) *df = 0.0;
        return 0.0;
    }
    double f = exp(-fr->A / P_hat);
    if (df) *df = f * fr->A / (P_hat * P_hat);
    return f;
}

void sj_flowrule_phi_st_eval(const sj_flowrule *fr, double J, double P_hat, sj_flowrule_eval *out)
{
    double df;
    double f = sj_flowrule_frac(fr, P_hat, &df);
    double K = f * fr->k1 + (1.0 - f) * fr->k0;
    double beta = f * fr->beta1 + (1.0 - f) * fr->beta0;
    double lnJ = log(J);
    double Jb = exp(beta * lnJ);
    out->f = f;
    out->phi = f * fr->phi1 + (1.0 - f) * fr->phi0 - K * Jb;
    out->dphi_dJ = -K * beta * Jb / J;
    /* chain rule through f: d(phi_J)/df - d(K)/df J^beta - K J^beta ln J d(beta)/df */
    out->dphi_dPhat = df * ((fr->phi1 - fr->phi0) - (fr->k1 - fr->k0) * Jb -
                            K * Jb * lnJ * (fr->beta1 - fr->beta0));
}

double sj_flowrule_phi_st(const sj_flowrule *fr, double J, double P_hat)
{
    double f = sj_flowrule_frac(fr, P_hat, NULL);
    double K = f * fr->k1 + (1.0 - f) * fr->k0;
    double beta = f * fr->beta1 + (1.0 - f) * fr->beta0;
    return f * fr->phi1 + (1.0 - f) * fr->phi0 - K * pow(J, beta);
}

double sj_flowrule_mu_st(const sj_flowrule *fr, double J, double P_hat)
{
    double f = sj_flowrule_frac(fr, P_hat, NULL);
    double muJ = f * fr->mu_J1 + (1.0 - f) * fr->mu_J0;
    double C = f * fr->mu_k1 + (1.0 - f) * fr->mu_k0;
    double alpha = f * fr->mu_alpha1 + (1.0 - f) * fr->mu_alpha0;
    return muJ + C * pow(J, alpha);
}

/* Linear least squares of y = c0 + c1 x with x = J^e; returns the residual sum of squares. */
static double lsq_at(size_t n, const double *J, const double *y, double e, double *c0, double *c1)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t k = 0; k < n; k++) {
        double x = pow(J[k], e);
        sx += x;
        sy += y[k];
        sxx += x * x;
        sxy += x * y[k];
    }
    double det = (double)n * sxx - sx * sx;
    if (!(fabs(det) > 1e-300)) {
        *c0 = *c1 = NAN;
        return INFINITY;
    }
    *c1 = ((double)n * sxy - sx * sy) / det;
    *c0 = (sy - *c1 * sx) / (double)n;
    double r = 0;
    for (size_t k = 0; k < n; k++) {
        double d = y[k] - *c0 - *c1 * pow(J[k], e);
        r += d * d;
    }
    return r;
}

int sj_flowrule_fit_power(size_t n, const double *J, const double *y, double e_lo, double e_hi,
                          double *c0, double *c1, double *e, double *rms, sj_status *st)
{
    if (n < 3 || !(e_lo < e_hi))
        return sj_fail(st, SJ_ERR_INPUT, "power-law fit: %zu points (need 3) on [%g, %g]", n, e_lo,
                       e_hi);
    for (size_t k = 0; k < n; k++)
        if (!(J[k] > 0.0) || !isfinite(y[k]))
            return sj_fail(st, SJ_ERR_INPUT, "power-law fit: point %zu has J = %g, y = %g", k, J[k],
                           y[k]);
    /* Golden-section search on e: the residual of the inner linear problem is unimodal for data
     * of this form in practice; a coarse scan first guards against a poor bracket. */
    const int nscan = 40;
    double best = INFINITY, eb = e_lo, a0, a1;
    for (int k = 0; k <= nscan; k++) {
        double ek = e_lo + (e_hi - e_lo) * k / nscan;
        double r = lsq_at(n, J, y, ek, &a0, &a1);
        if (r < best) { best = r; eb = ek; }
    }
    double h = (e_hi - e_lo) / nscan;
    double lo = fmax(e_lo, eb - h), hi = fmin(e_hi, eb + h);
    const double gr = 0.5 * (sqrt(5.0) - 1.0);
    double x1 = hi - gr * (hi - lo), x2 = lo + gr * (hi - lo);
    double r1 = lsq_at(n, J, y, x1, &a0, &a1), r2 = lsq_at(n, J, y, x2, &a0, &a1);
    for (int it = 0; it < 200 && hi - lo > 1e-13 * (1.0 + fabs(lo)); it++) {
        if (r1 < r2) {
            hi = x2;
            x2 = x1;
            r2 = r1;
            x1 = hi - gr * (hi - lo);
            r1 = lsq_at(n, J, y, x1, &a0, &a1);
        } else {
            lo = x1;
            x1 = x2;
            r1 = r2;
            x2 = lo + gr * (hi - lo);
            r2 = lsq_at(n, J, y, x2, &a0, &a1);
        }
    }
    *e = 0.5 * (lo + hi);
    double r = lsq_at(n, J, y, *e, c0, c1);
    if (!isfinite(r) || !isfinite(*c0) || !isfinite(*c1))
        return sj_fail(st, SJ_ERR_NUMERIC, "power-law fit: degenerate data (no finite fit)");
    if (rms) *rms = sqrt(r / (double)n);
    return SJ_OK;
}
