/* Steady-state flow rules of the shear-thickening suspension (docs/physics.md §9, paper SM2).
 *
 * Wyart–Cates form, interpolated between the frictionless (0) and frictional (1) branches by the
 * fraction of frictional contacts f(P̂) = exp(-A / P̂) (f ≡ 0 for the frictionless variant):
 *
 *     phi_st(J, P̂) = phi_J(P̂) - K(P̂) J^beta(P̂)
 *     phi_J = f phi1 + (1-f) phi0,   K = f k1 + (1-f) k0,   beta = f beta1 + (1-f) beta0
 *
 *     mu_st(J, P̂)  = mu_J(P̂) + C(P̂) J^alpha(P̂)                         (our choice, see below)
 *     mu_J = f mu_J1 + (1-f) mu_J0,  C = f mu_k1 + (1-f) mu_k0,
 *     alpha = f mu_alpha1 + (1-f) mu_alpha0
 *
 * Why this mu_st form: the paper gives no mu_st fit (SM2 shows the DEM data only). The same
 * "value at jamming + power of J" form as phi_st, interpolated with the same f, keeps one code
 * path and one fitting routine (sj_flowrule_fit_power) for both, fits the usual dense-suspension
 * friction law mu = mu_c + c J^(1/2) with alpha = 1/2, and is monotone in J. The defaults
 * (mu_J0 0.10, mu_J1 0.35, mu_k = 1, alpha = 1/2) are placeholders typical of 2D disks; they must
 * be replaced by fits of our own steady DEM runs. mu_st only feeds the diagnostic shear stress
 * tau of the continuum model (it does not enter the Darcy–Reynolds dynamics).
 *
 * Variables: J = eta0 gdot a / P (viscous number), P̂ = P / P_rep (reduced pressure).
 * Pure functions of a const parameter struct; no allocation, no globals.
 */
#ifndef SJ_FLOWRULES_H
#define SJ_FLOWRULES_H
#include <stddef.h>

#include "io/params.h"

typedef struct sj_flowrule {
    double phi0, k0, beta0;          /* frictionless branch phi = phi0 - k0 J^beta0 (SM2) */
    double phi1, k1, beta1;          /* frictional branch phi = phi1 - k1 J^beta1 (SM2) */
    double A;                        /* f = exp(-A / P̂) */
    double mu_J0, mu_k0, mu_alpha0;  /* frictionless mu = mu_J0 + mu_k0 J^mu_alpha0 */
    double mu_J1, mu_k1, mu_alpha1;  /* frictional mu = mu_J1 + mu_k1 J^mu_alpha1 */
    int frictionless;                /* 1: f ≡ 0 (non-shear-thickening comparison, Fig 3a dashed) */
} sj_flowrule;

/* Values of phi_st and its partial derivatives at one (J, P̂). */
typedef struct sj_flowrule_eval {
    double phi;        /* phi_st */
    double dphi_dJ;    /* ∂phi_st/∂J at fixed P̂ */
    double dphi_dPhat; /* ∂phi_st/∂P̂ at fixed J */
    double f;          /* frictional fraction f(P̂) */
} sj_flowrule_eval;

/* sj_flowrule_defaults — the SM2 values (phi0 0.843, k0 0.55, beta0 0.5, phi1 0.809, k1 0.68,
 * beta1 0.44, A 4.5), frictional (frictionless = 0), and the placeholder mu_st fit above. */
void sj_flowrule_defaults(sj_flowrule *fr);

/* sj_flowrule_from_params — copy the [model] rows of the parameter table into fr. */
void sj_flowrule_from_params(const sj_params *p, sj_flowrule *fr);

/* sj_flowrule_frac — frictional fraction f(P̂) = exp(-A/P̂) (0 for P̂ <= 0 or frictionless);
 * if df is not NULL, *df = df/dP̂. */
double sj_flowrule_frac(const sj_flowrule *fr, double P_hat, double *df);

/* sj_flowrule_phi_st — steady volume fraction phi_st(J, P̂). J > 0, P̂ > 0. */
double sj_flowrule_phi_st(const sj_flowrule *fr, double J, double P_hat);

/* sj_flowrule_phi_st_eval — phi_st with both partial derivatives (Newton Jacobians). */
void sj_flowrule_phi_st_eval(const sj_flowrule *fr, double J, double P_hat, sj_flowrule_eval *out);

/* sj_flowrule_mu_st — steady friction coefficient mu_st(J, P̂) = tau / P. */
double sj_flowrule_mu_st(const sj_flowrule *fr, double J, double P_hat);

/* sj_flowrule_fit_power — least-squares fit of y = c0 + c1 J^e to n >= 3 points (J > 0).
 * For a phi branch (phi = phi_J - k J^beta) the result is c0 = phi_J, c1 = -k, e = beta; for a mu
 * branch c0 = mu_J, c1 = C, e = alpha. For each e the problem is linear in (c0, c1); e is found by
 * golden-section search of the residual on [e_lo, e_hi] (e.g. 0.05, 2). Returns SJ_OK, or in st
 * SJ_ERR_INPUT (n < 3, J <= 0, e_lo >= e_hi) or SJ_ERR_NUMERIC (degenerate data). *rms (may be
 * NULL): rms residual. */
int sj_flowrule_fit_power(size_t n, const double *J, const double *y, double e_lo, double e_hi,
                          double *c0, double *c1, double *e, double *rms, sj_status *st);

#endif
