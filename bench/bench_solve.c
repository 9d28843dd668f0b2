/* bench_solve -- the resistance solve on frozen sheared states: CHOLMOD against PCG.
 *
 *   usage: bench_solve [--quick|--full] [--n N1,N2,..] [--reps R] [--prep-steps K]
 *                      [--geometry lees_edwards|walls] [--regime frictionless|frictional]
 *                      [--simplicial-max N] [--json PATH]
 *
 *   per case (geometry x regime, bench_common.h):
 *     base N = 2000: sj_sim_init, K sheared steps (CHOLMOD, delta 1e-3; quick K = 150, full 300),
 *       the previous step's solution at each delta kept for the warm starts, then frozen
 *     N = 20 000, 200 000 (full only): exact periodic tilings of the base (Lees–Edwards 5 x 2 and
 *       10 x 10; walls x-strips 10 x 1, 100 x 1); validated: the tiled CHOLMOD solution equals the
 *       periodic copy of the base one (tile_err < 1e-8)
 *     per delta = 1e-2, 1e-3, 1e-4 on the same frozen state:
 *       CHOLMOD simplicial and supernodal (pattern marked dirty before each repeat, so every
 *         repeat analyses): analyze / factorize / solve seconds (s->sol.res.t_*), the whole
 *         sj_sim_solve call, nnz(L), factorisation GFLOP/s (CHOLMOD's flop count / t_factor),
 *         relative residual; VALID when the residual is < 1e-8
 *       PCG (s->prm.solver = "pcg"), cold (x = 0) and warm (x = the previous step's solution):
 *         iterations, solve seconds (s->solve_seconds), the whole call, the lean operator's
 *         bytes per apply (the solver/operator.h model on one thread: 41 B per lubrication pair
 *         -- i, j, n, 1/g, log(1/g), class -- plus 72 B per mobile particle), velocity
 *         difference to CHOLMOD (max |x - x_chol| / max |x_chol|), tau_layer and P_mean
 *         relative differences (sim/measure.h), and the residual of the PCG solution against the
 *         assembled matrix; VALID when that residual is < 10 pcg_tol and both stress
 *         differences are < 1e-6. n/a while sj_sim_solve answers "pcg" with the CHOLMOD path.
 *     with solver/operator.h in the build, also per delta ("solve_op"): the operator against
 *       the assembled matrix (op_err, random x; VALID < 1e-12), sj_op_bytes_per_apply, the
 *       apply time on 1 and 2 threads (median of 31, and the 2-thread minimum), and -- only when
 *       sj_sim_solve has no PCG path -- PCG driven from here on the library's pieces
 *       (sj_op_apply, 3x3 block-Jacobi, sj_pcg_solve at pcg_tol) on the CHOLMOD right-hand
 *       side, cold and warm: iterations, seconds, velocity difference and residual against
 *       the assembled matrix (VALID < 10 pcg_tol)
 *   Timings: medians of R repeats (quick 3, full 5; 3 at N >= 100 000). Threads: whatever
 *   OMP_NUM_THREADS says (tools/run_bench.sh runs this with 1, and OPENBLAS_NUM_THREADS=1).
 */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench/bench_common.h"
#include "harness/report.h"
#include "sim/measure.h"
#include "solver/pcg.h"

/* The matrix-free operator (solver/operator.h): when it is in the build, every state also gets
 * a "solve_op" row -- the operator against the assembled matrix, its bytes per apply and apply
 * time on 1 and 2 threads, and (only while sj_sim_solve has no PCG path) PCG driven from here
 * on the library's pieces (sj_op_apply + 3x3 block-Jacobi + sj_pcg_solve on the CHOLMOD path's
 * right-hand side). */
#if defined(__has_include)
#if __has_include("solver/operator.h")
#define BENCH_HAVE_OP 1
#include "solver/operator.h"
#include "solver/pcg_op.h"
#include "solver/ssor.h"
#endif
#endif
#define SS_COLS 21 /* columns of the solve_ssor table */
#ifndef BENCH_HAVE_OP
#define BENCH_HAVE_OP 0
#endif

typedef struct opts {
    int quick, reps, prep_steps, simplicial_max, nn;
    int ns[8];
    const char *geometry, *regime, *json;
} opts;

typedef struct ctx {
    sj_report *st, *ch, *pc, *op, *ss;
    const opts *o;
    int pcg_absent;     /* 1 once "pcg" was answered by the CHOLMOD path */
    int all_valid;
} ctx;

static int nd_of(const sj_sim *s) { return 3 * s->p.n_mob + (s->box.kind == SJ_GEOM_WALLS); }

