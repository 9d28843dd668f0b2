/* The lean matrix-free resistance operator (see solver/operator.h for the data model, the
 * block formula, the byte model and the threading). */
#include "solver/operator.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "kernels/lubrication.h"

/* ---- storage -------------------------------------------------------------------------------- */

static void *alloc64(size_t bytes)
{
    bytes = (bytes + 63) & ~(size_t)63; /* aligned_alloc: size a multiple of the alignment */
    return aligned_alloc(64, bytes ? bytes : 64);
}

static void free_pairs(sj_op *op)
{
    free(op->i); free(op->j); free(op->nx); free(op->ny); free(op->ginv); free(op->L);
    free(op->cls);
    op->i = op->j = NULL;
    op->nx = op->ny = op->ginv = op->L = NULL;
    op->cls = NULL;
    op->cap = 0;
}

static int grow_pairs(sj_op *op, int need)
{
    if (need <= op->cap && op->i) return SJ_OK;
    free_pairs(op);
    int cap = need + need / 4 + 64;
    size_t c = (size_t)cap;
    op->i = alloc64(c * sizeof(int32_t));
    op->j = alloc64(c * sizeof(int32_t));
    op->nx = alloc64(c * sizeof(double));
    op->ny = alloc64(c * sizeof(double));
    op->ginv = alloc64(c * sizeof(double));
    op->L = alloc64(c * sizeof(double));
    op->cls = alloc64(c);
    if (!op->i || !op->j || !op->nx || !op->ny || !op->ginv || !op->L || !op->cls) {
        free_pairs(op);
        return SJ_ERR_NOMEM;
    }
    op->cap = cap;
    return SJ_OK;
}

static int grow_mob(sj_op *op, int nm, int n)
{
    if (nm <= op->cap_mob && n <= op->cap_part && op->drag) return SJ_OK;
    free(op->drag); free(op->rowp); free(op->fill); free(op->rcls);
    int cm = nm + nm / 4 + 16, cp = n + n / 4 + 16;
    op->drag = alloc64((size_t)3 * cm * sizeof(double));
    op->rowp = malloc(((size_t)cm + 1) * sizeof(int));
    op->fill = malloc(((size_t)cm + 1) * sizeof(int));
    op->rcls = malloc((size_t)cp);
    if (!op->drag || !op->rowp || !op->fill || !op->rcls) {
        free(op->drag); free(op->rowp); free(op->fill); free(op->rcls);
        op->drag = NULL; op->rowp = NULL; op->fill = NULL; op->rcls = NULL;
        op->cap_mob = op->cap_part = 0;
        return SJ_ERR_NOMEM;
    }
    op->cap_mob = cm;
    op->cap_part = cp;
    return SJ_OK;
}

/* ---- partition ------------------------------------------------------------------------------ */

/* Work of rows [0, r): the pairs they own plus a quarter pair per row (drag, y init). */
static double row_work(const sj_op *op, int r) { return op->rowp[r] + 0.25 * r; }

/* The partition owning row r, searching from partition u (row r >= prow[u]). */
static int owner(const sj_op *op, int u, int r)
{
    while (r >= op->prow[u + 1]) u++;
    return u;
}

static int partition(sj_op *op)
{
    int nt = op->nt_req > 0 ? op->nt_req : omp_get_max_threads();
    if (nt < 1) nt = 1;
    if (nt > SJ_OP_MAX_THREADS) nt = SJ_OP_MAX_THREADS;
    const int nm = op->n_mob;
    op->nt = nt;
    op->prow[0] = 0;
    op->prow[nt] = nm;
    const double total = row_work(op, nm);
    for (int t = 1; t < nt; t++) { /* smallest r with work(r) >= t total / nt */
        double target = total * t / nt;
        int lo = op->prow[t - 1], hi = nm;
        while (lo < hi) {
            int mid = lo + (hi - lo) / 2;
            if (row_work(op, mid) >= target) hi = mid;
            else lo = mid + 1;
        }
        op->prow[t] = lo;
    }
    /* boundary pairs: the i end in an earlier partition than the j end (i < j) */
    int cnt[SJ_OP_MAX_THREADS] = {0};
    for (int t = 0; t < nt; t++)
        for (int p = op->rowp[op->prow[t]]; p < op->rowp[op->prow[t + 1]]; p++)
            if (op->j[p] >= op->prow[t + 1]) cnt[owner(op, t + 1, op->j[p])]++;
    op->bptr[0] = 0;
    for (int t = 0; t < nt; t++) op->bptr[t + 1] = op->bptr[t] + cnt[t];
    op->n_bnd = op->bptr[nt];
    if (op->n_bnd > op->cap_bnd || !op->bnd) {
        free(op->bnd);
        int cap = op->n_bnd + op->n_bnd / 4 + 64;
        op->bnd = malloc((size_t)cap * sizeof(int32_t));
        if (!op->bnd) {
            op->cap_bnd = 0;
            return SJ_ERR_NOMEM;
        }
        op->cap_bnd = cap;
    }
    int fill[SJ_OP_MAX_THREADS];
    for (int t = 0; t < nt; t++) fill[t] = op->bptr[t];
    /* in increasing p: each list is in stream order, which the determinism argument needs */
    for (int t = 0; t < nt; t++)
        for (int p = op->rowp[op->prow[t]]; p < op->rowp[op->prow[t + 1]]; p++)
            if (op->j[p] >= op->prow[t + 1]) op->bnd[fill[owner(op, t + 1, op->j[p])]++] = p;
    return SJ_OK;
}

