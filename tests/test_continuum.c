/* Tests of the Darcy–Reynolds continuum model and the Wyart–Cates flow rules (continuum/,
 * docs/physics.md §9, paper Eqs. massparticle, SBM, PP_model and SM2).
 *
 * Oracles: closed forms of the flow rules and their finite-difference derivatives; the exact
 * parabola of the linear limit (phi - phi_st constant); an independent high-accuracy shooting
 * solution of the 0⁺ BVP (scipy DOP853, rtol 1e-12, computed outside this repository) as a
 * golden value; the limits of docs/physics.md §9 (frictionless large H: P_b/P_ext -> J_f/J_i; H -> 0:
 * P_b -> P_ext with the parabola amplitude); the observed grid order; mass bookkeeping of the
 * moving wall; relaxation to phi_st(J_f, P̂_ext); the CLI's bad-input contract.
 * Code units: a = 1, eta0 = 1/(6 pi), so kappa = 6 eta0 / a = 1/pi and gdot = 6 pi J P_ext.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <hdf5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "continuum/flowrules.h"
#include "continuum/model.h"
#include "io/units.h"

static const double SJ_PI = 3.14159265358979323846;
#define TESTOUT "build/testout"

/* The paper's Fig 3a conditions: P̂ = 0.2, J_i = 1e-3, J_f = 1e-1, gamma0 = 0.1, in units of
 * P_rep (P_rep = 1; the model depends on P / P_rep only, so this is a choice of F_u). */
static sj_model_setup fig3_setup(double H, int n_nodes, int frictionless)
{
    sj_model_setup su;
    memset(&su, 0, sizeof su);
    sj_flowrule_defaults(&su.fr);
    su.fr.frictionless = frictionless;
    su.H = H;
    su.P_rep = 1.0;
    su.P_ext = 0.2;
    su.J_i = 1e-3;
    su.J_f = 1e-1;
    su.gamma0 = 0.1;
    su.n_nodes = n_nodes;
    su.rtol = 1e-6;
    su.newton_tol = 1e-11;
    return su;
}

static int nodes_for(double H, double dy)
{
    double n = ceil(H / dy) + 1.0;
    return n < 65.0 ? 65 : (int)n;
}

/* P_b(0⁺) of one layer; fails the test if the solve fails. */
static double pb0(sj_model_setup su)
{
    sj_status st = SJ_STATUS_INIT;
    sj_model *m;
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    assert_non_null(m);
    assert_int_equal(sj_model_solve_instant(m), SJ_MODEL_OK);
    sj_model_obs o;
    sj_model_observe(m, &o);
    sj_model_free(&m);
    assert_null(m);
    return o.P_bottom;
}

/* ---- flow rules ------------------------------------------------------------------------- */

static void test_flowrule_branches(void **state)
{
    (void)state;
    sj_flowrule fr;
    sj_flowrule_defaults(&fr);
    /* P̂ -> 0: f = exp(-4500) = 0 exactly in double: the frictionless branch of SM2 */
    assert_float_equal(sj_flowrule_phi_st(&fr, 1e-2, 1e-3), 0.843 - 0.55 * 0.1, 1e-14);
    /* P̂ -> ∞: f = exp(-4.5e-8) = 1 - 4.5e-8: the frictional branch */
    double J = 1e-3, ref1 = 0.809 - 0.68 * pow(J, 0.44);
    assert_float_equal(sj_flowrule_phi_st(&fr, J, 1e8), ref1, 1e-8);
    /* the interpolation at f = 1/2 (P̂ = A / ln 2) */
    double Ph = 4.5 / log(2.0);
    double mid = 0.5 * (0.809 + 0.843) - 0.5 * (0.68 + 0.55) * pow(J, 0.5 * (0.44 + 0.5));
    assert_float_equal(sj_flowrule_phi_st(&fr, J, Ph), mid, 1e-14);
    assert_float_equal(sj_flowrule_frac(&fr, Ph, NULL), 0.5, 1e-15);
    /* frictionless variant: f ≡ 0 at any pressure */
    fr.frictionless = 1;
    assert_float_equal(sj_flowrule_frac(&fr, 1e6, NULL), 0.0, 0.0);
    assert_float_equal(sj_flowrule_phi_st(&fr, J, 1e6), 0.843 - 0.55 * sqrt(J), 1e-14);
    /* mu_st: mu_J + C J^alpha on each branch */
    fr.frictionless = 0;
    assert_float_equal(sj_flowrule_mu_st(&fr, 0.04, 1e-3), fr.mu_J0 + fr.mu_k0 * 0.2, 1e-14);
    assert_float_equal(sj_flowrule_mu_st(&fr, 0.04, 1e9), fr.mu_J1 + fr.mu_k1 * 0.2, 1e-8);
}

static void test_flowrule_derivatives(void **state)
{
    (void)state;
    sj_flowrule fr;
    sj_flowrule_defaults(&fr);
    const double Js[] = {1e-5, 1e-3, 0.1, 0.7}, Ps[] = {0.3, 2.0, 6.5, 40.0};
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++) {
            double J = Js[a], P = Ps[b];
            sj_flowrule_eval e;
            sj_flowrule_phi_st_eval(&fr, J, P, &e);
            assert_float_equal(e.phi, sj_flowrule_phi_st(&fr, J, P), 1e-15);
            double hJ = 1e-6 * J, hP = 1e-6 * P;
            double dJ = (sj_flowrule_phi_st(&fr, J + hJ, P) - sj_flowrule_phi_st(&fr, J - hJ, P)) /
                        (2 * hJ);
            double dP = (sj_flowrule_phi_st(&fr, J, P + hP) - sj_flowrule_phi_st(&fr, J, P - hP)) /
                        (2 * hP);
            /* central differences: truncation ~1e-12 relative, round-off ~1e-16 phi / h */
            assert_float_equal(e.dphi_dJ, dJ, 1e-6 * fabs(dJ) + 1e-9 / J);
            assert_float_equal(e.dphi_dPhat, dP, 1e-6 * fabs(dP) + 1e-9 / P);
        }
}

