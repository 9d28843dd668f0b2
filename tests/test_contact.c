/* Tests of the reference contact springs with critical-load friction (kernels/contact.h,
 * docs/physics.md §4, SM3, Mari et al. 2014).
 *
 *   normal_spring           kn h n on i, opposite on j, no torque (hand values)
 *   no_contact              h > 0: SJ_CT_NONE, xi = 0, zero forces
 *   frictionless_threshold  |kn h| <= f_rep (incl. equality): xi reset, no tangential force
 *   stick                   inside the cone: xi unchanged, f_t = kt xi t, torques ai, aj kt xi
 *   slide                   outside: xi rescaled onto the cone keeping its sign
 *   pair_balance            F_i + F_j = 0; total torque about the origin kt xi (ai+aj-dist)
 *   vt_kinematics           rigid motion / rolling give vt = 0 at h = 0; sliding gives the
 *                           surface velocity difference; O(h) value of a rigid rotation at overlap
 *   spring_power            spring power = -kt xi vt (+ normal part): torque signs consistent
 *                           with sj_contact_vt (d xi/dt = vt stores energy kt xi^2/2)
 *   pair_size_scaling       kn_scaling = pair_size (LF_DEM): a 1.0-1.0 pair as constant; a
 *                           1.0-1.4 pair: normal force kn r^2 h = kn r (dist - ai - aj), the
 *                           critical load on the scaled force, tangential kt r xi, and the
 *                           implicit stiffness of the same scaled springs
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "kernels/contact.h"

static const sj_contact_params CP = {.kn = 2000.0, .kt = 1000.0, .mu_p = 0.5, .f_rep = 1.0};
static const double AI = 1.0, AJ = 1.4; /* a = the small radius (docs/physics.md §2) */

static void check_abs(double got, double want, double atol, const char *what)
{
    if (fabs(got - want) > atol) {
        print_error("%s: got %.17g want %.17g (|err| %.3g > %.3g)\n", what, got, want,
                    fabs(got - want), atol);
        fail();
    }
}

static void test_pair_size_scaling(void **state)
{
    (void)state;
    sj_contact_params ps = CP;
    ps.pair_size = 1;
    double fi[3], fj[3], gi[3], gj[3], xi = 0.001, x2 = 0.001;
    /* two small particles: r = 1, the same springs */
    int s0 = sj_contact_spring_ref(&CP, 1.0, 1.0, -0.01, 1.0, 0.0, &xi, fi, fj);
    int s1 = sj_contact_spring_ref(&ps, 1.0, 1.0, -0.01, 1.0, 0.0, &x2, gi, gj);
    assert_int_equal(s0, s1);
    for (int k = 0; k < 3; k++) check_abs(gi[k], fi[k], 0.0, "r = 1 pair");
    /* small-large: r = 1.2; h = -4e-4 gives |kn h| = 0.8 <= f_rep (frictionless) with constant
     * springs and kn r^2 |h| = 1.152 > f_rep (frictional) when scaled */
    const double r = 0.5 * (AI + AJ), h = -4e-4;
    xi = x2 = 0.0;
    assert_int_equal(sj_contact_spring_ref(&CP, AI, AJ, h, 1.0, 0.0, &xi, fi, fj), SJ_CT_FRICTIONLESS);
    assert_int_equal(sj_contact_spring_ref(&ps, AI, AJ, h, 1.0, 0.0, &x2, gi, gj), SJ_CT_STICK);
    check_abs(gi[0], CP.kn * r * r * h, 1e-15, "scaled normal force");
    /* as a length: the force is kn r times the overlap dist - ai - aj = h r */
    check_abs(gi[0], CP.kn * r * (h * r), 1e-15, "kn r times the overlap");
    /* a sticking stretch: tangential force kt r xi along t = (0, 1), torques ai, aj kt r xi */
    const double x0 = 1e-5;
    x2 = x0;
    assert_int_equal(sj_contact_spring_ref(&ps, AI, AJ, -0.01, 1.0, 0.0, &x2, gi, gj), SJ_CT_STICK);
    check_abs(gi[1], CP.kt * r * x0, 1e-15, "scaled tangential force");
    check_abs(gi[2], AI * CP.kt * r * x0, 1e-15, "scaled torque on i");
    check_abs(gj[2], AJ * CP.kt * r * x0, 1e-15, "scaled torque on j");
    /* the Coulomb bound uses the scaled normal force */
    x2 = 1.0;
    assert_int_equal(sj_contact_spring_ref(&ps, AI, AJ, -0.01, 1.0, 0.0, &x2, gi, gj), SJ_CT_SLIDE);
    check_abs(CP.kt * r * x2, CP.mu_p * (CP.kn * r * r * 0.01 - CP.f_rep), 1e-12, "cone");
    /* implicit stiffness: dt 2 kn r^2 / (ai + aj) and dt kt r */
    sj_lub_coef c0, c1;
    sj_contact_stiffness(&CP, AI, AJ, SJ_CT_STICK, 0.1, &c0);
    sj_contact_stiffness(&ps, AI, AJ, SJ_CT_STICK, 0.1, &c1);
    check_abs(c1.xa, c0.xa * r * r, 1e-12, "implicit normal");
    check_abs(c1.ya, c0.ya * r, 1e-12, "implicit tangential");
    check_abs(c1.c12, c0.c12 * r, 1e-12, "implicit rotation");
}

