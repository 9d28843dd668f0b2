/* Assembly of R on a fixed pattern and the CHOLMOD reference solve (see solver/resistance.h). */
#include "solver/resistance.h"

#include <omp.h>
#include <stdlib.h>
#include <string.h>

static int grow_int(int **a, int *cap, int need)
{
    if (need <= *cap) return SJ_OK;
    int nc = need + need / 2 + 16;
    int *q = realloc(*a, (size_t)nc * sizeof(int));
    if (!q) return SJ_ERR_NOMEM;
    *a = q;
    *cap = nc;
    return SJ_OK;
}

static int nomem(sj_status *st, const sj_resistance *r)
{
    return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the resistance matrix (%d unknowns)",
                   r->n_dof);
}

static void start_cholmod(sj_resistance *r)
{
    if (r->started) return;
    cholmod_start(&r->cm);
    r->cm.print = 0;
    r->cm.error_handler = NULL;
    r->cm.supernodal = CHOLMOD_AUTO;

    r->started = 1;
}

void sj_res_set_mode(sj_resistance *r, const char *mode)
{
    start_cholmod(r);
    r->cm.supernodal = strcmp(mode, "simplicial") == 0   ? CHOLMOD_SIMPLICIAL
                       : strcmp(mode, "supernodal") == 0 ? CHOLMOD_SUPERNODAL
                                                         : CHOLMOD_AUTO;
    r->mode_auto = strcmp(mode, "auto") == 0;
}

int sj_res_pattern(sj_resistance *r, const sj_particles *p, const sj_pairs *pl, int wall_dof,
                   sj_status *st)
{
    start_cholmod(r);
    int nm = p->n_mob;
    r->n_mob = nm;
    r->wall_dof = wall_dof;
    r->n_dof = 3 * nm + wall_dof;
    /* auto: simplicial for small systems (measured faster below ~3000 unknowns on 2 cores, where
     * the supernodal code's fixed 4-thread OpenMP regions cost more than they save), else
     * CHOLMOD's own flop-based choice */
    if (r->mode_auto) r->cm.supernodal = r->n_dof < 3000 ? CHOLMOD_SIMPLICIAL : CHOLMOD_AUTO;
    int cap_mob = r->cap_mob, cap_mob2 = r->cap_mob, cap_col = r->cap_col, cap_pair = r->cap_pair;
    if (grow_int(&r->nlow, &cap_mob, nm) || grow_int(&r->top_rank, &cap_mob2, nm) ||
        grow_int(&r->colp, &cap_col, r->n_dof + 1) || grow_int(&r->pair_slot, &cap_pair, pl->np))
        return nomem(st, r);
    r->cap_mob = cap_mob < cap_mob2 ? cap_mob : cap_mob2;
    r->cap_col = cap_col;
    r->cap_pair = cap_pair;

    /* ranks: pairs are sorted by (i, j), so visiting them in order appends i in increasing
     * order to the column list of j, and the mobile partners of the top wall in increasing i */
    memset(r->nlow, 0, (size_t)nm * sizeof(int));
    for (int k = 0; k < nm; k++) r->top_rank[k] = -1;
    r->n_top_rows = 0;
    for (int q = 0; q < pl->np; q++) {
        int i = pl->i[q], j = pl->j[q];
        r->pair_slot[q] = -1;
        if (i >= nm) continue;
        if (j < nm) r->pair_slot[q] = r->nlow[j]++;
        else if (p->kind[j] == SJ_WALL_TOP && wall_dof) {
            if (r->top_rank[i] < 0) r->top_rank[i] = r->n_top_rows++;
            r->pair_slot[q] = r->top_rank[i];
        }
    }
    /* column pointers */
    int nnz = 0;
    for (int j = 0; j < nm; j++)
        for (int b = 0; b < 3; b++) {
            r->colp[3 * j + b] = nnz;
            nnz += 3 * r->nlow[j] + b + 1;
        }
    if (wall_dof) {
        r->colp[3 * nm] = nnz;
        nnz += 3 * r->n_top_rows + 1;
    }
    r->colp[r->n_dof] = nnz;
    r->nnz = nnz;
    int cap_nnz = r->cap_nnz;
    if (grow_int(&r->rowi, &cap_nnz, nnz)) return nomem(st, r);
    if (cap_nnz != r->cap_nnz) {
        double *v = realloc(r->val, (size_t)cap_nnz * sizeof(double));
        if (!v) return nomem(st, r);
        r->val = v;
        r->cap_nnz = cap_nnz;
    }
    /* row indices: lower neighbours per column, then the diagonal rows */
    int *fill = calloc((size_t)nm + 1, sizeof(int));
    if (!fill) return nomem(st, r);
    for (int q = 0; q < pl->np; q++) {
        int i = pl->i[q], j = pl->j[q];
        if (i >= nm) continue;
        if (j < nm) {
            int s = r->pair_slot[q];
            for (int b = 0; b < 3; b++)
                for (int a = 0; a < 3; a++) r->rowi[r->colp[3 * j + b] + 3 * s + a] = 3 * i + a;
        } else if (r->pair_slot[q] >= 0) {
            int s = r->pair_slot[q];
            for (int a = 0; a < 3; a++) r->rowi[r->colp[3 * nm] + 3 * s + a] = 3 * i + a;
        }
    }
    free(fill);
    for (int j = 0; j < nm; j++)
        for (int b = 0; b < 3; b++)
            for (int a = 0; a <= b; a++)
                r->rowi[r->colp[3 * j + b] + 3 * r->nlow[j] + a] = 3 * j + a;
    if (wall_dof) r->rowi[nnz - 1] = 3 * nm;

    /* CHOLMOD headers over our arrays */
    cholmod_sparse *A = &r->A;
    memset(A, 0, sizeof *A);
    A->nrow = A->ncol = (size_t)r->n_dof;
    A->nzmax = (size_t)nnz;
    A->p = r->colp;
    A->i = r->rowi;
    A->x = r->val;
    A->stype = 1;
    A->itype = CHOLMOD_INT;
    A->xtype = CHOLMOD_REAL;
    A->dtype = CHOLMOD_DOUBLE;
    A->sorted = 1;
    A->packed = 1;
    r->Abb = *A;
    if (wall_dof) {
        r->Abb.nrow = r->Abb.ncol = (size_t)(3 * nm);
        r->Abb.nzmax = (size_t)r->colp[3 * nm];
    }
    r->need_analyze = 1;
    return SJ_OK;
}