/* Repeats for a state: the option, at most 3 from N = 100 000 on (seconds per solve). */
static int reps_of(const ctx *c, const sj_sim *s)
{
    return s->p.n_mob >= 100000 && c->o->reps > 3 ? 3 : c->o->reps;
}

static const char *short_geo(const char *g) { return strcmp(g, "walls") ? "LE" : "walls"; }
static const char *short_reg(const char *r) { return strcmp(r, "frictional") ? "fl" : "fr"; }

/* CHOLMOD at one delta and mode, R repeats. Leaves s solved by CHOLMOD. */
static int bench_cholmod(ctx *c, sj_sim *s, const char *mode, const char *tag, sj_status *st)
{
    int R = reps_of(c, s);
    double ta[16], tf[16], ts[16], tc[16], resid = 0.0;
    snprintf(s->prm.solver, sizeof s->prm.solver, "cholmod");
    sj_sim_derive(s);
    snprintf(s->prm.cholmod_mode, sizeof s->prm.cholmod_mode, "%s", mode);
    for (int r = 0; r < R; r++) {
        s->sol.pattern_dirty = 1; /* re-analyse (and apply the mode) every repeat */
        double t0 = sj_wtime();
        int rc = sj_sim_solve(s, st);
        tc[r] = sj_wtime() - t0;
        if (rc) return rc;
        ta[r] = s->sol.res.t_analyze;
        tf[r] = s->sol.res.t_factor;
        ts[r] = s->sol.res.t_solve;
        resid = fmax(resid, s->solve_resid);
    }
    double lnz = s->sol.res.cm.lnz, fl = s->sol.res.cm.fl;
    int ord = s->sol.res.cm.method[s->sol.res.cm.selected].ordering;
    char label[64];
    snprintf(label, sizeof label, "%s d=%.0e %s", tag, s->prm.delta,
             strcmp(mode, "simplicial") ? "super" : "simpl");
    double fmed = bench_median(tf, R);
    double vals[10] = {s->p.n_mob, s->prm.delta, bench_median(ta, R), fmed, bench_median(ts, R),
                       bench_median(tc, R), lnz * 1e-6, fl / fmed * 1e-9, ord, resid};
    int valid = isfinite(resid) && resid < 1e-8;
    c->all_valid &= valid;
    sj_report_row(c->ch, label, vals, valid ? "VALID" : "INVALID", NULL);
    return SJ_OK;
}

/* Result of the PCG repeats of one start kind. */
typedef struct pcg_res {
    int status;           /* 0 measured, 1 n/a (no PCG path), 2 failed */
    double iters, solve_s, call_s;
    long fallbacks;
} pcg_res;

/* PCG with a cold (x = 0) or warm (x = xprev) start, R repeats; the last solution in x_out. */
static int run_pcg(ctx *c, sj_sim *s, int warm, const double *xprev, double *x_out, pcg_res *pr,
                   sj_status *st)
{
    int R = reps_of(c, s), nd = nd_of(s);
    double it[16], ts[16], tc[16];
    memset(pr, 0, sizeof *pr);
    snprintf(s->prm.solver, sizeof s->prm.solver, "pcg");
    sj_sim_derive(s);
    s->prm.pcg_force_tol = 0.0; /* this benchmark measures solves at the relative pcg_tol */
    long fb0 = s->n_fallback;
    for (int r = 0; r < R; r++) {
        if (warm) memcpy(s->x, xprev, (size_t)nd * sizeof(double));
        else memset(s->x, 0, (size_t)nd * sizeof(double));
        double t0 = sj_wtime();
        int rc = sj_sim_solve(s, st);
        tc[r] = sj_wtime() - t0;
        if (rc) {
            fprintf(stderr, "bench_solve: PCG solve failed: %s\n", st->msg);
            pr->status = 2;
            return SJ_OK;
        }
        if (s->solve_path != SJ_PATH_PCG && s->n_fallback == fb0) {
            pr->status = 1; /* "pcg" was answered by the direct solve: no PCG path yet */
            return SJ_OK;
        }
        it[r] = s->solve_iters;
        ts[r] = s->solve_seconds;
    }
    pr->iters = bench_median(it, R);
    pr->solve_s = bench_median(ts, R);
    pr->call_s = bench_median(tc, R);
    pr->fallbacks = s->n_fallback - fb0;
    memcpy(x_out, s->x, (size_t)nd * sizeof(double));
    return SJ_OK;
}

