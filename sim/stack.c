/* Restacking a prepared walls layer (see sim/stack.h for the construction). */
#include "sim/stack.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/state.h"
#include "sim/sim.h"

double sj_stack_min_height(double gap) { return gap + SJ_STACK_MARGIN; }

void sj_layer_free(sj_layer *l)
{
    free(l->x); free(l->y); free(l->a); free(l->kind);
    memset(l, 0, sizeof *l);
}

static int layer_alloc(sj_layer *l, int n)
{
    memset(l, 0, sizeof *l);
    l->x = malloc((size_t)n * sizeof *l->x);
    l->y = malloc((size_t)n * sizeof *l->y);
    l->a = malloc((size_t)n * sizeof *l->a);
    l->kind = malloc((size_t)n * sizeof *l->kind);
    if (!l->x || !l->y || !l->a || !l->kind) {
        sj_layer_free(l);
        return SJ_ERR_NOMEM;
    }
    return SJ_OK;
}

/* One piece: the file's mobile centres in [lo, hi) (hi inclusive for the top piece), placed at
 * y - lo + base with x + sx (mod lx). */
typedef struct piece { double lo, hi, base, sx; int top; } piece;

static int in_piece(const piece *q, double y)
{
    return y >= q->lo && (q->top ? y <= q->hi : y < q->hi);
}

static double wrap(double x, double lx) { return x - lx * floor(x / lx); }

/* The seam relaxation of one seam at height ys (sim/stack.h): the band's particles binned in x,
 * Jacobi sweeps in which every overlapping pair moves its movable particles apart by half the
 * overlap, shared between them (a Gauss-Seidel update, which corrects each pair in full,
 * stalled at overlaps near 0.2 in the overfull band). Returns the largest reduced overlap left,
 * or -1 when out of memory. */
static double relax_seam(sj_layer *L, int n_mob, double ys, double amax)
{
    const double lx = L->lx, reach = SJ_STACK_BAND + 2.0 * amax + 1.0;
    int nb = 0;
    for (int k = 0; k < n_mob; k++) nb += fabs(L->y[k] - ys) < reach;
    int nbin = (int)floor(lx / (2.0 * amax + 1e-9));
    if (nbin < 3) nbin = 1; /* a narrow box: every band particle is a neighbour of every other */
    size_t nq = (size_t)(nb ? nb : 1);
    int *idx = malloc(nq * sizeof *idx), *bin = malloc(nq * sizeof *bin);
    int *sorted = malloc(nq * sizeof *sorted), *mov = malloc(nq * sizeof *mov);
    int *head = malloc((size_t)(nbin + 1) * sizeof *head);
    int *fill = malloc((size_t)nbin * sizeof *fill);
    double *dx = malloc(nq * sizeof *dx), *dy = malloc(nq * sizeof *dy);
    double worst = -1.0;
    if (!idx || !bin || !sorted || !mov || !head || !fill || !dx || !dy) goto out;
    nb = 0;
    for (int k = 0; k < n_mob; k++)
        if (fabs(L->y[k] - ys) < reach) {
            mov[nb] = fabs(L->y[k] - ys) < SJ_STACK_BAND; /* fixed for all sweeps */
            idx[nb++] = k;
        }
    for (int sweep = 0; sweep <= SJ_STACK_SWEEPS; sweep++) { /* the last one only measures */
        /* the bins are rebuilt each sweep: the particles move */
        memset(head, 0, (size_t)(nbin + 1) * sizeof *head);
        for (int q = 0; q < nb; q++) {
            int b = nbin > 1 ? (int)(wrap(L->x[idx[q]], lx) / lx * nbin) : 0;
            bin[q] = b < nbin ? b : nbin - 1;
            head[bin[q] + 1]++;
            dx[q] = dy[q] = 0.0;
        }
        for (int b = 0; b < nbin; b++) head[b + 1] += head[b];
        memcpy(fill, head, (size_t)nbin * sizeof *fill);
        for (int q = 0; q < nb; q++) sorted[fill[bin[q]]++] = q;
        worst = 0.0;
        for (int q = 0; q < nb; q++) {
            int i = idx[q], nnb = nbin > 1 ? 3 : 1;
            for (int db = 0; db < nnb; db++) {
                int b = nbin > 1 ? (bin[q] + nbin - 1 + db) % nbin : 0;
                for (int t = head[b]; t < head[b + 1]; t++) {
                    int r = sorted[t];
                    if (r <= q || (!mov[q] && !mov[r])) continue;
                    int j = idx[r];
                    double ex = L->x[j] - L->x[i], ey = L->y[j] - L->y[i];
                    ex -= lx * round(ex / lx);
                    double sum = L->a[i] + L->a[j], d2 = ex * ex + ey * ey;
                    if (d2 >= sum * sum) continue;
                    double d = sqrt(d2), ov = sum - d;
                    if (2.0 * ov / sum > worst) worst = 2.0 * ov / sum;
                    if (d <= 0.0) { ex = 0.0; ey = 1.0; d = 1.0; }
                    double share = mov[q] && mov[r] ? 0.25 : 0.5, ux = ex / d, uy = ey / d;
                    if (mov[q]) { dx[q] -= share * ov * ux; dy[q] -= share * ov * uy; }
                    if (mov[r]) { dx[r] += share * ov * ux; dy[r] += share * ov * uy; }
                }
            }
        }
        if (worst < SJ_STACK_OVERLAP || sweep == SJ_STACK_SWEEPS) break;
        for (int q = 0; q < nb; q++) {
            L->x[idx[q]] = wrap(L->x[idx[q]] + dx[q], lx);
            L->y[idx[q]] += dy[q];
        }
    }
out:
    free(idx); free(bin); free(sorted); free(mov); free(head); free(fill); free(dx); free(dy);
    return worst;
}

