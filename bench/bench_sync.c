/* bench_sync -- what OpenMP synchronisation costs on this machine: one barrier inside a parallel
 * region, one empty fork/join, and a 6000-element update + dot (the vector work of one PCG
 * iteration at N = 2000) as a parallel for; then the same loop inside one region (a barrier per
 * pass, no fork/join) at 6000, 60 000 and 600 000 elements, which shows how the loop's own work
 * scales with the threads from cache-resident to memory-bound sizes. These bound what a second
 * thread can give a CG iteration of a few tens of microseconds (README "Performance,
 * 2026-12-17").
 *   usage: OMP_NUM_THREADS=T bench_sync [REPS]            (default 20000)
 * Prints microseconds per barrier, per fork/join and per loop, medians of 5 rounds. */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    const int R = argc > 1 ? atoi(argv[1]) : 20000, n = 6000;
    if (R < 1) {
        fprintf(stderr, "usage: bench_sync [REPS >= 1]\n");
        return 2;
    }
    double *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b), tb[5], tf[5], tl[5], s = 0.0;
    if (!a || !b) return 1;
    for (int i = 0; i < n; i++) { a[i] = i; b[i] = 1.0; }
    for (int round = 0; round < 5; round++) {
        double t0 = omp_get_wtime();
#pragma omp parallel
        for (int r = 0; r < R; r++) {
#pragma omp barrier
        }
        tb[round] = (omp_get_wtime() - t0) / R;
        t0 = omp_get_wtime();
        for (int r = 0; r < R; r++) {
#pragma omp parallel
            { __asm__ volatile("" ::: "memory"); }
        }
        tf[round] = (omp_get_wtime() - t0) / R;
        t0 = omp_get_wtime();
        for (int r = 0; r < R; r++) {
#pragma omp parallel for schedule(static) reduction(+ : s)
            for (int i = 0; i < n; i++) {
                b[i] = b[i] * 0.999 + a[i] * 1e-9;
                s += b[i] * a[i];
            }
        }
        tl[round] = (omp_get_wtime() - t0) / R;
    }
    qsort(tb, 5, sizeof *tb, cmp);
    qsort(tf, 5, sizeof *tf, cmp);
    qsort(tl, 5, sizeof *tl, cmp);
    printf("bench_sync: %d threads: barrier %.2f us, fork/join %.2f us, %d-element update + dot "
           "%.2f us (medians of 5 x %d; checksum %.6g)\n", omp_get_max_threads(), 1e6 * tb[2],
           1e6 * tf[2], n, 1e6 * tl[2], R, s);
    free(a);
    free(b);
    /* the loop inside one region, the data first touched by the threads that use it */
    const int sizes[3] = {6000, 60000, 600000};
    for (int z = 0; z < 3; z++) {
        const int m = sizes[z], reps = (int)(1.2e8 / m) > 10 ? (int)(1.2e8 / m) : 10;
        double *u = malloc((size_t)m * sizeof *u), *v = malloc((size_t)m * sizeof *v), tr[5];
        if (!u || !v) return 1;
#pragma omp parallel for schedule(static)
        for (int i = 0; i < m; i++) { u[i] = i; v[i] = 1.0; }
        for (int round = 0; round < 5; round++) {
            double acc = 0.0, t0 = omp_get_wtime();
#pragma omp parallel reduction(+ : acc)
            for (int r = 0; r < reps; r++) {
#pragma omp for schedule(static)
                for (int i = 0; i < m; i++) {
                    v[i] = v[i] * 0.999 + u[i] * 1e-9;
                    acc += v[i] * u[i];
                }
            }
            tr[round] = (omp_get_wtime() - t0) / reps;
            s += acc;
        }
        qsort(tr, 5, sizeof *tr, cmp);
        printf("bench_sync: %d threads: %d-element update + dot inside one region %.2f us "
               "(median of 5 x %d)\n", omp_get_max_threads(), m, 1e6 * tr[2], reps);
        free(u);
        free(v);
    }
    return s == 42.0; /* keeps the sums alive */
}