/* The residual |b - R x| / |b| of x with the assembled matrix of the last CHOLMOD solve. */
static double assembled_residual(const sj_sim *s, const double *b, const double *x)
{
    int nd = nd_of(s);
    double *y = malloc((size_t)nd * sizeof(double));
    if (!y) return NAN;
    sj_res_apply(&s->sol.res, x, y);
    double rr = 0.0, bb = 0.0;
    for (int k = 0; k < nd; k++) {
        rr += (b[k] - y[k]) * (b[k] - y[k]);
        bb += b[k] * b[k];
    }
    free(y);
    return bb > 0 ? sqrt(rr / bb) : sqrt(rr);
}

#if BENCH_HAVE_OP
/* Median (and, when mn is not NULL, minimum) seconds of one f(ctx, x, y) over 31 timed calls
 * after one warm-up. The minimum matters for the operator's two-thread apply: on the shared
 * 2-core machine a second thread whose core is busy with another job stalls a parallel region
 * for whole scheduler ticks (seen as ~8 ms applies), so the two-thread median measures the
 * neighbours as much as the code. */
static double time_fn(void (*f)(void *, const double *, double *), void *ctx, const double *x,
                      double *y, double *mn)
{
    enum { NA = 31 };
    double t[NA];
    f(ctx, x, y);
    for (int r = 0; r < NA; r++) {
        double a = sj_wtime();
        f(ctx, x, y);
        t[r] = sj_wtime() - a;
    }
    const double med = bench_median(t, NA); /* sorts t */
    if (mn) *mn = t[0];
    return med;
}

/* Operator row of one state and delta; s was just solved by CHOLMOD at this delta (s->sol.res and
 * s->w.b current, x_ch its solution). xprev: the warm start; do_pcg: also run PCG from here
 * (when sj_sim_solve's PCG path is missing), else those columns are NaN. */
