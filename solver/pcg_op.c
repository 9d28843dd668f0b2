/* One-region block-Jacobi PCG on the matrix-free resistance operator (see solver/pcg_op.h). */
#include "solver/pcg_op.h"

#include <math.h>
#include <omp.h>
#include <string.h>

#include "solver/pcg_blocks.h"

/* Outcome of a CG cycle. */
enum { CYC_CONVERGED, CYC_MAXIT, CYC_NAN, CYC_INDEF_A, CYC_INDEF_M };

/* sum_e a[e] b[e] over [e0, e1) in 8 independent lanes (the chains of one accumulator would
 * make the loop latency-bound), added in a fixed order. */
static inline double dot8(const double *restrict a, const double *restrict b, size_t e0,
                          size_t e1)
{
    double acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    size_t e = e0;
    for (; e + 8 <= e1; e += 8)
        for (int l = 0; l < 8; l++) acc[l] += a[e + l] * b[e + l];
    double t = 0.0;
    for (; e < e1; e++) t += a[e] * b[e];
    return (((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]))) + t;
}

/* CG iterations from (x, r, z, p, rz) until the recurrence residual is below tol or a failure;
 * one parallel region of nt threads. */
static int cycle(const sj_pcg_opts *o, const sj_op *op, const sj_bjacobi3 *P, int nt,
                 double bnorm, double *x, double *r, double *z, double *p, double *q,
                 double *rz_io, int *it_io, sj_pcg_result *res)
{
    sj_padded ppq[SJ_PCG_MAX_THREADS], prr[SJ_PCG_MAX_THREADS], prz[SJ_PCG_MAX_THREADS],
        prm[SJ_PCG_MAX_THREADS];
    /* the per-body test (solver/pcg.h force_bound): max_k |r_k|^2 against its bound squared */
    const int body = o->force_bound > 0.0;
    const double fb2 = o->force_bound * o->force_bound;
    const int nb = P->nb, tail = P->tail, n = P->n;
    const double *restrict inv = P->inv;
    int why = CYC_CONVERGED;
#pragma omp parallel num_threads(nt)
    {
        const int me = omp_get_thread_num(), nth = omp_get_num_threads();
        /* own rows: with one partition per thread and no top-wall row (the apply's only
         * serial part), a thread's vector blocks are its partition's rows, complete after its
         * own part of the apply, so p.q needs no barrier before it (three barriers per
         * iteration instead of five) */
        const int own = op->nt == nth && nth > 1 && op->np >= op->par_min && !op->wall_dof;
        const int b0 = own ? op->prow[me] : (int)((long)nb * me / nth);
        const int b1 = own ? op->prow[me + 1] : (int)((long)nb * (me + 1) / nth);
        const int last = me == nth - 1; /* owns the tail (the top-wall unknown) */
        double rz = *rz_io;
        int it = *it_io, my_why = CYC_CONVERGED;
        for (;;) {
            if (own) sj_op_apply_partition(op, me, p, q);
            else sj_op_apply_team(op, p, q);
            double a = dot8(p, q, 3 * (size_t)b0, 3 * (size_t)b1);
            if (last && tail) a += p[n - 1] * q[n - 1];
            ppq[me].v[0] = a;
#pragma omp barrier
            const double pq = sj_partials_sum(ppq, nth);
            if (!isfinite(pq)) { my_why = CYC_NAN; break; }
            if (pq <= 0.0) { my_why = CYC_INDEF_A; break; }
            const double alpha = rz / pq;
            double arr, arz, arm;
            sj_update_bj3_range(b0, b1, alpha, inv, p, q, x, r, z, &arr, &arz, &arm);
            if (last && tail) {
                x[n - 1] += alpha * p[n - 1];
                r[n - 1] -= alpha * q[n - 1];
                z[n - 1] = P->tail_inv * r[n - 1];
                arr += r[n - 1] * r[n - 1];
                arz += r[n - 1] * z[n - 1];
            }
            prr[me].v[0] = arr;
            prz[me].v[0] = arz;
            prm[me].v[0] = arm;
#pragma omp barrier
            const double rr = sj_partials_sum(prr, nth), rz_new = sj_partials_sum(prz, nth);
            double rm2 = 0.0;
            for (int t = 0; t < nth; t++) rm2 = fmax(rm2, prm[t].v[0]);
            it++;
            const double rec = sqrt(rr) / bnorm;
            if (me == 0) {
                res->iterations = it;
                res->applies_A++;
                res->applies_M++;
                res->relres_rec = rec;
                if (o->hist && it < o->hist_cap) {
                    o->hist[it] = rec;
                    if (it + 1 > res->hist_len) res->hist_len = it + 1;
                }
            }
            if (!isfinite(rr)) { my_why = CYC_NAN; break; }
            /* the tail was written by the last thread before the barrier */
            if (body ? rm2 < fb2 && (!tail || fabs(r[n - 1]) < o->tail_bound) : rec < o->tol) {
                my_why = CYC_CONVERGED;
                break;
            }
            if (it >= o->maxit) { my_why = CYC_MAXIT; break; }
            if (!isfinite(rz_new)) { my_why = CYC_NAN; break; }
            if (rz_new <= 0.0) { my_why = CYC_INDEF_M; break; }
            const double beta = rz_new / rz;
            for (size_t e = 3 * (size_t)b0; e < 3 * (size_t)b1; e++) p[e] = z[e] + beta * p[e];
            if (last && tail) p[n - 1] = z[n - 1] + beta * p[n - 1];
            rz = rz_new;
#pragma omp barrier
        }
        /* every thread left at the same point with the same outcome */
        if (me == 0) {
            why = my_why;
            *rz_io = rz;
            *it_io = it;
        }
    }
    return why;
}

