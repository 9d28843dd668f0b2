/* Resistance operator, CHOLMOD solve, wall constraint and balance identities (docs/physics.md §5, §7). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "sim/measure.h"
#include "sim/sim.h"

static sj_sim *make_sim(const char *geometry, int n, double H, double phi, double P_hat, double f_rep)
{
    sj_params p;
    sj_params_defaults(&p);
    snprintf(p.solver, sizeof p.solver, "cholmod"); /* these tests read the assembled s->sol.res */
    snprintf(p.geometry, sizeof p.geometry, "%s", geometry);
    if (strcmp(geometry, "lees_edwards") == 0) snprintf(p.mode, sizeof p.mode, "steady");
    p.n_particles = n;
    p.H = H;
    p.phi = phi;
    p.P_hat = P_hat;
    p.f_rep = f_rep;
    p.seed = 7;
    sj_sim *s = calloc(1, sizeof *s);
    sj_status st = SJ_STATUS_INIT;
    int rc = sj_sim_init(s, &p, &st);
    if (rc) fail_msg("init: %s", st.msg);
    return s;
}

static void free_sim(sj_sim *s) { sj_sim_free(s); free(s); }

/* Squeeze a few pairs into contact so springs, dashpots and friction are all present. */
static void compress_some(sj_sim *s, double frac)
{
    for (int k = 0; k < s->p.n_mob; k++) s->p.a[k] *= 1.0 + frac;
    sj_sim_update_pairs(s, 1, NULL);
}

static void shake_xi(sj_sim *s)
{
    for (int q = 0; q < s->pl.np; q++) s->pl.xi[q] = 1e-3 * ((q % 7) - 3);
}

/* Dense R built independently: drag + each pair block mapped through V = V0 + P x. */
static double *dense_R(const sj_sim *s, int *nd_out)
{
    const sj_particles *p = &s->p;
    int nm = p->n_mob, walls = s->box.kind == SJ_GEOM_WALLS, nd = 3 * nm + walls;
    double *R = calloc((size_t)nd * nd, sizeof(double));
    for (int k = 0; k < nm; k++) {
        R[(3 * k) * nd + 3 * k] += p->a[k];
        R[(3 * k + 1) * nd + 3 * k + 1] += p->a[k];
        R[(3 * k + 2) * nd + 3 * k + 2] += 4.0 / 3.0 * pow(p->a[k], 3);
    }
    if (walls)
        for (int k = nm; k < p->n; k++)
            if (p->kind[k] == SJ_WALL_TOP) R[(nd - 1) * nd + nd - 1] += p->a[k];
    for (int q = 0; q < s->pl.np; q++) {
        if (s->pl.h[q] >= s->prm.h_cut) continue;
        int i = s->pl.i[q], j = s->pl.j[q];
        sj_lub_coef c;
        double M[36];
        sj_lub_coef_ref(p->a[i], p->a[j], s->pl.h[q], s->prm.delta, &c);
        sj_lub_pair_matrix_ref(&c, s->pl.nx[q], s->pl.ny[q], M);
        /* map of the 6 pair velocities onto unknowns: -1 = fixed */
        int map[6];
        for (int a = 0; a < 3; a++) map[a] = 3 * i + a;
        for (int a = 0; a < 3; a++) {
            if (p->kind[j] == SJ_MOBILE) map[3 + a] = 3 * j + a;
            else map[3 + a] = (p->kind[j] == SJ_WALL_TOP && a == 1) ? nd - 1 : -1;
        }
        for (int a = 0; a < 6; a++)
            for (int b = 0; b < 6; b++)
                if (map[a] >= 0 && map[b] >= 0) R[map[a] * nd + map[b]] += M[6 * a + b];
    }
    *nd_out = nd;
    return R;
}