static int nomem(sj_status *st, const sj_op *op)
{
    return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the resistance operator (%d particles)",
                   op->n_mob);
}

int sj_op_set_threads(sj_op *op, int nt, sj_status *st)
{
    op->nt_req = nt > 0 ? nt : 0;
    if (!op->rowp) return SJ_OK; /* not built yet: used at the first build */
    return partition(op) ? nomem(st, op) : SJ_OK;
}

/* ---- build ---------------------------------------------------------------------------------- */

static int radius_index(sj_op *op, double a)
{
    for (int r = 0; r < op->n_rad; r++)
        if (op->rad[r] == a) return r;
    if (op->n_rad == SJ_OP_MAX_RADII) return -1;
    op->rad[op->n_rad] = a;
    return op->n_rad++;
}

/* Which classes a build's entries use: mm[s][ri][rj] for mobile-mobile entries, w[s][ri][rj]
 * for wall entries (s = 0 lubrication, 1 implicit spring), ri, rj the radius indices of the
 * entry's two ends in stream orientation. */
typedef struct class_use {
    unsigned char mm[2][SJ_OP_MAX_RADII][SJ_OP_MAX_RADII];
    unsigned char w[2][SJ_OP_MAX_RADII][SJ_OP_MAX_RADII];
} class_use;

/* The prefactor column of class (s, ri, rj) into ktab column c: sj_lub_class, or the implicit
 * spring's dt = 1 sticking block of cp (sj_op_build_springs). */
static void put_class(sj_op *op, int c, int spring, const sj_contact_params *cp, int ri, int rj)
{
    double v[SJ_OPK_NCOEF];
    if (spring) {
        sj_lub_coef k;
        sj_contact_stiffness(cp, op->rad[ri], op->rad[rj], SJ_CT_STICK, 1.0, &k);
        const double kv[SJ_OPK_NCOEF] = {k.xa, k.ya, k.b1, k.b2, k.c1, k.c2, k.c12};
        memcpy(v, kv, sizeof v);
    } else {
        sj_lub_class k;
        sj_lub_class_ref(op->rad[ri], op->rad[rj], &k);
        const double kv[SJ_OPK_NCOEF] = {k.xa, k.ya, k.b1, k.b2, k.c1, k.c2, k.c12};
        memcpy(v, kv, sizeof v);
    }
    for (int m = 0; m < SJ_OPK_NCOEF; m++) op->ktab[m * SJ_OPK_MAX_CLASS + c] = v[m];
}

/* Number the classes in use in a fixed order, whatever the pair order or the thread count:
 * the mobile-mobile ones first (lubrication, then springs; radius indices lexicographic), then
 * the wall entries' that are new. map[s][ri][rj] gets the column. Returns 0, or -1 past
 * SJ_OPK_MAX_CLASS. */
