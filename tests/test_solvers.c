/* Fast path against the reference path on whole trajectories: solver = pcg vs solver = cholmod
 * and solver = pcg_ssor (also with kn_scaling = pair_size, which must change the trajectory),
 * the CHOLMOD fallback of a failed PCG solve, and thread-count independence of full steps. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "sim/measure.h"
#include "sim/sim.h"

static sj_sim *make(const char *geometry, const char *solver, int n)
{
    sj_params p;
    sj_params_defaults(&p);
    snprintf(p.geometry, sizeof p.geometry, "%s", geometry);
    if (strcmp(geometry, "lees_edwards") == 0) {
        snprintf(p.mode, sizeof p.mode, "steady");
        p.f_rep = 0.05; /* frictional contacts appear under the shear */
        p.kn = 20000;
        p.kt = 2000;
    } else {
        p.H = 14;
        p.f_rep = 0.2;
    }
    snprintf(p.solver, sizeof p.solver, "%s", solver);
    p.n_particles = n;
    p.seed = 11;
    p.pcg_tol = 1e-12;
    p.pcg_force_tol = 0.0; /* the relative test: these compare PCG with CHOLMOD closely */
    sj_sim *s = calloc(1, sizeof *s);
    sj_status st = SJ_STATUS_INIT;
    if (sj_sim_init(s, &p, &st)) fail_msg("init: %s", st.msg);
    return s;
}

/* step observer: the smallest reduced gap of the solved state into *(double *)ctx */
static int min_gap(void *ctx, sj_sim *s, double *dt_cap, sj_status *st)
{
    double *h = ctx;
    (void)dt_cap;
    for (int q = 0; q < s->pl.np; q++) *h = fmin(*h, s->pl.h[q]);
    return 0;
}

static void steps(sj_sim *s, int n)
{
    sj_status st = SJ_STATUS_INIT;
    for (int k = 0; k < n; k++)
        if (sj_sim_step(s, INFINITY, NULL, NULL, &st)) fail_msg("step: %s", st.msg);
    if (sj_sim_solve(s, &st)) fail_msg("solve: %s", st.msg);
}

/* positions by id and the stresses of two runs of the same system */
static double max_pos_diff(const sj_sim *a, const sj_sim *b)
{
    int n = a->p.n;
    int *wb = malloc((size_t)n * sizeof(int));
    for (int k = 0; k < n; k++) wb[b->p.id[k]] = k;
    double d = 0.0;
    for (int k = 0; k < n; k++) {
        int m = wb[a->p.id[k]];
        double dx = a->p.x[k] - b->p.x[m], dy = a->p.y[k] - b->p.y[m];
        dx -= a->box.lx * floor(dx / a->box.lx + 0.5);
        if (a->box.kind == SJ_GEOM_LE) dy -= a->box.ly * floor(dy / a->box.ly + 0.5);
        d = fmax(d, fmax(fabs(dx), fabs(dy)));
    }
    free(wb);
    return d;
}

/* contacts of each SJ_CT_* state in the current pair list */
static void count_states(const sj_sim *s, int n[4])
{
    n[0] = n[1] = n[2] = n[3] = 0;
    for (int q = 0; q < s->pl.np; q++) n[s->w.pst[q]]++;
}

/* kn_scaling = pair_size (LF_DEM's springs, kernels/contact.h sj_contact_k) on a made system */
static void set_pair_size(sj_sim *s)
{
    snprintf(s->prm.kn_scaling, sizeof s->prm.kn_scaling, "pair_size");
    sj_sim_derive(s);
}