static void assembled_equals_dense(const char *geom)
{
    sj_sim *s = make_sim(geom, 120, 14, 0.78, 0.75, 1.0);
    compress_some(s, 0.01);
    sj_status st = SJ_STATUS_INIT;
    assert_int_equal(sj_sim_solve(s, &st), SJ_OK);
    int nd;
    double *R = dense_R(s, &nd);
    assert_int_equal(nd, s->sol.res.n_dof);
    double *e = calloc((size_t)nd, sizeof(double)), *y = malloc((size_t)nd * sizeof(double));
    double rmax = 0.0, dmax = 0.0;
    for (int k = 0; k < nd * nd; k++) rmax = fmax(rmax, fabs(R[k]));
    for (int c = 0; c < nd; c++) {
        e[c] = 1.0;
        sj_res_apply(&s->sol.res, e, y);
        e[c] = 0.0;
        for (int r = 0; r < nd; r++) dmax = fmax(dmax, fabs(y[r] - R[r * nd + c]));
    }
    assert_true(dmax <= 1e-13 * rmax);
    free(e); free(y); free(R);
    free_sim(s);
}

static void test_assembled_matches_dense_walls(void **state) { (void)state; assembled_equals_dense("walls"); }
static void test_assembled_matches_dense_le(void **state) { (void)state; assembled_equals_dense("lees_edwards"); }

/* x'Ry = y'Rx, p'Rp > 0 with R's smallest eigen-direction bounded below by the drag */
static void test_operator_symmetric_positive(void **state)
{
    (void)state;
    sj_sim *s = make_sim("walls", 150, 16, 0.78, 0.75, 1.0);
    compress_some(s, 0.01);
    sj_status st = SJ_STATUS_INIT;
    assert_int_equal(sj_sim_solve(s, &st), SJ_OK);
    int nd = s->sol.res.n_dof;
    double *x = malloc(nd * sizeof(double)), *y = malloc(nd * sizeof(double));
    double *Rx = malloc(nd * sizeof(double)), *Ry = malloc(nd * sizeof(double));
    uint64_t rng[4];
    sj_rng_seed(rng, 3);
    double amin = 1e30;
    for (int k = 0; k < s->p.n_mob; k++) amin = fmin(amin, s->p.a[k]);
    for (int t = 0; t < 20; t++) {
        for (int k = 0; k < nd; k++) { x[k] = sj_rng_uniform(rng) - 0.5; y[k] = sj_rng_uniform(rng) - 0.5; }
        sj_res_apply(&s->sol.res, x, Rx);
        sj_res_apply(&s->sol.res, y, Ry);
        double xRy = 0, yRx = 0, xRx = 0, xx = 0;
        for (int k = 0; k < nd; k++) { xRy += x[k] * Ry[k]; yRx += y[k] * Rx[k]; xRx += x[k] * Rx[k]; xx += x[k] * x[k]; }
        assert_true(fabs(xRy - yRx) <= 1e-12 * (fabs(xRy) + 1e-30) * 10 + 1e-12);
        /* the drag alone gives x'Rx >= min(a, 4/3 a^3) |x|^2 */
        assert_true(xRx >= fmin(amin, 4.0 / 3.0 * pow(amin, 3)) * xx * (1 - 1e-12));
    }
    free(x); free(y); free(Rx); free(Ry);
    free_sim(s);
}

/* a single free particle under a force moves at the Stokes velocity F / a (and T / (4/3 a^3)) */
static void test_single_particle_stokes(void **state)
{
    (void)state;
    sj_resistance r;
    memset(&r, 0, sizeof r);
    sj_particles p;
    sj_particles_alloc(&p, 1, NULL);
    p.n_mob = 1;
    sj_pairs pl;
    memset(&pl, 0, sizeof pl);
    sj_pairs_reserve(&pl, 1, 1, NULL);
    assert_int_equal(sj_res_pattern(&r, &p, &pl, 0, NULL), 0);
    sj_res_zero(&r);
    double a = 1.4, D[9] = {a, 0, 0, 0, a, 0, 0, 0, 4.0 / 3.0 * a * a * a};
    sj_res_add_diag(&r, 0, D);
    double b[3] = {0.3, -0.7, 0.2}, x[3];
    assert_int_equal(sj_res_factor_solve(&r, b, x, 0, NULL), 0);
    assert_true(fabs(x[0] - 0.3 / a) < 1e-14);
    assert_true(fabs(x[1] + 0.7 / a) < 1e-14);
    assert_true(fabs(x[2] - 0.2 / (4.0 / 3.0 * a * a * a)) < 1e-14);
    sj_res_free(&r);
    sj_particles_free(&p);
    sj_pairs_free(&pl);
}