void sj_res_zero(sj_resistance *r) { memset(r->val, 0, (size_t)r->nnz * sizeof(double)); }

void sj_res_add_diag(sj_resistance *r, int k, const double *D)
{
    for (int b = 0; b < 3; b++) {
        double *col = r->val + r->colp[3 * k + b] + 3 * r->nlow[k];
        for (int a = 0; a <= b; a++) col[a] += D[3 * a + b];
    }
}

void sj_res_add_pair(sj_resistance *r, int pair, int i, int j, int kind_j, const double *M)
{
    double Mii[9];
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) Mii[3 * a + b] = M[6 * a + b];
    sj_res_add_diag(r, i, Mii);
    if (kind_j == SJ_MOBILE) {
        double Mjj[9];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) Mjj[3 * a + b] = M[6 * (a + 3) + b + 3];
        sj_res_add_diag(r, j, Mjj);
        int s = r->pair_slot[pair];
        for (int b = 0; b < 3; b++) {
            double *col = r->val + r->colp[3 * j + b] + 3 * s;
            for (int a = 0; a < 3; a++) col[a] += M[6 * a + 3 + b];
        }
    } else if (kind_j == SJ_WALL_TOP && r->wall_dof) {
        int s = r->pair_slot[pair];
        double *col = r->val + r->colp[3 * r->n_mob] + 3 * s;
        for (int a = 0; a < 3; a++) col[a] += M[6 * a + 4];
        r->val[r->nnz - 1] += M[6 * 4 + 4];
    }
}

void sj_res_add_wall_diag(sj_resistance *r, double v) { r->val[r->nnz - 1] += v; }

void sj_res_apply(const sj_resistance *r, const double *x, double *y)
{
    int n = r->n_dof;
    memset(y, 0, (size_t)n * sizeof(double));
    for (int c = 0; c < n; c++) {
        double xc = x[c], acc = 0.0;
        for (int k = r->colp[c]; k < r->colp[c + 1]; k++) {
            int row = r->rowi[k];
            double v = r->val[k];
            acc += v * x[row];
            if (row != c) y[row] += v * xc;
        }
        y[c] += acc;
    }
}

static int cholmod_failed(sj_status *st, const sj_resistance *r, const char *what)
{
    return sj_fail(st, r->cm.status == CHOLMOD_OUT_OF_MEMORY ? SJ_ERR_NOMEM : SJ_ERR_NUMERIC,
                   "CHOLMOD %s failed (status %d, %d unknowns)", what, r->cm.status, r->n_dof);
}