/* fast (with ssor_order = order when not NULL) against cholmod over 60 steps */
static void compare_paths(const char *geom, int pair_size, const char *fast, const char *order)
{
    sj_sim *a = make(geom, fast, 300), *b = make(geom, "cholmod", 300);
    if (order) {
        snprintf(a->prm.ssor_order, sizeof a->prm.ssor_order, "%s", order);
        sj_sim_derive(a);
    }
    if (pair_size) {
        set_pair_size(a);
        set_pair_size(b);
    }
    if (strcmp(geom, "lees_edwards") == 0) /* every contact implicit (sticking: tangential blocks) */
        a->prm.spring_cfl = b->prm.spring_cfl = 0.0;
    steps(a, 60);
    steps(b, 60);
    /* both paths carried the implicit spring blocks (the default), on contacts, and in
     * Lees-Edwards on sticking frictional ones (their tangential blocks) */
    int nst[4], nimp = 0;
    count_states(b, nst);
    for (int q = 0; q < b->pl.np; q++) nimp += b->w.pimp[q];
    print_message("%s: %d contacts, %d with implicit blocks\n", geom,
                  nst[SJ_CT_FRICTIONLESS] + nst[SJ_CT_STICK] + nst[SJ_CT_SLIDE], nimp);
    assert_true(a->dt_imp > 0.0 && b->dt_imp > 0.0 && nimp > 0);
    assert_true(nst[SJ_CT_FRICTIONLESS] + nst[SJ_CT_STICK] + nst[SJ_CT_SLIDE] > 0);
    if (strcmp(geom, "lees_edwards") == 0) assert_true(nst[SJ_CT_STICK] > 0 && nimp == nst[1] + nst[2] + nst[3]);
    assert_true(a->n_pcg > 0);
    assert_int_equal(a->n_fallback, 0);
    assert_int_equal(b->n_pcg, 0);
    double d = max_pos_diff(a, b);
    if (d > 1e-8) fail_msg("%s: positions differ by %.3g after 60 steps", geom, d);
    sj_meas ma, mb;
    sj_meas_alloc(&ma, 8, NULL);
    sj_meas_alloc(&mb, 8, NULL);
    sj_measure(a, &ma);
    sj_measure(b, &mb);
    double scale = fabs(mb.P_mean) + fabs(mb.tau_layer);
    assert_true(scale > 0);
    if (fabs(ma.P_mean - mb.P_mean) > 1e-6 * scale || fabs(ma.tau_layer - mb.tau_layer) > 1e-6 * scale)
        fail_msg("%s: stresses P %.10g vs %.10g, tau %.10g vs %.10g", geom, ma.P_mean, mb.P_mean,
                 ma.tau_layer, mb.tau_layer);
    if (strcmp(geom, "walls") == 0)
        assert_true(fabs(a->box.y_top - b->box.y_top) <= 1e-8);
    if (pair_size) {
        /* the scaling changes the trajectory: the same system with constant springs */
        sj_sim *c = make(geom, "cholmod", 300);
        if (strcmp(geom, "lees_edwards") == 0) c->prm.spring_cfl = 0.0;
        steps(c, 60);
        double dc = max_pos_diff(b, c);
        print_message("%s: pair_size vs constant springs: positions differ by %.3g\n", geom, dc);
        assert_true(dc > 1e-6);
        sj_sim_free(c); free(c);
    }
    sj_meas_free(&ma);
    sj_meas_free(&mb);
    sj_sim_free(a); free(a);
    sj_sim_free(b); free(b);
}

static void test_pcg_trajectory_walls(void **state)
{
    (void)state;
    compare_paths("walls", 0, "pcg", NULL);
}
static void test_pcg_trajectory_le(void **state)
{
    (void)state;
    compare_paths("lees_edwards", 0, "pcg", NULL);
}
static void test_pcg_trajectory_pair_size(void **state)
{
    (void)state;
    compare_paths("lees_edwards", 1, "pcg", NULL);
}
/* SSOR-CG (what solver = auto runs on one thread at small N) along the same trajectories, in
 * the natural and the multicolour sweep order */