static void test_flowrule_fit(void **state)
{
    (void)state;
    /* a DEM-like branch phi = 0.8 - 0.6 J^0.45 and a mu branch 0.3 + 0.9 J^0.55 */
    enum { N = 12 };
    double J[N], phi[N], mu[N];
    for (int k = 0; k < N; k++) {
        J[k] = pow(10.0, -4.0 + 3.0 * k / (N - 1));
        phi[k] = 0.8 - 0.6 * pow(J[k], 0.45);
        mu[k] = 0.3 + 0.9 * pow(J[k], 0.55);
    }
    double c0, c1, e, rms;
    assert_int_equal(sj_flowrule_fit_power(N, J, phi, 0.05, 2.0, &c0, &c1, &e, &rms, NULL), 0);
    assert_float_equal(c0, 0.8, 1e-7);
    assert_float_equal(c1, -0.6, 1e-6);
    assert_float_equal(e, 0.45, 1e-6);
    assert_true(rms < 1e-9);
    assert_int_equal(sj_flowrule_fit_power(N, J, mu, 0.05, 2.0, &c0, &c1, &e, NULL, NULL), 0);
    assert_float_equal(c0, 0.3, 1e-7);
    assert_float_equal(c1, 0.9, 1e-6);
    assert_float_equal(e, 0.55, 1e-6);
    J[3] = -1.0;
    sj_status st = SJ_STATUS_INIT;
    assert_int_equal(sj_flowrule_fit_power(N, J, mu, 0.05, 2.0, &c0, &c1, &e, NULL, &st),
                     SJ_ERR_INPUT);
    assert_non_null(strstr(st.msg, "point 3"));
    assert_int_equal(sj_flowrule_fit_power(2, J, mu, 0.05, 2.0, &c0, &c1, &e, NULL, NULL), SJ_ERR_INPUT);
}

/* The key phi_init reaches the layer: 0 (the default) starts at the steady flow-rule phi at J_i,
 * a value starts the layer there instead. */
static void test_phi_init_key(void **state)
{
    (void)state;
    sj_params p;
    sj_params_defaults(&p);
    sj_status st = SJ_STATUS_INIT;
    sj_model_setup su;
    sj_model_setup_from_params(&p, &su);
    assert_true(su.phi_init == 0.0);
    sj_model *m;
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    sj_model_obs o;
    sj_model_observe(m, &o);
    assert_float_equal(o.phi_mean, sj_flowrule_phi_st(&su.fr, su.J_i, su.P_ext / su.P_rep), 1e-12);
    sj_model_free(&m);
    if (sj_params_set(&p, "phi_init=0.8172", &st)) fail_msg("%s", st.msg);
    sj_model_setup_from_params(&p, &su);
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    sj_model_observe(m, &o);
    assert_float_equal(o.phi_mean, 0.8172, 1e-12);
    sj_model_free(&m);
    assert_int_not_equal(sj_params_set(&p, "phi_init=1", &st), 0); /* range [0, 1) */
}

/* ---- instantaneous (0⁺) solve ------------------------------------------------------------ */

/* H = 50 under the Fig 3a conditions with phi - phi_st held constant: k0 = k1 = 0,
 * phi0 = phi1 = 0.80, phi = 0.82, so the source s - s^2 phi_st is the same at every P. */
static sj_model_setup constant_source_setup(int n_nodes)
{
    sj_model_setup su = fig3_setup(50.0, n_nodes, 0);
    su.fr.k0 = su.fr.k1 = 0.0;
    su.fr.phi0 = su.fr.phi1 = 0.80;
    su.phi_init = 0.82;
    return su;
}

/* phi - phi_st held constant (k0 = k1 = 0, phi0 = phi1 = 0.80, phi = 0.82): the source is
 * constant and the profile is the exact parabola P = P_ext + kappa (gdot/gamma0)(phi - phi_st)
 * (H² - y²)/2, which the three-point scheme reproduces at the nodes to round-off. */
static void test_linear_limit_parabola(void **state)
{
    (void)state;
    sj_model_setup su = constant_source_setup(101);
    sj_status st = SJ_STATUS_INIT;
    sj_model *m;
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    assert_non_null(m);
    assert_int_equal(sj_model_solve_instant(m), SJ_MODEL_OK);
    int n = sj_model_nodes(m);
    double *y = malloc((size_t)n * sizeof *y), *P = malloc((size_t)n * sizeof *P);
    double *v = malloc((size_t)n * sizeof *v);
    sj_model_profiles(m, y, P, NULL, v, NULL);
    double gdot = 6.0 * SJ_PI * su.J_f * su.P_ext, S = (1.0 / SJ_PI) * gdot / su.gamma0 * 0.02;
    assert_float_equal(y[n - 1], su.H, 1e-12 * su.H);
    double Pmax = su.P_ext + 0.5 * S * su.H * su.H;
    for (int j = 0; j < n; j++) {
        double ex = su.P_ext + 0.5 * S * (su.H * su.H - y[j] * y[j]);
        assert_float_equal(P[j], ex, 1e-12 * Pmax);
        /* SBM: v = -(1/(kappa phi)) dP/dy = S y / (kappa phi) = (gdot/gamma0)(1 - phi_st/phi) y */
        double vex = gdot / su.gamma0 * (1.0 - 0.80 / 0.82) * y[j];
        assert_float_equal(v[j], vex, 1e-10 * fabs(gdot / su.gamma0 * su.H));
    }
    free(y);
    free(P);
    free(v);
    sj_model_free(&m);
}

/* gamma0(J) = gamma0 J_ref / J (alpha = 1) with phi - phi_st held constant: the source is
 * proportional to P, P'' = -C P in the mass coordinate with C = R J_ref (s - s^2 phi_st) / gamma0
 * (kappa = eta0 R, g(P) = P J_ref / (eta0 gamma0); gdot drops out), so P(m) = P_ext cos(sqrt(C)
 * m) / cos(sqrt(C) M) and v = -(1/kappa) dP/dm. R = 4.5 a (not the paper's 6) checks that the
 * drag enters as kappa = eta0 R. The three-point scheme is second order: 401 nodes at
 * sqrt(C) M = 1.2 put the error near 1e-6 relative. */