/* SM3 Schur formula and the augmented system agree to 1e-10 */
static void test_wall_formulations_agree(void **state)
{
    (void)state;
    sj_sim *s = make_sim("walls", 200, 18, 0.78, 0.75, 0.05);
    compress_some(s, 0.01);
    shake_xi(s);
    sj_status st = SJ_STATUS_INIT;
    snprintf(s->prm.wall_solve, SJ_STR_MAX, "augmented");
    sj_sim_derive(s); /* the solver keys are read once, by sj_sim_derive */
    assert_int_equal(sj_sim_solve(s, &st), SJ_OK);
    int nd = s->sol.res.n_dof;
    double *xa = malloc(nd * sizeof(double));
    memcpy(xa, s->x, nd * sizeof(double));
    snprintf(s->prm.wall_solve, SJ_STR_MAX, "schur");
    sj_sim_derive(s);
    shake_xi(s);
    assert_int_equal(sj_sim_solve(s, &st), SJ_OK);
    double dmax = 0, xmax = 0;
    for (int k = 0; k < nd; k++) { dmax = fmax(dmax, fabs(xa[k] - s->x[k])); xmax = fmax(xmax, fabs(xa[k])); }
    assert_true(xmax > 0);
    assert_true(dmax <= 1e-10 * xmax);
    assert_true(fabs(xa[nd - 1] - s->x[nd - 1]) <= 1e-10 * fabs(xa[nd - 1]) + 1e-14);
    free(xa);
    free_sim(s);
}

/* after each solve the total vertical force on the top wall balances P_ext l_x */
/* step observer: the top wall is balanced and the solve converged */
static int wall_balanced(void *ctx, sj_sim *s, double *dt_cap, sj_status *st)
{
    (void)ctx;
    (void)dt_cap;
    assert_true(fabs(s->wall_force_y) <= 1e-9 * s->P_ext * s->box.lx);
    assert_true(s->solve_resid < 1e-10);
    return 0;
}

static void test_top_wall_force_balance(void **state)
{
    (void)state;
    sj_sim *s = make_sim("walls", 200, 18, 0.78, 0.75, 1.0);
    compress_some(s, 0.005);
    sj_status st = SJ_STATUS_INIT;
    for (int k = 0; k < 5; k++) assert_int_equal(sj_sim_step(s, INFINITY, wall_balanced, NULL, &st), SJ_OK);
    free_sim(s);
}

/* step observer: the solved state's profiles P (dipoles) and P_force_balance agree */
static int profiles_agree(void *ctx, sj_sim *s, double *dt_cap, sj_status *st)
{
    sj_meas *m = ctx;
    (void)dt_cap;
    sj_measure(s, m);
    double pmax = 0;
    for (int k = 0; k < m->n_bins; k++) pmax = fmax(pmax, fabs(m->prof.P[k]));
    for (int k = 0; k < m->n_bins; k++)
        assert_true(fabs(m->prof.P[k] - m->prof.P_force_balance[k]) <= 1e-8 * pmax);
    return 0;
}