static double dot(int n, const double *a, const double *b)
{
    double s = 0.0;
    for (int k = 0; k < n; k++) s += a[k] * b[k];
    return s;
}

/* r = b - R x into w->r; returns |r| / |b|. */
static double true_relres(const sj_op *op, const double *b, const double *x, double bnorm,
                          sj_pcg_work *w, sj_pcg_result *res)
{
    const int n = op->n_dof;
    sj_op_apply((void *)op, x, w->q);
    res->applies_A++;
    for (int k = 0; k < n; k++) w->r[k] = b[k] - w->q[k];
    return sqrt(dot(n, w->r, w->r)) / bnorm;
}

static sj_pcg_reason finish(sj_pcg_result *res, sj_pcg_reason why)
{
    res->reason = why;
    return why;
}

sj_pcg_reason sj_pcg_solve_op(const sj_pcg_opts *o, const sj_op *op, const sj_bjacobi3 *P,
                              const double *b, double *x, sj_pcg_result *res, sj_pcg_work *w)
{
    if (!res) return SJ_PCG_BADARG;
    memset(res, 0, sizeof *res);
    res->relres = res->relres0 = res->relres_rec = NAN;
    if (!o || !op || !P || !b || !x || !w || P->n != op->n_dof || w->n < op->n_dof ||
        !(o->tol > 0.0) || o->maxit < 0 || !sj_pcg_body_test_ok(o, op->n_dof))
        return finish(res, SJ_PCG_BADARG);
    const int n = op->n_dof;
    const double bnorm = sqrt(dot(n, b, b));
    res->bnorm = bnorm;
    if (!isfinite(bnorm)) return finish(res, SJ_PCG_NAN);
    if (bnorm == 0.0) {
        memset(x, 0, (size_t)n * sizeof *x);
        res->relres = res->relres0 = res->relres_rec = 0.0;
        if (o->hist && o->hist_cap > 0) { o->hist[0] = 0.0; res->hist_len = 1; }
        return finish(res, SJ_PCG_CONVERGED);
    }
    int nt = omp_get_max_threads();
    if (nt > SJ_PCG_MAX_THREADS) nt = SJ_PCG_MAX_THREADS;
    if (n < SJ_PCG_PAR_MIN && op->np < op->par_min) nt = 1;
    double *r = w->r, *z = w->z, *p = w->p, *q = w->q;
    int it = 0;
    for (int entry = 0;; entry++) {
        const double rel = true_relres(op, b, x, bnorm, w, res);
        if (!isfinite(rel)) return finish(res, SJ_PCG_NAN);
        res->relres = rel;
        if (entry == 0) {
            res->relres0 = rel;
            res->relres_rec = rel;
        }
        if (o->hist && it < o->hist_cap) {
            o->hist[it] = rel;
            if (it + 1 > res->hist_len) res->hist_len = it + 1;
        }
        if (sj_pcg_met(o, n, w->r, rel)) return finish(res, SJ_PCG_CONVERGED);
        if (entry > 0) {
            if (res->restarts >= o->max_restarts) return finish(res, SJ_PCG_BREAKDOWN);
            res->restarts++;
        }
        if (it >= o->maxit) return finish(res, SJ_PCG_MAXIT);
        sj_bjacobi3_apply((void *)P, r, z);
        res->applies_M++;
        double rz = dot(n, r, z);
        if (!isfinite(rz)) return finish(res, SJ_PCG_NAN);
        if (rz <= 0.0) return finish(res, SJ_PCG_INDEFINITE_M);
        memcpy(p, z, (size_t)n * sizeof *p);
        const int why = cycle(o, op, P, nt, bnorm, x, r, z, p, q, &rz, &it, res);
        if (why == CYC_CONVERGED) continue; /* -> the true-residual check */
        if (why == CYC_NAN) return finish(res, SJ_PCG_NAN);
        res->relres = true_relres(op, b, x, bnorm, w, res);
        if (!isfinite(res->relres)) return finish(res, SJ_PCG_NAN);
        if (why == CYC_MAXIT) {
            const int ok = sj_pcg_met(o, n, w->r, res->relres);
            return finish(res, ok ? SJ_PCG_CONVERGED : SJ_PCG_MAXIT);
        }
        return finish(res, why == CYC_INDEF_A ? SJ_PCG_INDEFINITE_A : SJ_PCG_INDEFINITE_M);
    }
}