static void test_gamma0_J_cosine(void **state)
{
    (void)state;
    sj_model_setup su = constant_source_setup(401);
    su.drag_R = 4.5;
    su.g0_alpha = 1.0;
    double s = 1.0 / 0.82, src = s - s * s * 0.80, M = 0.82 * su.H, kap = su.drag_R / (6.0 * SJ_PI);
    double wM = 1.2, C = wM * wM / (M * M);
    su.g0_Jref = C * su.gamma0 / (su.drag_R * src);
    sj_status st = SJ_STATUS_INIT;
    sj_model *m;
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    assert_int_equal(sj_model_solve_instant(m), SJ_MODEL_OK);
    int n = sj_model_nodes(m);
    double *y = malloc((size_t)n * sizeof *y), *P = malloc((size_t)n * sizeof *P);
    double *v = malloc((size_t)n * sizeof *v);
    sj_model_profiles(m, y, P, NULL, v, NULL);
    double Pb = su.P_ext / cos(wM), rc = sqrt(C);
    print_message("gamma0 ~ 1/J, R = 4.5: P_b = %.10g, exact %.10g\n", P[0], Pb);
    for (int j = 0; j < n; j++) {
        double mj = y[j] / s; /* uniform s: m = y / s */
        assert_float_equal(P[j], su.P_ext * cos(rc * mj) / cos(wM), 3e-6 * Pb);
        double vex = su.P_ext * rc * sin(rc * mj) / (kap * cos(wM));
        assert_float_equal(v[j], vex, 1e-4 * su.P_ext * rc * tan(wM) / kap);
    }
    /* and alpha = 0 with the same R and gamma0 is the plain parabola of the constant source */
    su.g0_alpha = 0.0;
    sj_model_free(&m);
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    assert_int_equal(sj_model_solve_instant(m), SJ_MODEL_OK);
    sj_model_profiles(m, y, P, NULL, v, NULL);
    double gdot = 6.0 * SJ_PI * su.J_f * su.P_ext;
    assert_float_equal(P[0], su.P_ext + 0.5 * kap * gdot / su.gamma0 * src * M * M, 1e-10 * P[0]);
    free(y);
    free(P);
    free(v);
    sj_model_free(&m);
}

/* P'' = -kappa g(P) src in the mass coordinate (src = s - s^2 phi_st constant), g(P) = gdot /
 * gamma0(J(P)), gamma0(J) = gmin + (gamma0 - gmin) (J / J_ref)^alpha, J = sigma_v / P: the
 * right-hand side of the shooting ODE below. */
typedef struct {
    double kap, gdot, src, sigma_v, J_ref, alpha, gamma0, gmin;
} law_ode;

static double law_rhs(const void *ctx, double P)
{
    const law_ode *o = ctx;
    double q = pow(o->sigma_v / (P * o->J_ref), o->alpha);
    return -o->kap * o->gdot / (o->gmin + (o->gamma0 - o->gmin) * q) * o->src;
}

/* P(M) of P'' = rhs(ctx, P) from P(0) = P0, P'(0) = 0 (classical RK4, nsteps steps): the
 * independent shooting of the tests below. The march stops early, returning the P reached, once
 * P <= floor (-INFINITY: never) or P is no longer finite. */
static double rk4_shoot(double (*rhs)(const void *, double), const void *ctx, double P0, double M,
                        int nsteps, double floor)
{
    double P = P0, Q = 0.0, h = M / nsteps;
    for (int k = 0; k < nsteps && P > floor && isfinite(P); k++) {
        double k1p = Q, k1q = rhs(ctx, P);
        double k2p = Q + 0.5 * h * k1q, k2q = rhs(ctx, P + 0.5 * h * k1p);
        double k3p = Q + 0.5 * h * k2q, k3q = rhs(ctx, P + 0.5 * h * k2p);
        double k4p = Q + h * k3q, k4q = rhs(ctx, P + h * k3p);
        P += h / 6.0 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p);
        Q += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
    }
    return P;
}

/* The floored law gamma0(J) = gmin + (gamma0 - gmin) (J/J_ref)^alpha (gmin = 0.05, gamma0 = 0.2,
 * alpha = 0.5) with phi - phi_st held constant: P_b(0⁺) against an independent RK4 shooting of
 * the same ODE (bisection on P(0) for P(M) = P_ext), on two grids: second order, and within
 * 1e-5 relative on 801 nodes. */
static void test_gamma0_J_floor_shooting(void **state)
{
    (void)state;
    double pb[2];
    law_ode o;
    for (int k = 0; k < 2; k++) {
        sj_model_setup su = constant_source_setup(k ? 1601 : 401);
        su.gamma0 = 0.2;
        su.g0_min = 0.05;
        su.g0_alpha = 0.5;
        su.g0_Jref = 1e-3;
        pb[k] = pb0(su);
        double s = 1.0 / 0.82, gdot = 6.0 * SJ_PI * su.J_f * su.P_ext;
        o = (law_ode){1.0 / SJ_PI, gdot, s - s * s * 0.80, su.J_f * su.P_ext, su.g0_Jref,
                      su.g0_alpha, su.gamma0, su.g0_min};
    }
    double M = 0.82 * 50.0, lo = 0.2, hi = 1e4;
    for (int it = 0; it < 200 && hi - lo > 1e-13 * hi; it++) {
        double mid = 0.5 * (lo + hi);
        if (rk4_shoot(law_rhs, &o, mid, M, 20000, -INFINITY) > 0.2) hi = mid;
        else lo = mid;
    }
    double ref = 0.5 * (lo + hi);
    double e0 = fabs(pb[0] - ref), e1 = fabs(pb[1] - ref);
    print_message("floored gamma0(J): P_b %.10g (401 nodes), %.10g (1601), shooting %.10g; "
                  "order %.2f\n", pb[0], pb[1], ref, log(e0 / e1) / log(4.0));
    assert_true(ref > 5.0 * 0.2);                          /* a real pressure build-up */
    assert_true(e1 < 1e-5 * ref);
    assert_true(log(e0 / e1) / log(4.0) > 1.8);
}

/* Only kappa / gamma0 enters the 0⁺ problem: halving the drag R and gamma0 together leaves
 * P(0⁺) unchanged to round-off, with the paper's flow rules and with gamma0(J). */
static void test_drag_gamma0_ratio(void **state)
{
    (void)state;
    for (int law = 0; law < 2; law++) {
        sj_model_setup su = fig3_setup(200.0, nodes_for(200.0, 0.5), 0);
        su.g0_alpha = law ? 0.16 : 0.0;
        su.g0_Jref = 1e-3;
        su.drag_R = 6.0;
        double p1 = pb0(su);
        su.drag_R = 3.0;
        su.gamma0 *= 0.5;
        double p2 = pb0(su);
        print_message("alpha %.2f: P_b(0+) %.12g (R = 6) and %.12g (R = 3, gamma0 / 2)\n",
                      su.g0_alpha, p1, p2);
        assert_float_equal(p2, p1, 1e-9 * p1);
        /* a J law with gamma0 falling at small J raises P_b(0+) where J < J_ref */
        if (law) {
            sj_model_setup c = fig3_setup(200.0, nodes_for(200.0, 0.5), 0);
            assert_true(p1 > pb0(c));
        }
    }
}