static int bench_operator(ctx *c, sj_sim *s, const char *tag, const double *x_ch,
                          const double *xprev, int do_pcg)
{
    int nd = nd_of(s), nm = s->p.n_mob, wall = s->box.kind == SJ_GEOM_WALLS, R = reps_of(c, s);
    char label[64];
    snprintf(label, sizeof label, "%s d=%.0e", tag, s->prm.delta);
    sj_op op;
    memset(&op, 0, sizeof op);
    double *y1 = malloc((size_t)nd * sizeof(double)), *y2 = malloc((size_t)nd * sizeof(double));
    double *xr = malloc((size_t)nd * sizeof(double)), *xs = malloc((size_t)nd * sizeof(double));
    double *blocks = malloc((size_t)9 * (nm ? nm : 1) * sizeof(double));
    sj_bjacobi3 *P = sj_bjacobi3_alloc(nm, wall);
    sj_pcg_work *w = sj_pcg_work_alloc(nd);
    if (!y1 || !y2 || !xr || !xs || !blocks || !P || !w) return SJ_ERR_NOMEM;
    int T0 = omp_get_max_threads();
    double t0 = sj_wtime(), wdiag = 0.0;
    int rc = sj_op_build(&op, &s->p, &s->pl, s->prm.delta, s->prm.h_cut, wall, NULL);
    if (rc == SJ_OK) rc = sj_op_diag_blocks(&op, blocks, &wdiag, NULL);
    int bj = rc == SJ_OK ? sj_bjacobi3_build(P, blocks, wdiag, NULL) : SJ_ERR_INPUT;
    double setup = sj_wtime() - t0;
    double vals[16];
    for (int k = 0; k < 16; k++) vals[k] = NAN;
    vals[0] = nm;
    vals[1] = s->prm.delta;
    const char *status = "INVALID";
    if (rc == SJ_OK && bj == SJ_OK) {
        /* the operator against the assembled matrix of the same state and delta */
        uint64_t st[4];
        sj_rng_seed(st, 777);
        for (int k = 0; k < nd; k++) xr[k] = 2.0 * sj_rng_uniform(st) - 1.0;
        sj_op_apply(&op, xr, y1);
        sj_res_apply(&s->sol.res, xr, y2);
        double op_err = bench_rel_maxdiff(y1, y2, nd);
        double bytes = (double)sj_op_bytes_per_apply(&op);
        double ta1, ta2 = NAN, ta2min = NAN;
        ta1 = time_fn(sj_op_apply, &op, xr, y1, NULL);
        omp_set_num_threads(2);
        if (sj_op_set_threads(&op, 2, NULL) == SJ_OK) ta2 = time_fn(sj_op_apply, &op, xr, y1, &ta2min);
        int n_bnd2 = op.n_bnd; /* pairs computed twice with 2 partitions */
        omp_set_num_threads(T0);
        sj_op_set_threads(&op, T0, NULL);
        /* PCG, cold and warm, on the CHOLMOD path's right-hand side */
        sj_pcg_opts o = sj_pcg_defaults();
        o.tol = s->prm.pcg_tol;
        o.maxit = s->prm.pcg_maxit;
        double it[2] = {NAN, NAN}, ts[2] = {NAN, NAN}, vd[2] = {NAN, NAN}, res[2] = {NAN, NAN};
        int conv = 1;
        for (int warm = 0; warm < 2 && do_pcg; warm++) {
            double tt[16];
            sj_pcg_result pr;
            for (int r = 0; r < R; r++) {
                if (warm) memcpy(xs, xprev, (size_t)nd * sizeof(double));
                else memset(xs, 0, (size_t)nd * sizeof(double));
                double a = sj_wtime();
                sj_pcg_solve(&o, nd, sj_op_apply, &op, sj_bjacobi3_apply, P, s->w.b, xs, &pr, w);
                tt[r] = sj_wtime() - a;
            }
            conv &= pr.reason == SJ_PCG_CONVERGED;
            it[warm] = pr.iterations;
            ts[warm] = bench_median(tt, R);
            vd[warm] = bench_rel_maxdiff(xs, x_ch, nd);
            sj_res_apply(&s->sol.res, xs, y2);
            double rr = 0.0, bb = 0.0;
            for (int k = 0; k < nd; k++) {
                rr += (s->w.b[k] - y2[k]) * (s->w.b[k] - y2[k]);
                bb += s->w.b[k] * s->w.b[k];
            }
            res[warm] = sqrt(rr / bb);
        }
        /* the preconditioners side by side at the same tolerance: block-Jacobi (the generic
         * sj_pcg_solve) and Eisenstat-SSOR (solver/ssor.h) in the natural order, cold and warm,
         * one thread; then warm on 1 and 2 threads: the one-region block-Jacobi PCG of the
         * fast path (sj_pcg_solve_op) and Eisenstat-SSOR in the multicolour order, with the
         * Eisenstat apply's time (median of 31) in both orders */
        {
            sj_ssor S, M;
            memset(&S, 0, sizeof S);
            memset(&M, 0, sizeof M);
            double sv[SS_COLS];
            for (int k = 0; k < SS_COLS; k++) sv[k] = NAN;
            sv[0] = nm;
            sv[1] = s->prm.delta;
            int sok = 0;
            double a0 = sj_wtime();
            if (sj_ssor_build(&S, &op, blocks, wdiag, P, SJ_SSOR_NATURAL, NULL) == SJ_OK) {
                sv[10] = sj_wtime() - a0;
                sok = 1;
                for (int warm = 0; warm < 2; warm++) {
                    double tb[16], tq[16];
                    sj_pcg_result pb, pq;
                    for (int r = 0; r < R; r++) {
                        if (warm) memcpy(xs, xprev, (size_t)nd * sizeof(double));
                        else memset(xs, 0, (size_t)nd * sizeof(double));
                        double a = sj_wtime();
                        sj_pcg_solve(&o, nd, sj_op_apply, &op, sj_bjacobi3_apply, P, s->w.b, xs,
                                     &pb, w);
                        tb[r] = sj_wtime() - a;
                        if (warm) memcpy(xs, xprev, (size_t)nd * sizeof(double));
                        else memset(xs, 0, (size_t)nd * sizeof(double));
                        a = sj_wtime();
                        sj_ssor_solve(&S, &op, &o, s->w.b, xs, &pq, w);
                        tq[r] = sj_wtime() - a;
                    }
                    sok &= pb.reason == SJ_PCG_CONVERGED && pq.reason == SJ_PCG_CONVERGED &&
                           bench_rel_maxdiff(xs, x_ch, nd) < 1e-6;
                    sv[2 + 4 * warm] = pb.iterations;
                    sv[3 + 4 * warm] = bench_median(tb, R);
                    sv[4 + 4 * warm] = pq.iterations;
                    sv[5 + 4 * warm] = bench_median(tq, R);
                }
                sv[11] = time_fn(sj_ssor_eisenstat_apply, &S, xr, y1, NULL);
            }
            a0 = sj_wtime();
            if (sok && sj_ssor_build(&M, &op, blocks, wdiag, P, SJ_SSOR_COLOUR, NULL) == SJ_OK) {
                sv[12] = sj_wtime() - a0;
                sv[13] = M.ncol;
                for (int T = 1; T <= 2; T++) {
                    omp_set_num_threads(T);
                    sj_op_set_threads(&op, T, NULL);
                    double tb[16], tq[16];
                    sj_pcg_result pb, pq;
                    for (int r = 0; r < R; r++) {
                        memcpy(xs, xprev, (size_t)nd * sizeof(double));
                        double a = sj_wtime();
                        sj_pcg_solve_op(&o, &op, P, s->w.b, xs, &pb, w);
                        tb[r] = sj_wtime() - a;
                        memcpy(xs, xprev, (size_t)nd * sizeof(double));
                        a = sj_wtime();
                        sj_ssor_solve(&M, &op, &o, s->w.b, xs, &pq, w);
                        tq[r] = sj_wtime() - a;
                    }
                    sok &= pb.reason == SJ_PCG_CONVERGED && pq.reason == SJ_PCG_CONVERGED &&
                           bench_rel_maxdiff(xs, x_ch, nd) < 1e-6;
                    sv[14] = pq.iterations;
                    sv[14 + T] = bench_median(tq, R);
                    sv[16 + T] = bench_median(tb, R);
                    sv[18 + T] = time_fn(sj_ssor_eisenstat_apply, &M, xr, y1, NULL);
                }
                omp_set_num_threads(T0);
                sj_op_set_threads(&op, T0, NULL);
            } else {
                sok = 0;
            }
            c->all_valid &= sok;
            sj_report_row(c->ss, label, sv, sok ? "VALID" : "INVALID", NULL);
            sj_ssor_free(&S);
            sj_ssor_free(&M);
        }
        double v2[16] = {nm, s->prm.delta, bytes * 1e-6, ta1 * 1e6, ta2 * 1e6, ta2min * 1e6,
                         bytes / ta1 * 1e-9, op_err, setup, it[0], ts[0], it[1], ts[1],
                         fmax(vd[0], vd[1]), fmax(res[0], res[1]), (double)n_bnd2};
        memcpy(vals, v2, sizeof vals);
        int ok = op_err < 1e-12 && conv && (!do_pcg || fmax(res[0], res[1]) < 10.0 * o.tol);
        status = ok ? "VALID" : "INVALID";
    } else {
        fprintf(stderr, "bench_solve: %s: operator build failed (%d / %d)\n", label, rc, bj);
    }
    c->all_valid &= !strcmp(status, "VALID");
    sj_report_row(c->op, label, vals, status, NULL);
    sj_op_free(&op);
    sj_bjacobi3_free(&P);
    sj_pcg_work_free(&w);
    free(y1); free(y2); free(xr); free(xs); free(blocks);
    return SJ_OK;
}
#endif