static void test_normal_spring(void **state)
{
    (void)state;
    double nx = 0.6, ny = -0.8, xi = 0.0, fi[3], fj[3];
    double h = -0.01; /* |kn h| = 20 > f_rep */
    int s = sj_contact_spring_ref(&CP, AI, AJ, h, nx, ny, &xi, fi, fj);
    assert_int_equal(s, SJ_CT_STICK);
    check_abs(fi[0], -20.0 * 0.6, 1e-12, "fn_i x");
    check_abs(fi[1], -20.0 * -0.8, 1e-12, "fn_i y");
    /* pushes i away from j: f_i . n < 0 */
    assert_true(fi[0] * nx + fi[1] * ny < 0);
    check_abs(fj[0], 12.0, 1e-12, "fn_j x");
    check_abs(fj[1], -16.0, 1e-12, "fn_j y");
    check_abs(fi[2], 0.0, 0.0, "no normal torque i");
    check_abs(fj[2], 0.0, 0.0, "no normal torque j");
}

static void test_no_contact(void **state)
{
    (void)state;
    double xi = 0.3, fi[3] = {1, 1, 1}, fj[3] = {1, 1, 1};
    int s = sj_contact_spring_ref(&CP, AI, AJ, 1e-9, 1.0, 0.0, &xi, fi, fj);
    assert_int_equal(s, SJ_CT_NONE);
    check_abs(xi, 0.0, 0.0, "xi reset on separation");
    for (int k = 0; k < 3; k++) {
        check_abs(fi[k], 0.0, 0.0, "fi zero");
        check_abs(fj[k], 0.0, 0.0, "fj zero");
    }
}

static void test_frictionless_threshold(void **state)
{
    (void)state;
    const double hs[] = {0.0, -1e-4, -2.5e-4, -5e-4}; /* |kn h| = 0, 0.2, 0.5, 1 = f_rep */
    for (int k = 0; k < 4; k++) {
        double xi = 0.004, fi[3], fj[3], nx = 0.0, ny = 1.0;
        int s = sj_contact_spring_ref(&CP, AI, AJ, hs[k], nx, ny, &xi, fi, fj);
        assert_int_equal(s, SJ_CT_FRICTIONLESS);
        check_abs(xi, 0.0, 0.0, "xi reset below the critical load");
        check_abs(fi[0], 0.0, 1e-15, "no tangential force (t = -x)");
        check_abs(fi[1], CP.kn * hs[k], 1e-12, "normal force kept");
        check_abs(fi[2], 0.0, 0.0, "no torque i");
        check_abs(fj[2], 0.0, 0.0, "no torque j");
    }
    /* just above: frictional with a tiny cone; a small xi survives */
    double xi = 1e-7, fi[3], fj[3];
    int s = sj_contact_spring_ref(&CP, AI, AJ, -5.1e-4, 1.0, 0.0, &xi, fi, fj);
    /* bound = 0.5 (1.02 - 1) = 0.01; kt xi = 1e-4 inside */
    assert_int_equal(s, SJ_CT_STICK);
    check_abs(xi, 1e-7, 0.0, "xi kept just above f_rep");
}