int sj_stack_layer(const sj_layer *in, double height, uint64_t rng[4], sj_layer *out,
                   sj_stack_info *info, sj_status *st)
{
    memset(out, 0, sizeof *out);
    const double g = in->gap, m = SJ_STACK_MARGIN;
    if (!(g >= SJ_STACK_MIN_GAP))
        return sj_fail(st, SJ_ERR_INPUT, "key 'init_height': the init layer's wall gap %.6g is too "
                       "thin to restack (at least %g a)", g, SJ_STACK_MIN_GAP);
    if (!(height >= sj_stack_min_height(g)))
        return sj_fail(st, SJ_ERR_INPUT, "key 'init_height' = %.6g: must be 0 (off) or at least "
                       "the init layer's wall gap + %g a = %.6g", height, m,
                       sj_stack_min_height(g));
    /* pieces: bottom, k middle, top; the new gap (g - m) + k (g - 2m) + h_top */
    const double b = g - 2.0 * m;
    int k = 0;
    double htop = height - (g - m);
    while (htop > g - m) {
        k++;
        htop -= b;
    }
    int np = k + 2;
    piece *pc = malloc((size_t)np * sizeof *pc);
    if (!pc) return SJ_ERR_NOMEM;
    double base = 0.0;
    for (int q = 0; q < np; q++) {
        piece *p = &pc[q];
        p->top = q == np - 1;
        p->lo = q == 0 ? 0.0 : p->top ? g - htop : m;
        p->hi = p->top ? g : g - m;
        p->sx = q == 0 ? 0.0 : sj_rng_uniform(rng) * in->lx;
        p->base = base;
        base = p->base + (p->hi - p->lo);
    }
    int n_new = 0, n_wall = 0;
    double amax = 0.0;
    for (int i = 0; i < in->n; i++) {
        if (in->a[i] > amax) amax = in->a[i];
        if (in->kind[i] != SJ_MOBILE) { n_wall++; continue; }
        for (int q = 0; q < np; q++) n_new += in_piece(&pc[q], in->y[i]);
    }
    int rc = layer_alloc(out, n_new + n_wall);
    if (rc) { free(pc); return rc; }
    int c = 0;
    for (int q = 0; q < np; q++)
        for (int i = 0; i < in->n; i++) {
            if (in->kind[i] != SJ_MOBILE || !in_piece(&pc[q], in->y[i])) continue;
            out->x[c] = wrap(in->x[i] + pc[q].sx, in->lx);
            out->y[c] = in->y[i] - pc[q].lo + pc[q].base;
            out->a[c] = in->a[i];
            out->kind[c] = SJ_MOBILE;
            c++;
        }
    for (int w = SJ_WALL_BOT; w <= SJ_WALL_TOP; w++)
        for (int i = 0; i < in->n; i++) {
            if (in->kind[i] != w) continue;
            out->x[c] = w == SJ_WALL_TOP ? wrap(in->x[i] + pc[np - 1].sx, in->lx) : in->x[i];
            out->y[c] = w == SJ_WALL_TOP ? height : 0.0;
            out->a[c] = in->a[i];
            out->kind[c] = w;
            c++;
        }
    out->n = c;
    out->lx = in->lx;
    out->gap = height;
    double worst = 0.0;
    for (int q = 1; q < np; q++) {
        double wq = relax_seam(out, n_new, pc[q].base, amax);
        if (wq < 0.0) {
            free(pc);
            sj_layer_free(out);
            return SJ_ERR_NOMEM;
        }
        if (wq > worst) worst = wq;
    }
    free(pc);
    info->pieces = np;
    info->worst = worst;
    info->n_mob = n_new;
    info->top_from = g - htop;
    return SJ_OK;
}