/* One frozen state: its description row, then CHOLMOD and PCG rows per delta.
 * xprev[d]: the previous step's solution at bench_deltas[d] (warm starts). */
static int bench_state(ctx *c, sj_sim *s, const char *geo, const char *reg, double tile_err,
                       double **xprev, sj_status *st)
{
    const opts *o = c->o;
    int nd = nd_of(s), nm = s->p.n_mob, rc;
    char tag[48];
    snprintf(tag, sizeof tag, "%s %s N=%d", short_geo(geo), short_reg(reg), nm);
    sj_meas m0, mch, mpc;
    if (sj_meas_alloc(&m0, s->prm.n_bins, NULL) || sj_meas_alloc(&mch, s->prm.n_bins, NULL) ||
        sj_meas_alloc(&mpc, s->prm.n_bins, NULL))
        return SJ_ERR_NOMEM;
    sj_measure(s, &m0);
    int nlub = 0;
    for (int q = 0; q < s->pl.np; q++) nlub += s->pl.h[q] < s->prm.h_cut;
    double model_mb = (41.0 * nlub + 72.0 * nm) * 1e-6; /* solver/operator.h model, 1 thread */
    int tvalid = isfinite(tile_err) && tile_err < 1e-8;
    double sv[9] = {nm, nd, s->pl.np, nlub, m0.contacts_per_particle, m0.frictional_fraction,
                    s->strain, model_mb, tile_err};
    sj_report_row(c->st, tag, sv, tvalid ? "VALID" : "INVALID", NULL);
    c->all_valid &= tvalid;

    double *xch = malloc((size_t)nd * sizeof(double)), *bch = malloc((size_t)nd * sizeof(double));
    double *xpc[2] = {malloc((size_t)nd * sizeof(double)), malloc((size_t)nd * sizeof(double))};
    if (!xch || !bch || !xpc[0] || !xpc[1]) return SJ_ERR_NOMEM;
    double delta0 = s->prm.delta;
    for (int d = 0; d < BENCH_NDELTA; d++) {
        s->prm.delta = bench_deltas[d];
        if (nm <= o->simplicial_max && (rc = bench_cholmod(c, s, "simplicial", tag, st)))
            return rc;
        if ((rc = bench_cholmod(c, s, "supernodal", tag, st))) return rc;
        memcpy(xch, s->x, (size_t)nd * sizeof(double));
        memcpy(bch, s->w.b, (size_t)nd * sizeof(double));
        sj_measure(s, &mch);

        pcg_res pr[2];
        double dv[2] = {NAN, NAN}, dtau[2] = {NAN, NAN}, dP[2] = {NAN, NAN};
        for (int w = 0; w < 2; w++) {
            if (c->pcg_absent) { pr[w].status = 1; continue; }
            if ((rc = run_pcg(c, s, w, xprev[d], xpc[w], &pr[w], st))) return rc;
            if (pr[w].status == 1) { c->pcg_absent = 1; continue; }
            if (pr[w].status) continue;
            sj_measure(s, &mpc);
            dv[w] = bench_rel_maxdiff(xpc[w], xch, nd);
            dtau[w] = bench_rel(mpc.tau_layer, mch.tau_layer);
            dP[w] = bench_rel(mpc.P_mean, mch.P_mean);
        }
        double res[2] = {NAN, NAN};
        if (pr[0].status == 0 || pr[1].status == 0) {
            /* residuals against the assembled matrix: one more, untimed, CHOLMOD assembly of
             * this state (the PCG path need not keep s->sol.res current) */
            snprintf(s->prm.solver, sizeof s->prm.solver, "cholmod");
            sj_sim_derive(s);
            if ((rc = sj_sim_solve(s, st))) return rc;
            for (int w = 0; w < 2; w++)
                if (pr[w].status == 0) res[w] = assembled_residual(s, bch, xpc[w]);
        }
#if BENCH_HAVE_OP
        /* s->sol.res and s->w.b are those of the CHOLMOD path here; PCG is driven from the bench only
         * when sj_sim_solve has no PCG path */
        if ((rc = bench_operator(c, s, tag, xch, xprev[d], pr[0].status != 0))) return rc;
#endif
        for (int w = 0; w < 2; w++) {
            char label[64];
            snprintf(label, sizeof label, "%s d=%.0e %s", tag, s->prm.delta, w ? "warm" : "cold");
            const char *status;
            if (pr[w].status == 1) status = "n/a";
            else if (pr[w].status == 2) status = "INVALID";
            else {
                int ok = res[w] < 10.0 * s->prm.pcg_tol && dtau[w] < 1e-6 && dP[w] < 1e-6;
                status = !ok ? "INVALID" : (pr[w].fallbacks ? "VALID+FB" : "VALID");
            }
            if (pr[w].status != 1) c->all_valid &= strncmp(status, "VALID", 5) == 0;
            int m = pr[w].status == 0;
            double vals[11] = {nm, s->prm.delta, m ? pr[w].iters : NAN, m ? pr[w].solve_s : NAN,
                               m ? pr[w].call_s : NAN, m ? model_mb : NAN, dv[w], dtau[w], dP[w],
                               res[w], m ? (double)pr[w].fallbacks : NAN};
            sj_report_row(c->pc, label, vals, status, NULL);
        }
    }
    s->prm.delta = delta0;
    snprintf(s->prm.solver, sizeof s->prm.solver, "cholmod");
    sj_sim_derive(s);
    free(xch); free(bch); free(xpc[0]); free(xpc[1]);
    sj_meas_free(&m0); sj_meas_free(&mch); sj_meas_free(&mpc);
    return SJ_OK;
}

