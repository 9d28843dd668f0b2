/* SSOR and Eisenstat-SSOR CG for the resistance operator (see solver/ssor.h). */
#include "solver/ssor.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "kernels/lubrication.h"
#include "solver/pcg_blocks.h"

/* ---- build ---------------------------------------------------------------------------------- */

static int grow(sj_ssor *S, int nm, int n, int np, int nc)
{
    if (nm + 1 > S->cap_nm) {
        free(S->crowp); free(S->cfill); free(S->u); free(S->Dpk.inv);
        int c = nm + nm / 4 + 16;
        S->crowp = malloc((size_t)(c + 1) * sizeof(int));
        S->cfill = malloc((size_t)(c + 1) * sizeof(int));
        S->u = malloc((size_t)3 * c * sizeof(double));
        S->Dpk.inv = malloc((size_t)6 * c * sizeof(double));
        S->cap_nm = (S->crowp && S->cfill && S->u && S->Dpk.inv) ? c : 0;
        if (!S->cap_nm) return SJ_ERR_NOMEM;
    }
    if (n > S->cap_n) {
        free(S->acc); free(S->t); free(S->s); free(S->bh); free(S->yh);
        int c = n + n / 4 + 16;
        S->acc = malloc((size_t)c * sizeof(double));
        S->t = malloc((size_t)c * sizeof(double));
        S->s = malloc((size_t)c * sizeof(double));
        S->bh = malloc((size_t)c * sizeof(double));
        S->yh = malloc((size_t)c * sizeof(double));
        S->cap_n = (S->acc && S->t && S->s && S->bh && S->yh) ? c : 0;
        if (!S->cap_n) return SJ_ERR_NOMEM;
    }
    if (np > S->cap) {
        free(S->B);
        int c = np + np / 4 + 64;
        S->B = malloc((size_t)9 * c * sizeof(double));
        S->cap = S->B ? c : 0;
        if (!S->cap) return SJ_ERR_NOMEM;
    }
    if (nc > S->cap_c) {
        free(S->ccol); free(S->cB); free(S->tmp_r); free(S->tmp_c); free(S->tmp_B);
        int c = nc + nc / 4 + 64;
        S->ccol = malloc((size_t)c * sizeof(int));
        S->cB = malloc((size_t)9 * c * sizeof(double));
        S->tmp_r = malloc((size_t)c * sizeof(int));
        S->tmp_c = malloc((size_t)c * sizeof(int));
        S->tmp_B = malloc((size_t)9 * c * sizeof(double));
        S->cap_c = (S->ccol && S->cB && S->tmp_r && S->tmp_c && S->tmp_B) ? c : 0;
        if (!S->cap_c) return SJ_ERR_NOMEM;
    }
    return SJ_OK;
}

/* Block (i, j) of a pair of coefficients c and unit vector n from i to j: the coupling of i's
 * force and torque to j's velocity and spin in kernels/lubrication.c sj_lub_pair_apply_ref
 * (t = (-ny, nx)):
 *   [ -(xa nx nx + ya tx tx)  -(xa nx ny + ya tx ty)  -b2 tx ]
 *   [ -(xa ny nx + ya ty tx)  -(xa ny ny + ya ty ty)  -b2 ty ]
 *   [   b1 tx                   b1 ty                   c12  ]                              */
static inline void offdiag(const sj_lub_coef *c, double nx, double ny, double *B)
{
    const double tx = -ny, ty = nx;
    B[0] = -(c->xa * nx * nx + c->ya * tx * tx);
    B[1] = -(c->xa * nx * ny + c->ya * tx * ty);
    B[2] = -c->b2 * tx;
    B[3] = B[1];
    B[4] = -(c->xa * ny * ny + c->ya * ty * ty);
    B[5] = -c->b2 * ty;
    B[6] = c->b1 * tx;
    B[7] = c->b1 * ty;
    B[8] = c->c12;
}

/* A block between mobile i and partner j off the stream (a contact block, or a wall pair):
 * -1 a fixed wall (diagonal only), -2 the top wall (its column into u), else a mobile partner
 * (into the contact list, lower index first). */