static int assign_classes(sj_op *op, const class_use *u, const sj_contact_params *cp,
                          int map[2][SJ_OP_MAX_RADII][SJ_OP_MAX_RADII])
{
    const int R = op->n_rad;
    for (int sp = 0; sp < 2; sp++)
        for (int a = 0; a < SJ_OP_MAX_RADII; a++)
            for (int b = 0; b < SJ_OP_MAX_RADII; b++) map[sp][a][b] = -1;
    op->n_cls = 0;
    for (int wall = 0; wall < 2; wall++) {
        for (int sp = 0; sp < 2; sp++)
            for (int a = 0; a < R; a++)
                for (int b = 0; b < R; b++) {
                    if (!(wall ? u->w[sp][a][b] : u->mm[sp][a][b]) || map[sp][a][b] >= 0) continue;
                    if (op->n_cls == SJ_OPK_MAX_CLASS) return -1;
                    put_class(op, op->n_cls, sp, cp, a, b);
                    map[sp][a][b] = op->n_cls++;
                }
        if (!wall) op->n_cls_mm = op->n_cls;
    }
    return 0;
}

int sj_op_build(sj_op *op, const sj_particles *p, const sj_pairs *pl, double delta,
                double h_cut, int wall_dof, sj_status *st)
{
    return sj_op_build_springs(op, p, pl, NULL, NULL, delta, h_cut, wall_dof, NULL, st);
}

int sj_op_build_gap(sj_op *op, const sj_particles *p, const sj_pairs *pl, const double *gig,
                    const double *gL, double delta, double h_cut, int wall_dof, sj_status *st)
{
    return sj_op_build_springs(op, p, pl, gig, gL, delta, h_cut, wall_dof, NULL, st);
}

static int too_many(sj_status *st, const char *what, int max)
{
    return sj_fail(st, SJ_ERR_LIMIT, "the resistance operator holds at most %d distinct %s "
                   "(SJ_OP_MAX_RADII, SJ_OPK_MAX_CLASS in solver/operator.h, kernels/dispatch.h)",
                   max, what);
}

/* What a build reads: the list, its gap functions (or NULL) and the springs (or NULL). */
typedef struct build_in {
    const sj_particles *p;
    const sj_pairs *pl;
    const double *gig, *gL;
    double delta, h_cut;
    const sj_op_springs *sp;
} build_in;

static inline int lub_entry(const build_in *in, int q) { return in->pl->h[q] < in->h_cut; }
static inline int spring_entry(const build_in *in, int q) { return in->sp && in->sp->on[q]; }

/* Stream slot p: list pair q oriented i -> j (sg turns the list's normal round), class c, and the
 * two per-entry scalars (1/g and log(1/g), or a spring's scales). */
static void put_entry(sj_op *op, int p, int q, int i, int j, int c, double sg, const sj_pairs *pl,
                      double ginv, double L)
{
    op->i[p] = i;
    op->j[p] = j;
    op->nx[p] = sg * pl->nx[q];
    op->ny[p] = sg * pl->ny[q];
    op->ginv[p] = ginv;
    op->L[p] = L;
    op->cls[p] = (uint8_t)c;
}

/* The entries of list pair q, oriented a -> b (a mobile; b mobile above a, or a wall particle;
 * sg the sign that turns the list's normal round), into stream slots *pos on: its lubrication
 * entry (the gap functions from gig, gL when given, else computed here), then its spring entry
 * (the class column scaled by sj_contact_stiffness_scales in the places of 1/g and log(1/g)). */
static void put_entries(sj_op *op, const build_in *in,
                        int map[2][SJ_OP_MAX_RADII][SJ_OP_MAX_RADII], int q, int a, int b,
                        double sg, int *pos)
{
    const int nm = op->n_mob;
    int jj = b;
    if (b >= nm) jj = in->p->kind[b] == SJ_WALL_TOP && op->wall_dof ? -2 : -1;
    const int ra = op->rcls[a], rb = op->rcls[b];
    if (lub_entry(in, q)) {
        double ginv, L;
        if (in->gig) {
            ginv = in->gig[q];
            L = in->gL[q];
        } else {
            /* h <= 0: the dashpot, frozen at h = 0; log(1/g) as sj_lub_coef_ref, the same
             * rounding as the assembled R */
            const double g = sj_lub_gap(in->pl->h[q], in->delta);
            ginv = 1.0 / g;
            L = log(1.0 / g);
        }
        put_entry(op, (*pos)++, q, a, jj, map[0][ra][rb], sg, in->pl, ginv, L);
    }
    if (spring_entry(in, q)) {
        double sn, st;
        sj_contact_stiffness_scales(in->sp->state[q], in->sp->dt, &sn, &st);
        put_entry(op, (*pos)++, q, a, jj, map[1][ra][rb], sg, in->pl, sn, st);
    }
}