/* One case: prepare the base, then every requested N (base or tiling). */
static int bench_case(ctx *c, const char *geo, const char *reg, sj_status *st)
{
    const opts *o = c->o;
    const int n0 = 2000;
    sj_params prm;
    if (bench_case_params(&prm, geo, reg, n0)) return SJ_ERR_INPUT;
    sj_sim base;
    double *xprev[BENCH_NDELTA] = {NULL, NULL, NULL};
    double t0 = sj_wtime();
    int rc = bench_prepare(&base, &prm, o->prep_steps, xprev, st);
    if (rc) return rc;
    int walls = base.box.kind == SJ_GEOM_WALLS, nwb = base.p.n - base.p.n_mob;
    printf("# %s %s: base N=%d sheared %lld steps to strain %.4f (phi %.4f) in %.1f s\n", geo,
           reg, n0, base.step, base.strain, sj_sim_phi(&base), sj_wtime() - t0);
    fflush(stdout);
    double *xbase = malloc((size_t)nd_of(&base) * sizeof(double));
    if (!xbase) return SJ_ERR_NOMEM;
    memcpy(xbase, base.x, (size_t)nd_of(&base) * sizeof(double)); /* solved at delta 1e-3 */
    for (int u = 0; u < o->nn; u++) {
        int N = o->ns[u], T = N / n0, mx, my;
        if (T < 1 || T * n0 != N) {
            fprintf(stderr, "bench_solve: N = %d is not a multiple of %d, skipped\n", N, n0);
            continue;
        }
        if (T == 1) {
            if ((rc = bench_state(c, &base, geo, reg, 0.0, xprev, st))) return rc;
            continue;
        }
        bench_tiling_of(T, walls, &mx, &my);
        sj_sim big;
        if ((rc = bench_tile(&base, mx, my, &big, st))) return rc;
        double *xt[BENCH_NDELTA];
        for (int d = 0; d < BENCH_NDELTA; d++)
            if (!(xt[d] = bench_tile_vector(&big, base.p.n_mob, nwb, xprev[d]))) return SJ_ERR_NOMEM;
        double *xref = bench_tile_vector(&big, base.p.n_mob, nwb, xbase);
        if (!xref) return SJ_ERR_NOMEM;
        /* the tiled solution must be the periodic copy of the base one */
        snprintf(big.prm.solver, sizeof big.prm.solver, "cholmod");
        sj_sim_derive(&big);
        big.prm.delta = BENCH_PREP_DELTA;
        t0 = sj_wtime();
        if ((rc = sj_sim_solve(&big, st))) return rc;
        double terr = bench_rel_maxdiff(big.x, xref, nd_of(&big));
        printf("# %s %s: N=%d = %d x %d tiling, first solve %.1f s, tiling error %.2e\n", geo,
               reg, N, mx, my, sj_wtime() - t0, terr);
        fflush(stdout);
        rc = bench_state(c, &big, geo, reg, terr, xt, st);
        for (int d = 0; d < BENCH_NDELTA; d++) free(xt[d]);
        free(xref);
        sj_sim_free(&big);
        if (rc) return rc;
    }
    free(xbase);
    for (int d = 0; d < BENCH_NDELTA; d++) free(xprev[d]);
    sj_sim_free(&base);
    return SJ_OK;
}