static void test_ssor_trajectory(void **state)
{
    (void)state;
    compare_paths("walls", 0, "pcg_ssor", "natural");
    compare_paths("lees_edwards", 0, "pcg_ssor", "natural");
    compare_paths("walls", 0, "pcg_ssor", "colour");
    compare_paths("lees_edwards", 0, "pcg_ssor", "colour");
}

/* solver = auto: CHOLMOD below 1800 unknowns; from there SSOR-CG on one thread below 5000
 * mobile particles, block-Jacobi PCG on two threads (sim.c solver_now) */
static void test_auto_path(void **state)
{
    (void)state;
    sj_status st = SJ_STATUS_INIT;
    int keep = omp_get_max_threads();
    omp_set_num_threads(1);
    sj_sim *a = make("lees_edwards", "auto", 700), *c = make("lees_edwards", "auto", 300);
    if (sj_sim_solve(a, &st) || sj_sim_solve(c, &st)) fail_msg("solve: %s", st.msg);
    assert_int_equal(a->solve_path, SJ_PATH_PCG);
    assert_true(a->sol.ssor.nm == a->p.n_mob); /* the SSOR blocks were built for this solve */
    assert_int_equal(c->solve_path, SJ_PATH_CHOLMOD);
    omp_set_num_threads(2);
    sj_sim *b = make("lees_edwards", "auto", 700);
    if (sj_sim_solve(b, &st)) fail_msg("solve: %s", st.msg);
    assert_int_equal(b->solve_path, SJ_PATH_PCG);
    assert_int_equal(b->sol.ssor.nm, 0); /* block-Jacobi: no SSOR blocks */
    omp_set_num_threads(keep);
    sj_sim_free(a); free(a);
    sj_sim_free(b); free(b);
    sj_sim_free(c); free(c);
}

/* a PCG solve that cannot converge (1 iteration allowed) falls back to CHOLMOD, is counted, and
 * gives the reference answer */
static void test_fallback_counted(void **state)
{
    (void)state;
    sj_sim *a = make("walls", "pcg", 200), *b = make("walls", "cholmod", 200);
    a->prm.pcg_maxit = 1;
    a->prm.spring_release = b->prm.spring_release = 0; /* one solve per step */
    steps(a, 5);
    steps(b, 5);
    assert_int_equal(a->n_fallback, 6);
    assert_int_equal(a->solve_path, SJ_PATH_CHOLMOD);
    assert_true(max_pos_diff(a, b) == 0.0);
    sj_meas m;
    sj_meas_alloc(&m, 4, NULL);
    sj_measure(a, &m);
    assert_true(m.solver_fallbacks == 6.0);
    sj_meas_free(&m);
    /* the reason, in the observable's code and in words (the run's stderr line quotes these) */
    assert_int_equal(a->fallback_reason, SJ_PCG_MAXIT);
    assert_int_equal(a->fallback_detail.code, SJ_ERR_NUMERIC);
    if (!strstr(a->fallback_detail.msg, "after 1 iterations"))
        fail_msg("fallback detail: '%s'", a->fallback_detail.msg);
    /* a set-up failure is a reason of its own: a 3x3 diagonal block that is not positive
     * definite (a negative drag: what a broken state would give) */
    a->prm.pcg_maxit = 1000;
    a->p.a[5] = -a->p.a[5];
    sj_status st = SJ_STATUS_INIT;
    sj_sim_solve(a, &st);
    assert_int_equal(a->fallback_reason, SJ_FB_SETUP_PRECOND);
    if (!strstr(a->fallback_detail.msg, "not positive definite"))
        fail_msg("fallback detail: '%s'", a->fallback_detail.msg);
    a->p.a[5] = -a->p.a[5];
    assert_int_equal(a->n_fallback, 7);
    sj_sim_free(a); free(a);
    sj_sim_free(b); free(b);
}

