/* bench_step -- full time steps: seconds per unit strain, particle-steps per second, peak RSS.
 *
 *   usage: bench_step --n N [--case GEOMETRY:REGIME] [--threads T]
 *                     [--solver cholmod|pcg|pcg_ssor] [--steps K] [--warm W] [--prep P]
 *                     [--base B] [--json PATH] [--set key=value]...
 *
 *   one configuration per process, so that the peak RSS (VmHWM of /proc/self/status, read at
 *   the end) belongs to it; tools/run_bench.sh runs the grid N x threads x solver back to back.
 *     base: sj_sim_init with B particles (default: N up to 10 000, else 1000 / 2000 / 10 000 so
 *       that N / B is a square tiling) and P sheared steps with the solver under test
 *     N > B: the exact periodic tiling of the base (bench_common.h)
 *     W untimed steps (the first CHOLMOD analysis, caches), then K timed steps, each
 *       sj_sim_step (the step of sim/run.c without its output observer)
 *   reported: median and mean seconds per step, mean strain per step, seconds per unit strain
 *   (timed seconds / timed strain), particle-steps per second (N K / timed seconds), the
 *   solve's share of the step, median PCG iterations, pair-list rebuilds in the timed window
 *   (each one re-analyses on the CHOLMOD path), peak RSS, and tau_layer / P_mean of the final
 *   state (so run_bench.sh can compare the two solvers' trajectories).
 *   VALID when every step succeeded with finite velocities and the solve residual stayed below
 *   1e-8 relative (CHOLMOD) or within 10 times the bound of the PCG stopping test (sim.h
 *   solve_excess < 10); VALID+FB when PCG fell back to CHOLMOD on some steps;
 *   n/a when solver = pcg is answered by the CHOLMOD path (no PCG path in this build).
 */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench_common.h"
#include "harness/report.h"
#include "sim/measure.h"

static int is_square(int t)
{
    int r = (int)lround(sqrt((double)t));
    return r * r == t;
}

/* Default base size: N itself up to 10 000, else the largest of 10 000, 2000, 1000 giving a
 * square tiling, else the largest dividing N. */
static int default_base(int N)
{
    if (N <= 10000) return N;
    const int cand[3] = {10000, 2000, 1000};
    for (int k = 0; k < 3; k++)
        if (N % cand[k] == 0 && is_square(N / cand[k])) return cand[k];
    for (int k = 0; k < 3; k++)
        if (N % cand[k] == 0) return cand[k];
    return N;
}

