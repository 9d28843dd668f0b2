/* Tests of harness/: repetition statistics, bandwidth and FMA probes, named timers, report
 * table and JSON lines. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define SJ_TIMERS /* the macros are live in this file (the library is built without) */
#include "harness/probe.h"
#include "harness/report.h"
#include "harness/stats.h"
#include "harness/timer.h"

static void spin(double seconds)
{
    double t0 = sj_wtime();
    while (sj_wtime() - t0 < seconds) {
    }
}

static void check_ordered(const sj_stats *s)
{
    assert_true(isfinite(s->min) && isfinite(s->median) && isfinite(s->max));
    assert_true(s->min <= s->median && s->median <= s->max);
    assert_true(s->min <= s->mean && s->mean <= s->max);
}

static void test_stats_of(void **state)
{
    sj_stats s;
    const double odd[5] = {3, 1, 5, 2, 4};
    assert_int_equal(sj_stats_of(odd, 5, &s, NULL), 0);
    assert_int_equal(s.n, 5);
    assert_true(s.min == 1 && s.median == 3 && s.max == 5 && s.mean == 3);
    assert_true(odd[0] == 3 && odd[2] == 5); /* input untouched */
    const double even[4] = {4, 1, 3, 2};
    assert_int_equal(sj_stats_of(even, 4, &s, NULL), 0);
    assert_true(s.median == 2.5);
    const double one[1] = {7};
    assert_int_equal(sj_stats_of(one, 1, &s, NULL), 0);
    assert_true(s.min == 7 && s.median == 7 && s.max == 7);
    const double bad[3] = {1, NAN, 2};
    assert_int_equal(sj_stats_of(bad, 3, &s, NULL), 0);
    assert_true(isnan(s.median));
    assert_int_equal(sj_stats_of(odd, 0, &s, NULL), SJ_ERR_INPUT);
}

typedef struct { long calls; double work_s; } counter;
static void count_call(void *ctx)
{
    counter *c = ctx;
    c->calls++;
    spin(c->work_s);
}

static void test_repeat(void **state)
{
    counter c = {0, 2e-5};
    sj_repeat_opts o = sj_repeat_defaults();
    o.reps = 7;
    o.min_batch_s = 1e-3;
    double samples[7];
    int inner = 0;
    sj_stats s;
    assert_int_equal(sj_repeat(count_call, &c, &o, samples, &inner, &s, NULL), 0);
    assert_int_equal(s.n, 7);
    check_ordered(&s);
    assert_true(inner >= 1);
    assert_true(s.min >= 2e-5 * 0.999); /* each call spins at least 20 us: a lower bound that
                                           load cannot break */
    assert_true(c.calls >= o.warmup + (long)o.reps * inner);
    for (int r = 0; r < 7; r++) assert_true(samples[r] >= s.min && samples[r] <= s.max);
    /* fixed inner count: exact call count */
    c.calls = 0;
    o.inner = 3;
    o.warmup = 1;
    assert_int_equal(sj_repeat(count_call, &c, &o, NULL, &inner, &s, NULL), 0);
    assert_int_equal(inner, 3);
    assert_int_equal(c.calls, 1 + 7 * 3);
    o.reps = 0;
    assert_int_equal(sj_repeat(count_call, &c, &o, NULL, NULL, &s, NULL), SJ_ERR_INPUT);
}

static void test_probe_triad(void **state)
{
    sj_stats g;
    assert_int_equal(sj_probe_triad(256 * 1024, 1, 3, &g, NULL), 0);
    check_ordered(&g);
    /* GB/s: positive; above 10 TB/s would mean the loop was not executed (noise only slows) */
    assert_true(g.min > 0 && g.max < 1e4);
    assert_int_equal(sj_probe_triad(1 << 20, 0, 3, &g, NULL), 0);
    check_ordered(&g);
    assert_true(g.min > 0);
    assert_int_equal(sj_probe_triad(16, 1, 3, &g, NULL), SJ_ERR_INPUT);
    assert_int_equal(sj_probe_triad(1 << 20, 1, 0, &g, NULL), SJ_ERR_INPUT);
}

static void test_probe_fma(void **state)
{
    sj_stats g;
    sj_probe_isa used;
    assert_int_equal(sj_probe_fma(SJ_PROBE_REF, 3, &g, &used, NULL), 0);
    assert_int_equal(used, SJ_PROBE_REF);
    check_ordered(&g);
    assert_true(g.min > 0 && g.max < 1e4); /* GFLOP/s of one core: no core does 10 TFLOP/s */
    assert_int_equal(sj_probe_fma(SJ_PROBE_AUTO, 3, &g, &used, NULL), 0);
    check_ordered(&g);
    assert_int_equal(used, sj_probe_have_avx2() ? SJ_PROBE_AVX2 : SJ_PROBE_REF);
    if (!sj_probe_have_avx2()) assert_int_equal(sj_probe_fma(SJ_PROBE_AVX2, 3, &g, NULL, NULL), SJ_ERR_INPUT);
    /* the kernels do the arithmetic they claim: 0 rounds leave the start values */
    double s0 = 0;
    for (int j = 0; j < SJ_PROBE_CHAINS_REF; j++) s0 += 1.0 + 1e-3 * j;
    assert_true(fabs(sj_probe_fma_kernel_ref(0) - s0) < 1e-12);
    assert_true(sj_probe_fma_kernel_ref(1000) < s0); /* chains decay towards 1 */
}