/* Serial build for a list in any order and orientation: counting sort on the lower index. */
static int build_any(sj_op *op, const build_in *in, sj_status *st)
{
    const sj_pairs *pl = in->pl;
    const int nm = op->n_mob;
    class_use use;
    memset(&use, 0, sizeof use);
    int *rowp = op->rowp;
    memset(rowp, 0, ((size_t)nm + 1) * sizeof(int));
    int nw = 0, nspr = 0;
    for (int q = 0; q < pl->np; q++) {
        const int lub = lub_entry(in, q), spr = spring_entry(in, q);
        if (!lub && !spr) continue;
        int a = pl->i[q], b = pl->j[q];
        const int ma = a < nm, mb = b < nm;
        if (!ma && !mb) continue;
        if ((ma && mb && a > b) || !ma) { int t = a; a = b; b = t; }
        unsigned char (*u)[SJ_OP_MAX_RADII][SJ_OP_MAX_RADII] = mb && ma ? use.mm : use.w;
        u[0][op->rcls[a]][op->rcls[b]] |= (unsigned char)lub;
        u[1][op->rcls[a]][op->rcls[b]] |= (unsigned char)spr;
        if (ma && mb) rowp[a + 1] += lub + spr;
        else nw += lub + spr;
        nspr += spr;
    }
    for (int r = 0; r < nm; r++) rowp[r + 1] += rowp[r];
    const int np = rowp[nm];
    if (grow_pairs(op, np + nw)) return nomem(st, op);
    op->np = np;
    op->nw = nw;
    op->n_spr = nspr;
    int map[2][SJ_OP_MAX_RADII][SJ_OP_MAX_RADII];
    if (assign_classes(op, &use, in->sp ? in->sp->cp : NULL, map))
        return too_many(st, "pair classes", SJ_OPK_MAX_CLASS);
    /* mobile-mobile pairs in list order within a row (the list is sorted by (i, j), so rows come
     * out sorted by j), oriented lower -> higher; wall pairs after them, in list order */
    int *fill = op->fill;
    memcpy(fill, rowp, ((size_t)nm + 1) * sizeof(int));
    int w = np;
    for (int q = 0; q < pl->np; q++) {
        if (!lub_entry(in, q) && !spring_entry(in, q)) continue;
        int a = pl->i[q], b = pl->j[q];
        const int ma = a < nm, mb = b < nm;
        if (!ma && !mb) continue;
        double sg = 1.0;
        if ((ma && mb && a > b) || !ma) { int t = a; a = b; b = t; sg = -1.0; }
        put_entries(op, in, map, q, a, b, sg, ma && mb ? &fill[a] : &w);
    }
    return SJ_OK;
}

/* Parallel build for a list in its CSR form (sorted by i, i < j, start[] valid): each thread
 * takes a chunk of rows (balanced on listed pairs), counts, then fills its entries from its
 * offsets. The stream is the same as build_any's for the same list. Returns SJ_OK, an error
 * (st), or -1 when the list is not in that form after all (build_any then). */