static void add_other(sj_ssor *S, const sj_lub_coef *c, double nx, double ny, int i, int j)
{
    if (j == -1) return;
    double B[9];
    offdiag(c, nx, ny, B);
    if (j == -2) { /* the wall unknown moves the top-wall particle up: the vy_j column */
        for (int a = 0; a < 3; a++) S->u[3 * (size_t)i + a] += B[3 * a + 1];
        return;
    }
    const int k = S->nc++;
    S->tmp_r[k] = i < j ? i : j;
    S->tmp_c[k] = i < j ? j : i;
    double *Bk = S->tmp_B + 9 * (size_t)k;
    for (int a = 0; a < 3; a++) /* block (lo, hi): the transpose when i is the higher index */
        for (int b = 0; b < 3; b++) Bk[3 * a + b] = i < j ? B[3 * a + b] : B[3 * b + a];
}

int sj_ssor_build(sj_ssor *S, const sj_op *op, const double *D, double wall_diag,
                  const sj_bjacobi3 *P, sj_status *st)
{
    const int nm = op->n_mob, n = op->n_dof, np = op->np;
    if (!P || P->nb != nm || P->tail != op->wall_dof || (!D && nm > 0))
        return sj_fail(st, SJ_ERR_INPUT, "sj_ssor_build: the diagonal blocks do not match the "
                       "operator (%d particles)", nm);
    if (grow(S, nm, n, np > 0 ? np : 1, op->nc > 0 ? op->nc : 1))
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the SSOR blocks (%d pairs)", np);
    S->nm = nm;
    S->n = n;
    S->wall = op->wall_dof;
    S->np = np;
    S->rowp = op->rowp;
    S->col = op->j;
    S->Dinv = P;
    S->Dw = wall_diag;
    /* D packed symmetric (00, 01, 02, 11, 12, 22) */
    S->Dpk.nb = nm;
    S->Dpk.tail = op->wall_dof;
    S->Dpk.n = n;
    S->Dpk.tail_inv = wall_diag;
    S->Dpk.bad_block = -1;
    for (int r = 0; r < nm; r++) {
        const double *Dr = D + 9 * (size_t)r;
        double *q = S->Dpk.inv + 6 * (size_t)r;
        q[0] = Dr[0]; q[1] = Dr[1]; q[2] = Dr[2]; q[3] = Dr[4]; q[4] = Dr[5]; q[5] = Dr[8];
    }
    /* the stream's mobile-mobile pairs, in stream order (a CSR by i already) */
    for (int p = 0; p < np; p++) {
        sj_lub_coef c;
        sj_op_pair_coef(op, p, &c);
        offdiag(&c, op->nx[p], op->ny[p], S->B + 9 * (size_t)p);
    }
    memset(S->u, 0, (size_t)3 * nm * sizeof(double));
    S->nc = 0;
    for (int p = np; p < np + op->nw; p++) {
        sj_lub_coef c;
        sj_op_pair_coef(op, p, &c);
        add_other(S, &c, op->nx[p], op->ny[p], op->i[p], op->j[p]);
    }
    for (int e = 0; e < op->nc; e++)
        add_other(S, &op->ccoef[e], op->cnx[e], op->cny[e], op->ci[e], op->cj[e]);
    /* the contact blocks: CSR by the lower index, list order within a row */
    memset(S->crowp, 0, (size_t)(nm + 1) * sizeof(int));
    for (int k = 0; k < S->nc; k++) S->crowp[S->tmp_r[k] + 1]++;
    for (int r = 0; r < nm; r++) S->crowp[r + 1] += S->crowp[r];
    memcpy(S->cfill, S->crowp, (size_t)(nm + 1) * sizeof(int));
    for (int k = 0; k < S->nc; k++) {
        const int q = S->cfill[S->tmp_r[k]]++;
        S->ccol[q] = S->tmp_c[k];
        memcpy(S->cB + 9 * (size_t)q, S->tmp_B + 9 * (size_t)k, 9 * sizeof(double));
    }
    return SJ_OK;
}

void sj_ssor_free(sj_ssor *S)
{
    free(S->B); free(S->crowp); free(S->ccol); free(S->cfill); free(S->cB); free(S->u);
    free(S->Dpk.inv);
    free(S->acc); free(S->t); free(S->s); free(S->bh); free(S->yh);
    free(S->tmp_r); free(S->tmp_c); free(S->tmp_B);
    memset(S, 0, sizeof *S);
}

/* ---- sweeps --------------------------------------------------------------------------------- */