/* P(y) from pair dipoles (Irving–Kirkwood) equals P(y) from force balance, in any state */
static void test_pressure_profiles_agree(void **state)
{
    (void)state;
    sj_sim *s = make_sim("walls", 240, 20, 0.78, 0.75, 0.2);
    compress_some(s, 0.01);
    shake_xi(s);
    sj_status st = SJ_STATUS_INIT;
    sj_meas m;
    sj_meas_alloc(&m, 10, NULL);
    for (int step = 0; step < 3; step++)
        assert_int_equal(sj_sim_step(s, INFINITY, profiles_agree, &m, &st), SJ_OK);
    sj_meas_free(&m);
    free_sim(s);
}

/* power balance: summing V . (force balance) over the mobile particles and the rigid top wall
 * (lab-frame V), the power of the external forces (wall drive, imposed pressure) and of the
 * springs equals the power of the drag and of the SM3 pair forces -M.V' + R_FE:E_inf
 * (V' = V - V_inf, docs/physics.md §4), each recomputed here from the reference kernels:
 *   F_drive u_top - P_ext l_x v_y + sum V.F_springs
 *       = sum_i zeta_i V.(V - V_inf) + sum_pairs V.(M.V' - R_FE:E_inf)     */
static void test_power_balance(void **state)
{
    (void)state;
    sj_sim *s = make_sim("walls", 200, 18, 0.78, 0.75, 0.2);
    compress_some(s, 0.01);
    shake_xi(s);
    sj_status st = SJ_STATUS_INIT;
    assert_int_equal(sj_sim_solve(s, &st), SJ_OK);
    const sj_particles *p = &s->p;
    double diss = 0, pin = 0;
    for (int k = 0; k < p->n; k++) {
        double vinf[3] = {s->gdot * p->y[k], 0.0, -0.5 * s->gdot};
        double v[3] = {p->vx[k], p->vy[k], p->w[k]};
        double zeta[3] = {p->a[k], p->a[k], 4.0 / 3.0 * pow(p->a[k], 3)};
        int ncomp = p->kind[k] == SJ_MOBILE ? 3 : (p->kind[k] == SJ_WALL_TOP ? 2 : 0);
        for (int c = 0; c < ncomp; c++) {
            diss += zeta[c] * v[c] * (v[c] - vinf[c]);
        }
        for (int c = 0; c < 3; c++) pin += v[c] * s->w.fs[3 * k + c];
    }
    double fdrive_x = 0.0;
    for (int q = 0; q < s->pl.np; q++) {
        int i = s->pl.i[q], j = s->pl.j[q];
        if (p->kind[j] == SJ_WALL_TOP) fdrive_x += s->w.pf[2 * q]; /* = -(force on the wall) */
        if (s->pl.h[q] >= s->prm.h_cut) continue;
        sj_lub_coef c;
        double M[36];
        sj_lub_coef_ref(p->a[i], p->a[j], s->pl.h[q], s->prm.delta, &c);
        sj_lub_pair_matrix_ref(&c, s->pl.nx[q], s->pl.ny[q], M);
        double V[6] = {p->vx[i], p->vy[i], p->w[i], p->vx[j] + s->pl.dvx_inf[q], p->vy[j], p->w[j]};
        double yj = p->y[i] + s->pl.dist[q] * s->pl.ny[q];
        double Vp[6] = {V[0] - s->gdot * p->y[i], V[1], V[2] + 0.5 * s->gdot,
                        V[3] - s->gdot * yj,      V[4], V[5] + 0.5 * s->gdot};
        double g = fmax(s->pl.h[q], 0.0) + s->prm.delta, rfe[6] = {0};
        sj_lub_strain k;
        sj_lub_strain_class_ref(p->a[i], p->a[j], &k);
        sj_lub_strain_apply_ref(&k, 1.0 / g, log(1.0 / g), s->pl.nx[q], s->pl.ny[q], 0.0,
                                0.5 * s->gdot, rfe, rfe + 3);
        for (int a = 0; a < 6; a++) {
            if (a == 5 && p->kind[j] != SJ_MOBILE) continue; /* walls do not rotate */
            double mv = -rfe[a];
            for (int b = 0; b < 6; b++) mv += M[6 * a + b] * Vp[b];
            diss += V[a] * mv;
        }
    }
    /* the drive force on the top wall balances the particles' horizontal forces on it (and the
     * top-wall drag, zero horizontally on the wall line) */
    double u_top = s->gdot * s->box.y_top;
    pin += fdrive_x * u_top - s->P_ext * s->box.lx * s->box.vy_top;
    double scale = 0;
    for (int k = 0; k < p->n_mob; k++) scale += p->a[k] * (p->vx[k] * p->vx[k] + p->vy[k] * p->vy[k]);
    assert_true(scale > 0);
    assert_true(fabs(pin - diss) <= 1e-7 * scale);
    free_sim(s);
}