int main(int argc, char **argv)
{
    int N = 0, threads = 1, steps = 0, warm = -1, prep = -1, base_n = 0;
    const char *cas = "lees_edwards:frictionless", *solver = "cholmod", *json = NULL;
    const char *sets[16];
    int nsets = 0;
    for (int k = 1; k < argc; k++) {
        const char *a = argv[k], *v = k + 1 < argc ? argv[k + 1] : NULL;
        if (v && !strcmp(a, "--n")) { N = atoi(v); k++; }
        else if (v && !strcmp(a, "--case")) { cas = v; k++; }
        else if (v && !strcmp(a, "--threads")) { threads = atoi(v); k++; }
        else if (v && !strcmp(a, "--solver")) { solver = v; k++; }
        else if (v && !strcmp(a, "--steps")) { steps = atoi(v); k++; }
        else if (v && !strcmp(a, "--warm")) { warm = atoi(v); k++; }
        else if (v && !strcmp(a, "--prep")) { prep = atoi(v); k++; }
        else if (v && !strcmp(a, "--base")) { base_n = atoi(v); k++; }
        else if (v && !strcmp(a, "--json")) { json = v; k++; }
        else if (v && !strcmp(a, "--set") && nsets < 16) { sets[nsets++] = v; k++; }
        else { N = 0; break; }
    }
    char geo[32], reg[32];
    const char *colon = strchr(cas, ':');
    if (N < 2 || threads < 1 || !colon || colon - cas >= (long)sizeof geo ||
        (strcmp(solver, "cholmod") && strcmp(solver, "pcg") && strcmp(solver, "pcg_ssor"))) {
        fprintf(stderr, "usage: %s --n N [--case lees_edwards|walls:frictionless|frictional, or lees_edwards:lfdem_frictionless|lfdem_frictional] "
                        "[--threads T] [--solver cholmod|pcg|pcg_ssor] [--steps K] [--warm W] "
                        "[--prep P] [--base B] [--json PATH] [--set key=value]...\n", argv[0]);
        return 2;
    }
    snprintf(geo, sizeof geo, "%.*s", (int)(colon - cas), cas);
    snprintf(reg, sizeof reg, "%s", colon + 1);
    if (steps <= 0) steps = (int)fmin(200.0, fmax(3.0, 4e5 / N));
    if (warm < 0) warm = (int)fmin(10.0, fmax(1.0, steps / 4.0));
    if (prep < 0) prep = 100;
    if (base_n <= 0) base_n = default_base(N);
    if (!json) json = bench_json_path();
    omp_set_num_threads(threads);
    bench_banner(stdout, "bench_step", steps);

    const char *cols[16] = {"N", "threads", "steps", "step_s_med", "step_s_mean",
                            "strain_step", "s_per_strain", "pstep_per_s", "solve_frac",
                            "iters_med", "rebuilds", "RSS_MB", "tau_end", "P_end", "fallbacks",
                            "base_N"};
    sj_report *rep = sj_report_new("step", 16, cols);
    if (!rep) return 1;
    char label[64];
    sj_status st = SJ_STATUS_INIT;
    const char *rl = !strcmp(reg, "frictional")           ? "fr"
                     : !strcmp(reg, "lfdem_frictionless") ? "lfdem-fl"
                     : !strcmp(reg, "lfdem_frictional")   ? "lfdem-fr"
                                                          : "fl";
    snprintf(label, sizeof label, "%s %s %s N=%d T=%d", strcmp(geo, "walls") ? "LE" : "walls", rl,
             solver, N, threads);

    sj_params prm;
    if (bench_case_params(&prm, geo, reg, base_n)) {
        fprintf(stderr, "bench_step: unknown case %s\n", cas);
        return 2;
    }
    snprintf(prm.solver, sizeof prm.solver, "%s", solver);
    for (int k = 0; k < nsets; k++)
        if (sj_params_set(&prm, sets[k], &st)) {
            fprintf(stderr, "bench_step: %s\n", st.msg);
            return 2;
        }
    int is_pcg = strcmp(solver, "cholmod") != 0;
    /* PCG: the stopping measure over its bound (sim.h solve_excess; < 1 when met) */
    double tol = is_pcg ? 10.0 : 1e-8;
    sj_sim base, big, *s = &base;
    double t0 = sj_wtime();
    int rc = sj_sim_init(&base, &prm, &st);
    if (rc) {
        fprintf(stderr, "bench_step: %s\n", st.msg);
        return 1;
    }
    /* capability: does "pcg" reach the PCG path? */
    if ((rc = sj_sim_solve(&base, &st))) {
        fprintf(stderr, "bench_step: %s\n", st.msg);
        return 1;
    }
    if (is_pcg && base.solve_path != SJ_PATH_PCG && base.n_fallback == 0) {
        double vals[16];
        for (int k = 0; k < 16; k++) vals[k] = NAN;
        vals[0] = N; vals[1] = threads; vals[15] = base_n;
        sj_report_row(rep, label, vals, "n/a", NULL);
        sj_report_print(rep, stdout);
        printf("# n/a: sj_sim_solve answered solver = pcg with the CHOLMOD path (the "
               "matrix-free PCG path is not in this build)\n");
        if (sj_report_append_json(rep, json, NULL)) fprintf(stderr, "bench_step: cannot write %s\n", json);
        sj_report_free(&rep);
        sj_sim_free(&base);
        return 0;
    }
    for (int k = 0; k < prep; k++)
        if ((rc = bench_step(&base, &st))) {
            fprintf(stderr, "bench_step: preparation: %s\n", st.msg);
            return 1;
        }
    if (N != base_n) {
        int T = N / base_n, mx, my;
        if (T * base_n != N) {
            fprintf(stderr, "bench_step: N = %d is not a multiple of the base %d\n", N, base_n);
            return 2;
        }
        bench_tiling_of(T, base.box.kind == SJ_GEOM_WALLS, &mx, &my);
        if ((rc = bench_tile(&base, mx, my, &big, &st))) {
            fprintf(stderr, "bench_step: %s\n", st.msg);
            return 1;
        }
        sj_sim_free(&base);
        s = &big;
        printf("# N=%d: %d x %d tiling of a sheared N=%d state\n", N, mx, my, base_n);
    }
    printf("# %s: prepared in %.1f s (%d steps at N=%d), strain %.4f\n", label, sj_wtime() - t0,
           prep, base_n, s->strain);
    fflush(stdout);

    int valid = 1;
    for (int k = 0; k < warm && valid; k++)
        if ((rc = bench_step(s, &st))) valid = 0;
    double *ts = malloc((size_t)steps * sizeof(double)), *it = malloc((size_t)steps * sizeof(double));
    if (!ts || !it) return 1;
    double tsum = 0.0, gsum = 0.0, solve_sum = 0.0;
    int nreb0 = s->n_rebuild;
    long fb0 = s->n_fallback;
    int done = 0;
    sj_timer_reset(); /* the timed steps only (a TIMERS=1 build; nothing otherwise) */
    for (int k = 0; k < steps && valid; k++) {
        double g0 = s->strain, a = sj_wtime();
        rc = sj_sim_step(s, INFINITY, NULL, NULL, &st);
        ts[k] = sj_wtime() - a;
        if (rc) { valid = 0; break; }
        /* the solve's statistics stay in s until the next step */
        double solve_s = s->solve_seconds;
        double resid = s->solve_path == SJ_PATH_PCG ? s->solve_excess : s->solve_resid;
        it[k] = s->solve_iters;
        if (!(resid < tol) && s->solve_path == (is_pcg ? SJ_PATH_PCG : SJ_PATH_CHOLMOD)) {
            fprintf(stderr, "bench_step: step %d residual %.3g above %.3g\n", k, resid, tol);
            valid = 0;
        }
        tsum += ts[k];
        gsum += s->strain - g0;
        solve_sum += solve_s;
        done++;
    }
    if (!valid) fprintf(stderr, "bench_step: %s\n", st.msg);
    sj_timer_report(stdout);
    long fallbacks = s->n_fallback - fb0;
    int rebuilds = s->n_rebuild - nreb0;
    /* stresses of the final state (an untimed solve of it) */
    sj_meas m;
    double tau = NAN, P = NAN;
    if (valid && sj_meas_alloc(&m, s->prm.n_bins, NULL) == 0) {
        if (sj_sim_solve(s, &st) == 0) {
            sj_measure(s, &m);
            tau = m.tau_layer;
            P = m.P_mean;
        }
        sj_meas_free(&m);
    }
    double mean = done ? tsum / done : NAN;
    double med = done ? bench_median(ts, done) : NAN;
    double itm = done && is_pcg ? bench_median(it, done) : (done ? 0.0 : NAN);
    double vals[16] = {N, threads, done, med, mean, done ? gsum / done : NAN,
                       gsum > 0 ? tsum / gsum : NAN, tsum > 0 ? (double)N * done / tsum : NAN,
                       tsum > 0 ? solve_sum / tsum : NAN, itm, rebuilds, bench_vmhwm_mb(), tau,
                       P, (double)fallbacks, base_n};
    sj_report_row(rep, label, vals, !valid ? "INVALID" : (fallbacks ? "VALID+FB" : "VALID"), NULL);
    sj_report_print(rep, stdout);
    if (sj_report_append_json(rep, json, NULL)) fprintf(stderr, "bench_step: cannot write %s\n", json);
    else printf("# appended to %s\n", json);
    sj_report_free(&rep);
    free(ts);
    free(it);
    sj_sim_free(s);
    return valid ? 0 : 1;
}