/* The per-body stopping test (pcg_force_norm = max, docs/numerics.md "Stopping test"): every
 * PCG solve of a walls and a Lees-Edwards run ends with each body's residual below its bound,
 * on both PCG paths; SSOR-CG (a 2-norm target, checked afterwards) still gets there when its
 * first target is far too loose (pcg_rho forced to its largest value), and the measured ratio
 * replaces the forced one. The 2-norm test reports its own measure. */
static void test_force_norm(void **state)
{
    (void)state;
    const char *geo[2] = {"walls", "lees_edwards"}, *solver[2] = {"pcg", "pcg_ssor"};
    for (int g = 0; g < 2; g++)
        for (int v = 0; v < 2; v++) {
            sj_sim *s = make(geo[g], solver[v], 300);
            s->prm.pcg_force_tol = 1e-5;
            snprintf(s->prm.pcg_force_norm, sizeof s->prm.pcg_force_norm, "max");
            sj_sim_derive(s);
            sj_status st = SJ_STATUS_INIT;
            double worst = 0.0;
            for (int k = 0; k < 8; k++) {
                if (k == 5) s->pcg_rho = sqrt(s->p.n_mob + 1.0);
                if (sj_sim_step(s, INFINITY, NULL, NULL, &st)) fail_msg("step: %s", st.msg);
                assert_int_equal(s->solve_path, SJ_PATH_PCG);
                assert_true(s->solve_excess > 0.0 && s->solve_excess < 1.0);
                assert_true(s->pcg_rho >= 1.0 && s->pcg_rho < sqrt(s->p.n_mob + 1.0));
                worst = fmax(worst, s->solve_excess);
            }
            assert_int_equal(s->n_fallback, 0);
            print_message("  %s %s: largest body residual over its bound %.2f, ratio %.1f\n",
                          geo[g], solver[v], worst, s->pcg_rho);
            /* the 2-norm test: its measure is |r| over the bound */
            snprintf(s->prm.pcg_force_norm, sizeof s->prm.pcg_force_norm, "2");
            sj_sim_derive(s);
            if (sj_sim_step(s, INFINITY, NULL, NULL, &st)) fail_msg("step: %s", st.msg);
            assert_true(s->solve_excess > 0.0 && s->solve_excess < 1.0);
            sj_sim_free(s);
            free(s);
        }
}

/* Linearly implicit springs (docs/physics.md §6): the Lees–Edwards system (kn = 20000) sheared
 * slowly (rate 1e-3: slow particles, stiff springs) is where the explicit springs need the
 * spring_cfl cap; the implicit ones run at the displacement-limited step, many times longer,
 * and stay stable with bounded overlaps. */
static void test_implicit_springs(void **state)
{
    (void)state;
    const int n_steps = 150;
    double mean_dt[2], P[2], hmin[2];
    for (int imp = 0; imp < 2; imp++) {
        sj_sim *s = make("lees_edwards", "cholmod", 300);
        s->prm.spring_implicit = imp;
        s->gdot = 1e-3;
        sj_status st = SJ_STATUS_INIT;
        double sum = 0.0;
        hmin[imp] = 0.0;
        for (int k = 0; k < n_steps; k++) {
            if (sj_sim_step(s, INFINITY, min_gap, &hmin[imp], &st)) fail_msg("step: %s", st.msg);
            if (k > 0) sum += s->dt; /* the step just taken */
        }
        if (sj_sim_solve(s, &st)) fail_msg("solve: %s", st.msg);
        assert_true(imp ? s->dt_imp > 0.0 : s->dt_imp == 0.0);
        mean_dt[imp] = sum / (n_steps - 1);
        sj_meas m;
        sj_meas_alloc(&m, 4, NULL);
        sj_measure(s, &m);
        P[imp] = m.P_mean;
        sj_meas_free(&m);
        sj_sim_free(s);
        free(s);
    }
    print_message("implicit springs: mean dt %.3g vs explicit %.3g; min h %.3g vs %.3g; P %.4g vs %.4g\n",
                  mean_dt[1], mean_dt[0], hmin[1], hmin[0], P[1], P[0]);
    assert_true(mean_dt[1] > 10.0 * mean_dt[0]);
    assert_true(hmin[1] > -0.05 && hmin[0] > -0.05);
    assert_true(P[1] > 0.0 && P[0] > 0.0);
}