/* Golden value: scipy shooting of P'' = -F(P) in the mass coordinate, H = 100, Fig 3a
 * conditions: P_b(0⁺) = 174.67411897844303. Observed order of the vertex-centred scheme: 2 once
 * the top boundary layer (the frictionless layer under the top wall, screening length
 * ~ 1 a at P̂ = 0.2) is resolved; on grids coarser than ~ a / 4 the order is pre-asymptotic
 * (1 to 1.8), while the error is already below 3e-6 relative at dy = a / 4 (the default). */
static void test_grid_convergence(void **state)
{
    (void)state;
    const double ref = 174.67411897844303;
    enum { K = 4 };
    double pb[K], err[K];
    for (int k = 0; k < K; k++) { /* node spacing a / 8 down to a / 64 */
        int n = 800 * (1 << k) + 1;
        pb[k] = pb0(fig3_setup(100.0, n, 0));
        err[k] = fabs(pb[k] - ref);
        print_message("n = %5d P_b = %.12f  error %.3e\n", n, pb[k], err[k]);
    }
    for (int k = 1; k + 1 < K; k++) {
        double order = log2(err[k] / err[k + 1]);
        print_message("observed order %.3f\n", order);
        assert_true(order > 1.9 && order < 2.1);
    }
    /* self-convergence without the reference gives the same order */
    double p_self = log2(fabs(pb[1] - pb[2]) / fabs(pb[2] - pb[3]));
    assert_true(p_self > 1.9 && p_self < 2.1);
    assert_true(err[0] < 1e-6 * ref);
    /* Richardson extrapolation of the two finest grids hits the reference closely */
    double rich = pb[K - 1] + (pb[K - 1] - pb[K - 2]) / 3.0;
    assert_float_equal(rich, ref, 1e-8 * ref);
}

/* docs/physics.md §9: frictionless, large H: P_b(0⁺)/P_ext -> J_f/J_i (within 1 % at H/a = 1600). */
static void test_frictionless_large_H(void **state)
{
    (void)state;
    double r = pb0(fig3_setup(1600.0, nodes_for(1600.0, 0.25), 1)) / 0.2;
    print_message("frictionless H = 1600: P_b/P_ext = %.8f (J_f/J_i = 100)\n", r);
    assert_float_equal(r, 100.0, 1.0);
    /* and it saturates: no (H/a)^2 growth without the frictional transition */
    double r2 = pb0(fig3_setup(3200.0, nodes_for(3200.0, 0.5), 1)) / 0.2;
    assert_float_equal(r2, r, 1e-6 * r);
}

/* docs/physics.md §9: H -> 0: P_b(0⁺) -> P_ext, with the parabola amplitude
 * kappa (gdot/gamma0)(phi_i - phi_st(J_f)) H^2 / 2 (the source evaluated at P_ext). */
static void test_small_H(void **state)
{
    (void)state;
    sj_flowrule fr;
    sj_flowrule_defaults(&fr);
    double phi_i = sj_flowrule_phi_st(&fr, 1e-3, 0.2), phi_f = sj_flowrule_phi_st(&fr, 0.1, 0.2);
    double g = 6.0 * SJ_PI * 0.1 * 0.2 / 0.1;
    double prev = NAN;
    for (int k = 0; k < 3; k++) {
        double H = 1e-3 * pow(10.0, k);
        double d = pb0(fig3_setup(H, 65, 0)) - 0.2;
        double amp = (1.0 / SJ_PI) * g * (phi_i - phi_f) * H * H / 2.0; /* s² M² = H² */
        assert_true(d > 0.0);
        assert_float_equal(d, amp, 2e-2 * amp + 1e-15); /* the source changes with P: O(amp) */
        if (k > 0) assert_float_equal(d / prev, 100.0, 3.0); /* ∝ H² */
        prev = d;
    }
    assert_true(pb0(fig3_setup(1e-2, 65, 0)) / 0.2 - 1.0 < 1e-4);
}

/* The paper's (H/a)^2 growth of the frictional branch: local slope at H = 1600 near 2. */
static void test_frictional_scaling(void **state)
{
    (void)state;
    double p1 = pb0(fig3_setup(1600.0 / 1.1, nodes_for(1600.0 / 1.1, 0.5), 0));
    double p2 = pb0(fig3_setup(1600.0 * 1.1, nodes_for(1600.0 * 1.1, 0.5), 0));
    double slope = log(p2 / p1) / log(1.21);
    print_message("frictional d ln P_b / d ln H at 1600 = %.4f\n", slope);
    assert_true(slope > 1.85 && slope < 2.0);
}

/* Which 0⁺ solution (docs/physics.md §9 "Which solution at 0⁺"): the one whose bottom pressure
 * is nearest P_ext, reached from the flat state, so P_b(0⁺) never decreases with H. The paper's
 * flow rules at P̂ = 0.75, J_i = 1e-3 (layer from phi_st(J_i)): at J_f = 0.0015 a constant-volume
 * state exists (P_cv = 1.333 P_rep) and P_b climbs to it from below; at J_f = 0.002 it does not,
 * the lower solutions end at a fold between H/a = 100 and 141, and P_b jumps there to the
 * shear-jammed branch. */
static sj_model_setup jf_setup(double H, double J_f)
{
    sj_model_setup su = fig3_setup(H, nodes_for(H, 0.25), 0);
    su.P_ext = 0.75;
    su.J_f = J_f;
    return su;
}

/* P'' = -kappa (gdot/gamma0) (s - s^2 phi_st(J(P), P̂)) in the mass coordinate (uniform
 * s = 1/phi_i, P_rep = 1): the 0⁺ problem written out here, independent of the solver. */
typedef struct {
    sj_flowrule fr;
    double kap, g, s, sigma_v;
} shoot_ode;