static int factor(sj_resistance *r, cholmod_sparse *A, cholmod_factor **L, sj_status *st)
{
    double t0 = omp_get_wtime();
    if (r->need_analyze || !*L) {
        if (*L) cholmod_free_factor(L, &r->cm);
        *L = cholmod_analyze(A, &r->cm);
        if (!*L) return cholmod_failed(st, r, "analysis");
        r->n_analyze++;
    }
    double t1 = omp_get_wtime();
    r->t_analyze = t1 - t0;
    cholmod_factorize(A, *L, &r->cm);
    r->t_factor = omp_get_wtime() - t1;
    r->n_factor++;
    if (r->cm.status == CHOLMOD_NOT_POSDEF) {
        /* L->minor is the column in the permuted order: map back to the matrix column */
        size_t m = (*L)->minor;
        const int *perm = (*L)->Perm;
        r->not_posdef_dof = (perm && m < (*L)->n) ? perm[m] : (int)m;
        return sj_fail(st, SJ_ERR_NUMERIC, "resistance matrix not positive definite (CHOLMOD) at "
                       "unknown %d", r->not_posdef_dof);
    }
    return r->cm.status < 0 ? cholmod_failed(st, r, "factorisation") : SJ_OK;
}

static int solve_with(sj_resistance *r, cholmod_factor *L, int n, int nrhs, const double *b,
                      double *x, sj_status *st)
{
    double t0 = omp_get_wtime();
    cholmod_dense B;
    memset(&B, 0, sizeof B);
    B.nrow = (size_t)n;
    B.ncol = (size_t)nrhs;
    B.nzmax = (size_t)n * nrhs;
    B.d = (size_t)n;
    B.x = (void *)b;
    B.xtype = CHOLMOD_REAL;
    B.dtype = CHOLMOD_DOUBLE;
    cholmod_dense *X = cholmod_solve(CHOLMOD_A, L, &B, &r->cm);
    if (!X) return cholmod_failed(st, r, "solve");
    memcpy(x, X->x, (size_t)n * nrhs * sizeof(double));
    cholmod_free_dense(&X, &r->cm);
    r->t_solve = omp_get_wtime() - t0;
    return SJ_OK;
}

int sj_res_factor_solve(sj_resistance *r, const double *b, double *x, int schur, sj_status *st)
{
    r->not_posdef_dof = -1;
    int rc;
    if (!schur || !r->wall_dof) {
        rc = factor(r, &r->A, &r->L, st);
        r->need_analyze = 0;
        if (rc) return rc;
        return solve_with(r, r->L, r->n_dof, 1, b, x, st);
    }
    /* SM3: V' = R_bb^-1 (b_b - c v_y) with c the top-wall column; two right-hand sides */
    int nb = 3 * r->n_mob;
    rc = factor(r, &r->Abb, &r->Lbb, st);
    r->need_analyze = 0;
    if (rc) return rc;
    double *rhs = calloc((size_t)2 * nb, sizeof(double)), *z = malloc((size_t)2 * nb * sizeof(double));
    if (!rhs || !z) { free(rhs); free(z); return nomem(st, r); }
    memcpy(rhs, b, (size_t)nb * sizeof(double));
    int c0 = r->colp[nb];
    for (int k = c0; k < r->nnz - 1; k++) rhs[nb + r->rowi[k]] = r->val[k];
    rc = solve_with(r, r->Lbb, nb, 2, rhs, z, st);
    if (!rc) {
        double cz1 = 0.0, cz2 = 0.0;
        for (int k = c0; k < r->nnz - 1; k++) {
            cz1 += r->val[k] * z[r->rowi[k]];
            cz2 += r->val[k] * z[nb + r->rowi[k]];
        }
        double vy = (b[nb] - cz1) / (r->val[r->nnz - 1] - cz2);
        for (int k = 0; k < nb; k++) x[k] = z[k] - vy * z[nb + k];
        x[nb] = vy;
    }
    free(rhs);
    free(z);
    return rc;
}

void sj_res_free(sj_resistance *r)
{
    if (r->started) {
        if (r->L) cholmod_free_factor(&r->L, &r->cm);
        if (r->Lbb) cholmod_free_factor(&r->Lbb, &r->cm);
        cholmod_finish(&r->cm);
    }
    free(r->colp); free(r->rowi); free(r->val); free(r->nlow); free(r->pair_slot); free(r->top_rank);
    memset(r, 0, sizeof *r);
}
