/* Repetition statistics for benchmarks (docs/style.md practice 10; HPCG-style min/median/max).
 *
 *   sj_repeat(fn, ctx, opts, samples, out):
 *     warm-up: fn x opts->warmup                   (caches, page faults, clock ramp-up)
 *     batch:   inner = opts->inner, or calibrated so one batch lasts >= opts->min_batch_s
 *     sample:  reps x [ t = wall(fn x inner) / inner ]  -> seconds per call
 *     out:     min <= median <= max, mean over the samples
 * The median is what benchmarks report (robust to the ±30 % noise of shared cores); min is the
 * best case, max shows interference.
 */
#ifndef SJ_STATS_H
#define SJ_STATS_H
#include "core/status.h"

typedef void (*sj_bench_fn)(void *ctx);

typedef struct sj_stats {
    int n;           /* samples */
    double min, median, max, mean;
} sj_stats;

typedef struct sj_repeat_opts {
    int warmup;         /* untimed calls before the first sample */
    int reps;           /* samples (>= 1) */
    int inner;          /* calls per sample; <= 0: calibrate from min_batch_s */
    double min_batch_s; /* calibration target for one sample (e.g. 1e-3) */
} sj_repeat_opts;

/* sj_repeat_defaults -- warmup 2, reps 5, inner calibrated to >= 2 ms per sample. */
sj_repeat_opts sj_repeat_defaults(void);

/* sj_stats_of -- statistics of x[0..n-1] (n >= 1); x is not modified. Returns SJ_OK, or in st
 * SJ_ERR_INPUT (n < 1, a NULL pointer) or SJ_ERR_NOMEM (a sorted copy is made). NaN samples make
 * every field NaN. */
int sj_stats_of(const double *x, int n, sj_stats *out, sj_status *st);

/* sj_repeat -- time fn(ctx) as above. samples: NULL, or room for opts->reps seconds-per-call
 * values (sample order). *inner_used (may be NULL) receives the calls per sample. Returns SJ_OK,
 * or SJ_ERR_INPUT / SJ_ERR_NOMEM (st). */
int sj_repeat(sj_bench_fn fn, void *ctx, const sj_repeat_opts *opts, double *samples,
              int *inner_used, sj_stats *out, sj_status *st);

#endif