static double shoot_rhs(const void *ctx, double P)
{
    const shoot_ode *o = ctx;
    return -o->kap * o->g * (o->s - o->s * o->s * sj_flowrule_phi_st(&o->fr, o->sigma_v / P, P));
}

/* P(M) from P(0) = P0 (rk4_shoot, 4000 steps): a trajectory that falls below P_ext / 10 is
 * stopped there (it can only go on falling); one that blows up counts as +infinity. */
static double shoot(const shoot_ode *o, double P0, double M, double P_ext)
{
    double P = rk4_shoot(shoot_rhs, o, P0, M, 4000, 0.1 * P_ext);
    return isfinite(P) ? P : INFINITY;
}

/* The first bottom pressure above P_ext whose trajectory ends at P_ext (scan by 1 %, then
 * bisection). */
static double first_shot(sj_model_setup su)
{
    shoot_ode o;
    o.fr = su.fr;
    double phi = sj_model_phi_start(&su), gdot = 6.0 * SJ_PI * su.J_f * su.P_ext;
    o.kap = 1.0 / SJ_PI;
    o.g = gdot / su.gamma0;
    o.s = 1.0 / phi;
    o.sigma_v = su.J_f * su.P_ext;
    double M = phi * su.H, lo = su.P_ext * (1.0 + 1e-9), hi = NAN;
    for (double p = lo * 1.01; p < 1e4 * su.P_ext; lo = p, p *= 1.01)
        if (shoot(&o, p, M, su.P_ext) > su.P_ext) {
            hi = p;
            break;
        }
    assert_true(isfinite(hi));
    for (int it = 0; it < 100 && hi - lo > 1e-13 * hi; it++) {
        double mid = 0.5 * (lo + hi);
        if (shoot(&o, mid, M, su.P_ext) > su.P_ext) hi = mid;
        else lo = mid;
    }
    return 0.5 * (lo + hi);
}

static void test_first_solution(void **state)
{
    (void)state;
    /* J_f = 0.0015: up to the constant-volume pressure, never past it */
    sj_model_setup su = jf_setup(25.0, 0.0015);
    double phi = sj_model_phi_start(&su);
    double Pcv = sj_model_P_constant_volume(&su.fr, phi, su.J_f * su.P_ext, 1.0, su.P_ext);
    double prev = su.P_ext;
    for (double H = 25.0; H < 1601.0; H *= sqrt(2.0)) {
        double p = pb0(jf_setup(H, 0.0015));
        print_message("J_f 0.0015 H %7.1f: P_b %.6f (P_cv %.6f)\n", H, p, Pcv);
        assert_true(p >= prev && p < Pcv);
        prev = p;
    }
    assert_true(prev > 0.999 * Pcv);
    /* J_f = 0.002: the fold, and on either side the first solution of the shooting */
    double H_lo = NAN, p_lo = NAN, H_hi = NAN, p_hi = NAN;
    prev = su.P_ext;
    for (double H = 50.0; H < 401.0; H *= 1.1) {
        double p = pb0(jf_setup(H, 0.002));
        assert_true(p >= prev);
        if (p > 3.0 * prev && !isfinite(H_hi)) {
            H_lo = H / 1.1;
            p_lo = prev;
            H_hi = H;
            p_hi = p;
        }
        prev = p;
    }
    assert_true(isfinite(H_hi) && H_lo > 90.0 && H_hi < 150.0);
    double s_lo = first_shot(jf_setup(H_lo, 0.002)), s_hi = first_shot(jf_setup(H_hi, 0.002));
    print_message("J_f 0.002: fold between H %.1f (P_b %.6f, shooting %.6f) and %.1f (%.6f, %.6f)\n",
                  H_lo, p_lo, s_lo, H_hi, p_hi, s_hi);
    assert_float_equal(p_lo, s_lo, 1e-5 * s_lo);
    assert_float_equal(p_hi, s_hi, 1e-5 * s_hi);
}

/* ---- transient -------------------------------------------------------------------------- */

/* The wall integrated from the Darcy flux at the top equals the gap implied by the nodal phi:
 * the mass inside the moving wall is M at every output to round-off. */
static void test_transient_mass(void **state)
{
    (void)state;
    sj_model_setup su = fig3_setup(100.0, 401, 0);
    su.P_ext = 0.75;
    sj_status st = SJ_STATUS_INIT;
    sj_model *m;
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    assert_non_null(m);
    double M = sj_model_mass(m);
    const double strains[] = {1e-3, 1e-2, 0.1, 0.5, 1.0, 2.0, 5.0};
    sj_model_obs o;
    for (int k = 0; k < 7; k++) {
        assert_int_equal(sj_model_advance(m, strains[k]), SJ_MODEL_OK);
        sj_model_observe(m, &o);
        assert_float_equal(o.strain, strains[k], 1e-12 * strains[k]);
        assert_float_equal(o.wall, o.wall_mass, 1e-13 * o.wall);
        assert_float_equal(o.phi_mean * o.wall, M, 1e-13 * M);
    }
    assert_true(o.wall > 1.01 * su.H); /* it did dilate */
    long long steps, rej;
    sj_model_stats(m, &steps, &rej, NULL, NULL);
    print_message("H = 100 to strain 5: %lld steps, %lld rejected, wall %.6f\n", steps, rej,
                  o.wall);
    sj_model_free(&m);
    /* the same with gamma0(J) (alpha = 0.16, J_ref = 1e-3) and R = 5.143 a */
    su.g0_alpha = 0.16;
    su.g0_Jref = 1e-3;
    su.drag_R = 5.143;
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    for (int k = 0; k < 7; k++) {
        assert_int_equal(sj_model_advance(m, strains[k]), SJ_MODEL_OK);
        sj_model_observe(m, &o);
        assert_float_equal(o.wall, o.wall_mass, 1e-13 * o.wall);
        assert_float_equal(o.phi_mean * o.wall, M, 1e-13 * M);
    }
    assert_true(o.wall > 1.01 * su.H);
    sj_model_free(&m);
}