/* acc_c += B^T w for the blocks [k0, k1) of a row. */
static inline void scatter_t(const double *restrict Bs, const int32_t *restrict col, int k0,
                             int k1, const double *w, double *restrict acc)
{
    for (int k = k0; k < k1; k++) {
        const double *B = Bs + 9 * (size_t)k;
        double *ac = acc + 3 * (size_t)col[k];
        ac[0] += B[0] * w[0] + B[3] * w[1] + B[6] * w[2];
        ac[1] += B[1] * w[0] + B[4] * w[1] + B[7] * w[2];
        ac[2] += B[2] * w[0] + B[5] * w[1] + B[8] * w[2];
    }
}

/* s -= B t_c for the blocks [k0, k1) of a row. */
static inline void gather(const double *restrict Bs, const int32_t *restrict col, int k0, int k1,
                          const double *restrict t, double *s)
{
    for (int k = k0; k < k1; k++) {
        const double *B = Bs + 9 * (size_t)k, *tc = t + 3 * (size_t)col[k];
        s[0] -= B[0] * tc[0] + B[1] * tc[1] + B[2] * tc[2];
        s[1] -= B[3] * tc[0] + B[4] * tc[1] + B[5] * tc[2];
        s[2] -= B[6] * tc[0] + B[7] * tc[1] + B[8] * tc[2];
    }
}

/* w = Lt^-1 v, and with add != NULL w += add after (the Eisenstat sum). */
static void forward(sj_ssor *S, const double *restrict v, double *restrict w,
                    const double *restrict add)
{
    const int nm = S->nm;
    double *restrict acc = S->acc;
    const double *restrict inv = S->Dinv->inv;
    const int32_t *ccol = (const int32_t *)S->ccol;
    memset(acc, 0, (size_t)3 * nm * sizeof(double));
    double uw = 0.0;
    for (int r = 0; r < nm; r++) {
        const double s[3] = {v[3 * r] - acc[3 * r], v[3 * r + 1] - acc[3 * r + 1],
                             v[3 * r + 2] - acc[3 * r + 2]};
        double wr[3];
        sj_sym3(inv + 6 * (size_t)r, s, wr);
        scatter_t(S->B, S->col, S->rowp[r], S->rowp[r + 1], wr, acc);
        if (S->nc) scatter_t(S->cB, ccol, S->crowp[r], S->crowp[r + 1], wr, acc);
        if (S->wall) {
            const double *u = S->u + 3 * (size_t)r;
            uw += u[0] * wr[0] + u[1] * wr[1] + u[2] * wr[2];
        }
        for (int a = 0; a < 3; a++) w[3 * r + a] = add ? wr[a] + add[3 * r + a] : wr[a];
    }
    if (S->wall) {
        const double ww = (v[3 * nm] - uw) / S->Dw;
        w[3 * nm] = add ? ww + add[3 * nm] : ww;
    }
}

/* t = Lt^-T v, and with dres != NULL dres = v - D t as well (the Eisenstat middle term). */
static void backward(const sj_ssor *S, const double *restrict v, double *restrict t,
                     double *restrict dres)
{
    const int nm = S->nm;
    const double *restrict inv = S->Dinv->inv, *restrict Dp = S->Dpk.inv;
    const int32_t *ccol = (const int32_t *)S->ccol;
    const double tw = S->wall ? v[3 * nm] / S->Dw : 0.0;
    if (S->wall) {
        t[3 * nm] = tw;
        if (dres) dres[3 * nm] = v[3 * nm] - S->Dw * tw;
    }
    for (int r = nm - 1; r >= 0; r--) {
        double s[3] = {v[3 * r], v[3 * r + 1], v[3 * r + 2]};
        gather(S->B, S->col, S->rowp[r], S->rowp[r + 1], t, s);
        if (S->nc) gather(S->cB, ccol, S->crowp[r], S->crowp[r + 1], t, s);
        if (S->wall) {
            const double *u = S->u + 3 * (size_t)r;
            s[0] -= u[0] * tw;
            s[1] -= u[1] * tw;
            s[2] -= u[2] * tw;
        }
        double *tr = t + 3 * (size_t)r;
        sj_sym3(inv + 6 * (size_t)r, s, tr);
        if (dres) {
            double d[3];
            sj_sym3(Dp + 6 * (size_t)r, tr, d);
            for (int a = 0; a < 3; a++) dres[3 * r + a] = v[3 * r + a] - d[a];
        }
    }
}

void sj_ssor_forward(sj_ssor *S, const double *v, double *w) { forward(S, v, w, NULL); }
void sj_ssor_backward(const sj_ssor *S, const double *v, double *t) { backward(S, v, t, NULL); }

