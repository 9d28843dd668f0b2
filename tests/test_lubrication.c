/* Tests of the reference pair lubrication kernel (kernels/lubrication.h, docs/physics.md §4).
 *
 *   coef_formulas            coefficients vs the docs/physics.md §4 formulas, lambda = 1.4, 1/1.4, 1;
 *                            h <= 0 gives the dashpot (h = 0) values
 *   jo_symmetries            pair (j,i) maps onto (i,j) as docs/physics.md §4 states; rigid identities
 *   class_matches_ref        sj_lub_class_ref + sj_lub_coef_from_class == sj_lub_coef_ref
 *   matrix_symmetric_psd     6x6 block symmetric, PSD, exactly 3 null modes (LAPACK dsyev_)
 *   apply_equals_matrix      matrix-free apply == matrix product
 *   rigid_motion_free        translation / rotation about any point: zero force and torque
 *   action_reaction          F_i + F_j = 0 and zero total torque about the origin
 *   squeeze_sign             approaching spheres are pushed apart
 *   strain_coupling_cancels  docs/physics.md §4 question: R_FE:E = -R_lub(s=1).V_E term by term
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <string.h>
#include <cmocka.h>

#include "kernels/lubrication.h"

/* LAPACK (OpenBLAS) symmetric eigensolver; trailing hidden lengths of the character arguments
 * (gfortran convention). */
extern void dsyev_(const char *jobz, const char *uplo, const int *n, double *a, const int *lda,
                   double *w, double *work, const int *lwork, int *info, size_t ljobz,
                   size_t luplo);

static const double A_S = 1.0, A_L = 1.4; /* docs/physics.md §2 radii: a = the small radius */
static const double DELTA = 1e-3;
static const double TWO_PI = 6.283185307179586477;