/* Relaxation to the new steady state: phi -> phi_st(J_f, P̂_ext), P -> P_ext everywhere. */
static void test_transient_relaxes(void **state)
{
    (void)state;
    sj_model_setup su = fig3_setup(10.0, 81, 0);
    su.P_ext = 0.75;
    sj_status st = SJ_STATUS_INIT;
    sj_model *m;
    if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
    assert_non_null(m);
    assert_int_equal(sj_model_advance(m, 300.0), SJ_MODEL_OK);
    int n = sj_model_nodes(m);
    double *P = malloc((size_t)n * sizeof *P), *phi = malloc((size_t)n * sizeof *phi);
    sj_model_profiles(m, NULL, P, phi, NULL, NULL);
    double phi_f = sj_model_phi_steady(m, su.J_f);
    for (int j = 0; j < n; j++) {
        assert_float_equal(phi[j], phi_f, 1e-8);
        assert_float_equal(P[j], su.P_ext, 1e-8 * su.P_ext);
    }
    sj_model_obs o;
    sj_model_observe(m, &o);
    assert_float_equal(o.wall, sj_model_mass(m) / phi_f, 1e-7 * o.wall);
    free(P);
    free(phi);
    sj_model_free(&m);
}

/* Time-step convergence: P_b at strain 1 changes by < 1e-3 relative from rtol 1e-6 to 1e-8. */
static void test_transient_rtol(void **state)
{
    (void)state;
    double pb[2];
    for (int k = 0; k < 2; k++) {
        sj_model_setup su = fig3_setup(50.0, 201, 0);
        su.rtol = k ? 1e-8 : 1e-6;
        sj_status st = SJ_STATUS_INIT;
        sj_model *m;
        if (sj_model_create(&m, &su, &st)) fail_msg("%s", st.msg);
        assert_non_null(m);
        assert_int_equal(sj_model_advance(m, 1.0), SJ_MODEL_OK);
        sj_model_obs o;
        sj_model_observe(m, &o);
        pb[k] = o.P_bottom;
        sj_model_free(&m);
    }
    assert_float_equal(pb[0], pb[1], 1e-3 * pb[1]);
}

/* ---- CLI ---------------------------------------------------------------------------------- */

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* Run sj_model_main with stderr captured; returns the code, *lines = stderr line count, first
 * line in first[]. */
static int run_main(int argc, char **argv, int *lines, char *first, size_t firstlen)
{
    const char *cap = TESTOUT "/continuum_stderr.txt";
    fflush(stderr);
    int saved = dup(fileno(stderr));
    FILE *f = freopen(cap, "w", stderr);
    assert_non_null(f);
    int rc = sj_model_main(argc, argv);
    fflush(stderr);
    dup2(saved, fileno(stderr));
    close(saved);
    FILE *r = fopen(cap, "r");
    assert_non_null(r);
    char buf[2048];
    *lines = 0;
    first[0] = '\0';
    while (fgets(buf, sizeof buf, r)) {
        if (*lines == 0) {
            strncpy(first, buf, firstlen - 1);
            first[firstlen - 1] = '\0';
        }
        (*lines)++;
    }
    fclose(r);
    return rc;
}

static void test_cli_bad_input(void **state)
{
    (void)state;
    mkdir("build", 0755);
    mkdir(TESTOUT, 0755);
    const char *cfg = TESTOUT "/continuum_bad.ini";
    const char *out = TESTOUT "/continuum_bad.h5";
    struct {
        const char *ini, *set, *sweep, *needle;
    } cases[] = {
        {"[system]\nH = -5\n", NULL, NULL, "'H'"},
        {"[model]\ngamma0 = 0\n", NULL, NULL, "'gamma0'"},
        {"[physics]\nJ_f = 0\n", NULL, NULL, "'J_f'"},
        {"[physics]\nJ_i = -1e-3\n", NULL, NULL, "'J_i'"},
        {"[physics]\nP_hat = 0\n", NULL, NULL, "'P_hat'"},
        {"[model]\nfoo = 1\n", NULL, NULL, "'foo'"},
        {"[physics]\nP_hat = 0.2\n", "gamma0=-1", NULL, "'gamma0'"},
        {"[physics]\nP_hat = 0.2\n", "no_such_key=1", NULL, "'no_such_key'"},
        {"[physics]\nP_hat = 0.2\n", NULL, "X", "--sweep"},
        {"[model]\nsweep_H = 25,abc\n", NULL, "H", "'sweep_H'"},
        {"[physics]\nJ_i = 1e3\n", NULL, NULL, "'J_i'"}, /* phi_st(J_i) < 0 */
        {"[model]\nn_nodes = 2\n", NULL, NULL, "'n_nodes'"},
        {"[model]\ngamma0_J_exp = 3\n", NULL, NULL, "'gamma0_J_exp'"},
        {"[model]\ngamma0_J_ref = 0\n", NULL, NULL, "'gamma0_J_ref'"},
        {"[model]\ndrag_R = 0\n", NULL, NULL, "'drag_R'"},
        {"[model]\ngamma0 = 0.1\ngamma0_J_exp = 0.2\ngamma0_min = 0.1\n", NULL, NULL,
         "'gamma0_min'"},
    };
    char outset[256];
    snprintf(outset, sizeof outset, "output=%s", out);
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        remove(out);
        write_text(cfg, cases[k].ini);
        char *argv[12];
        int argc = 0;
        argv[argc++] = "model";
        argv[argc++] = (char *)cfg;
        argv[argc++] = "--set";
        argv[argc++] = outset;
        if (cases[k].set) {
            argv[argc++] = "--set";
            argv[argc++] = (char *)cases[k].set;
        }
        if (cases[k].sweep) {
            argv[argc++] = "--sweep";
            argv[argc++] = (char *)cases[k].sweep;
        }
        int lines;
        char first[1024];
        int rc = run_main(argc, argv, &lines, first, sizeof first);
        if (rc != 2 || lines != 1 || strncmp(first, "shearjam: ", 10) != 0 ||
            !strstr(first, cases[k].needle))
            print_message("case %zu: rc %d, %d lines: %s", k, rc, lines, first);
        assert_int_equal(rc, 2);
        assert_int_equal(lines, 1);
        assert_int_equal(strncmp(first, "shearjam: ", 10), 0);
        assert_non_null(strstr(first, cases[k].needle));
        assert_false(file_exists(out));
    }
    /* a missing config file */
    char *argv[] = {"model", TESTOUT "/no_such_config.ini"};
    int lines;
    char first[1024];
    assert_int_equal(run_main(2, argv, &lines, first, sizeof first), 2);
    assert_int_equal(lines, 1);
    remove(cfg);
}

static double read_attr_double(hid_t loc, const char *name)
{
    double v = NAN;
    hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
    assert_true(a >= 0);
    H5Aread(a, H5T_NATIVE_DOUBLE, &v);
    H5Aclose(a);
    return v;
}