/* a Lees–Edwards system at rest (gdot = 0, no contacts) does not move */
static void test_rest_state(void **state)
{
    (void)state;
    sj_sim *s = make_sim("lees_edwards", 100, 10, 0.6, 0.75, 1.0);
    s->gdot = 0.0;
    s->cp.kn = s->cp.kt = 0.0; /* the packing's residual overlaps would push */
    sj_status st = SJ_STATUS_INIT;
    assert_int_equal(sj_sim_solve(s, &st), SJ_OK);
    for (int k = 0; k < 3 * s->p.n_mob; k++) assert_true(fabs(s->x[k]) < 1e-14);
    free_sim(s);
}

/* SM3 strain coupling in the solve: an isolated unequal pair (a_i = 1, a_j = 1.4, lambda = 1.4)
 * in a large Lees–Edwards box under simple shear v_inf = (gdot y, 0). Away from contact there
 * are no springs, so the right-hand side of the solve is exactly R_FE:E_inf on the pair: along
 * the extensional axis n = (1, 1)/sqrt 2 (n.E.n = gdot/2, (E n).t = 0) the force on i is
 * (X^G_11 + X^G_21)(gdot/2) n, along n = (1, 0) ((E n).t = gdot/2) it is
 * 2 (Y^G_11 + Y^G_21)(gdot/2) t with torques 2 Y^H (gdot/2), where (Jeffrey & Onishi 1984, the
 * functions of docs/physics.md §4; X_21(lambda) = X_11(1/lambda) at a_i <-> a_j)
 *   X^G_11 = (2/3) a_i^2 g1G(lambda)/g,  X^G_21 = (2/3) a_j^2 g1G(1/lambda)/g,
 *   Y^G_11 = (2/3) a_i^2 g2G(lambda) L,  Y^G_21 = (2/3) a_j^2 g2G(1/lambda) L,
 *   Y^H_11 + Y^H_21 = (4/3) (a_i^3 g2H(lambda) + a_j^3 g5H(1/lambda)) L,  g = h + delta.
 * Checked at h = 0.01, 0.1, 0.4 to 1e-12, and against the hand identities
 * X^G_11 + X^G_21 = (a_i + a_j) X^A_11, Y^G_11 + Y^G_21 = (a_i + a_j) Y^A_11 / 2. */
