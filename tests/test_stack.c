/* Restacking a walls layer (sim/stack.h, system.init_height): the new layer has the height
 * asked, its walls on their lines, every particle inside, no overlap beyond what the seam
 * relaxation reports, the source's density, the source untouched away from the seams (bottom
 * part in place, top part in place against the top wall), and the same pieces for the same
 * seed; heights and gaps out of range are refused. The source is a packing of the generator. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/state.h"
#include "io/params.h"
#include "sim/sim.h"
#include "sim/stack.h"

/* a generator packing of wall gap H (walls, phi 0.8), as a layer in the sim's particle order */
static sj_layer source(double H, int n, sj_sim *s)
{
    sj_params p;
    sj_params_defaults(&p);
    p.n_particles = n;
    p.H = H;
    p.phi = 0.8;
    p.seed = 7;
    sj_status st = SJ_STATUS_INIT;
    if (sj_sim_init(s, &p, &st)) fail_msg("init: %s", st.msg);
    sj_layer L = {s->p.n, s->p.x, s->p.y, s->p.a, NULL, s->box.lx, s->box.y_top - s->box.y_bot};
    L.kind = malloc((size_t)L.n * sizeof *L.kind);
    assert_non_null(L.kind);
    for (int k = 0; k < L.n; k++) L.kind[k] = s->p.kind[k];
    assert_true(s->box.y_bot == 0.0);
    return L;
}

/* the largest reduced overlap -h over all pairs with a mobile particle (brute force) */
static double max_overlap(const sj_layer *L)
{
    double w = 0.0;
    for (int i = 0; i < L->n; i++)
        for (int j = i + 1; j < L->n; j++) {
            if (L->kind[i] != SJ_MOBILE && L->kind[j] != SJ_MOBILE) continue;
            double dx = L->x[j] - L->x[i], dy = L->y[j] - L->y[i];
            dx -= L->lx * round(dx / L->lx);
            double sum = L->a[i] + L->a[j], d = sqrt(dx * dx + dy * dy);
            w = fmax(w, 2.0 * (sum - d) / sum);
        }
    return w;
}

/* mobile area over lx * (y1 - y0) for the centres in [y0, y1) */
static double area_fraction(const sj_layer *L, double y0, double y1)
{
    double A = 0.0;
    for (int k = 0; k < L->n; k++)
        if (L->kind[k] == SJ_MOBILE && L->y[k] >= y0 && L->y[k] < y1) A += M_PI * L->a[k] * L->a[k];
    return A / (L->lx * (y1 - y0));
}

