/* Repetition statistics (see harness/stats.h). */
#include "harness/stats.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "harness/timer.h"

sj_repeat_opts sj_repeat_defaults(void)
{
    sj_repeat_opts o = {.warmup = 2, .reps = 5, .inner = 0, .min_batch_s = 2e-3};
    return o;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int sj_stats_of(const double *x, int n, sj_stats *out, sj_status *st)
{
    if (!x || !out || n < 1) return sj_fail(st, SJ_ERR_INPUT, "statistics of %d values", n);
    out->n = n;
    double sum = 0.0;
    for (int i = 0; i < n; i++) sum += x[i];
    if (isnan(sum)) { /* qsort with NaN has no meaningful order */
        out->min = out->median = out->max = out->mean = NAN;
        return SJ_OK;
    }
    double *s = malloc((size_t)n * sizeof *s);
    if (!s) return sj_fail(st, SJ_ERR_NOMEM, "statistics: out of memory for %d values", n);
    memcpy(s, x, (size_t)n * sizeof *s);
    qsort(s, (size_t)n, sizeof *s, cmp_double);
    out->min = s[0];
    out->max = s[n - 1];
    out->median = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
    out->mean = sum / n;
    free(s);
    return SJ_OK;
}

static double batch(sj_bench_fn fn, void *ctx, long inner)
{
    double t0 = sj_wtime();
    for (long k = 0; k < inner; k++) fn(ctx);
    return sj_wtime() - t0;
}

int sj_repeat(sj_bench_fn fn, void *ctx, const sj_repeat_opts *opts, double *samples,
              int *inner_used, sj_stats *out, sj_status *st)
{
    if (!fn || !opts || !out || opts->reps < 1)
        return sj_fail(st, SJ_ERR_INPUT, "repeat: no function, options or output, or reps < 1");
    for (int k = 0; k < opts->warmup; k++) fn(ctx);
    long inner = opts->inner;
    if (inner <= 0) { /* double the batch until it lasts min_batch_s (cap: 2^30 calls) */
        inner = 1;
        while (batch(fn, ctx, inner) < opts->min_batch_s && inner < (1L << 30)) inner *= 2;
    }
    double *t = samples ? samples : malloc((size_t)opts->reps * sizeof *t);
    if (!t) return sj_fail(st, SJ_ERR_NOMEM, "repeat: out of memory for %d samples", opts->reps);
    for (int r = 0; r < opts->reps; r++) t[r] = batch(fn, ctx, inner) / (double)inner;
    int rc = sj_stats_of(t, opts->reps, out, st);
    if (inner_used) *inner_used = (int)inner;
    if (!samples) free(t);
    return rc;
}