/* deterministic xorshift64* in [0, 1) */
static double urand(uint64_t *s)
{
    *s ^= *s >> 12;
    *s ^= *s << 25;
    *s ^= *s >> 27;
    return (double)((*s * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

static void check_rel(double got, double want, double rtol, const char *what)
{
    double err = fabs(got - want), sc = fabs(want) > 1e-300 ? fabs(want) : 1.0;
    if (err > rtol * sc) {
        print_error("%s: got %.17g want %.17g (rel err %.3g > %.3g)\n", what, got, want,
                    err / sc, rtol);
        fail();
    }
}

static void check_abs(double got, double want, double atol, const char *what)
{
    if (fabs(got - want) > atol) {
        print_error("%s: got %.17g want %.17g (|err| %.3g > %.3g)\n", what, got, want,
                    fabs(got - want), atol);
        fail();
    }
}

static const double PAIRS[5][2] = {
    {1.0, 1.4}, /* lambda = 1.4 */
    {1.4, 1.0}, /* lambda = 1/1.4 */
    {1.0, 1.0},
    {1.4, 1.4},
    {0.8, 0.8},
};

/* (1) ---------------------------------------------------------------------------------------- */
static void test_coef_formulas(void **state)
{
    (void)state;
    const double hs[] = {0.3, 0.05, 1e-4, 0.0, -0.02};
    for (int p = 0; p < 5; p++) {
        double ai = PAIRS[p][0], aj = PAIRS[p][1], l = aj / ai, m = ai / aj;
        for (int k = 0; k < 5; k++) {
            double h = hs[k], g = (h > 0 ? h : 0) + DELTA, L = log(1.0 / g);
            sj_lub_coef c;
            sj_lub_coef_ref(ai, aj, h, DELTA, &c);
            /* docs/physics.md §4 written out again, independently of sj_jo_* */
            double xa = ai * 2 * l * l / pow(1 + l, 3) / g;
            double ya = ai * (4.0 / 15) * l * (2 + l + 2 * l * l) / pow(1 + l, 3) * L;
            double b1 = (2.0 / 3) * ai * ai * (-0.2 * l * (4 + l) / pow(1 + l, 2)) * L;
            double b2 = (2.0 / 3) * aj * aj * (-0.2 * m * (4 + m) / pow(1 + m, 2)) * L;
            double c1 = (4.0 / 3) * pow(ai, 3) * 0.4 * l / (1 + l) * L;
            double c2 = (4.0 / 3) * pow(aj, 3) * 0.4 * m / (1 + m) * L;
            double c12 = pow(ai + aj, 3) / 6 * 0.8 * l * l / pow(1 + l, 4) * L;
            check_rel(c.xa, xa, 1e-13, "xa");
            check_rel(c.ya, ya, 1e-13, "ya");
            check_rel(c.b1, b1, 1e-13, "b1");
            check_rel(c.b2, b2, 1e-13, "b2");
            check_rel(c.c1, c1, 1e-13, "c1");
            check_rel(c.c2, c2, 1e-13, "c2");
            check_rel(c.c12, c12, 1e-13, "c12");
        }
    }
    /* Equal unit spheres by hand: g1 = 1/4, g2A = 1/6, (2/3) g2B = -1/6, (4/3) g2C = 4/15,
     * (8/6) g4C = 1/15. h = 0.009: g = 0.01, L = log(100). */
    sj_lub_coef c;
    sj_lub_coef_ref(1.0, 1.0, 0.009, DELTA, &c);
    double L = log(100.0);
    check_rel(c.xa, 25.0, 1e-13, "xa hand");
    check_rel(c.ya, L / 6, 1e-13, "ya hand");
    check_rel(c.b1, -L / 6, 1e-13, "b1 hand");
    check_rel(c.b2, -L / 6, 1e-13, "b2 hand");
    check_rel(c.c1, 4 * L / 15, 1e-13, "c1 hand");
    check_rel(c.c12, L / 15, 1e-13, "c12 hand");
    /* contact: dashpot = lubrication frozen at h = 0, bit-identical for any overlap */
    sj_lub_coef c0, cn;
    sj_lub_coef_ref(A_S, A_L, 0.0, DELTA, &c0);
    const double ov[] = {-1e-12, -0.01, -0.3};
    for (int k = 0; k < 3; k++) {
        sj_lub_coef_ref(A_S, A_L, ov[k], DELTA, &cn);
        assert_memory_equal(&c0, &cn, sizeof c0);
    }
    check_rel(c0.xa, A_S * 2 * 1.96 / pow(2.4, 3) / DELTA, 1e-13, "dashpot xa = 1/delta");
}

/* (2) ---------------------------------------------------------------------------------------- */
static void swap_blocks(const double *M, double *S)
{
    for (int r = 0; r < 6; r++)
        for (int q = 0; q < 6; q++)
            S[((r + 3) % 6) * 6 + (q + 3) % 6] = M[r * 6 + q];
}

static void test_jo_symmetries(void **state)
{
    (void)state;
    const double lams[] = {1.4, 1 / 1.4, 1.0, 0.37, 2.9};
    for (int p = 0; p < 5; p++) {
        double ai = 0.9, aj = ai * lams[p], as = ai + aj;
        double h = 0.013;
        sj_lub_coef c, d;
        sj_lub_coef_ref(ai, aj, h, DELTA, &c);
        sj_lub_coef_ref(aj, ai, h, DELTA, &d); /* the pair seen from j */
        /* X^A, Y^A, Y^C_12: X_22(lambda) = X_11(1/lambda), X_21 = X_12: same numbers */
        check_rel(ai * sj_jo_g1(lams[p]), aj * sj_jo_g1(1 / lams[p]), 1e-14, "X^A_22 = X^A_11");
        check_rel(ai * sj_jo_g2A(lams[p]), aj * sj_jo_g2A(1 / lams[p]), 1e-14, "Y^A_22 = Y^A_11");
        check_rel(d.xa, c.xa, 1e-14, "xa(j,i)");
        check_rel(d.ya, c.ya, 1e-14, "ya(j,i)");
        check_rel(d.c12, c.c12, 1e-14, "Y^C_21 = Y^C_12");
        /* Y^C_22(lambda) = Y^C_11(1/lambda) with ai <-> aj */
        check_rel(d.c1, c.c2, 1e-14, "Y^C_22");
        check_rel(d.c2, c.c1, 1e-14, "Y^C_11 of (j,i)");
        /* Y^B changes sign: Y^B_22(lambda) = -Y^B_11(1/lambda): -b2 = -(b1 of (j,i)) */
        check_rel(-c.b2, -d.b1, 1e-14, "Y^B_22 = -Y^B_11(1/lambda)");
        /* Y^B_21(lambda) = -Y^B_12(1/lambda): b2 = -(-b1 of (j,i)) */
        check_rel(c.b2, -(-d.b1), 1e-14, "Y^B_21 = -Y^B_12(1/lambda)");
        /* rigid-rotation identities of the leading order (header) */
        double sc = fabs(c.ya) * as + fabs(c.b1) + fabs(c.b2);
        check_abs(c.ya * as + c.b1 + c.b2, 0.0, 1e-14 * sc, "ya(ai+aj) + b1 + b2");
        sc = fabs(c.b1) * as + fabs(c.c1) + fabs(c.c12);
        check_abs(c.b1 * as + c.c1 + c.c12, 0.0, 1e-14 * sc, "b1(ai+aj) + c1 + c12");
        sc = fabs(c.b2) * as + fabs(c.c2) + fabs(c.c12);
        check_abs(c.b2 * as + c.c2 + c.c12, 0.0, 1e-14 * sc, "b2(ai+aj) + c2 + c12");
        /* The whole block: pair (j,i) with n -> -n is the (i,j) block with the particles
         * swapped. */
        double nx = cos(0.7), ny = sin(0.7);
        double M[36], N[36], S[36];
        sj_lub_pair_matrix_ref(&c, nx, ny, M);
        sj_lub_pair_matrix_ref(&d, -nx, -ny, N);
        swap_blocks(M, S);
        double mx = 0;
        for (int k = 0; k < 36; k++)
            mx = fmax(mx, fabs(M[k]));
        for (int k = 0; k < 36; k++)
            check_abs(N[k], S[k], 1e-14 * mx, "block of (j,i) = swapped block of (i,j)");
    }
}

/* class helper ------------------------------------------------------------------------------ */
static void test_class_matches_ref(void **state)
{
    (void)state;
    const double hs[] = {0.49, 0.1, 1e-3, 1e-5, 0.0, -0.05};
    for (int p = 0; p < 5; p++) {
        sj_lub_class k;
        sj_lub_class_ref(PAIRS[p][0], PAIRS[p][1], &k);
        for (int q = 0; q < 6; q++) {
            sj_lub_coef a, b;
            sj_lub_coef_ref(PAIRS[p][0], PAIRS[p][1], hs[q], DELTA, &a);
            sj_lub_coef_from_class(&k, hs[q], DELTA, &b);
            check_rel(b.xa, a.xa, 1e-15, "class xa");
            check_rel(b.ya, a.ya, 1e-15, "class ya");
            check_rel(b.b1, a.b1, 1e-15, "class b1");
            check_rel(b.b2, a.b2, 1e-15, "class b2");
            check_rel(b.c1, a.c1, 1e-15, "class c1");
            check_rel(b.c2, a.c2, 1e-15, "class c2");
            check_rel(b.c12, a.c12, 1e-15, "class c12");
        }
    }
}

/* random pair geometry: radii from PAIRS, gap log-uniform in [1e-4, 0.49] or an overlap */
typedef struct pairgeo {
    double ai, aj, h, dist, nx, ny, xi, yi, xj, yj;
    sj_lub_coef c;
} pairgeo;

static void random_pair(uint64_t *rng, int p, pairgeo *g)
{
    g->ai = PAIRS[p][0];
    g->aj = PAIRS[p][1];
    /* every 8th pair is a contact (overlap up to 3 %: dashpot values) */
    g->h = (urand(rng) < 0.125) ? -0.03 * urand(rng) : 1e-4 * pow(0.49 / 1e-4, urand(rng));
    g->dist = (g->ai + g->aj) * (1 + g->h / 2);
    double th = TWO_PI * urand(rng);
    g->nx = cos(th);
    g->ny = sin(th);
    g->xi = 20 * urand(rng) - 10;
    g->yi = 20 * urand(rng) - 10;
    g->xj = g->xi + g->dist * g->nx;
    g->yj = g->yi + g->dist * g->ny;
    sj_lub_coef_ref(g->ai, g->aj, g->h, DELTA, &g->c);
}

static double maxabs(const double *v, int n)
{
    double m = 0;
    for (int k = 0; k < n; k++)
        m = fmax(m, fabs(v[k]));
    return m;
}

/* (3) ---------------------------------------------------------------------------------------- */
static void test_matrix_symmetric_psd(void **state)
{
    (void)state;
    uint64_t rng = 0x9e3779b97f4a7c15ULL;
    for (int trial = 0; trial < 400; trial++) {
        pairgeo g;
        random_pair(&rng, trial % 4, &g);
        double M[36], A[36], w[6], work[64];
        sj_lub_pair_matrix_ref(&g.c, g.nx, g.ny, M);
        double mx = maxabs(M, 36);
        for (int r = 0; r < 6; r++)
            for (int q = 0; q < r; q++)
                check_abs(M[r * 6 + q], M[q * 6 + r], 1e-15 * mx, "M symmetric");
        memcpy(A, M, sizeof A);
        int n = 6, lwork = 64, info = 0;
        dsyev_("N", "U", &n, A, &n, w, work, &lwork, &info, 1, 1);
        assert_int_equal(info, 0);
        /* ascending: three rigid modes at zero (2 translations, 1 rotation), three positive */
        for (int k = 0; k < 3; k++)
            check_abs(w[k], 0.0, 1e-12 * w[5], "null eigenvalue");
        for (int k = 3; k < 6; k++) {
            if (!(w[k] > 1e-7 * w[5])) {
                print_error("eigenvalue %d = %.3g not positive (max %.3g, h %.3g)\n", k, w[k],
                            w[5], g.h);
                fail();
            }
        }
    }
}

/* (4) ---------------------------------------------------------------------------------------- */
static void test_apply_equals_matrix(void **state)
{
    (void)state;
    uint64_t rng = 12345;
    for (int trial = 0; trial < 200; trial++) {
        pairgeo g;
        random_pair(&rng, trial % 5, &g);
        double V[6], f[6], f0[6], ref[6], M[36];
        for (int k = 0; k < 6; k++) {
            V[k] = 2 * urand(&rng) - 1;
            f0[k] = f[k] = 2 * urand(&rng) - 1; /* apply must add */
        }
        sj_lub_pair_matrix_ref(&g.c, g.nx, g.ny, M);
        sj_lub_pair_apply_ref(&g.c, g.nx, g.ny, V, V + 3, f, f + 3);
        double sc = maxabs(M, 36) * maxabs(V, 6);
        for (int r = 0; r < 6; r++) {
            ref[r] = f0[r];
            for (int q = 0; q < 6; q++)
                ref[r] += M[r * 6 + q] * V[q];
            check_abs(f[r], ref[r], 1e-13 * sc, "apply vs matrix");
        }
    }
}

/* (5) ---------------------------------------------------------------------------------------- */
static void rigid_velocities(const pairgeo *g, double Ux, double Uy, double Om, double cx,
                             double cy, double *V)
{
    V[0] = Ux - Om * (g->yi - cy);
    V[1] = Uy + Om * (g->xi - cx);
    V[2] = Om;
    V[3] = Ux - Om * (g->yj - cy);
    V[4] = Uy + Om * (g->xj - cx);
    V[5] = Om;
}

/* Rigid motions at the SM3 leading order (no lever factor, kernels/lubrication.h): every rigid
 * translation is force- and torque-free; a rigid rotation Omega about any centre is free only at
 * contact separation. At gap h (dist = (ai+aj)(1 + h/2)) it gives, on the fluid,
 *   Q = ya (ai+aj) (h/2) Omega:  F_i = -Q t, F_j = +Q t,
 *   T_i = b1 (ai+aj) (h/2) Omega,  T_j = b2 (ai+aj) (h/2) Omega,
 * which is O(h) (x log(1/g)), the documented value. */
static void test_rigid_motion(void **state)
{
    (void)state;
    uint64_t rng = 777;
    for (int trial = 0; trial < 300; trial++) {
        pairgeo g;
        random_pair(&rng, trial % 5, &g);
        double V[6], f[6] = {0}, M[36];
        double Ux = 2 * urand(&rng) - 1, Uy = 2 * urand(&rng) - 1, Om = 2 * urand(&rng) - 1;
        double cx = 40 * urand(&rng) - 20, cy = 40 * urand(&rng) - 20;
        int mode = trial % 3; /* translation, rotation about a random centre, both */
        if (mode == 0) Om = 0;
        if (mode == 1) Ux = Uy = 0;
        rigid_velocities(&g, Ux, Uy, Om, cx, cy, V);
        sj_lub_pair_matrix_ref(&g.c, g.nx, g.ny, M);
        sj_lub_pair_apply_ref(&g.c, g.nx, g.ny, V, V + 3, f, f + 3);
        double sc = maxabs(M, 36) * maxabs(V, 6), as = g.ai + g.aj;
        double tx = -g.ny, ty = g.nx, Q = g.c.ya * as * 0.5 * g.h * Om;
        double want[6] = {-Q * tx, -Q * ty, g.c.b1 * as * 0.5 * g.h * Om,
                          Q * tx,  Q * ty,  g.c.b2 * as * 0.5 * g.h * Om};
        for (int k = 0; k < 6; k++)
            check_abs(f[k], want[k], 1e-12 * sc, "rigid motion: documented O(h) force/torque");
    }
    /* at contact separation (h = 0) the rotation is free, and at h = 0.1 the torque is not
     * small: the O(h) term is really there */
    pairgeo g = {.ai = A_S, .aj = A_L, .h = 0.1, .nx = 0.6, .ny = 0.8, .xi = 1.0, .yi = 2.0};
    g.dist = (g.ai + g.aj) * (1 + g.h / 2);
    g.xj = g.xi + g.dist * g.nx;
    g.yj = g.yi + g.dist * g.ny;
    sj_lub_coef_ref(g.ai, g.aj, g.h, DELTA, &g.c);
    double V[6], f[6] = {0};
    rigid_velocities(&g, 0, 0, 1.0, 0.3, -0.2, V);
    sj_lub_pair_apply_ref(&g.c, g.nx, g.ny, V, V + 3, f, f + 3);
    check_rel(f[2], g.c.b1 * (g.ai + g.aj) * g.h / 2, 1e-12, "rotation at h = 0.1: torque");
    assert_true(fabs(f[2]) > 1e-3 * fabs(g.c.c1));
    g.h = 0.0;
    g.dist = g.ai + g.aj;
    g.xj = g.xi + g.dist * g.nx;
    g.yj = g.yi + g.dist * g.ny;
    sj_lub_coef_ref(g.ai, g.aj, g.h, DELTA, &g.c);
    double f0[6] = {0};
    rigid_velocities(&g, 0, 0, 1.0, 0.3, -0.2, V);
    sj_lub_pair_apply_ref(&g.c, g.nx, g.ny, V, V + 3, f0, f0 + 3);
    for (int k = 0; k < 6; k++)
        check_abs(f0[k], 0.0, 1e-12 * g.c.xa, "rotation at contact separation: free");
}

/* (6) ---------------------------------------------------------------------------------------- */
static void test_action_reaction(void **state)
{
    (void)state;
    uint64_t rng = 4242;
    for (int trial = 0; trial < 200; trial++) {
        pairgeo g;
        random_pair(&rng, trial % 5, &g);
        double V[6], f[6] = {0}, M[36];
        for (int k = 0; k < 6; k++)
            V[k] = 2 * urand(&rng) - 1;
        sj_lub_pair_matrix_ref(&g.c, g.nx, g.ny, M);
        sj_lub_pair_apply_ref(&g.c, g.nx, g.ny, V, V + 3, f, f + 3);
        double sc = maxabs(M, 36) * maxabs(V, 6);
        check_abs(f[0] + f[3], 0.0, 1e-14 * sc, "Fx_i + Fx_j");
        check_abs(f[1] + f[4], 0.0, 1e-14 * sc, "Fy_i + Fy_j");
        /* angular momentum: r_i x F_i + r_j x F_j + T_i + T_j = (dist - ai - aj) Q with Q the
         * generalised tangential force ya q + b1 w_i + b2 w_j (the transpose of the O(h)
         * rigid-rotation action above; zero at contact separation). */
        double tx = -g.ny, ty = g.nx;
        double q = (V[3] - V[0]) * tx + (V[4] - V[1]) * ty;
        double Q = g.c.ya * q + g.c.b1 * V[2] + g.c.b2 * V[5];
        double Lz = g.xi * f[1] - g.yi * f[0] + g.xj * f[4] - g.yj * f[3] + f[2] + f[5];
        check_abs(Lz, (g.dist - g.ai - g.aj) * Q, 1e-12 * sc * 20, "total torque about the origin");
    }
}

static void test_squeeze_sign(void **state)
{
    (void)state;
    sj_lub_coef c;
    sj_lub_coef_ref(A_S, A_L, 0.02, DELTA, &c);
    double nx = 0.6, ny = 0.8;
    double vi[3] = {0, 0, 0}, vj[3] = {-nx, -ny, 0}; /* j approaches i at unit speed */
    double fi[3] = {0}, fj[3] = {0};
    sj_lub_pair_apply_ref(&c, nx, ny, vi, vj, fi, fj);
    /* force ON i is -fi: along -n with magnitude xa (i pushed away from j) */
    check_rel(-fi[0], -c.xa * nx, 1e-14, "squeeze on i, x");
    check_rel(-fi[1], -c.xa * ny, 1e-14, "squeeze on i, y");
    check_rel(-fj[0], c.xa * nx, 1e-14, "squeeze on j, x");
    check_abs(fi[2], 0.0, 1e-15, "no squeeze torque");
    /* a shear motion of j along t, no rotation: force on i along +t (dragged along), force on
     * j along -t, both with magnitude ya; torques on the fluid b1, b2 */
    double tx = -ny, ty = nx;
    double vj2[3] = {tx, ty, 0}, gi[3] = {0}, gj[3] = {0};
    sj_lub_pair_apply_ref(&c, nx, ny, vi, vj2, gi, gj);
    check_rel(-(gi[0] * tx + gi[1] * ty), c.ya, 1e-14, "shear drag on i");
    check_rel(gi[2], c.b1, 1e-14, "shear torque i");
    check_rel(gj[2], c.b2, 1e-14, "shear torque j");
}

/* (7) THE STRAIN-COUPLING QUESTION of docs/physics.md §4 ---------------------------------------------------
 *
 * Paper SM3: F_h = -R_FV.V' + R_FE:E∞ with V' = V - V∞. The question is whether, at the
 * singular order kept here, R_FE:E∞ = -R_lub.V_E (V_E: U_alpha = E∞.x_alpha, omega = 0), in
 * which case F_h = -R_lub.V (the rotational part of V∞ is a rigid rotation, annihilated by
 * R_lub) and lubrication needs no explicit strain term.
 *
 * Conventions (Jeffrey & Onishi 1984 §1, Jeffrey 1992; the same ones Mari et al. 2014 use):
 * the force on the fluid is F = A.(U - U∞) + B~.(Ω - Ω∞) - G~:E∞, torque T = B.(U - U∞) +
 * C.(Ω - Ω∞) - H~:E∞, so the force ON the particles is -R_FV.V' + (G~, H~):E∞, i.e.
 * R_FE:E∞ = (G~:E∞, H~:E∞). The transposes exchange the particle labels as well as the
 * indices:  G~^{(αβ)}_{ijk} = G^{(βα)}_{jki},  H~^{(αβ)}_{ijk} = H^{(βα)}_{jki}, with (d the
 * unit vector from sphere 1 to sphere 2 for every αβ)
 *   G^{(αβ)}_{ijk} = X^G_{αβ} (d_i d_j - δ_ij/3) d_k + Y^G_{αβ} (d_i δ_jk + d_j δ_ik - 2 d_i d_j d_k)
 *   H^{(αβ)}_{ijk} = Y^H_{αβ} (ε_ikl d_l d_j + ε_jkl d_l d_i).
 * Contracting: F_α = Σ_β [X^G_{βα} (d.E.d) d + 2 Y^G_{βα} (E.d - (d.E.d) d)],
 *              T_α = Σ_β 2 Y^H_{βα} d x (E.d)     (cross-checked against the published LF_DEM
 * implementation of Mari & Seto: force on sphere 1 uses X^G_11 + X^G_21, torque Y^H_11 + Y^H_21).
 *
 * By hand, with λ = aj/ai and a_j = λ a_i (docs/physics.md §4 functions and symmetries):
 *   X^G_11 + X^G_21 = (2/3) a_i^2 [g1G(λ) + λ^2 g1G(1/λ)]/g = 2 a_i^2 λ^2/(1+λ)^2 /g
 *                   = (a_i + a_j) X^A_11,
 *   Y^G_11 + Y^G_21 = (2/15) a_i^2 λ (2 + λ + 2λ^2)/(1+λ)^2 L = (a_i + a_j) Y^A_11 / 2,
 *   Y^H_11 + Y^H_21 = (1/15) a_i^3 λ (4 + λ)/(1+λ) L = -(a_i + a_j) Y^B_11 / 2,
 *   Y^H_12 + Y^H_22 = (1/15) a_i^3 λ^2 (1 + 4λ)/(1+λ) L = -(a_i + a_j) Y^B_21 / 2 (Y^B_21 = b2),
 * and -R_lub.V_E with x_j - x_i = (a_i + a_j) d gives exactly these: squeeze
 * (a_i+a_j) X^A_11 (d.E.d) d, shear (a_i+a_j) Y^A_11 (E.d)_t t, torque -(a_i+a_j) b1 (E.d)_t.
 * So the two cancel for every λ, separately at order 1/g and at order L.
 *
 * The test below builds the 3D tensors G, H element by element (not the contracted forms),
 * contracts them with the 3D E∞ and compares with -M(s=1).V_E for λ = 1.4, 1/1.4 and 1, the
 * 1/g and L parts separately and together, for an in-plane pure strain, the strain part of
 * simple shear and random traceless in-plane strains. It also checks that the wrong transpose
 * (G^{(αβ)} instead of G^{(βα)}) does not match, so the comparison discriminates.
 *
 * At the actual separation dist = (ai+aj)(1 + h/2) with the lever s, -M(s).V_E differs from
 * R_FE:E∞ by the factor 1 + h/2 on the normal force, s on the tangential force and 1 on the
 * torques: an O(h) x singular = O(1) difference, i.e. beyond the leading order kept.
 */
typedef struct jo_strain {
    double XG[2][2], YG[2][2], YH[2][2];
} jo_strain;

static void jo_strain_fill(double ai, double aj, double invg, double L, jo_strain *J)
{
    double l = aj / ai, m = ai / aj;
    J->XG[0][0] = (2.0 / 3) * ai * ai * sj_jo_g1G(l) * invg;
    J->XG[0][1] = -J->XG[0][0];
    J->XG[1][1] = -(2.0 / 3) * aj * aj * sj_jo_g1G(m) * invg; /* X_22(λ) = -X_11(1/λ) */
    J->XG[1][0] = -J->XG[1][1];                              /* X_21(λ) = -X_12(1/λ) */
    J->YG[0][0] = (2.0 / 3) * ai * ai * sj_jo_g2G(l) * L;
    J->YG[0][1] = -J->YG[0][0];
    J->YG[1][1] = -(2.0 / 3) * aj * aj * sj_jo_g2G(m) * L;
    J->YG[1][0] = -J->YG[1][1];
    J->YH[0][0] = (4.0 / 3) * ai * ai * ai * sj_jo_g2H(l) * L;
    J->YH[0][1] = (4.0 / 3) * ai * ai * ai * sj_jo_g5H(l) * L;
    J->YH[1][1] = (4.0 / 3) * aj * aj * aj * sj_jo_g2H(m) * L; /* Y_22(λ) = Y_11(1/λ) */
    J->YH[1][0] = (4.0 / 3) * aj * aj * aj * sj_jo_g5H(m) * L; /* Y_21(λ) = Y_12(1/λ) */
}

static double eps3(int i, int j, int k)
{
    return (double)((i - j) * (j - k) * (k - i)) / 2.0; /* Levi-Civita for 0..2 */
}

static double Gt(const jo_strain *J, int a, int b, const double *d, int i, int j, int k)
{
    double dij = i == j, djk = j == k, dik = i == k;
    return J->XG[a][b] * (d[i] * d[j] - dij / 3) * d[k] +
           J->YG[a][b] * (d[i] * djk + d[j] * dik - 2 * d[i] * d[j] * d[k]);
}

static double Ht(const jo_strain *J, int a, int b, const double *d, int i, int j, int k)
{
    double s = 0;
    for (int l = 0; l < 3; l++)
        s += eps3(i, k, l) * d[l] * d[j] + eps3(j, k, l) * d[l] * d[i];
    return J->YH[a][b] * s;
}

/* R_FE:E∞ restricted to the plane: out = (Fx_1, Fy_1, Tz_1, Fx_2, Fy_2, Tz_2).
 * transpose = 1: the JO convention G~^{(αβ)}_{ijk} = G^{(βα)}_{jki}; 0: the wrong G^{(αβ)}_{jki}. */
static void rfe_apply(const jo_strain *J, const double *d, double E[3][3], int transpose,
                      double *out)
{
    for (int al = 0; al < 2; al++) {
        double F[3] = {0, 0, 0}, T[3] = {0, 0, 0};
        for (int be = 0; be < 2; be++) {
            int a = transpose ? be : al, b = transpose ? al : be;
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    for (int k = 0; k < 3; k++) {
                        F[i] += Gt(J, a, b, d, j, k, i) * E[j][k];
                        T[i] += Ht(J, a, b, d, j, k, i) * E[j][k];
                    }
        }
        /* in-plane restriction: out-of-plane components vanish for in-plane d and E */
        if (fabs(F[2]) > 1e-14 * (fabs(F[0]) + fabs(F[1]) + 1) ||
            fabs(T[0]) + fabs(T[1]) > 1e-14 * (fabs(T[2]) + 1)) {
            print_error("out-of-plane strain force/torque\n");
            fail();
        }
        out[3 * al + 0] = F[0];
        out[3 * al + 1] = F[1];
        out[3 * al + 2] = T[2];
    }
}

/* -M.V_E with x_i = (x0, y0), x_j = x_i + sep d; force ON the particles. */
static void minus_rlub_ve(const sj_lub_coef *c, const double *d, double sep, double E[3][3],
                          double x0, double y0, double *out)
{
    double xj = x0 + sep * d[0], yj = y0 + sep * d[1];
    double vi[3] = {E[0][0] * x0 + E[0][1] * y0, E[1][0] * x0 + E[1][1] * y0, 0};
    double vj[3] = {E[0][0] * xj + E[0][1] * yj, E[1][0] * xj + E[1][1] * yj, 0};
    double f[6] = {0};
    sj_lub_pair_apply_ref(c, d[0], d[1], vi, vj, f, f + 3);
    for (int k = 0; k < 6; k++)
        out[k] = -f[k];
}

static double strain_mismatch(const double *a, const double *b)
{
    double sc = fmax(maxabs(a, 6), maxabs(b, 6)), e = 0;
    for (int k = 0; k < 6; k++)
        e = fmax(e, fabs(a[k] - b[k]));
    return sc > 0 ? e / sc : e;
}

static void test_strain_coupling_cancels(void **state)
{
    (void)state;
    const double lams[] = {1.4, 1 / 1.4, 1.0};
    uint64_t rng = 2024;
    double worst = 0, worst_wrong = 1e300, worst_lib = 0;
    for (int p = 0; p < 3; p++) {
        double ai = (lams[p] >= 1) ? A_S : A_L, aj = ai * lams[p];
        sj_lub_class k;
        sj_lub_class_ref(ai, aj, &k);
        for (int e = 0; e < 12; e++) {
            double E[3][3] = {{0}};
            if (e == 0) { /* in-plane pure strain */
                E[0][0] = 1;
                E[1][1] = -1;
            } else if (e == 1) { /* strain part of simple shear v = (y, 0) */
                E[0][1] = E[1][0] = 0.5;
            } else { /* random traceless in-plane strain */
                E[0][0] = 2 * urand(&rng) - 1;
                E[1][1] = -E[0][0];
                E[0][1] = E[1][0] = 2 * urand(&rng) - 1;
            }
            double th = TWO_PI * urand(&rng);
            double d[3] = {cos(th), sin(th), 0};
            double x0 = 10 * urand(&rng) - 5, y0 = 10 * urand(&rng) - 5;
            /* order: 0 = the 1/g terms alone, 1 = the log(1/g) terms alone, 2.. = full at g */
            for (int order = 0; order < 5; order++) {
                double invg, L;
                sj_lub_coef c;
                if (order < 2) {
                    invg = order == 0 ? 1 : 0;
                    L = order == 1 ? 1 : 0;
                    c = (sj_lub_coef){k.xa * invg, k.ya * L, k.b1 * L, k.b2 * L,
                                      k.c1 * L,    k.c2 * L, k.c12 * L};
                } else {
                    double h = (order == 2) ? 0.2 : (order == 3 ? 1e-3 : -0.01);
                    double g = (h > 0 ? h : 0) + DELTA;
                    invg = 1 / g;
                    L = log(invg);
                    sj_lub_coef_ref(ai, aj, h, DELTA, &c);
                }
                jo_strain J;
                jo_strain_fill(ai, aj, invg, L, &J);
                double rfe[6], rfe_wrong[6], lub[6];
                rfe_apply(&J, d, E, 1, rfe);
                rfe_apply(&J, d, E, 0, rfe_wrong);
                minus_rlub_ve(&c, d, ai + aj, E, x0, y0, lub);
                double mis = strain_mismatch(rfe, lub);
                worst = fmax(worst, mis);
                if (mis > 1e-12) {
                    print_error("lambda %.4g E#%d order %d: R_FE:E differs from -R_lub.V_E by "
                                "%.3g relative\n", lams[p], e, order, mis);
                    for (int q = 0; q < 6; q++)
                        print_error("  [%d] R_FE:E %.15g  -R_lub.V_E %.15g\n", q, rfe[q], lub[q]);
                    fail();
                }
                worst_wrong = fmin(worst_wrong, strain_mismatch(rfe_wrong, lub));
                /* the library's contracted coding (sj_lub_strain_apply_ref, used by the
                 * right-hand side and the pair forces) equals the tensor contraction */
                sj_lub_strain ks;
                sj_lub_strain_class_ref(ai, aj, &ks);
                double lib[6] = {0};
                sj_lub_strain_apply_ref(&ks, invg, L, d[0], d[1], E[0][0], E[0][1], lib, lib + 3);
                double mis_lib = strain_mismatch(rfe, lib);
                worst_lib = fmax(worst_lib, mis_lib);
                if (mis_lib > 1e-12) {
                    print_error("lambda %.4g E#%d order %d: sj_lub_strain_apply_ref differs from "
                                "the tensor R_FE:E by %.3g\n", lams[p], e, order, mis_lib);
                    fail();
                }
                if (order == 2) {
                    /* the strain driving at the actual separation dist = (ai+aj)(1 + h/2), which
                     * an earlier version used, is off by the factor 1 + h/2 in every component:
                     * O(h) x singular = O(1), beyond the leading order SM3 keeps */
                    double h = 0.2, act[6];
                    minus_rlub_ve(&c, d, (ai + aj) * (1 + h / 2), E, x0, y0, act);
                    double sc = maxabs(rfe, 6);
                    for (int q = 0; q < 6; q++)
                        check_abs(act[q], (1 + h / 2) * rfe[q], 1e-12 * sc, "actual separation");
                }
            }
        }
    }
    /* the comparison discriminates: the wrong label transpose is off by O(1) */
    assert_true(worst_wrong > 0.1);
    print_message("strain coupling: max rel |R_FE:E + R_lub.V_E| = %.2e, library coding %.2e; "
                  "wrong transpose min mismatch %.2f\n", worst, worst_lib, worst_wrong);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_coef_formulas),
        cmocka_unit_test(test_jo_symmetries),
        cmocka_unit_test(test_class_matches_ref),
        cmocka_unit_test(test_matrix_symmetric_psd),
        cmocka_unit_test(test_apply_equals_matrix),
        cmocka_unit_test(test_rigid_motion),
        cmocka_unit_test(test_action_reaction),
        cmocka_unit_test(test_squeeze_sign),
        cmocka_unit_test(test_strain_coupling_cancels),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
