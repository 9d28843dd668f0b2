/* The paper's units and regime (docs/physics.md §2, io/units.h).
 *
 *   conversions_round_trip   P_hat <-> P, (J, P) <-> gdot, P_rep = f_rep / (6 pi a), radii 1 and
 *                            1.4; the sim and the model take their scales from io/units.h
 *   walls_frictionless_075   a steady walls run at P_hat = 0.75, J = 1e-3 (the paper's
 *                            preparation) has fewer than 1 % frictional contacts
 *   walls_frictional_30      at P_hat = 30 most contacts (> 50 %) are frictional
 *   phi_bulk                 the bulk area fraction against the layer profile
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "continuum/model.h"
#include "io/units.h"
#include "sim/measure.h"
#include "sim/sim.h"

static void test_conversions_round_trip(void **state)
{
    (void)state;
    const double f_reps[] = {1.0, 0.01, 37.5};
    const double P_hats[] = {0.2, 0.75, 30.0};
    const double Js[] = {1e-3, 0.1};
    for (int a = 0; a < 3; a++) {
        double fr = f_reps[a];
        assert_true(fabs(sj_units_P_rep(fr) - fr / (6.0 * M_PI)) <= 1e-15 * fr);
        for (int b = 0; b < 3; b++) {
            double P = sj_units_P(P_hats[b], fr);
            assert_true(fabs(sj_units_P_hat(P, fr) - P_hats[b]) <= 1e-14 * P_hats[b]);
            for (int c = 0; c < 2; c++) {
                double gd = sj_units_gdot(Js[c], P);
                assert_true(fabs(sj_units_J(gd, P) - Js[c]) <= 1e-14 * Js[c]);
                /* with a = 1, eta0 = 1/(6 pi): gdot = J P_hat f_rep */
                assert_true(fabs(gd - Js[c] * P_hats[b] * fr) <= 1e-14 * gd);
            }
        }
    }
    double as, al;
    sj_units_radii(1.4, &as, &al);
    assert_true(as == 1.0 && al == 1.4);

    /* the DEM takes its scales from here: radii, P_ext, gdot */
    sj_params p;
    sj_params_defaults(&p);
    p.n_particles = 60;
    p.H = 14;
    p.P_hat = 0.75;
    p.J_i = 1e-3;
    p.f_rep = 2.0;
    sj_sim s;
    sj_status st = SJ_STATUS_INIT;
    int rc = sj_sim_init(&s, &p, &st);
    if (rc) fail_msg("init: %s", st.msg);
    assert_true(fabs(s.P_ext - sj_units_P(0.75, 2.0)) <= 1e-15);
    assert_true(fabs(s.gdot - 1e-3 * 0.75 * 2.0) <= 1e-15);
    int small = 0, large = 0;
    for (int k = 0; k < s.p.n; k++) {
        small += s.p.a[k] == 1.0;
        large += s.p.a[k] == 1.4;
    }
    assert_int_equal(small + large, s.p.n);
    assert_true(small > 0 && large > 0);
    sj_sim_free(&s);

    /* and so does the continuum model */
    sj_model_setup su;
    sj_model_setup_from_params(&p, &su);
    assert_true(fabs(su.P_rep - 2.0 / (6.0 * M_PI)) <= 1e-15);
    assert_true(fabs(su.P_ext - 0.75 * su.P_rep) <= 1e-15);
}

/* step observer: frictional fraction and phi_bulk of the solved states from strain `next` on,
 * every `every` */
typedef struct avg_ctx {
    sj_meas m;
    double next, every, sum, sphi;
    int n;
} avg_ctx;

static int average_from(void *ctx, sj_sim *s, double *dt_cap, sj_status *st)
{
    avg_ctx *a = ctx;
    (void)dt_cap;
    if (s->strain >= a->next) {
        sj_measure(s, &a->m);
        a->sum += a->m.frictional_fraction;
        a->sphi += a->m.phi_bulk;
        a->n++;
        a->next += a->every;
    }
    return 0;
}

