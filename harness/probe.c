/* Bandwidth and FMA probes (see harness/probe.h). */
#include "harness/probe.h"
#include "kernels/dispatch.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>

#include "harness/timer.h"

/* ---- triad --------------------------------------------------------------------------------- */

typedef struct triad {
    long n;
    int nt;
    double *a, *b, *c;
} triad;

/* passes of a = b + s c; each thread keeps its static block across passes (no barrier) */
static double triad_run(const triad *T, long passes, double s)
{
    double *restrict a = T->a;
    const double *restrict b = T->b, *restrict c = T->c;
    const long n = T->n;
    double t0 = sj_wtime();
#pragma omp parallel num_threads(T->nt)
    for (long p = 0; p < passes; p++) {
#pragma omp for schedule(static) nowait
        for (long i = 0; i < n; i++) a[i] = b[i] + s * c[i];
    }
    return sj_wtime() - t0;
}

static double *alloc_doubles(long n)
{
    size_t bytes = ((size_t)n * sizeof(double) + 63) & ~(size_t)63;
    return aligned_alloc(64, bytes);
}

int sj_probe_triad(size_t ws_bytes, int nthreads, int reps, sj_stats *gbs, sj_status *st)
{
    if (!gbs || reps < 1 || ws_bytes < 3 * 8 * sizeof(double))
        return sj_fail(st, SJ_ERR_INPUT, "triad: %d repetitions of %zu bytes", reps, ws_bytes);
    triad T = {.n = (long)(ws_bytes / (3 * sizeof(double))),
               .nt = nthreads > 0 ? nthreads : omp_get_max_threads()};
    T.a = alloc_doubles(T.n);
    T.b = alloc_doubles(T.n);
    T.c = alloc_doubles(T.n);
    double *g = malloc((size_t)reps * sizeof *g);
    int rc = SJ_OK;
    if (!T.a || !T.b || !T.c || !g) {
        rc = sj_fail(st, SJ_ERR_NOMEM, "triad: out of memory for %zu bytes", ws_bytes);
        goto out;
    }
    /* first touch with the triad's own static schedule: pages and lines land with their thread */
#pragma omp parallel for schedule(static) num_threads(T.nt)
    for (long i = 0; i < T.n; i++) {
        T.a[i] = 0.0;
        T.b[i] = 1.0 + 1e-6 * (double)(i % 1000);
        T.c[i] = 2.0 - 1e-6 * (double)(i % 777);
    }
    const double s = 0.5; /* exact: b + s c is correctly rounded and repeatable */
    /* at least 64 MiB moved per sample, so one late thread wake-up cannot dominate a sample of
     * a cache-sized working set; then double until a sample lasts >= 10 ms */
    long passes = (long)((64u << 20) / (3 * sizeof(double) * (size_t)T.n));
    if (passes < 1) passes = 1;
    triad_run(&T, 1, s); /* warm-up: caches, page mapping, clock ramp-up */
    while (triad_run(&T, passes, s) < 1e-2 && passes < (1L << 30)) passes *= 2;
    const double bytes = 3.0 * sizeof(double) * (double)T.n * (double)passes;
    for (int r = 0; r < reps; r++) g[r] = bytes / triad_run(&T, passes, s) * 1e-9;
    int bad = T.a[T.n - 1] != T.b[T.n - 1] + s * T.c[T.n - 1];
    for (long i = 0; i < T.n; i += 1 + T.n / 4096) bad |= T.a[i] != T.b[i] + s * T.c[i];
    rc = bad ? sj_fail(st, SJ_ERR_NUMERIC, "triad: validation failed (a != b + s c)")
             : sj_stats_of(g, reps, gbs, st);
out:
    free(T.a);
    free(T.b);
    free(T.c);
    free(g);
    return rc;
}

/* ---- FMA peak ------------------------------------------------------------------------------ */

/* 24 chains = 12 xmm accumulators at SSE2 (plus m and c: 14 of 16 registers); mul + add each. */
double sj_probe_fma_kernel_ref(long iters)
{
    double acc[SJ_PROBE_CHAINS_REF];
    for (int j = 0; j < SJ_PROBE_CHAINS_REF; j++) acc[j] = 1.0 + 1e-3 * j;
    const double m = 0.999999999, c = 1e-9; /* fixed point 1: no overflow or denormals */
    for (long k = 0; k < iters; k++)
        for (int j = 0; j < SJ_PROBE_CHAINS_REF; j++) acc[j] = acc[j] * m + c;
    double s = 0.0;
    for (int j = 0; j < SJ_PROBE_CHAINS_REF; j++) s += acc[j];
    return s;
}

int sj_probe_have_avx2(void) { return sj_cpu_has_avx2_fma(); }

int sj_probe_fma(sj_probe_isa isa, int reps, sj_stats *gflops, sj_probe_isa *used, sj_status *st)
{
    if (!gflops || reps < 1) return sj_fail(st, SJ_ERR_INPUT, "fma probe: %d repetitions", reps);
    if (isa == SJ_PROBE_AUTO) isa = sj_probe_have_avx2() ? SJ_PROBE_AVX2 : SJ_PROBE_REF;
    if (isa == SJ_PROBE_AVX2 && !sj_probe_have_avx2())
        return sj_fail(st, SJ_ERR_INPUT, "fma probe: AVX2 + FMA requested, the CPU has none");
    if (isa != SJ_PROBE_REF && isa != SJ_PROBE_AVX2)
        return sj_fail(st, SJ_ERR_INPUT, "fma probe: unknown ISA %d", (int)isa);
    double (*kern)(long) = isa == SJ_PROBE_AVX2 ? sj_probe_fma_kernel_avx2 : sj_probe_fma_kernel_ref;
    const double chains = isa == SJ_PROBE_AVX2 ? SJ_PROBE_CHAINS_AVX2 : SJ_PROBE_CHAINS_REF;
    double *g = malloc((size_t)reps * sizeof *g);
    if (!g) return sj_fail(st, SJ_ERR_NOMEM, "fma probe: out of memory");
    volatile double sink = 0.0; /* the kernels' results are used */
    long iters = 1024;
    double t;
    for (;;) { /* calibrate to >= 10 ms per sample; the first rounds double as warm-up */
        double t0 = sj_wtime();
        sink += kern(iters);
        t = sj_wtime() - t0;
        if (t >= 1e-2 || iters >= (1L << 40)) break;
        iters *= 2;
    }
    for (int r = 0; r < reps; r++) {
        double t0 = sj_wtime();
        sink += kern(iters);
        t = sj_wtime() - t0;
        g[r] = 2.0 * chains * (double)iters / t * 1e-9;
    }
    int rc = isfinite(sink) ? sj_stats_of(g, reps, gflops, st)
                            : sj_fail(st, SJ_ERR_NUMERIC, "fma probe: the chains are not finite");
    if (used) *used = isa;
    free(g);
    return rc;
}