/* Implicit springs on opening contacts (docs/physics.md §6): the walls system of the tests,
 * where dt k_n is many times the contact dashpot. Without the release (spring_release = 0) the
 * linearised springs leave contacts in tension, or past the Coulomb bound, at the end of the
 * step; with it, the solve releases them (counted) until none is left, on both paths. */
/* step observer of test_spring_release: the contacts whose implicit block still breaks the
 * contact law after each step's solve */
static int count_tensile(void *ctx, sj_sim *s, double *dt_cap, sj_status *st)
{
    (void)dt_cap;
    (void)st;
    *(long *)ctx += sj_sim_spring_violations(s);
    return 0;
}

static void test_spring_release(void **state)
{
    (void)state;
    const char *path[2] = {"cholmod", "pcg"};
    for (int k = 0; k < 2; k++)
        for (int rel = 0; rel < 2; rel++) {
            sj_sim *s = make("walls", path[k], 200);
            s->prm.spring_release = rel ? 8 : 0;
            sj_status st = SJ_STATUS_INIT;
            long released = 0, left = 0, passes_max = 0;
            for (int q = 0; q < 60; q++) {
                if (sj_sim_step(s, INFINITY, count_tensile, &left, &st)) fail_msg("step: %s", st.msg);
                released += s->springs_released;
                if (s->spring_passes > passes_max) passes_max = s->spring_passes;
            }
            print_message("%s, spring_release = %d: over 60 steps %ld releases, %ld contacts left "
                          "breaking the law, at most %ld passes\n", path[k], s->prm.spring_release,
                          released, left, passes_max);
            assert_true(s->dt_imp > 0.0);
            if (rel) {
                assert_true(released > 0);
                assert_int_equal(left, 0);
                assert_true(passes_max < s->prm.spring_release);
            } else {
                assert_true(left > 0);
                assert_int_equal(released, 0);
            }
            sj_sim_free(s);
            free(s);
        }
}

/* full steps on 1 and 2 threads agree to solver precision; 2 threads repeat bit for bit */
static void test_threads(void **state)
{
    (void)state;
    int saved = omp_get_max_threads();
    omp_set_num_threads(1);
    sj_sim *a = make("lees_edwards", "pcg", 400);
    steps(a, 40);
    omp_set_num_threads(2);
    sj_sim *b = make("lees_edwards", "pcg", 400), *c = make("lees_edwards", "pcg", 400);
    steps(b, 40);
    steps(c, 40);
    omp_set_num_threads(saved);
    double d = max_pos_diff(a, b);
    if (d > 1e-8) fail_msg("1 vs 2 threads: positions differ by %.3g", d);
    for (int k = 0; k < b->p.n; k++) {
        assert_true(b->p.x[k] == c->p.x[k]);
        assert_true(b->p.y[k] == c->p.y[k]);
    }
    sj_sim_free(a); free(a);
    sj_sim_free(b); free(b);
    sj_sim_free(c); free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pcg_trajectory_walls),
        cmocka_unit_test(test_pcg_trajectory_le),
        cmocka_unit_test(test_pcg_trajectory_pair_size),
        cmocka_unit_test(test_ssor_trajectory),
        cmocka_unit_test(test_auto_path),
        cmocka_unit_test(test_fallback_counted),
        cmocka_unit_test(test_force_norm),
        cmocka_unit_test(test_threads),
        cmocka_unit_test(test_implicit_springs),
        cmocka_unit_test(test_spring_release),
    };
    return cmocka_run_group_tests_name("solvers", tests, NULL, NULL);
}