static void test_stick(void **state)
{
    (void)state;
    /* h = -0.005: |kn h| = 10, bound = 0.5 (10 - 1) = 4.5; xi = 0.004: kt xi = 4 < 4.5 */
    double nx = 0.8, ny = 0.6, tx = -0.6, ty = 0.8;
    const double xis[] = {0.004, -0.004, 0.0045 - 1e-12};
    for (int k = 0; k < 3; k++) {
        double xi = xis[k], fi[3], fj[3];
        int s = sj_contact_spring_ref(&CP, AI, AJ, -0.005, nx, ny, &xi, fi, fj);
        assert_int_equal(s, SJ_CT_STICK);
        check_abs(xi, xis[k], 0.0, "stick leaves xi unchanged");
        double ft = CP.kt * xis[k];
        check_abs(fi[0], -10.0 * nx + ft * tx, 1e-12, "fi x");
        check_abs(fi[1], -10.0 * ny + ft * ty, 1e-12, "fi y");
        check_abs(fj[0], -fi[0], 0.0, "fj x");
        check_abs(fj[1], -fi[1], 0.0, "fj y");
        check_abs(fi[2], AI * ft, 1e-12, "torque on i = ai kt xi");
        check_abs(fj[2], AJ * ft, 1e-12, "torque on j = aj kt xi (same sign)");
    }
}

static void test_slide(void **state)
{
    (void)state;
    const double xis[] = {0.02, -0.02, 0.0046};
    for (int k = 0; k < 3; k++) {
        double xi = xis[k], fi[3], fj[3], nx = 1.0, ny = 0.0;
        int s = sj_contact_spring_ref(&CP, AI, AJ, -0.005, nx, ny, &xi, fi, fj);
        assert_int_equal(s, SJ_CT_SLIDE);
        double want = copysign(4.5 / CP.kt, xis[k]);
        check_abs(xi, want, 1e-15, "xi rescaled onto the cone, sign kept");
        /* |f_t| = mu_p (|f_n| - f_rep) exactly, t = (0, 1) */
        check_abs(fabs(fi[1]), CP.mu_p * (10.0 - CP.f_rep), 1e-12, "Coulomb bound");
        check_abs(fi[1], CP.kt * want, 1e-12, "f_t,i = kt xi t");
        check_abs(fi[2], AI * CP.kt * want, 1e-12, "torque i after sliding");
        check_abs(fj[2], AJ * CP.kt * want, 1e-12, "torque j after sliding");
        /* a second call at the same load: the projected stretch is on the cone, so the contact
         * is still sliding (the state label is idempotent) and xi does not move */
        double xi2 = xi;
        s = sj_contact_spring_ref(&CP, AI, AJ, -0.005, nx, ny, &xi2, fi, fj);
        assert_true(s == SJ_CT_SLIDE);
        check_abs(xi2, xi, 0.0, "projected xi stays on the cone");
    }
}

static void test_pair_balance(void **state)
{
    (void)state;
    uint64_t z = 99;
    for (int k = 0; k < 100; k++) {
        z = z * 6364136223846793005ULL + 1442695040888963407ULL;
        double u = (double)(z >> 11) / 9007199254740992.0;
        double th = 6.283185307179586 * u, nx = cos(th), ny = sin(th);
        double h = -0.03 * u, xi = (u - 0.5) * 0.01, fi[3], fj[3];
        sj_contact_spring_ref(&CP, AI, AJ, h, nx, ny, &xi, fi, fj);
        check_abs(fi[0] + fj[0], 0.0, 1e-13, "Fx_i + Fx_j");
        check_abs(fi[1] + fj[1], 0.0, 1e-13, "Fy_i + Fy_j");
        /* Total torque about the origin with r_i = 0, r_j = dist n: dist n x f_j + T_i + T_j
         * = kt xi (ai + aj - dist) = kt xi (ai+aj)(-h/2): zero at h = 0, O(h) at overlap
         * (the SM3 lever arms a_i, a_j; documented, not hidden). */
        double dist = (AI + AJ) * (1 + h / 2);
        double Lz = dist * (nx * fj[1] - ny * fj[0]) + fi[2] + fj[2];
        check_abs(Lz, CP.kt * xi * (AI + AJ - dist), 1e-12, "angular momentum of the springs");
    }
}