int main(int argc, char **argv)
{
    opts o = {.quick = 0, .reps = 0, .prep_steps = 0, .simplicial_max = 20000, .nn = 0,
              .geometry = NULL, .regime = NULL, .json = NULL};
    for (int k = 1; k < argc; k++) {
        const char *a = argv[k], *v = k + 1 < argc ? argv[k + 1] : NULL;
        if (!strcmp(a, "--quick")) o.quick = 1;
        else if (!strcmp(a, "--full")) o.quick = 0;
        else if (v && !strcmp(a, "--reps")) { o.reps = atoi(v); k++; }
        else if (v && !strcmp(a, "--prep-steps")) { o.prep_steps = atoi(v); k++; }
        else if (v && !strcmp(a, "--simplicial-max")) { o.simplicial_max = atoi(v); k++; }
        else if (v && !strcmp(a, "--n")) { o.nn = bench_parse_list(v, o.ns, 8); k++; }
        else if (v && !strcmp(a, "--geometry")) { o.geometry = v; k++; }
        else if (v && !strcmp(a, "--regime")) { o.regime = v; k++; }
        else if (v && !strcmp(a, "--json")) { o.json = v; k++; }
        else {
            fprintf(stderr, "usage: %s [--quick|--full] [--n N1,N2,..] [--reps R] "
                            "[--prep-steps K] [--geometry G] [--regime R] [--simplicial-max N] "
                            "[--json PATH]\n", argv[0]);
            return 2;
        }
    }
    if (!o.nn) {
        o.ns[0] = 2000; o.nn = 1;
        if (!o.quick) { o.ns[1] = 20000; o.ns[2] = 200000; o.nn = 3; }
    }
    if (o.reps <= 0) o.reps = o.quick ? 3 : 5;
    if (o.reps > 16) o.reps = 16;
    if (o.prep_steps <= 0) o.prep_steps = o.quick ? 150 : 300;
    if (!o.json) o.json = bench_json_path();
    bench_banner(stdout, "bench_solve", o.reps);

    const char *scol[9] = {"N", "n_dof", "pairs", "lub_pairs", "contacts_pp", "frict_frac",
                           "strain", "model_MB_apply", "tile_err"};
    const char *ccol[10] = {"N", "delta", "analyze_s", "factor_s", "solve_s", "call_s",
                            "nnzL_M", "factor_GFLOP_s", "ordering", "resid"};
    const char *pcol[11] = {"N", "delta", "iters", "solve_s", "call_s", "model_MB_apply",
                            "vel_diff", "tau_diff", "P_diff", "resid", "fallbacks"};
    ctx c = {.st = sj_report_new("solve_state", 9, scol),
             .ch = sj_report_new("solve_cholmod", 10, ccol),
             .pc = sj_report_new("solve_pcg", 11, pcol), .o = &o, .pcg_absent = 0,
             .all_valid = 1};
    const char *ocol[16] = {"N", "delta", "MB_apply", "apply_us_1t", "apply_us_2t",
                            "apply_us_2t_min", "GB_s_1t", "op_err", "setup_s", "cold_iters",
                            "cold_s", "warm_iters", "warm_s", "vel_diff", "resid",
                            "bnd_pairs_2t"};
    c.op = sj_report_new("solve_op", 16, ocol);
    const char *sscol[SS_COLS] = {"N", "delta", "bj_cold_it", "bj_cold_s", "ssor_cold_it",
                                  "ssor_cold_s", "bj_warm_it", "bj_warm_s", "ssor_warm_it",
                                  "ssor_warm_s", "ssor_build_s", "ssor_apply_s", "mc_build_s",
                                  "mc_colours", "mc_warm_it", "mc_warm_s_1t", "mc_warm_s_2t",
                                  "bjop_warm_s_1t", "bjop_warm_s_2t", "mc_apply_s_1t",
                                  "mc_apply_s_2t"};
    c.ss = sj_report_new("solve_ssor", SS_COLS, sscol);
    if (!c.st || !c.ch || !c.pc || !c.op) return 1;
    const char *geos[2] = {"lees_edwards", "walls"}, *regs[2] = {"frictionless", "frictional"};
    sj_status st = SJ_STATUS_INIT;
    int failed = 0;
    for (int g = 0; g < 2; g++)
        for (int r = 0; r < 2; r++) {
            if (o.geometry && strcmp(o.geometry, geos[g])) continue;
            if (o.regime && strcmp(o.regime, regs[r])) continue;
            int rc = bench_case(&c, geos[g], regs[r], &st);
            if (rc) {
                fprintf(stderr, "bench_solve: %s %s: %s\n", geos[g], regs[r], st.msg);
                failed = 1;
            }
        }
    sj_report_print(c.st, stdout);
    sj_report_print(c.ch, stdout);
    printf("# ordering: CHOLMOD method (2 AMD, 3 METIS, 4 NESDIS); factor GFLOP/s from CHOLMOD's "
           "flop count of the simplicial LL' factorisation; simplicial rows only up to N = %d "
           "(--simplicial-max: slower than supernodal from N ~ 10^4 on)\n", o.simplicial_max);
#if BENCH_HAVE_OP
    sj_report_print(c.op, stdout);
    sj_report_print(c.ss, stdout);
    printf("# solve_ssor: block-Jacobi (sj_pcg_solve on the matrix-free operator) and "
           "Eisenstat-SSOR in the natural order (sj_ssor_solve; ssor_build_s: its blocks, once; "
           "ssor_apply_s: one Eisenstat apply) at pcg_tol, cold and warm, medians of the "
           "repeats, one thread; mc_*: the multicolour order (build with the colouring, colours, "
           "warm iterations, warm solve and apply on 1 / 2 threads) beside the fast path's "
           "one-region block-Jacobi PCG (bjop_*, warm, 1 / 2 threads)\n");
    printf("# solve_op: the matrix-free operator (dispatch: %s) against the assembled matrix "
           "(op_err), its byte model and apply time (median of 31) on 1 / 2 threads (and the "
           "2-thread minimum: ~8 ms medians are scheduler stalls, the other core busy), PCG "
           "driven from the bench only without sj_sim_solve's PCG path; setup_s = operator "
           "build + block inverses\n",
           sj_dispatch_name());
#endif
    sj_report_print(c.pc, stdout);
    if (c.pcg_absent)
        printf("# PCG rows n/a: sj_sim_solve answered solver = pcg with the CHOLMOD path (the "
               "matrix-free PCG path is not in this build)\n");
    sj_params dflt;
    sj_params_defaults(&dflt);
    printf("# PCG: pcg_tol = %g (relative residual, the parameter default), pcg_maxit = %d; "
           "model_MB_apply: the lean operator's byte model, not a measurement\n", dflt.pcg_tol,
           dflt.pcg_maxit);
    int wr = sj_report_append_json(c.st, o.json, NULL) | sj_report_append_json(c.ch, o.json, NULL) |
             sj_report_append_json(c.pc, o.json, NULL);
#if BENCH_HAVE_OP
    wr |= sj_report_append_json(c.op, o.json, NULL) | sj_report_append_json(c.ss, o.json, NULL);
#endif
    if (wr) fprintf(stderr, "bench_solve: cannot write %s\n", o.json);
    else printf("# appended to %s\n", o.json);
    sj_report_free(&c.st);
    sj_report_free(&c.ch);
    sj_report_free(&c.pc);
    sj_report_free(&c.op);
    sj_report_free(&c.ss);
    return failed || !c.all_valid ? 1 : 0;
}
