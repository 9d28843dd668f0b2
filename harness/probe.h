/* Machine probes: memory bandwidth and floating-point peak, measured in the same run as the
 * benchmarks they normalise (docs/style.md practice 10: GB/s and GFLOP/s against the measured machine).
 *
 * Triad (STREAM-like):  a[i] = b[i] + s c[i],  i < n,  three double arrays, total ws_bytes.
 *   - Bytes counted per element: 24 (read b, c; write a), the STREAM convention. Plain stores
 *     also read a's line first (write-allocate), so out of cache the bus moves 32 bytes per
 *     element: the DRAM figure is 3/4 of the raw traffic, and the figure to compare a streaming
 *     kernel's counted bytes against.
 *   - Threads: each thread owns the same static block in every pass (first-touched by it, no
 *     barrier between passes), so a working set that fits the caches stays in each core's cache.
 *   - Each sample repeats passes until it lasts >= 10 ms; every pass is checked afterwards
 *     (a[i] == b[i] + s c[i] exactly), so an elided loop reports an error instead of a number.
 * FMA peak: one thread updates independent accumulator chains acc = acc m + c, enough chains
 *   to cover latency x throughput, all in registers: no loads or stores in the loop.
 *   - ref: portable C at the baseline ISA (x86-64: SSE2, 2 doubles per vector, separate mul and
 *     add because ISO C mode compiles with -ffp-contract=off): the peak plain-C kernels of the
 *     library can reach.
 *   - avx2: harness/probe_avx2.c, the same C with fma() compiled with -mavx2 -mfma (4 doubles,
 *     fused): the peak of the *_avx2.c kernels. AVX-512 is not probed (no AVX-512 build flags).
 *   Flops counted: 2 per multiply-add pair or fma. Result is GFLOP/s of one core.
 */
#ifndef SJ_PROBE_H
#define SJ_PROBE_H
#include <stddef.h>

#include "harness/stats.h"

typedef enum sj_probe_isa { SJ_PROBE_AUTO = 0, SJ_PROBE_REF = 1, SJ_PROBE_AVX2 = 2 } sj_probe_isa;

/* sj_probe_triad -- bandwidth of the triad over a working set of ws_bytes (>= 192) on nthreads
 * threads (<= 0: omp_get_max_threads()). gbs receives min/median/max GB/s (1e9 bytes/s) of reps
 * samples (>= 1). Returns SJ_OK; in st SJ_ERR_INPUT (bad arguments), SJ_ERR_NOMEM, or
 * SJ_ERR_NUMERIC if validation failed. */
int sj_probe_triad(size_t ws_bytes, int nthreads, int reps, sj_stats *gbs, sj_status *st);

/* sj_probe_have_avx2 -- 1 when the CPU and OS support AVX2 and FMA. */
int sj_probe_have_avx2(void);

/* sj_probe_fma -- floating-point peak of one core, GFLOP/s statistics over reps samples.
 * isa: SJ_PROBE_AUTO picks avx2 when available, else ref; *used (may be NULL) says which ran.
 * Returns SJ_OK; SJ_ERR_INPUT (st) for bad arguments or avx2 requested on a CPU without it. */
int sj_probe_fma(sj_probe_isa isa, int reps, sj_stats *gflops, sj_probe_isa *used,
                 sj_status *st);

/* Kernels (for the benchmark harness only): run iters rounds of the accumulator update and
 * return a value depending on every chain, so the loop cannot be removed. flops per round:
 * 2 * SJ_PROBE_CHAINS_{REF,AVX2}. */
#define SJ_PROBE_CHAINS_REF 24
#define SJ_PROBE_CHAINS_AVX2 48
double sj_probe_fma_kernel_ref(long iters);
double sj_probe_fma_kernel_avx2(long iters);

#endif