static void test_isolated_pair_strain_coupling(void **state)
{
    (void)state;
    sj_params p;
    sj_params_defaults(&p);
    snprintf(p.geometry, sizeof p.geometry, "lees_edwards");
    snprintf(p.mode, sizeof p.mode, "steady");
    snprintf(p.solver, sizeof p.solver, "cholmod");
    p.n_particles = 2;
    p.phi = 0.01;
    p.rate = 0.7;
    p.reorder = 0;
    const double hs[] = {0.01, 0.1, 0.4}, ai = 1.0, aj = 1.4, lam = aj / ai;
    for (int o = 0; o < 2; o++) {
        for (int k = 0; k < 3; k++) {
            sj_sim *s = calloc(1, sizeof *s);
            sj_status st = SJ_STATUS_INIT;
            if (sj_sim_init(s, &p, &st)) fail_msg("init: %s", st.msg);
            int I = s->p.a[0] < s->p.a[1] ? 0 : 1, J = 1 - I; /* I small, J large */
            assert_true(s->p.a[I] == ai && s->p.a[J] == aj);
            double th = o == 0 ? M_PI / 4 : 0.0, nx = cos(th), ny = sin(th);
            double d = (ai + aj) * (1 + hs[k] / 2);
            s->p.x[I] = 0.5 * s->box.lx;
            s->p.y[I] = 0.5 * s->box.ly;
            s->p.x[J] = s->p.x[I] + d * nx;
            s->p.y[J] = s->p.y[I] + d * ny;
            assert_int_equal(sj_sim_update_pairs(s, 1, NULL), 0);
            assert_int_equal(sj_sim_solve(s, &st), SJ_OK);
            assert_int_equal(s->pl.np, 1);
            assert_int_equal(s->pl.i[0], I < J ? I : J);
            double g = hs[k] + s->prm.delta, L = log(1.0 / g), e = 0.5 * s->gdot;
            double xg = (2.0 / 3) * (ai * ai * sj_jo_g1G(lam) + aj * aj * sj_jo_g1G(1 / lam)) / g;
            double yg = (2.0 / 3) * (ai * ai * sj_jo_g2G(lam) + aj * aj * sj_jo_g2G(1 / lam)) * L;
            double hi = (4.0 / 3) * (ai * ai * ai * sj_jo_g2H(lam) + aj * aj * aj * sj_jo_g5H(1 / lam)) * L;
            double hj = (4.0 / 3) * (ai * ai * ai * sj_jo_g5H(lam) + aj * aj * aj * sj_jo_g2H(1 / lam)) * L;
            double tx = -ny, ty = nx, want[6];
            if (o == 0) { /* extensional axis: the X^G squeeze term only */
                double F = xg * e;
                double xa = ai * sj_jo_g1(lam) / g;
                assert_true(fabs(xg - (ai + aj) * xa) <= 1e-13 * xg);
                double w[6] = {F * nx, F * ny, 0, -F * nx, -F * ny, 0};
                memcpy(want, w, sizeof w);
            } else { /* along x: the Y^G shear term and the Y^H torques */
                double F = 2 * yg * e;
                double ya = ai * sj_jo_g2A(lam) * L;
                assert_true(fabs(yg - 0.5 * (ai + aj) * ya) <= 1e-13 * yg);
                double w[6] = {F * tx, F * ty, 2 * hi * e, -F * tx, -F * ty, 2 * hj * e};
                memcpy(want, w, sizeof w);
            }
            double sc = 0;
            for (int c = 0; c < 6; c++) sc = fmax(sc, fabs(want[c]));
            const double *bI = s->w.b + 3 * I, *bJ = s->w.b + 3 * J;
            for (int c = 0; c < 3; c++) {
                if (fabs(bI[c] - want[c]) > 1e-12 * sc || fabs(bJ[c] - want[3 + c]) > 1e-12 * sc)
                    fail_msg("orientation %d h %g component %d: rhs (%.17g, %.17g) want (%.17g, "
                             "%.17g)", o, hs[k], c, bI[c], bJ[c], want[c], want[3 + c]);
            }
            sj_sim_free(s);
            free(s);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_assembled_matches_dense_walls),
        cmocka_unit_test(test_assembled_matches_dense_le),
        cmocka_unit_test(test_operator_symmetric_positive),
        cmocka_unit_test(test_single_particle_stokes),
        cmocka_unit_test(test_wall_formulations_agree),
        cmocka_unit_test(test_top_wall_force_balance),
        cmocka_unit_test(test_pressure_profiles_agree),
        cmocka_unit_test(test_power_balance),
        cmocka_unit_test(test_rest_state),
        cmocka_unit_test(test_isolated_pair_strain_coupling),
    };
    return cmocka_run_group_tests_name("operator", tests, NULL, NULL);
}