void sj_ssor_upper_mul(const sj_ssor *S, const double *restrict x, double *restrict y)
{
    sj_bjacobi3_apply((void *)&S->Dpk, x, y); /* D x */
    const double xw = S->wall ? x[3 * S->nm] : 0.0;
    const int32_t *ccol = (const int32_t *)S->ccol;
    for (int r = 0; r < S->nm; r++) {
        double s[3] = {0.0, 0.0, 0.0};
        gather(S->B, S->col, S->rowp[r], S->rowp[r + 1], x, s);
        if (S->nc) gather(S->cB, ccol, S->crowp[r], S->crowp[r + 1], x, s);
        for (int a = 0; a < 3; a++) y[3 * r + a] -= s[a] - S->u[3 * (size_t)r + a] * xw;
    }
}

void sj_ssor_dmul(void *ctx, const double *r, double *z)
{
    sj_bjacobi3_apply(&((sj_ssor *)ctx)->Dpk, r, z);
}

void sj_ssor_eisenstat_apply(void *ctx, const double *v, double *y)
{
    sj_ssor *S = ctx;
    backward(S, v, S->t, S->s); /* t = Lt^-T v, s = v - D t */
    forward(S, S->s, y, S->t);  /* y = Lt^-1 s + t */
}

void sj_ssor_apply_ref(void *ctx, const double *r, double *z)
{
    sj_ssor *S = ctx;
    sj_ssor_forward(S, r, S->t);
    sj_ssor_dmul(S, S->t, S->s);
    sj_ssor_backward(S, S->s, z);
}

/* ---- solve ---------------------------------------------------------------------------------- */

static double norm2(int n, const double *v)
{
    double s = 0.0;
    for (int k = 0; k < n; k++) s += v[k] * v[k];
    return sqrt(s);
}

sj_pcg_reason sj_ssor_solve(sj_ssor *S, const sj_op *op, const sj_pcg_opts *o, const double *b,
                            double *x, sj_pcg_result *res, sj_pcg_work *w)
{
    const int n = S->n;
    memset(res, 0, sizeof *res);
    if (!o || !b || !x || !w || w->n < n || n != op->n_dof || !(o->tol > 0.0)) {
        res->reason = SJ_PCG_BADARG;
        return res->reason;
    }
    const double bn = norm2(n, b);
    res->bnorm = bn;
    if (bn == 0.0) {
        memset(x, 0, (size_t)n * sizeof(double));
        res->relres = 0.0;
        return res->reason = SJ_PCG_CONVERGED;
    }
    double *bh = S->bh, *yh = S->yh, *r = S->s; /* r: the true residual (s is free here) */
    sj_ssor_forward(S, b, bh);
    sj_ssor_upper_mul(S, x, yh);
    sj_pcg_opts oh = *o;
    sj_pcg_reason why = SJ_PCG_CONVERGED;
    double relres = INFINITY;
    for (int pass = 0; pass < 3; pass++) {
        sj_pcg_result rh;
        /* z = D r as the block "inverse" of PCG's fused block-Jacobi update */
        why = sj_pcg_solve(&oh, n, sj_ssor_eisenstat_apply, S, sj_bjacobi3_apply, &S->Dpk, bh, yh,
                           &rh, w);
        res->iterations += rh.iterations;
        res->restarts += rh.restarts;
        res->applies_A += rh.applies_A;
        res->applies_M += rh.applies_M;
        if (pass == 0) res->relres0 = rh.relres0;
        res->relres_rec = rh.relres_rec;
        sj_ssor_backward(S, yh, x);
        if (why == SJ_PCG_NAN || why == SJ_PCG_BADARG) break;
        sj_op_apply((void *)op, x, r);
        res->applies_A++;
        for (int k = 0; k < n; k++) r[k] = b[k] - r[k];
        relres = norm2(n, r) / bn;
        if (!isfinite(relres)) {
            why = SJ_PCG_NAN;
            break;
        }
        if (why != SJ_PCG_CONVERGED || relres < o->tol) break;
        /* the transformed residual met tol, the true one did not: go on with a tighter one */
        oh.tol *= 0.5 * o->tol / relres;
        why = SJ_PCG_BREAKDOWN;
        if (oh.maxit > rh.iterations) oh.maxit -= rh.iterations;
    }
    res->relres = relres;
    res->reason = why;
    return why;
}