static int read_dims(hid_t file, const char *path, hsize_t *dims)
{
    hid_t d = H5Dopen2(file, path, H5P_DEFAULT);
    assert_true(d >= 0);
    hid_t sp = H5Dget_space(d);
    int rank = H5Sget_simple_extent_ndims(sp);
    H5Sget_simple_extent_dims(sp, dims, NULL);
    H5Sclose(sp);
    H5Dclose(d);
    return rank;
}

/* The transient file follows the shared layout and its P_bottom at 0⁺ matches the library. */
static void test_cli_transient_file(void **state)
{
    (void)state;
    mkdir("build", 0755);
    mkdir(TESTOUT, 0755);
    const char *cfg = TESTOUT "/continuum_run.ini", *out = TESTOUT "/continuum_run.h5";
    char ini[512];
    snprintf(ini, sizeof ini,
             "[system]\nH = 20\n[physics]\nP_hat = 0.2\nJ_i = 1e-3\nJ_f = 0.1\n"
             "[protocol]\nstrain_end = 0.5\nout_log_start = 1e-3\nout_log_per_decade = 2\n"
             "out_dgamma = 0.25\n[model]\ngamma0 = 0.1\nn_nodes = 41\n[output]\noutput = %s\n"
             "progress = 0\n", out);
    write_text(cfg, ini);
    remove(out);
    char *argv[] = {"model", (char *)cfg};
    assert_int_equal(sj_model_main(2, argv), 0);
    hid_t f = H5Fopen(out, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    hsize_t dims[4];
    /* outputs: 0⁺, 1e-3, 3.16e-3, 1e-2, 3.16e-2, 0.1, 0.316, 0.25, 0.5 -> 9 entries */
    assert_int_equal(read_dims(f, "/observables/strain/value", dims), 1);
    assert_int_equal((int)dims[0], 9);
    const char *names[] = {"wall_position", "phi", "P_bottom", "tau"};
    for (int k = 0; k < 4; k++) {
        char p[128];
        snprintf(p, sizeof p, "/observables/%s/value", names[k]);
        assert_int_equal(read_dims(f, p, dims), 1);
        assert_int_equal((int)dims[0], 9);
    }
    const char *prof[] = {"y_centre", "P", "phi", "v", "frictional_fraction"};
    for (int k = 0; k < 5; k++) {
        char p[128];
        snprintf(p, sizeof p, "/observables/profiles/%s/value", prof[k]);
        assert_int_equal(read_dims(f, p, dims), 2);
        assert_int_equal((int)dims[0], 9);
        assert_int_equal((int)dims[1], 41);
    }
    hid_t obs = H5Gopen2(f, "/observables", H5P_DEFAULT);
    double pb = read_attr_double(obs, "P_bottom_0plus");
    H5Gclose(obs);
    double pbv[9];
    hid_t d = H5Dopen2(f, "/observables/P_bottom/value", H5P_DEFAULT);
    H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, pbv);
    H5Dclose(d);
    assert_float_equal(pbv[0], pb, 0.0);
    /* the file is in F_u/a with P_rep = f_rep / (6 pi a) (io/units.h); fig3_setup works in
     * units of P_rep (P_rep = 1): compare P / P_rep */
    double to_prep = 1.0 / sj_units_P_rep(1.0);
    assert_float_equal(pb * to_prep, pb0(fig3_setup(20.0, 41, 0)), 1e-12 * pb * to_prep);
    assert_true(pbv[8] < pbv[0]); /* the pressure relaxes as the layer dilates */
    hid_t par = H5Gopen2(f, "/parameters", H5P_DEFAULT);
    assert_float_equal(read_attr_double(par, "H"), 20.0, 0.0);
    H5Gclose(par);
    assert_true(H5Aexists_by_name(f, "/", "source", H5P_DEFAULT) > 0);
    H5Fclose(f);
    remove(out);
    remove(cfg);
}

/* The H sweep writes both branches and matches single solves. */
static void test_cli_sweep_file(void **state)
{
    (void)state;
    mkdir("build", 0755);
    mkdir(TESTOUT, 0755);
    const char *cfg = TESTOUT "/continuum_sweep.ini", *out = TESTOUT "/continuum_sweep.h5";
    char ini[512];
    snprintf(ini, sizeof ini,
             "[physics]\nP_hat = 0.2\nJ_i = 1e-3\nJ_f = 0.1\n[model]\nn_nodes = 101\n"
             "sweep_H = 5, 25,100\n[output]\noutput = %s\nprogress = 0\n", out);
    write_text(cfg, ini);
    remove(out);
    char *argv[] = {"model", (char *)cfg, "--sweep", "H"};
    assert_int_equal(sj_model_main(4, argv), 0);
    hid_t f = H5Fopen(out, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    hsize_t dims[4];
    assert_int_equal(read_dims(f, "/sweep/H", dims), 1);
    assert_int_equal((int)dims[0], 3);
    const double Hs[3] = {5, 25, 100};
    const char *br[2] = {"/sweep/frictional/P_bottom_0plus", "/sweep/frictionless/P_bottom_0plus"};
    for (int b = 0; b < 2; b++) {
        double pb[3];
        hid_t d = H5Dopen2(f, br[b], H5P_DEFAULT);
        assert_true(d >= 0);
        H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, pb);
        H5Dclose(d);
        for (int k = 0; k < 3; k++)
            assert_float_equal(pb[k] / sj_units_P_rep(1.0), pb0(fig3_setup(Hs[k], 101, b)),
                               1e-12 * pb[k] / sj_units_P_rep(1.0));
    }
    assert_int_equal(read_dims(f, "/sweep/frictional/2/P", dims), 1);
    assert_int_equal((int)dims[0], 101);
    H5Fclose(f);
    remove(out);
    remove(cfg);
}

/* The constant-volume pressure of the J_f sweep and of a transient is taken at the phi the layer
 * starts at: the flow rule's at J_i, or phi_init when that is set. */