static int build_csr(sj_op *op, const build_in *in, sj_status *st)
{
    const sj_pairs *pl = in->pl;
    const int nm = op->n_mob, n = in->p->n;
    const int *start = pl->start;
    int T = omp_get_max_threads();
    if (T > SJ_OP_MAX_THREADS) T = SJ_OP_MAX_THREADS;
    if (pl->np < op->par_min) T = 1;
    int rlo[SJ_OP_MAX_THREADS + 1], toff[SJ_OP_MAX_THREADS + 1], woff[SJ_OP_MAX_THREADS + 1];
    int tsp[SJ_OP_MAX_THREADS];
    class_use use[SJ_OP_MAX_THREADS];
    int bad = 0, err = 0, map[2][SJ_OP_MAX_RADII][SJ_OP_MAX_RADII];
#pragma omp parallel num_threads(T) if (T > 1)
    {
        const int nth = omp_get_num_threads(), t = omp_get_thread_num();
#pragma omp single
        {
            rlo[0] = 0;
            rlo[nth] = nm;
            for (int u = 1; u < nth; u++) { /* the first row whose pairs start at u / nth */
                const long target = (long)start[nm] * u / nth;
                int lo = rlo[u - 1], hi = nm;
                while (lo < hi) {
                    const int mid = lo + (hi - lo) / 2;
                    if (start[mid] >= target) hi = mid;
                    else lo = mid + 1;
                }
                rlo[u] = lo;
            }
        }
        const int r0 = rlo[t], r1 = rlo[t + 1];
        class_use *cu = &use[t];
        memset(cu, 0, sizeof *cu);
        int cnt = 0, nwt = 0, nst = 0, ok = 1;
        for (int r = r0; r < r1 && ok; r++) {
            const int ra = op->rcls[r];
            for (int q = start[r]; q < start[r + 1]; q++) {
                const int b = pl->j[q];
                if (pl->i[q] != r || b <= r || b >= n) { ok = 0; break; }
                const int lub = lub_entry(in, q), spr = spring_entry(in, q);
                if (!lub && !spr) continue;
                unsigned char (*u)[SJ_OP_MAX_RADII][SJ_OP_MAX_RADII] = b < nm ? cu->mm : cu->w;
                u[0][ra][op->rcls[b]] |= (unsigned char)lub;
                u[1][ra][op->rcls[b]] |= (unsigned char)spr;
                if (b < nm) cnt += lub + spr;
                else nwt += lub + spr;
                nst += spr;
            }
            op->rowp[r + 1] = cnt; /* this chunk's running count, offset below */
        }
        toff[t + 1] = cnt;
        woff[t + 1] = nwt;
        tsp[t] = nst;
        if (!ok) {
#pragma omp atomic write
            bad = 1;
        }
#pragma omp barrier
#pragma omp single
        if (!bad) {
            toff[0] = woff[0] = 0;
            op->n_spr = 0;
            for (int u = 0; u < nth; u++) {
                toff[u + 1] += toff[u];
                woff[u + 1] += woff[u];
                op->n_spr += tsp[u];
                if (u) /* the threads' class use, merged */
                    for (size_t k = 0; k < sizeof(class_use); k++)
                        ((unsigned char *)&use[0])[k] |= ((unsigned char *)&use[u])[k];
            }
            op->np = toff[nth];
            op->nw = woff[nth];
            op->rowp[0] = 0;
            if (grow_pairs(op, op->np + op->nw)) err = nomem(st, op);
            else if (assign_classes(op, &use[0], in->sp ? in->sp->cp : NULL, map))
                err = too_many(st, "pair classes", SJ_OPK_MAX_CLASS);
        }
        if (!bad && !err) {
            for (int r = r0; r < r1; r++) op->rowp[r + 1] += toff[t];
            int pos = toff[t], w = op->np + woff[t];
            for (int q = start[r0]; q < start[r1]; q++) {
                if (!lub_entry(in, q) && !spring_entry(in, q)) continue;
                const int b = pl->j[q];
                put_entries(op, in, map, q, pl->i[q], b, 1.0, b < nm ? &pos : &w);
            }
        }
    }
    if (bad) return -1;
    return err;
}