static void timed_twice(void)
{
    SJ_TIMER_START(inner_site);
    spin(1e-4);
    SJ_TIMER_STOP(inner_site);
}

static void test_timers(void **state)
{
    for (int k = 0; k < 7; k++) {
        SJ_TIMER_START(unit_loop);
        spin(2e-4);
        SJ_TIMER_STOP(unit_loop);
    }
    long calls = -1;
    double sec = -1;
    assert_int_equal(sj_timer_get("unit_loop", &calls, &sec), 0);
    assert_int_equal(calls, 7);
    assert_true(sec >= 7 * 2e-4 * 0.999 && sec < 1.0);
    /* two call sites, one name */
    SJ_TIMER_START(inner_site);
    SJ_TIMER_STOP(inner_site);
    timed_twice();
    timed_twice();
    assert_int_equal(sj_timer_get("inner_site", &calls, &sec), 0);
    assert_int_equal(calls, 3);
    /* nesting: only the outermost pair counts; an unmatched stop is ignored */
    int id = sj_timer_id("nested");
    sj_timer_start_id(id);
    sj_timer_start_id(id);
    sj_timer_stop_id(id);
    sj_timer_stop_id(id);
    sj_timer_stop_id(id);
    assert_int_equal(sj_timer_get("nested", &calls, NULL), 0);
    assert_int_equal(calls, 1);
    assert_int_equal(sj_timer_get("never_registered", &calls, NULL), SJ_ERR_INPUT);
    /* report lists the names */
    FILE *f = tmpfile();
    assert_non_null(f);
    sj_timer_report(f);
    rewind(f);
    char buf[4096] = {0};
    size_t got = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    assert_true(got > 0);
    assert_non_null(strstr(buf, "unit_loop"));
    assert_non_null(strstr(buf, "inner_site"));
    sj_timer_reset();
    assert_int_equal(sj_timer_get("unit_loop", &calls, &sec), 0);
    assert_true(calls == 0 && sec == 0.0);
}

static void test_report(void **state)
{
    sj_machine m;
    sj_report_machine(&m);
    assert_true(strlen(m.host) > 0 && strlen(m.cpu) > 0 && strlen(m.date) == 20);
    assert_true(m.threads >= 1);
    const char *cols[3] = {"N", "us", "GB/s"};
    sj_report *r = sj_report_new("unit", 3, cols);
    assert_non_null(r);
    const double v1[3] = {2000, 20.5, 9.25}, v2[3] = {18000, NAN, INFINITY};
    assert_int_equal(sj_report_row(r, "plain", v1, "VALID", NULL), 0);
    assert_int_equal(sj_report_row(r, "a \"quoted\" row", v2, "INVALID", NULL), 0);
    for (int k = 0; k < 40; k++) assert_int_equal(sj_report_row(r, "grow", v1, NULL, NULL), 0);

    FILE *f = tmpfile();
    assert_non_null(f);
    sj_report_print(r, f);
    rewind(f);
    char buf[16384] = {0};
    assert_true(fread(buf, 1, sizeof buf - 1, f) > 0);
    fclose(f);
    assert_non_null(strstr(buf, "GB/s"));
    assert_non_null(strstr(buf, "plain"));
    assert_non_null(strstr(buf, "VALID"));

    char path[] = "/tmp/sj_report_test_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    close(fd);
    assert_int_equal(sj_report_append_json(r, path, NULL), 0);
    assert_int_equal(sj_report_append_json(r, path, NULL), 0); /* appends */
    f = fopen(path, "r");
    assert_non_null(f);
    char line[4096];
    int nlines = 0;
    while (fgets(line, sizeof line, f)) {
        size_t len = strlen(line);
        assert_true(line[0] == '{' && line[len - 2] == '}' && line[len - 1] == '\n');
        if (nlines % 42 == 0) {
            assert_non_null(strstr(line, "\"bench\":\"unit\""));
            assert_non_null(strstr(line, "\"values\":{\"N\":2000,\"us\":20.5,\"GB/s\":9.25}"));
        }
        if (nlines % 42 == 1) {
            assert_non_null(strstr(line, "\"label\":\"a \\\"quoted\\\" row\""));
            assert_non_null(strstr(line, "\"us\":null,\"GB/s\":null"));
        }
        for (const char *k = "host\0cpu\0compiler\0flags\0git\0date\0ncpu\0threads\0"; *k;
             k += strlen(k) + 1) {
            char key[32];
            snprintf(key, sizeof key, "\"%s\":", k);
            assert_non_null(strstr(line, key));
        }
        nlines++;
    }
    fclose(f);
    unlink(path);
    assert_int_equal(nlines, 2 * 42);
    assert_int_equal(sj_report_append_json(r, "/nonexistent-dir/x.jsonl", NULL), SJ_ERR_IO);
    sj_report_free(&r);
    assert_null(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stats_of),   cmocka_unit_test(test_repeat),
        cmocka_unit_test(test_probe_triad), cmocka_unit_test(test_probe_fma),
        cmocka_unit_test(test_timers),     cmocka_unit_test(test_report),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