static void test_cli_constant_volume_phi(void **state)
{
    (void)state;
    mkdir("build", 0755);
    mkdir(TESTOUT, 0755);
    const char *cfg = TESTOUT "/continuum_cv.ini", *out = TESTOUT "/continuum_cv.h5";
    char ini[512];
    snprintf(ini, sizeof ini,
             "[physics]\nP_hat = 0.75\nJ_i = 1e-3\nJ_f = 1.5e-3\n[model]\nn_nodes = 65\n"
             "sweep_H_J_f = 25\nsweep_J_f = 0.0011,0.0015\n[output]\noutput = %s\nprogress = 0\n", out);
    write_text(cfg, ini);
    sj_params p;
    sj_params_defaults(&p);
    sj_status st = SJ_STATUS_INIT;
    if (sj_params_set(&p, "P_hat=0.75", &st)) fail_msg("%s", st.msg);
    sj_model_setup su;
    sj_model_setup_from_params(&p, &su);
    double phi_rule = sj_flowrule_phi_st(&su.fr, 1e-3, 0.75);
    const double phis[2] = {0.0, phi_rule - 0.002};
    /* a looser start flows at a lower pressure */
    double cv_rule = sj_model_P_constant_volume(&su.fr, phi_rule, 1.5e-3 * su.P_ext, su.P_rep, su.P_ext);
    for (int c = 0; c < 2; c++) {
        char set[64];
        snprintf(set, sizeof set, "phi_init=%.17g", phis[c]);
        remove(out);
        char *argv[] = {"model", (char *)cfg, "--sweep", "Jf", "--set", set};
        assert_int_equal(sj_model_main(6, argv), 0);
        hid_t f = H5Fopen(out, H5F_ACC_RDONLY, H5P_DEFAULT);
        assert_true(f >= 0);
        double cv[2];
        hid_t d = H5Dopen2(f, "/sweep/frictional/P_constant_volume", H5P_DEFAULT);
        assert_true(d >= 0);
        H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, cv);
        H5Dclose(d);
        H5Fclose(f);
        double phi = phis[c] > 0 ? phis[c] : phi_rule, Jf[2] = {0.0011, 0.0015};
        for (int k = 0; k < 2; k++) {
            double want = sj_model_P_constant_volume(&su.fr, phi, Jf[k] * su.P_ext, su.P_rep, su.P_ext);
            assert_true(isfinite(want));
            assert_float_equal(cv[k], want, 1e-12 * want);
        }
        /* the transient at J_f = 1.5e-3 carries the same value */
        remove(out);
        char *argv2[] = {"model", (char *)cfg, "--set", set, "--set", "strain_end=1e-3"};
        assert_int_equal(sj_model_main(6, argv2), 0);
        f = H5Fopen(out, H5F_ACC_RDONLY, H5P_DEFAULT);
        assert_true(f >= 0);
        hid_t g = H5Gopen2(f, "/observables", H5P_DEFAULT);
        assert_float_equal(read_attr_double(g, "P_constant_volume"), cv[1], 1e-9 * cv[1]);
        H5Gclose(g);
        H5Fclose(f);
        if (c == 1) assert_true(cv[1] < 0.999 * cv_rule);
    }
    remove(out);
    remove(cfg);
}

/* model.flowrules: the fitted flow-rule file (tools/plot_steady.py --write-ini) is read after
 * CONFIG and before --set; a missing file is bad input (exit 2, no output file). */
static void test_cli_flowrules_file(void **state)
{
    (void)state;
    mkdir("build", 0755);
    mkdir(TESTOUT, 0755);
    const char *fr = TESTOUT "/flowrules_fit.ini", *cfg = TESTOUT "/continuum_fr.ini";
    const char *out = TESTOUT "/continuum_fr.h5";
    write_text(fr, "; fitted\n[model]\nA = 3.25\nphi1 = 0.801\nk0 = 0.6\n");
    char ini[512];
    snprintf(ini, sizeof ini,
             "[physics]\nP_hat = 0.2\n[model]\nn_nodes = 65\nA = 9\nflowrules = %s\n"
             "sweep_H = 25\n[output]\noutput = %s\nprogress = 0\n", fr, out);
    write_text(cfg, ini);
    remove(out);
    char *argv[] = {"model", (char *)cfg, "--sweep", "H", "--set", "k0=0.5"};
    assert_int_equal(sj_model_main(6, argv), 0);
    hid_t f = H5Fopen(out, H5F_ACC_RDONLY, H5P_DEFAULT);
    assert_true(f >= 0);
    hid_t par = H5Gopen2(f, "/parameters", H5P_DEFAULT);
    assert_float_equal(read_attr_double(par, "A"), 3.25, 0.0);      /* the file over CONFIG */
    assert_float_equal(read_attr_double(par, "phi1"), 0.801, 0.0);
    assert_float_equal(read_attr_double(par, "k0"), 0.5, 0.0);      /* --set over the file */
    H5Gclose(par);
    H5Fclose(f);
    remove(out);
    snprintf(ini, sizeof ini, "[model]\nflowrules = %s/missing.ini\n[output]\noutput = %s\n",
             TESTOUT, out);
    write_text(cfg, ini);
    char *argv2[] = {"model", (char *)cfg};
    int lines = 0;
    char first[1024];
    assert_int_equal(run_main(2, argv2, &lines, first, sizeof first), 2);
    assert_int_equal(lines, 1);
    assert_non_null(strstr(first, "flowrules"));
    assert_false(file_exists(out));
    remove(cfg);
    remove(fr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_flowrule_branches),
        cmocka_unit_test(test_flowrule_derivatives),
        cmocka_unit_test(test_flowrule_fit),
        cmocka_unit_test(test_phi_init_key),
        cmocka_unit_test(test_linear_limit_parabola),
        cmocka_unit_test(test_grid_convergence),
        cmocka_unit_test(test_gamma0_J_cosine),
        cmocka_unit_test(test_gamma0_J_floor_shooting),
        cmocka_unit_test(test_drag_gamma0_ratio),
        cmocka_unit_test(test_frictionless_large_H),
        cmocka_unit_test(test_small_H),
        cmocka_unit_test(test_frictional_scaling),
        cmocka_unit_test(test_first_solution),
        cmocka_unit_test(test_transient_mass),
        cmocka_unit_test(test_transient_relaxes),
        cmocka_unit_test(test_transient_rtol),
        cmocka_unit_test(test_cli_bad_input),
        cmocka_unit_test(test_cli_transient_file),
        cmocka_unit_test(test_cli_sweep_file),
        cmocka_unit_test(test_cli_constant_volume_phi),
        cmocka_unit_test(test_cli_flowrules_file),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