int sj_op_build_springs(sj_op *op, const sj_particles *p, const sj_pairs *pl, const double *gig,
                        const double *gL, double delta, double h_cut, int wall_dof,
                        const sj_op_springs *sp, sj_status *st)
{
    if ((gig == NULL) != (gL == NULL))
        return sj_fail(st, SJ_ERR_INPUT, "sj_op_build_gap: gig and gL must both be given or both "
                       "NULL");
    if (!op || !p || !pl || !(delta > 0.0) || p->n_mob < 0 || p->n_mob > p->n)
        return sj_fail(st, SJ_ERR_INPUT, "sj_op_build: bad argument (delta = %g)", delta);
    if (sp && (!sp->on || !sp->state || !sp->cp))
        return sj_fail(st, SJ_ERR_INPUT, "sj_op_build_springs: the springs need on, state and "
                       "cp");
    sj_dispatch_init();
    const int nm = p->n_mob;
    op->n_mob = nm;
    op->wall_dof = wall_dof ? 1 : 0;
    op->n_dof = 3 * nm + op->wall_dof;
    if (op->par_min == 0) op->par_min = SJ_OP_PAR_MIN;
    if (grow_mob(op, nm, p->n)) return nomem(st, op);
    if (!op->ktab) {
        op->ktab = alloc64((size_t)SJ_OPK_NCOEF * SJ_OPK_MAX_CLASS * sizeof(double));
        if (!op->ktab) return nomem(st, op);
    }
    memset(op->ktab, 0, (size_t)SJ_OPK_NCOEF * SJ_OPK_MAX_CLASS * sizeof(double));

    op->n_rad = 0;
    for (int k = 0; k < p->n; k++) {
        int r = radius_index(op, p->a[k]);
        if (r < 0) return too_many(st, "radii", SJ_OP_MAX_RADII);
        op->rcls[k] = (uint8_t)r;
    }
    op->drag_top = 0.0;
    for (int k = 0; k < nm; k++) {
        double a = p->a[k];
        op->drag[3 * k] = a;
        op->drag[3 * k + 1] = a;
        op->drag[3 * k + 2] = sj_drag_rot(a);
    }
    for (int k = nm; k < p->n; k++)
        if (p->kind[k] == SJ_WALL_TOP) op->drag_top += p->a[k]; /* permeable wall's drag */

    const build_in in = {p, pl, gig, gL, delta, h_cut, sp};
    int rc = -1;
    if (pl->start && pl->n_start >= p->n + 1 && pl->start[0] == 0 && pl->start[p->n] == pl->np &&
        op->csr_build >= 0)
        rc = build_csr(op, &in, st);
    op->built_csr = rc >= 0;
    if (rc < 0) rc = build_any(op, &in, st);
    if (rc) return rc;
    op->n_top = 0;
    for (int e = op->np; e < op->np + op->nw; e++) op->n_top += op->j[e] == -2;
    return partition(op) ? nomem(st, op) : SJ_OK;
}

void sj_op_set_prefetch(sj_op *op, int mode) { op->pf_mode = mode > 0 ? 1 : (mode < 0 ? -1 : 0); }

void sj_op_free(sj_op *op)
{
    if (!op) return;
    free_pairs(op);
    free(op->ktab); free(op->drag); free(op->rowp); free(op->fill); free(op->rcls); free(op->bnd);
    memset(op, 0, sizeof *op);
}

/* ---- apply ---------------------------------------------------------------------------------- */

static sj_opk view(const sj_op *op, int n_cls)
{
    sj_opk k = {op->i, op->j, op->nx, op->ny, op->ginv, op->L, op->cls, op->ktab, n_cls,
                op->pf_mode > 0 || (op->pf_mode == 0 && op->n_mob >= SJ_OP_PREFETCH_MIN)};
    return k;
}

/* Wall pairs of the mobile rows [r0, r1): y_i += f_i, in stream order. */
static void apply_walls_rows(const sj_op *op, int r0, int r1, const double *x, double *y)
{
    const sj_opk k = view(op, op->n_cls);
    const int nm = op->n_mob;
    const double xw = op->wall_dof ? x[3 * nm] : 0.0;
    for (int p = op->np; p < op->np + op->nw; p++) {
        const int i = op->i[p];
        if (i < r0 || i >= r1) continue;
        const int top = op->j[p] == -2;
        const double xj[3] = {0.0, top ? xw : 0.0, 0.0};
        double Fx, Fy, Ti, Tj;
        sj_op_pair_action_ref(&k, p, x + 3 * (size_t)i, xj, &Fx, &Fy, &Ti, &Tj);
        y[3 * i] += Fx;
        y[3 * i + 1] += Fy;
        y[3 * i + 2] += Ti;
    }
}

/* One block of the readable form, y += M (x_i, x_j) with M from coefficients c: j >= 0 a mobile
 * partner, -1 a fixed wall particle, -2 a top-wall particle moving with xw (the wall row gets
 * f_j's y component, into *yw). For sj_op_apply_ref. */
static void block_apply_ref(const sj_lub_coef *c, double nx, double ny, int i, int j,
                            const double *x, double xw, double *y, double *yw)
{
    double fi[3] = {0, 0, 0}, fj[3] = {0, 0, 0};
    const double wall_v[3] = {0.0, j == -2 ? xw : 0.0, 0.0};
    const double *vj = j >= 0 ? x + 3 * (size_t)j : wall_v;
    sj_lub_pair_apply_ref(c, nx, ny, x + 3 * (size_t)i, vj, fi, fj);
    for (int a = 0; a < 3; a++) y[3 * i + a] += fi[a];
    if (j >= 0)
        for (int a = 0; a < 3; a++) y[3 * j + a] += fj[a];
    else if (j == -2)
        *yw += fj[1];
}