/* Mean frictional fraction of a short steady walls run (N = 150, H = 24 a), averaged over the
 * outputs in the second half of the strain window. kn = 40 max(P_hat, 1), kt = kn / 4 as in
 * tools/steady_sweep.sh. */
static double steady_fraction(double P_hat, double J, double strain, double *phi_bulk)
{
    sj_params p;
    sj_params_defaults(&p);
    snprintf(p.mode, sizeof p.mode, "steady");
    p.n_particles = 150;
    p.H = 24;
    p.P_hat = P_hat;
    p.J = J;
    p.kn = 40.0 * fmax(P_hat, 1.0);
    p.kt = p.kn / 4;
    p.seed = 5;
    sj_sim *s = calloc(1, sizeof *s);
    sj_status st = SJ_STATUS_INIT;
    if (sj_sim_init(s, &p, &st)) fail_msg("init: %s", st.msg);
    avg_ctx a = {.next = 0.5 * strain, .every = 0.02 * strain};
    sj_meas_alloc(&a.m, 8, NULL);
    while (s->strain < strain)
        if (sj_sim_step(s, INFINITY, average_from, &a, &st)) fail_msg("step: %s", st.msg);
    sj_meas_free(&a.m);
    sj_sim_free(s);
    free(s);
    assert_true(a.n > 10);
    *phi_bulk = a.sphi / a.n;
    return a.sum / a.n;
}

static void test_walls_frictionless_075(void **state)
{
    (void)state;
    double phib, f = steady_fraction(0.75, 1e-3, 0.4, &phib);
    print_message("P_hat = 0.75, J = 1e-3: frictional fraction %.4f, phi_bulk %.4f\n", f, phib);
    assert_true(f < 0.01);
    assert_true(phib > 0.7 && phib < 0.9);
}

static void test_walls_frictional_30(void **state)
{
    (void)state;
    double phib, f = steady_fraction(30.0, 1e-2, 0.4, &phib);
    print_message("P_hat = 30, J = 1e-2: frictional fraction %.4f, phi_bulk %.4f\n", f, phib);
    assert_true(f > 0.5);
}

/* phi_bulk over the slab bulk_margin away from each wall line: with the margin at its cap gap/4
 * it is the mean of the two middle layers of a 4-layer phi profile (the same exact disc–slab
 * areas, summed per layer instead of over the slab); with a small margin it is close to phi
 * over the whole gap, and above both ends of the ordered wall layers it is larger than phi. */
static void test_phi_bulk(void **state)
{
    (void)state;
    sj_params p;
    sj_params_defaults(&p);
    p.n_particles = 300;
    p.H = 30;
    p.n_bins = 4;
    p.bulk_margin = 1e6; /* capped at gap / 4 */
    sj_sim s;
    sj_status st = SJ_STATUS_INIT;
    if (sj_sim_init(&s, &p, &st)) fail_msg("init: %s", st.msg);
    if (sj_sim_solve(&s, &st)) fail_msg("solve: %s", st.msg);
    sj_meas m;
    sj_meas_alloc(&m, 4, NULL);
    sj_measure(&s, &m);
    double mid = 0.5 * (m.prof.phi[1] + m.prof.phi[2]);
    assert_true(fabs(m.phi_bulk - mid) <= 1e-12 * mid);
    assert_true(m.phi_bulk > m.phi);
    s.prm.bulk_margin = 6.0;
    sj_measure(&s, &m);
    print_message("phi %.4f, phi_bulk(6 a) %.4f, middle half %.4f\n", m.phi, m.phi_bulk, mid);
    assert_true(m.phi_bulk > m.phi && m.phi_bulk < 1.0);
    sj_meas_free(&m);
    sj_sim_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_conversions_round_trip),
        cmocka_unit_test(test_phi_bulk),
        cmocka_unit_test(test_walls_frictionless_075),
        cmocka_unit_test(test_walls_frictional_30),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