static void test_restack_geometry(void **state)
{
    (void)state;
    sj_sim s;
    sj_layer in = source(40.0, 420, &s);
    const double g = in.gap, m = SJ_STACK_MARGIN;
    double heights[] = {g + 14.0, 2.0 * g, 3.6 * g};
    int want_pieces[] = {2, 4, 8}; /* middle pieces of g - 2 m = 16 a */
    for (int h = 0; h < 3; h++) {
        uint64_t rng[4];
        sj_rng_seed(rng, 3);
        sj_layer out;
        sj_stack_info info;
        sj_status st = SJ_STATUS_INIT;
        assert_int_equal(sj_stack_layer(&in, heights[h], rng, &out, &info, &st), SJ_OK);
        assert_int_equal(info.pieces, want_pieces[h]);
        assert_true(out.gap == heights[h]);
        assert_true(out.lx == in.lx);
        int nw[3] = {0, 0, 0}, nw_in[3] = {0, 0, 0};
        for (int k = 0; k < in.n; k++) nw_in[in.kind[k]]++;
        for (int k = 0; k < out.n; k++) {
            nw[out.kind[k]]++;
            assert_true(out.x[k] >= 0.0 && out.x[k] < out.lx);
            if (out.kind[k] == SJ_WALL_BOT) assert_true(out.y[k] == 0.0);
            else if (out.kind[k] == SJ_WALL_TOP) assert_true(out.y[k] == out.gap);
            else assert_true(out.y[k] > 0.0 && out.y[k] < out.gap);
        }
        assert_int_equal(nw[SJ_WALL_BOT], nw_in[SJ_WALL_BOT]);
        assert_int_equal(nw[SJ_WALL_TOP], nw_in[SJ_WALL_TOP]);
        assert_int_equal(nw[SJ_MOBILE], info.n_mob);
        /* overlaps: no worse than the source's own and the relaxation's report */
        double w = max_overlap(&out), w_in = max_overlap(&in);
        if (!(w <= fmax(w_in, info.worst) + 1e-12))
            fail_msg("height %g: overlap %g, source %g, seams %g", heights[h], w, w_in, info.worst);
        assert_true(info.worst < 0.1);
        /* density: the bulk between the wall zones as the source's, to 2 % */
        double f_in = area_fraction(&in, m, g - m), f_out = area_fraction(&out, m, out.gap - m);
        if (fabs(f_out / f_in - 1.0) > 0.02)
            fail_msg("height %g: bulk phi %g against %g", heights[h], f_out, f_in);
        /* the bottom piece: the source's particles below its seam band, in place, first */
        int c = 0;
        for (int k = 0; k < in.n; k++) {
            if (in.kind[k] != SJ_MOBILE || in.y[k] >= g - m) continue;
            if (in.y[k] < g - m - SJ_STACK_BAND - 1.0) {
                assert_true(out.x[c] == in.x[k]);
                assert_true(out.y[c] == in.y[k]);
            }
            c++;
        }
        /* the top piece: the source's centres from info.top_from, the last mobiles of out in
         * the source order, in place against the top wall and shifted in x as it is */
        int kt_in = -1, kt_out = -1, n_t = 0;
        for (int k = 0; k < in.n; k++) {
            if (kt_in < 0 && in.kind[k] == SJ_WALL_TOP) kt_in = k;
            n_t += in.kind[k] == SJ_MOBILE && in.y[k] >= info.top_from;
        }
        for (int k = 0; k < out.n && kt_out < 0; k++)
            if (out.kind[k] == SJ_WALL_TOP) kt_out = k;
        double shift = out.x[kt_out] - in.x[kt_in];
        int q = info.n_mob - n_t, checked = 0;
        for (int k = 0; k < in.n; k++) {
            if (in.kind[k] != SJ_MOBILE || in.y[k] < info.top_from) continue;
            if (in.y[k] >= info.top_from + SJ_STACK_BAND + 1.0) {
                double dx = out.x[q] - in.x[k] - shift;
                dx -= out.lx * round(dx / out.lx);
                assert_true(fabs(dx) < 1e-9);
                assert_true(fabs((out.gap - out.y[q]) - (g - in.y[k])) < 1e-9);
                checked++;
            }
            q++;
        }
        assert_int_equal(q, info.n_mob);
        assert_true(checked > 0);
        /* the same seed, the same layer */
        uint64_t rng2[4];
        sj_rng_seed(rng2, 3);
        sj_layer again;
        assert_int_equal(sj_stack_layer(&in, heights[h], rng2, &again, &info, &st), SJ_OK);
        assert_int_equal(again.n, out.n);
        assert_memory_equal(again.x, out.x, (size_t)out.n * sizeof *out.x);
        assert_memory_equal(again.y, out.y, (size_t)out.n * sizeof *out.y);
        sj_layer_free(&again);
        sj_layer_free(&out);
    }
    free(in.kind);
    sj_sim_free(&s);
}

static void test_restack_refused(void **state)
{
    (void)state;
    sj_sim s;
    sj_layer in = source(40.0, 420, &s);
    uint64_t rng[4];
    sj_rng_seed(rng, 1);
    sj_layer out;
    sj_stack_info info;
    sj_status st = SJ_STATUS_INIT;
    /* below the smallest height */
    assert_int_equal(sj_stack_layer(&in, in.gap + 10.0, rng, &out, &info, &st), SJ_ERR_INPUT);
    assert_non_null(strstr(st.msg, "init_height"));
    assert_null(out.x);
    /* a source too thin to cut */
    sj_layer thin = in;
    thin.gap = SJ_STACK_MIN_GAP - 1.0;
    st = (sj_status)SJ_STATUS_INIT;
    assert_int_equal(sj_stack_layer(&thin, 200.0, rng, &out, &info, &st), SJ_ERR_INPUT);
    assert_non_null(strstr(st.msg, "too thin"));
    free(in.kind);
    sj_sim_free(&s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_restack_geometry),
        cmocka_unit_test(test_restack_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