/* The top-wall row (wall_dof): its drag, minus the top-wall pairs' forces on the wall particles
 * in stream order (serial, after the rows). */
static void apply_wall_row(const sj_op *op, const double *x, double *y)
{
    if (!op->wall_dof) return;
    const sj_opk k = view(op, op->n_cls);
    const int nm = op->n_mob;
    const double xw = x[3 * nm];
    double yw = op->drag_top * xw;
    for (int p = op->np; p < op->np + op->nw; p++) {
        if (op->j[p] != -2) continue;
        const double xj[3] = {0.0, xw, 0.0};
        double Fx, Fy, Ti, Tj;
        sj_op_pair_action_ref(&k, p, x + 3 * (size_t)op->i[p], xj, &Fx, &Fy, &Ti, &Tj);
        yw -= Fy;
    }
    y[3 * nm] = yw;
}

/* Rows [prow[t], prow[t + 1]) of y = R x: drag, pair stream (implicit springs included), wall
 * pairs. */
static void apply_partition(const sj_op *op, const sj_kernels *kern, const sj_opk *k, int t,
                            const double *restrict x, double *restrict y)
{
    const int r0 = op->prow[t], r1 = op->prow[t + 1];
    const double *restrict d = op->drag;
    for (size_t e = 3 * (size_t)r0; e < 3 * (size_t)r1; e++) y[e] = d[e] * x[e];
    kern->op_pairs_j(k, op->bnd + op->bptr[t], op->bptr[t + 1] - op->bptr[t], x, y);
    kern->op_pairs(k, op->rowp[r0], op->rowp[r1], r1, x, y);
    if (op->nw) apply_walls_rows(op, r0, r1, x, y);
}

void sj_op_apply_with(const sj_op *op, const sj_kernels *kern, const double *x, double *y)
{
    const sj_opk k = view(op, op->n_cls_mm);
    const int nt = op->nt;
#pragma omp parallel num_threads(nt) if (nt > 1 && op->np >= op->par_min)
    {
        const int nth = omp_get_num_threads(), me = omp_get_thread_num();
        for (int t = me; t < nt; t += nth) apply_partition(op, kern, &k, t, x, y);
    }
    apply_wall_row(op, x, y);
}

void sj_op_apply_partition(const sj_op *op, int t, const double *x, double *y)
{
    const sj_opk k = view(op, op->n_cls_mm);
    apply_partition(op, sj_dispatch(), &k, t, x, y);
}

void sj_op_apply_team(const sj_op *op, const double *x, double *y)
{
    const sj_kernels *kern = sj_dispatch();
    const sj_opk k = view(op, op->n_cls_mm);
    const int nt = op->nt, nth = omp_get_num_threads(), me = omp_get_thread_num();
    if (nt > 1 && op->np >= op->par_min && nth > 1) {
        for (int t = me; t < nt; t += nth) apply_partition(op, kern, &k, t, x, y);
#pragma omp barrier
    } else {
#pragma omp single
        for (int t = 0; t < nt; t++) apply_partition(op, kern, &k, t, x, y);
    }
#pragma omp single
    apply_wall_row(op, x, y);
}

void sj_op_apply(void *op, const double *x, double *y)
{
    sj_op_apply_with((const sj_op *)op, sj_dispatch(), x, y);
}

/* ---- the readable twin ---------------------------------------------------------------------- */

static void coef_of(const sj_op *op, int p, sj_lub_coef *c)
{
    const double *kt = op->ktab;
    const int m = op->cls[p];
    const sj_lub_class k = {kt[SJ_OPK_XA * SJ_OPK_MAX_CLASS + m],
                            kt[SJ_OPK_YA * SJ_OPK_MAX_CLASS + m],
                            kt[SJ_OPK_B1 * SJ_OPK_MAX_CLASS + m],
                            kt[SJ_OPK_B2 * SJ_OPK_MAX_CLASS + m],
                            kt[SJ_OPK_C1 * SJ_OPK_MAX_CLASS + m],
                            kt[SJ_OPK_C2 * SJ_OPK_MAX_CLASS + m],
                            kt[SJ_OPK_C12 * SJ_OPK_MAX_CLASS + m]};
    /* sj_lub_coef_from_class with the stored 1/g and log(1/g) */
    c->xa = k.xa * op->ginv[p];
    c->ya = k.ya * op->L[p];
    c->b1 = k.b1 * op->L[p];
    c->b2 = k.b2 * op->L[p];
    c->c1 = k.c1 * op->L[p];
    c->c2 = k.c2 * op->L[p];
    c->c12 = k.c12 * op->L[p];
}