static void test_vt_kinematics(void **state)
{
    (void)state;
    double nx = cos(0.4), ny = sin(0.4), tx = -ny, ty = nx;
    double d = AI + AJ; /* touching: h = 0 */
    double xi_ = 1.3, yi_ = -0.7, xj_ = xi_ + d * nx, yj_ = yi_ + d * ny;
    /* rigid rotation Om about an arbitrary centre (plus a translation) */
    double Om = 0.37, cx = 5.0, cy = -3.0, Ux = 0.2, Uy = -0.9;
    double vi[3] = {Ux - Om * (yi_ - cy), Uy + Om * (xi_ - cx), Om};
    double vj[3] = {Ux - Om * (yj_ - cy), Uy + Om * (xj_ - cx), Om};
    check_abs(sj_contact_vt(nx, ny, AI, AJ, vi, vj), 0.0, 1e-14, "rigid motion: vt = 0");
    /* j rolls without slip on a fixed i: centre speed V along t, w_j = V / aj */
    double V = 0.8, fixed[3] = {0, 0, 0}, roll[3] = {V * tx, V * ty, V / AJ};
    check_abs(sj_contact_vt(nx, ny, AI, AJ, fixed, roll), 0.0, 1e-15, "rolling: vt = 0");
    /* counter-rotating gears on fixed centres */
    double gi[3] = {0, 0, 1.1}, gj[3] = {0, 0, -1.1 * AI / AJ};
    check_abs(sj_contact_vt(nx, ny, AI, AJ, gi, gj), 0.0, 1e-15, "gears: vt = 0");
    /* sliding: surface velocity difference of j relative to i along t */
    double sj_[3] = {0.5 * tx + 2.0 * nx, 0.5 * ty + 2.0 * ny, 0}; /* normal part ignored */
    check_abs(sj_contact_vt(nx, ny, AI, AJ, fixed, sj_), 0.5, 1e-15, "sliding j along t");
    double spin_i[3] = {0, 0, 0.3}; /* i's surface moves +ai w t: j slides back relative */
    check_abs(sj_contact_vt(nx, ny, AI, AJ, spin_i, fixed), -AI * 0.3, 1e-15, "spinning i");
    double spin_j[3] = {0, 0, 0.3}; /* j's contact point (at -aj n) moves -aj w t */
    check_abs(sj_contact_vt(nx, ny, AI, AJ, fixed, spin_j), -AJ * 0.3, 1e-15, "spinning j");
    /* at overlap h < 0 a rigid rotation gives vt = Om (dist - ai - aj) = Om (ai+aj) h/2 */
    double h = -0.02, dist = d * (1 + h / 2);
    double vj2[3] = {-Om * dist * ny, Om * dist * nx, Om}, vi2[3] = {0, 0, Om};
    check_abs(sj_contact_vt(nx, ny, AI, AJ, vi2, vj2), Om * d * h / 2, 1e-15,
              "rigid rotation at overlap: O(h) vt");
}

static void test_spring_power(void **state)
{
    (void)state;
    /* With d xi / dt = vt (the integrator's rule), the tangential spring power on the particles
     * f_i.v_i + f_j.v_j + T_i w_i + T_j w_j must be -kt xi vt, for any velocities: this ties the
     * torque signs of sj_contact_spring_ref to sj_contact_vt. */
    double nx = cos(2.1), ny = sin(2.1);
    double vi[3] = {0.3, -0.5, 0.7}, vj[3] = {-0.2, 0.4, -1.3};
    double xi = 0.003, fi[3], fj[3];
    int s = sj_contact_spring_ref(&CP, AI, AJ, -0.01, nx, ny, &xi, fi, fj);
    assert_int_equal(s, SJ_CT_STICK);
    double fn = CP.kn * -0.01;
    double un = (vj[0] - vi[0]) * nx + (vj[1] - vi[1]) * ny; /* separation rate */
    double P = fi[0] * vi[0] + fi[1] * vi[1] + fi[2] * vi[2] + fj[0] * vj[0] + fj[1] * vj[1] +
               fj[2] * vj[2];
    double vt = sj_contact_vt(nx, ny, AI, AJ, vi, vj);
    /* normal part: -fn un (fn < 0 and separating: positive work released by the spring) */
    check_abs(P, -CP.kt * xi * vt - fn * un, 1e-12, "spring power");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_normal_spring),        cmocka_unit_test(test_no_contact),
        cmocka_unit_test(test_frictionless_threshold), cmocka_unit_test(test_stick),
        cmocka_unit_test(test_slide),                cmocka_unit_test(test_pair_balance),
        cmocka_unit_test(test_vt_kinematics),        cmocka_unit_test(test_spring_power),
        cmocka_unit_test(test_pair_size_scaling),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