void sj_op_pair_coef(const sj_op *op, int p, sj_lub_coef *c) { coef_of(op, p, c); }

void sj_op_apply_ref(void *opv, const double *x, double *y)
{
    const sj_op *op = opv;
    const int nm = op->n_mob;
    const double xw = op->wall_dof ? x[3 * nm] : 0.0;
    for (int e = 0; e < 3 * nm; e++) y[e] = op->drag[e] * x[e];
    double yw = op->drag_top * xw;
    for (int p = 0; p < op->np + op->nw; p++) {
        sj_lub_coef c;
        coef_of(op, p, &c);
        block_apply_ref(&c, op->nx[p], op->ny[p], op->i[p], op->j[p], x, xw, y, &yw);
    }
    if (op->wall_dof) y[3 * nm] = yw;
}

/* ---- preconditioner blocks, byte model, timing ----------------------------------------------- */

/* One pair's contribution to the diagonal blocks: M = P^T K P restricted to one end:
 * xa n n^T + ya t t^T on the translations, -/+ b t on the translation-rotation entries
 * (q = (v_j - v_i).t), c on (w, w); j == -2 adds its (vy, vy) entry to *wd. */
static void add_diag(const sj_lub_coef *c, double nx, double ny, int i, int j, double *blocks9,
                     double *wd)
{
    const double n[2] = {nx, ny}, t[2] = {-ny, nx};
    double T[4];
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++) T[2 * a + b] = c->xa * n[a] * n[b] + c->ya * t[a] * t[b];
    double *Bi = blocks9 + 9 * (size_t)i;
    for (int a = 0; a < 2; a++) {
        for (int b = 0; b < 2; b++) Bi[3 * a + b] += T[2 * a + b];
        Bi[3 * a + 2] += -c->b1 * t[a];
        Bi[6 + a] += -c->b1 * t[a];
    }
    Bi[8] += c->c1;
    if (j >= 0) {
        double *Bj = blocks9 + 9 * (size_t)j;
        for (int a = 0; a < 2; a++) {
            for (int b = 0; b < 2; b++) Bj[3 * a + b] += T[2 * a + b];
            Bj[3 * a + 2] += c->b2 * t[a];
            Bj[6 + a] += c->b2 * t[a];
        }
        Bj[8] += c->c2;
    } else if (j == -2) {
        *wd += T[3]; /* (vy_j, vy_j) */
    }
}

int sj_op_diag_blocks(const sj_op *op, double *blocks9, double *wall_diag, sj_status *st)
{
    if (!op || (!blocks9 && op->n_mob > 0))
        return sj_fail(st, SJ_ERR_INPUT, "sj_op_diag_blocks: no operator or no block array");
    const int nm = op->n_mob;
    memset(blocks9, 0, (size_t)9 * nm * sizeof(double));
    for (int k = 0; k < nm; k++) {
        blocks9[9 * k] = op->drag[3 * k];
        blocks9[9 * k + 4] = op->drag[3 * k + 1];
        blocks9[9 * k + 8] = op->drag[3 * k + 2];
    }
    double wd = op->drag_top;
    for (int p = 0; p < op->np + op->nw; p++) {
        sj_lub_coef c;
        coef_of(op, p, &c);
        add_diag(&c, op->nx[p], op->ny[p], op->i[p], op->j[p], blocks9, &wd);
    }
    if (wall_diag) *wall_diag = op->wall_dof ? wd : 0.0;
    return SJ_OK;
}

size_t sj_op_bytes_per_apply(const sj_op *op)
{
    const size_t per_pair = 2 * sizeof(int32_t) + 4 * sizeof(double) + sizeof(uint8_t); /* 41 */
    size_t b = per_pair * ((size_t)op->np + op->nw + op->n_top);
    b += (sizeof(int32_t) + per_pair) * (size_t)op->n_bnd;
    b += (size_t)op->n_mob * 3 * sizeof(double) * 3; /* x, drag, y */
    b += op->wall_dof ? 2 * sizeof(double) : 0;
    b += (size_t)op->n_cls * SJ_OPK_NCOEF * sizeof(double);
    return b;
}
