/* DEM system set-up and one overdamped time step (see sim/sim.h for the call order). */
#include "sim/sim.h"
#include "sim/init_file.h"

#include "harness/timer.h"
#include "kernels/dispatch.h"
#include "io/units.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------- random numbers */

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

void sj_rng_seed(uint64_t st[4], uint64_t seed)
{
    for (int k = 0; k < 4; k++) st[k] = splitmix64(&seed);
}

static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

double sj_rng_uniform(uint64_t s[4])
{
    uint64_t r = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
    s[2] ^= s[0]; s[3] ^= s[1]; s[1] ^= s[2]; s[0] ^= s[3]; s[2] ^= t; s[3] = rotl(s[3], 45);
    return (double)(r >> 11) * 0x1.0p-53;
}

/* ---------------------------------------------------------------- geometry helpers */

double sj_sim_gap(const sj_sim *s)
{
    return s->box.kind == SJ_GEOM_WALLS ? s->box.y_top - s->box.y_bot : s->box.ly;
}

double sj_sim_area(const sj_sim *s) { return s->box.lx * sj_sim_gap(s); }

double sj_sim_phi(const sj_sim *s)
{
    double ap = 0.0;
    for (int k = 0; k < s->p.n_mob; k++) ap += M_PI * s->p.a[k] * s->p.a[k];
    return ap / sj_sim_area(s);
}

void sj_sim_set_initial_rate(sj_sim *s)
{
    if (s->box.kind == SJ_GEOM_WALLS) {
        sj_sim_set_J(s, strcmp(s->prm.mode, "transient") == 0 ? s->prm.J_i : s->prm.J);
    } else {
        s->gdot = s->prm.rate;
        s->P_ext = 0.0;
    }
}

void sj_sim_set_J(sj_sim *s, double J)
{
    s->P_ext = sj_units_P(s->prm.P_hat, s->prm.f_rep); /* P_rep = f_rep / (6 pi a) */
    s->gdot = sj_units_gdot(J, s->P_ext);               /* J = eta0 gdot a / P_ext */
}

static double list_distance_max(const sj_sim *s)
{
    double amax = 0.0;
    for (int k = 0; k < s->p.n; k++) amax = fmax(amax, s->p.a[k]);
    return sj_list_distance(amax, amax, sj_list_fac(s->prm.h_cut), s->prm.skin);
}

/* ---------------------------------------------------------------- packing */

/* Push apart overlapping discs (walls fixed) until the largest overlap / a < tol (*done = 1)
 * or maxit sweeps (*done = 0). Overdamped steepest descent on the harmonic overlap energy; pairs
 * from the cell list. Returns SJ_OK or SJ_ERR_NOMEM. */
static int relax_overlaps(sj_sim *s, double tol, int maxit, int *done, sj_status *st)
{
    sj_particles *p = &s->p;
    int nm = p->n_mob, rc = SJ_OK;
    double *fx = calloc((size_t)nm, sizeof(double)), *fy = calloc((size_t)nm, sizeof(double));
    if (!fx || !fy) {
        free(fx); free(fy);
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory relaxing a packing of %d particles", nm);
    }
    double worst = 0.0;
    for (int it = 0; it < maxit; it++) {
        if (it % 10 == 0 && (rc = sj_pairlist_build(&s->sol.cells, p, &s->box, 0.0, 0.6, &s->pl, st))) {
            free(fx); free(fy); return rc;
        }
        memset(fx, 0, (size_t)nm * sizeof(double));
        memset(fy, 0, (size_t)nm * sizeof(double));
        worst = 0.0;
        for (int q = 0; q < s->pl.np; q++) {
            int i = s->pl.i[q], j = s->pl.j[q];
            double dx, dy, dv;
            sj_box_sep(&s->box, p->x[i], p->y[i], p->x[j], p->y[j], 0.0, &dx, &dy, &dv);
            double d = sqrt(dx * dx + dy * dy), ov = p->a[i] + p->a[j] - d;
            if (ov <= 0.0 || d == 0.0) continue;
            worst = fmax(worst, ov);
            double ux = dx / d, uy = dy / d;
            int wi = i < nm, wj = j < nm;
            double share = (wi && wj) ? 0.5 : 1.0;
            if (wi) { fx[i] -= share * ov * ux; fy[i] -= share * ov * uy; }
            if (wj) { fx[j] += share * ov * ux; fy[j] += share * ov * uy; }
        }
        if (worst < tol) break;
        for (int k = 0; k < nm; k++) {
            p->x[k] += 0.9 * fx[k];
            p->y[k] += 0.9 * fy[k];
            p->x[k] -= s->box.lx * floor(p->x[k] / s->box.lx);
            if (s->box.kind == SJ_GEOM_LE) {
                if (p->y[k] >= s->box.ly) { p->y[k] -= s->box.ly; p->x[k] -= s->box.le_shift; }
                else if (p->y[k] < 0.0) { p->y[k] += s->box.ly; p->x[k] += s->box.le_shift; }
                p->x[k] -= s->box.lx * floor(p->x[k] / s->box.lx);
            } else {
                p->y[k] = fmin(fmax(p->y[k], s->box.y_bot + 0.5), s->box.y_top - 0.5);
            }
        }
    }
    free(fx);
    free(fy);
    *done = worst < tol;
    return SJ_OK;
}

/* A row of touching bidisperse wall discs along y = yline, spanning lx exactly. */
static int wall_row_count(double lx, double as, double al) { return (int)ceil(lx / (as + al)); }

static void place_wall_row(sj_sim *s, int first, int count, double yline, int kind)
{
    sj_particles *p = &s->p;
    double as, al, sum = 0.0;
    sj_units_radii(s->prm.size_ratio, &as, &al);
    for (int k = 0; k < count; k++) {
        p->a[first + k] = (sj_rng_uniform(s->rng) < 0.5) ? as : al;
        sum += 2.0 * p->a[first + k];
    }
    /* spread the centres so the row tiles lx (neighbours overlap slightly when sum > lx) */
    double scale = s->box.lx / sum, xc = 0.0;
    for (int k = 0; k < count; k++) {
        double d = 2.0 * p->a[first + k] * scale;
        p->x[first + k] = xc + 0.5 * d;
        xc += d;
        p->y[first + k] = yline;
        p->kind[first + k] = (unsigned char)kind;
    }
}

/* Random sequential insertion of the mobile discs at radii scaled by c (grid hashing). */
static int insert_random(sj_sim *s, double c, sj_status *st)
{
    sj_particles *p = &s->p;
    int nm = p->n_mob;
    double amax = 0.0;
    for (int k = 0; k < p->n; k++) amax = fmax(amax, p->a[k]);
    double awall = 0.0;
    for (int k = nm; k < p->n; k++) awall = fmax(awall, p->a[k]);
    double cell = 2.0 * amax, ylo, yhi;
    if (s->box.kind == SJ_GEOM_WALLS) { ylo = s->box.y_bot; yhi = s->box.y_top; }
    else { ylo = 0.0; yhi = s->box.ly; }
    int ncx = (int)fmax(1.0, floor(s->box.lx / cell)), ncy = (int)fmax(1.0, floor((yhi - ylo) / cell));
    double cw = s->box.lx / ncx, ch = (yhi - ylo) / ncy;
    int *head = malloc((size_t)ncx * ncy * sizeof(int)), *next = malloc((size_t)p->n * sizeof(int));
    double *r = malloc((size_t)p->n * sizeof(double));
    if (!head || !next || !r) {
        free(head); free(next); free(r);
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory inserting %d particles", nm);
    }
    for (int k = 0; k < ncx * ncy; k++) head[k] = -1;
    for (int k = 0; k < p->n; k++) r[k] = (k < nm) ? c * p->a[k] : p->a[k];
#define CELL_OF(xx, yy) (((int)fmin(ncy - 1, fmax(0, floor(((yy) - ylo) / ch)))) * ncx + \
                         ((int)fmin(ncx - 1, fmax(0, floor((xx) / cw)))))
    for (int k = nm; k < p->n; k++) {
        int cc = CELL_OF(p->x[k], p->y[k]);
        next[k] = head[cc];
        head[cc] = k;
    }
    long tries_max = 2000L * nm + 100000L;
    long tries = 0;
    for (int k = 0; k < nm; k++) {
        int placed = 0;
        while (!placed) {
            if (++tries > tries_max) {
                free(head); free(next); free(r);
                return sj_fail(st, SJ_ERR_INPUT, "key 'phi_insert': random insertion of %d "
                               "particles failed (placed %d); lower phi_insert", nm, k);
            }
            double x = sj_rng_uniform(s->rng) * s->box.lx, y;
            if (s->box.kind == SJ_GEOM_WALLS) /* clear of the wall rows (radius <= awall) */
                y = ylo + awall + r[k] + sj_rng_uniform(s->rng) * (yhi - ylo - 2.0 * (awall + r[k]));
            else
                y = sj_rng_uniform(s->rng) * s->box.ly;
            int cx = (int)fmin(ncx - 1, floor(x / cw)), cy = (int)fmin(ncy - 1, fmax(0, floor((y - ylo) / ch)));
            int ok = 1;
            for (int oy = -1; oy <= 1 && ok; oy++) {
                int yy = cy + oy;
                if (s->box.kind == SJ_GEOM_LE) yy = (yy + ncy) % ncy;
                else if (yy < 0 || yy >= ncy) continue;
                /* Lees–Edwards images across y: check every x cell of that row (rare rows) */
                int across = s->box.kind == SJ_GEOM_LE && (cy + oy < 0 || cy + oy >= ncy);
                for (int ox = across ? 0 : -1; ox <= (across ? ncx - 1 : 1) && ok; ox++) {
                    int xx = across ? ox : (cx + ox + ncx) % ncx;
                    for (int m = head[yy * ncx + xx]; m >= 0; m = next[m]) {
                        double dx, dy, dv;
                        sj_box_sep(&s->box, x, y, p->x[m], p->y[m], 0.0, &dx, &dy, &dv);
                        double rr = r[k] + r[m];
                        if (dx * dx + dy * dy < rr * rr) { ok = 0; break; }
                    }
                    if (ncx < 3 && !across && ox == 0) break;
                }
                if (ncy < 3 && s->box.kind == SJ_GEOM_LE && oy == 0) break;
            }
            if (!ok) continue;
            p->x[k] = x;
            p->y[k] = y;
            int cc = CELL_OF(x, y);
            next[k] = head[cc];
            head[cc] = k;
            placed = 1;
        }
    }
#undef CELL_OF
    free(head);
    free(next);
    free(r);
    return SJ_OK;
}

static int grow_arrays(sj_sim *s, sj_status *st)
{
    int np = s->pl.np;
    if (np > s->w.cap_pair) {
        int cap = np + np / 8 + 64; /* lists grow slowly: 12 % slack */
        free(s->w.pf); free(s->w.pfs); free(s->w.pst); free(s->w.pimp); free(s->w.ig); free(s->w.L);
        free(s->w.vt);
        s->w.vt = malloc((size_t)cap * sizeof(double));
        s->w.pf = malloc((size_t)cap * 2 * sizeof(double));
        s->w.pfs = malloc((size_t)cap * 2 * sizeof(double));
        s->w.pst = malloc((size_t)cap);
        s->w.pimp = malloc((size_t)cap);
        s->w.ig = malloc((size_t)cap * sizeof(double));
        s->w.L = malloc((size_t)cap * sizeof(double));
        free(s->w.pcls);
        s->w.pcls = malloc((size_t)cap);
        if (!s->w.pf || !s->w.pfs || !s->w.pst || !s->w.pimp || !s->w.ig || !s->w.L || !s->w.pcls ||
            !s->w.vt) {
            s->w.cap_pair = 0;
            return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the work arrays of %d pairs", np);
        }
        s->w.cap_pair = cap;
    }
    return SJ_OK;
}

/* Lees–Edwards tiling: pack n / tile^2 particles, then repeat the (periodic, unsheared) box
 * tile x tile times. The copies are exact periodic images, so the tiled state is as valid as the
 * base one; it makes the N = 1e5..1e6 benchmark states cheap to build. */
static int init_tiled(sj_sim *s, const sj_params *prm, sj_status *st)
{
    int t = prm->tile, t2 = t * t;
    if (prm->n_particles % t2 != 0)
        return sj_fail(st, SJ_ERR_INPUT, "key 'tile' = %d: n_particles = %d is not a multiple of "
                       "tile^2", t, prm->n_particles);
    sj_params base = *prm;
    base.tile = 1;
    base.n_particles = prm->n_particles / t2;
    sj_sim b;
    int rc = sj_sim_init(&b, &base, st);
    if (rc) { sj_sim_free(&b); return rc; }
    memset(s, 0, sizeof *s);
    s->prm = *prm;
    sj_sim_derive(s);
    s->gdot = b.gdot;
    s->P_ext = b.P_ext;
    memcpy(s->rng, b.rng, sizeof s->rng);
    s->box = b.box;
    s->box.lx = t * b.box.lx;
    s->box.ly = t * b.box.ly;
    int nb = b.p.n;
    if ((rc = sj_particles_alloc(&s->p, nb * t2, st))) { sj_sim_free(&b); return rc; }
    s->p.n_mob = nb * t2;
    for (int ty = 0; ty < t; ty++)
        for (int tx = 0; tx < t; tx++)
            for (int k = 0; k < nb; k++) {
                int m = (ty * t + tx) * nb + b.p.id[k];
                s->p.x[m] = b.p.x[k] + tx * b.box.lx;
                s->p.y[m] = b.p.y[k] + ty * b.box.ly;
                s->p.a[m] = b.p.a[k];
                s->p.kind[m] = SJ_MOBILE;
            }
    sj_sim_free(&b);
    return sj_sim_update_pairs(s, 1, st);
}

void sj_sim_derive(sj_sim *s)
{
    const sj_params *prm = &s->prm;
    s->cp = (sj_contact_params){prm->kn, prm->kt, prm->mu_p, prm->f_rep,
                                strcmp(prm->kn_scaling, "pair_size") == 0};
    /* the parameter table admits only these four names */
    s->solver = strcmp(prm->solver, "cholmod") == 0    ? SJ_SOLVER_CHOLMOD
                : strcmp(prm->solver, "pcg") == 0      ? SJ_SOLVER_PCG
                : strcmp(prm->solver, "pcg_ssor") == 0 ? SJ_SOLVER_PCG_SSOR
                                                       : SJ_SOLVER_AUTO;
    s->ssor_order = strcmp(prm->ssor_order, "natural") == 0  ? SJ_SSOR_NATURAL
                    : strcmp(prm->ssor_order, "colour") == 0 ? SJ_SSOR_COLOUR
                                                             : -1;
    s->wall_schur = strcmp(prm->wall_solve, "schur") == 0;
    s->force_norm_max = strcmp(prm->pcg_force_norm, "max") == 0;
}

int sj_sim_init(sj_sim *s, const sj_params *prm, sj_status *st)
{
    /* system.init: a given configuration replaces the packing generator (sim/init_file.h) */
    if (prm->init[0]) return sj_sim_init_from_file(s, prm, st);
    if (prm->init_height > 0.0)
        return sj_fail(st, SJ_ERR_INPUT, "key 'init_height' = %g restacks a configuration: it "
                       "needs system.init", prm->init_height);
    if (prm->tile > 1) {
        if (strcmp(prm->geometry, "lees_edwards") != 0)
            return sj_fail(st, SJ_ERR_INPUT, "key 'tile' = %d: tiling needs geometry = "
                           "lees_edwards", prm->tile);
        return init_tiled(s, prm, st);
    }
    memset(s, 0, sizeof *s);
    s->prm = *prm;
    sj_sim_derive(s);
    sj_rng_seed(s->rng, (uint64_t)prm->seed);
    int nm = prm->n_particles;
    double r = prm->size_ratio, as, al;
    sj_units_radii(r, &as, &al); /* a = the small radius (docs/physics.md §2) */
    /* equal area: N_s a_s^2 = N_l a_l^2 */
    int nl = (int)lround(nm / (1.0 + r * r)), ns = nm - nl;
    double ap = M_PI * (ns * as * as + nl * al * al);
    s->box.kind = strcmp(prm->geometry, "walls") == 0 ? SJ_GEOM_WALLS : SJ_GEOM_LE;
    int nw = 0;
    if (s->box.kind == SJ_GEOM_WALLS) {
        /* l_x from the fill fraction in the space left between the wall rows */
        double awall = 0.5 * (as + al);
        s->box.lx = ap / (prm->phi * (prm->H - 2.0 * awall));
        if (prm->H <= 4.0 * al)
            return sj_fail(st, SJ_ERR_INPUT, "key 'H' = %g: the gap must exceed 4 large radii",
                           prm->H);
        if (s->box.lx < 4.0 * al)
            return sj_fail(st, SJ_ERR_INPUT, "key 'H' = %g is too large for n_particles = %d: l_x "
                           "= %.3g < 4 large radii", prm->H, nm, s->box.lx);
        s->box.y_bot = 0.0;
        s->box.y_top = prm->H;
        nw = 2 * wall_row_count(s->box.lx, as, al);
    } else {
        s->box.lx = sqrt(ap / (prm->phi * prm->aspect));
        s->box.ly = prm->aspect * s->box.lx;
    }
    sj_sim_set_initial_rate(s);
    int rc = sj_particles_alloc(&s->p, nm + nw, st);
    if (rc) return rc;
    s->p.n_mob = nm;
    for (int k = 0; k < nm; k++) s->p.a[k] = (k < nl) ? al : as;
    for (int k = nm - 1; k > 0; k--) { /* shuffle the sizes */
        int m = (int)(sj_rng_uniform(s->rng) * (k + 1));
        double t = s->p.a[k]; s->p.a[k] = s->p.a[m]; s->p.a[m] = t;
    }
    if (nw) {
        place_wall_row(s, nm, nw / 2, s->box.y_bot, SJ_WALL_BOT);
        place_wall_row(s, nm + nw / 2, nw / 2, s->box.y_top, SJ_WALL_TOP);
    }
    /* insert small, then grow the radii to full size, removing overlaps at each stage (24 stages and
     * up to 40 000 final relaxation sweeps: walls fills pack up to phi = 0.81, near the flow-rule
     * phi of a preparation; the loop stops as soon as the overlaps are below tolerance) */
    double c0 = sqrt(prm->phi_insert / prm->phi);
    if ((rc = insert_random(s, c0, st))) return rc;
    double *a_full = malloc((size_t)nm * sizeof(double));
    if (!a_full) return sj_fail(st, SJ_ERR_NOMEM, "out of memory for %d radii", nm);
    memcpy(a_full, s->p.a, (size_t)nm * sizeof(double));
    int stages = 24;
    for (int stage = 0; stage <= stages; stage++) {
        double c = stage == stages ? 1.0 : c0 * pow(1.0 / c0, (double)stage / stages); /* exact radii */
        for (int k = 0; k < nm; k++) s->p.a[k] = c * a_full[k];
        int last = stage == stages, done = 0;
        rc = relax_overlaps(s, last ? 1e-3 : 2e-2, last ? 40000 : 400, &done, st);
        if (rc) { free(a_full); return rc; }
        if (last && !done) {
            free(a_full);
            return sj_fail(st, SJ_ERR_INPUT, "key 'phi' = %g: cannot build an overlap-free "
                           "packing at this area fraction", prm->phi);
        }
    }
    free(a_full);
    /* the real pair list; its history starts empty */
    s->pl.np = 0;
    return sj_sim_update_pairs(s, 1, st);
}

void sj_sim_free(sj_sim *s)
{
    sj_particles_free(&s->p);
    sj_pairs_free(&s->pl);
    sj_cells_free(&s->sol.cells);
    sj_res_free(&s->sol.res);
    sj_reorder_work_free(&s->sol.reo);
    sj_op_free(&s->sol.op);
    sj_bjacobi3_free(&s->sol.bj);
    sj_ssor_free(&s->sol.ssor);
    sj_pcg_work_free(&s->sol.pw);
    free(s->w.blocks);
    free(s->w.fs); free(s->w.pf); free(s->w.pfs); free(s->w.pst); free(s->w.pimp); free(s->x); free(s->w.b); free(s->w.tbuf);
    free(s->w.vt);
    free(s->w.ig); free(s->w.L); free(s->w.pcls);
    memset(s, 0, sizeof *s);
}

/* ---------------------------------------------------------------- pair list */

int sj_sim_update_pairs(sj_sim *s, int force, sj_status *st)
{
    sj_particles *p = &s->p;
    if (!force) {
        double dmax2 = 0.0;
        for (int k = 0; k < p->n; k++)
            dmax2 = fmax(dmax2, p->dxa[k] * p->dxa[k] + p->dya[k] * p->dya[k]);
        /* any pair within the list distance r has moved apart by at most 2 max|d'| + dgamma r */
        if (2.0 * sqrt(dmax2) + s->dgamma_rebuild * list_distance_max(s) < s->prm.skin) return SJ_OK;
    }
    /* memory order along a Morton curve before the list is rebuilt (the reorder remaps the old
     * list, whose history the rebuild then carries over) */
    int rc = s->prm.reorder ? sj_sim_reorder_ws(s, &s->sol.reo, st) : SJ_OK;
    if (rc == SJ_ERR_NOMEM) return rc;
    if (rc) sj_status_clear(st); /* a list that is not CSR is not reordered; the rebuild makes one */
    if ((rc = sj_pairlist_build(&s->sol.cells, p, &s->box, s->prm.h_cut, s->prm.skin, &s->pl, st)))
        return rc;
    memset(p->dxa, 0, (size_t)p->n * sizeof(double));
    memset(p->dya, 0, (size_t)p->n * sizeof(double));
    s->dgamma_rebuild = 0.0;
    s->n_rebuild++;
    s->sol.pattern_dirty = 1;
    return grow_arrays(s, st);
}

void sj_sim_geometry(sj_sim *s)
{
    const sj_particles *p = &s->p;
    sj_pairs *pl = &s->pl;
#pragma omp parallel for schedule(static)
    for (int q = 0; q < pl->np; q++) {
        int i = pl->i[q], j = pl->j[q];
        double dx, dy, dv;
        sj_box_sep(&s->box, p->x[i], p->y[i], p->x[j], p->y[j], s->gdot, &dx, &dy, &dv);
        double d = sqrt(dx * dx + dy * dy);
        pl->dist[q] = d;
        pl->nx[q] = dx / d;
        pl->ny[q] = dy / d;
        pl->h[q] = 2.0 * (d - p->a[i] - p->a[j]) / (p->a[i] + p->a[j]);
        pl->dvx_inf[q] = dv; /* image velocity offset; the affine relative velocity is gdot dy */
    }
}

/* ---------------------------------------------------------------- forces and solve */

/* Non-affine velocity V' = V - V_inf of pair q's partner j when j is a frozen wall particle,
 * without the top-wall unknown: the wall translates with v_inf at its own height (the top wall at
 * gdot y_top, the bottom at rest) and does not rotate, so w' = 0 - w_inf = +gdot/2. Mobile
 * partners: zero (their V' is the unknown). Particle i of a pair is always mobile. */
static void pair_v0_wall(const sj_sim *s, int q, double *vj0)
{
    int j = s->pl.j[q];
    vj0[0] = vj0[1] = vj0[2] = 0.0;
    if (s->p.kind[j] == SJ_MOBILE) return;
    double vwall = s->p.kind[j] == SJ_WALL_TOP ? s->gdot * s->box.y_top : 0.0;
    vj0[0] = vwall - s->gdot * s->p.y[j];
    vj0[2] = 0.5 * s->gdot;
}

/* The radius class of every listed pair (serial; a few classes: bidisperse particles and the
 * wall radius), with the Jeffrey–Onishi prefactors of each evaluated once. Pairs beyond
 * SJ_SIM_MAX_CLASS classes are marked SJ_SIM_NO_CLASS and evaluated per pair. */
static void classify_pairs(sj_sim *s)
{
    const sj_pairs *pl = &s->pl;
    const double *a = s->p.a;
    s->w.n_cls = 0;
    int last = -1;
    for (int q = 0; q < pl->np; q++) {
        const double ai = a[pl->i[q]], aj = a[pl->j[q]];
        int c = last;
        if (c < 0 || s->w.cls_a[c][0] != ai || s->w.cls_a[c][1] != aj) {
            for (c = 0; c < s->w.n_cls; c++)
                if (s->w.cls_a[c][0] == ai && s->w.cls_a[c][1] == aj) break;
            if (c == s->w.n_cls) {
                if (c == SJ_SIM_MAX_CLASS) {
                    s->w.pcls[q] = SJ_SIM_NO_CLASS;
                    continue;
                }
                s->w.cls_a[c][0] = ai;
                s->w.cls_a[c][1] = aj;
                sj_lub_class_ref(ai, aj, &s->w.cls_lub[c]);
                sj_lub_strain_class_ref(ai, aj, &s->w.cls_str[c]);
                s->w.n_cls++;
            }
        }
        s->w.pcls[q] = (unsigned char)c;
        last = c;
    }
}

/* The class prefactors of pair q: its row of the class table, or (a pair beyond the table)
 * evaluated into *tmp. */
static inline const sj_lub_class *pair_class(const sj_sim *s, int q, sj_lub_class *tmp)
{
    const int c = s->w.pcls[q];
    if (c != SJ_SIM_NO_CLASS) return &s->w.cls_lub[c];
    sj_lub_class_ref(s->p.a[s->pl.i[q]], s->p.a[s->pl.j[q]], tmp);
    return tmp;
}

static inline const sj_lub_strain *pair_strain_class(const sj_sim *s, int q, sj_lub_strain *tmp)
{
    const int c = s->w.pcls[q];
    if (c != SJ_SIM_NO_CLASS) return &s->w.cls_str[c];
    sj_lub_strain_class_ref(s->p.a[s->pl.i[q]], s->p.a[s->pl.j[q]], tmp);
    return tmp;
}

/* The lubrication (and dashpot) coefficients of pair q from its class and this step's gap
 * functions s->w.ig, s->w.L (gap_functions; the operator's stream is built from the same). */
static inline void pair_coef_gap(const sj_sim *s, int q, sj_lub_coef *c)
{
    sj_lub_class tmp;
    const sj_lub_class *k = pair_class(s, q, &tmp);
    const double ig = s->w.ig[q], L = s->w.L[q];
    *c = (sj_lub_coef){k->xa * ig, k->ya * L, k->b1 * L, k->b2 * L, k->c1 * L, k->c2 * L,
                       k->c12 * L};
}

/* R_FE:E_inf of pair q in simple shear at this step's rate, added into fi, fj. */
static inline void pair_strain(const sj_sim *s, int q, double *fi, double *fj)
{
    sj_lub_strain tmp;
    sj_lub_strain_apply_ref(pair_strain_class(s, q, &tmp), s->w.ig[q], s->w.L[q], s->pl.nx[q],
                            s->pl.ny[q], 0.0, 0.5 * s->gdot, fi, fj);
}

/* Hydrodynamic force and torque ON pair q's particles at the non-affine velocities vi, vj
 * (V' = V - V_inf, lab frame; the Lees–Edwards image offset is part of V_inf): the SM3 form
 * -R_lub.(V'_i, V'_j) + R_FE:E_inf (docs/physics.md §4), with this step's gap functions. Adds
 * into fi, fj. Simple shear v_inf = (gdot y, 0): E_inf = [[0, gdot/2], [gdot/2, 0]]. */
static void pair_hydro(const sj_sim *s, int q, const double *vi, const double *vj, double *fi,
                       double *fj)
{
    sj_lub_coef c;
    double ri[3] = {0, 0, 0}, rj[3] = {0, 0, 0};
    pair_coef_gap(s, q, &c);
    sj_lub_pair_apply_ref(&c, s->pl.nx[q], s->pl.ny[q], vi, vj, ri, rj);
    for (int a = 0; a < 3; a++) {
        fi[a] -= ri[a];
        fj[a] -= rj[a];
    }
    pair_strain(s, q, fi, fj);
}

/* The implicit spring block of pair q in this solve (kernels/contact.h sj_contact_stiffness,
 * docs/physics.md §6): 1 and *c for a contact that implicit_contacts marked, else 0. The pair
 * list has the mobile particle at i. */
static int pair_stiff(const sj_sim *s, int q, sj_lub_coef *c)
{
    if (!s->w.pimp[q]) return 0;
    sj_contact_stiffness(&s->cp, s->p.a[s->pl.i[q]], s->p.a[s->pl.j[q]], s->w.pst[q], s->dt_imp, c);
    return 1;
}

static double spring_dt_bound(const sj_sim *s, int q);

/* Which contacts carry an implicit block this solve (s->w.pimp, after springs): with the implicit
 * springs on (s->dt_imp > 0), those whose explicit update would not be safe at the step the
 * blocks are built for, dt_imp > spring_cfl * 2 zeta / k (spring_dt_bound; spring_cfl = 0:
 * every contact). The others stay explicit, and add no stiffness to the solve. */
static void implicit_contacts(sj_sim *s)
{
    const sj_pairs *pl = &s->pl;
    const double cfl = s->prm.spring_cfl;
#pragma omp parallel for schedule(static)
    for (int q = 0; q < pl->np; q++)
        s->w.pimp[q] = s->dt_imp > 0.0 && s->w.pst[q] != SJ_CT_NONE &&
                     (cfl <= 0.0 || s->dt_imp > cfl * spring_dt_bound(s, q));
}

/* Force ON pair q's particles of its implicit spring block at lab-frame velocities vi, vj
 * (the image offset already in vj): -dt K_s (V_i, V_j), added into fi, fj. */
static void stiff_force(const sj_sim *s, const sj_lub_coef *c, int q, const double *vi,
                        const double *vj, double *fi, double *fj)
{
    double ri[3] = {0, 0, 0}, rj[3] = {0, 0, 0};
    sj_lub_pair_apply_ref(c, s->pl.nx[q], s->pl.ny[q], vi, vj, ri, rj);
    for (int a = 0; a < 3; a++) {
        fi[a] -= ri[a];
        fj[a] -= rj[a];
    }
}

/* The change of pair q's implicit springs over the step (block c) at the solved lab-frame
 * velocities p->vx, vy, w (the image offset on j), added into fi, fj: the part of the pair
 * forces the solve carries for them (sj_sim_solve, spring_violation). */
static void stiff_change(const sj_sim *s, const sj_lub_coef *c, int q, double *fi, double *fj)
{
    const sj_particles *p = &s->p;
    const sj_pairs *pl = &s->pl;
    int i = pl->i[q], j = pl->j[q];
    const double vl_i[3] = {p->vx[i], p->vy[i], p->w[i]};
    const double vl_j[3] = {p->vx[j] + pl->dvx_inf[q], p->vy[j], p->w[j]};
    stiff_force(s, c, q, vl_i, vl_j, fi, fj);
}

/* How the implicit block of contact q breaks the contact law at the end of the step
 * (docs/physics.md §6), at the solved lab-frame velocities: the linearised spring
 * f_s(t) - dt K_s V is a line through the current force, and goes on past the law's kinks.
 * SPRING_PULLS: the normal force pulls (the contact opens within the step; the spring on i is
 * kn h n with n from i to j, so a positive n-component pulls). SPRING_SLIPS: a sticking
 * contact's tangential force exceeds the Coulomb bound mu_p (f_n - f_rep) (it slides within the
 * step). 0: neither, or no block. */
enum { SPRING_OK = 0, SPRING_PULLS = 1, SPRING_SLIPS = 2 };
static int spring_violation(const sj_sim *s, int q)
{
    const sj_pairs *pl = &s->pl;
    sj_lub_coef cs;
    if (!pair_stiff(s, q, &cs)) return SPRING_OK;
    double fi[3] = {s->w.pfs[2 * q], s->w.pfs[2 * q + 1], 0.0}, fj[3] = {0, 0, 0};
    stiff_change(s, &cs, q, fi, fj);
    const double nx = pl->nx[q], ny = pl->ny[q];
    const double fn = -(fi[0] * nx + fi[1] * ny); /* repulsion > 0 */
    if (fn < 0.0) return SPRING_PULLS;
    if (s->w.pst[q] == SJ_CT_STICK) {
        const double ft = fi[0] * -ny + fi[1] * nx;
        if (fabs(ft) > s->cp.mu_p * fmax(fn - s->cp.f_rep, 0.0)) return SPRING_SLIPS;
    }
    return SPRING_OK;
}

int sj_sim_spring_violations(const sj_sim *s)
{
    int n = 0;
#pragma omp parallel for schedule(static) reduction(+ : n)
    for (int q = 0; q < s->pl.np; q++) n += spring_violation(s, q) != SPRING_OK;
    return n;
}

/* Release what spring_violation finds: a contact that pulls loses its block (s->w.pimp[q] = 0)
 * and keeps its explicit force f_s(t), which is repulsive; a sticking contact that slips keeps
 * its normal block and loses the tangential one (labelled sliding for the rest of the step: its
 * tangential force is the explicit k_t xi(t), within the bound; the next step's springs label it
 * again from xi). Returns how many were released. */
static int release_springs(sj_sim *s)
{
    int n = 0;
#pragma omp parallel for schedule(static) reduction(+ : n)
    for (int q = 0; q < s->pl.np; q++) {
        const int v = spring_violation(s, q);
        if (v == SPRING_PULLS) s->w.pimp[q] = 0;
        else if (v == SPRING_SLIPS) s->w.pst[q] = SJ_CT_SLIDE;
        n += v != SPRING_OK;
    }
    return n;
}

/* 1/g and log(1/g) of every pair, once per step (dispatched SIMD kernel, chunk per thread). */
static void gap_functions(sj_sim *s)
{
    const sj_kernels *K = sj_dispatch();
    const sj_pairs *pl = &s->pl;
#pragma omp parallel
    {
        int nt = omp_get_num_threads(), t = omp_get_thread_num();
        int q0 = (int)((long)pl->np * t / nt), q1 = (int)((long)pl->np * (t + 1) / nt);
        K->pairs_gap(q1 - q0, pl->h + q0, s->prm.delta, s->prm.h_cut, s->w.ig + q0, s->w.L + q0);
    }
}

int sj_sim_reserve_dof(sj_sim *s, int n, sj_status *st)
{
    if (n <= s->cap_dof) return SJ_OK;
    free(s->x); free(s->w.b);
    s->x = calloc((size_t)n, sizeof(double));
    s->w.b = calloc((size_t)n, sizeof(double));
    s->cap_dof = (s->x && s->w.b) ? n : 0;
    if (!s->cap_dof) {
        free(s->x); free(s->w.b);
        s->x = s->w.b = NULL;
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for %d unknowns", n);
    }
    return SJ_OK;
}

/* Per-thread accumulation buffers (docs/style.md practice 13): thread t owns tbuf[t * len ...]; pair
 * loops run with a static schedule, each thread adds its pairs' contributions to its buffer, and
 * sum_thread_buffers adds the buffers in thread order. The result is bitwise reproducible for a
 * fixed thread count. Returns the buffer of this thread (zeroed), called inside the region. */
static int ensure_tbuf(sj_sim *s, size_t len, sj_status *st)
{
    int T = omp_get_max_threads();
    size_t need = (size_t)T * len;
    if (need > s->w.cap_tbuf) {
        free(s->w.tbuf);
        s->w.tbuf = malloc(need * sizeof(double));
        s->w.cap_tbuf = s->w.tbuf ? need : 0;
        if (!s->w.tbuf)
            return sj_fail(st, SJ_ERR_NOMEM, "out of memory for %d thread buffers of %zu values", T,
                           len);
    }
    s->w.tbuf_len = len;
    s->w.tbuf_threads = T;
    return SJ_OK;
}

static double *thread_buffer(sj_sim *s)
{
    double *f = s->w.tbuf + (size_t)omp_get_thread_num() * s->w.tbuf_len;
    memset(f, 0, s->w.tbuf_len * sizeof(double));
    return f;
}

/* out[k] (+)= sum over the threads of the region that filled the buffers, in thread order. */
static void sum_thread_buffers(const sj_sim *s, int nthreads, double *out, int add)
{
    size_t len = s->w.tbuf_len;
#pragma omp parallel for schedule(static)
    for (size_t k = 0; k < len; k++) {
        double v = add ? out[k] : 0.0;
        for (int t = 0; t < nthreads; t++) v += s->w.tbuf[(size_t)t * len + k];
        out[k] = v;
    }
}

/* Contact springs with the critical-load rule (updates xi), spring force per particle fs[3 n]
 * and per pair (force on i, pfs). */
static int springs(sj_sim *s, sj_status *st)
{
    sj_particles *p = &s->p;
    sj_pairs *pl = &s->pl;
    int rc = ensure_tbuf(s, (size_t)3 * p->n, st);
    if (rc) return rc;
    int used = 1;
    const sj_kernels *K = sj_dispatch();
#pragma omp parallel
    {
        double *f = thread_buffer(s);
        int nt = omp_get_num_threads(), t = omp_get_thread_num();
#pragma omp single
        used = nt;
        /* this thread's contiguous chunk of pairs, in blocks through the batch kernel (block
         * results on the stack: no per-pair scratch arrays), then the block's scatter */
        enum { BLK = 512 };
        double bfi[3 * BLK], btj[BLK];
        int q0 = (int)((long)pl->np * t / nt), q1 = (int)((long)pl->np * (t + 1) / nt);
        for (int b0 = q0; b0 < q1; b0 += BLK) {
            int m = q1 - b0 < BLK ? q1 - b0 : BLK;
            K->pairs_spring(m, pl->i + b0, pl->j + b0, p->a, pl->h + b0, pl->nx + b0, pl->ny + b0,
                            pl->xi + b0, &s->cp, s->w.pst + b0, bfi, btj);
            for (int r = 0; r < m; r++) {
                int q = b0 + r, i = pl->i[q], j = pl->j[q];
                const double *fi = bfi + 3 * r;
                pl->contact[q] = s->w.pst[q] != SJ_CT_NONE;
                s->w.pfs[2 * q] = fi[0];
                s->w.pfs[2 * q + 1] = fi[1];
                if (s->w.pst[q] == SJ_CT_NONE) continue;
                for (int c = 0; c < 3; c++) f[3 * i + c] += fi[c];
                f[3 * j] -= fi[0];
                f[3 * j + 1] -= fi[1];
                f[3 * j + 2] += btj[r];
            }
        }
    }
    sum_thread_buffers(s, used, s->w.fs, 0);
    return SJ_OK;
}

/* Right-hand side b = P^T (F_springs - R_L V_0 + R_FE:E_inf) - P_ext l_x e_wall
 * (docs/physics.md §5): the springs, the pair resistances acting on the walls' known non-affine
 * motion V_0 (pair_v0_wall: zero for mobile partners), the SM3 strain coupling, and the imposed
 * pressure on the top-wall unknown. */
static int build_rhs(sj_sim *s, sj_status *st)
{
    const sj_particles *p = &s->p;
    const sj_pairs *pl = &s->pl;
    int nm = p->n_mob, walls = s->box.kind == SJ_GEOM_WALLS, nd = 3 * nm + walls;
    double *b = s->w.b;
    for (int k = 0; k < 3 * nm; k++) b[k] = s->w.fs[k];
    if (walls) {
        b[3 * nm] = -s->P_ext * s->box.lx;
        for (int k = nm; k < p->n; k++)
            if (p->kind[k] == SJ_WALL_TOP) b[3 * nm] += s->w.fs[3 * k + 1];
    }
    int rc = ensure_tbuf(s, (size_t)nd, st);
    if (rc) return rc;
    int used = 1;
#pragma omp parallel
    {
        double *f = thread_buffer(s);
#pragma omp single
        used = omp_get_num_threads();
#pragma omp for schedule(static)
        for (int q = 0; q < pl->np; q++) {
            if (pl->h[q] >= s->prm.h_cut) continue;
            int i = pl->i[q], j = pl->j[q];
            double vi0[3] = {0, 0, 0}, vj0[3], fi[3] = {0, 0, 0}, fj[3] = {0, 0, 0};
            pair_v0_wall(s, q, vj0);
            if (p->kind[j] == SJ_MOBILE) pair_strain(s, q, fi, fj); /* V_0 = 0: no -R_L V_0 */
            else pair_hydro(s, q, vi0, vj0, fi, fj);
            sj_lub_coef cs;
            if (pair_stiff(s, q, &cs)) { /* the springs act on the lab-frame motion: its known
                                          * part, the affine flow plus a wall's own V_0 */
                const double vl_i[3] = {s->gdot * p->y[i], 0.0, -0.5 * s->gdot};
                const double vl_j[3] = {s->gdot * p->y[j] + pl->dvx_inf[q] + vj0[0], vj0[1],
                                        -0.5 * s->gdot + vj0[2]};
                stiff_force(s, &cs, q, vl_i, vl_j, fi, fj);
            }
            for (int cc = 0; cc < 3; cc++) f[3 * i + cc] += fi[cc];
            if (p->kind[j] == SJ_MOBILE)
                for (int cc = 0; cc < 3; cc++) f[3 * j + cc] += fj[cc];
            else if (p->kind[j] == SJ_WALL_TOP)
                f[3 * nm] += fj[1];
        }
    }
    sum_thread_buffers(s, used, b, 1);
    return SJ_OK;
}

/* Reference path: assemble R on the fixed pattern and solve with CHOLMOD. */
static int solve_cholmod(sj_sim *s, sj_status *st)
{
    sj_particles *p = &s->p;
    sj_pairs *pl = &s->pl;
    int nm = p->n_mob, walls = s->box.kind == SJ_GEOM_WALLS, wall_dof = walls ? 1 : 0;
    if (s->sol.pattern_dirty || s->sol.res.n_dof != 3 * nm + wall_dof) {
        sj_res_set_mode(&s->sol.res, s->prm.cholmod_mode);
        int rc = sj_res_pattern(&s->sol.res, p, pl, wall_dof, st);
        if (rc) return rc;
        s->sol.pattern_dirty = 0;
    }
    int nd = s->sol.res.n_dof;
    sj_res_zero(&s->sol.res);
    for (int k = 0; k < nm; k++) {
        double D[9] = {p->a[k], 0, 0, 0, p->a[k], 0, 0, 0, sj_drag_rot(p->a[k])};
        sj_res_add_diag(&s->sol.res, k, D);
    }
    for (int k = nm; k < p->n; k++) /* Stokes drag of the permeable top wall */
        if (walls && p->kind[k] == SJ_WALL_TOP) sj_res_add_wall_diag(&s->sol.res, p->a[k]);
    for (int q = 0; q < pl->np; q++) {
        if (pl->h[q] >= s->prm.h_cut) continue;
        sj_lub_coef c, cs;
        double M[36];
        pair_coef_gap(s, q, &c); /* the step's gap functions (gap_functions), as the fast path */
        if (pair_stiff(s, q, &cs)) {
            c.xa += cs.xa; c.ya += cs.ya; c.b1 += cs.b1; c.b2 += cs.b2;
            c.c1 += cs.c1; c.c2 += cs.c2; c.c12 += cs.c12;
        }
        sj_lub_pair_matrix_ref(&c, pl->nx[q], pl->ny[q], M);
        sj_res_add_pair(&s->sol.res, q, pl->i[q], pl->j[q], p->kind[pl->j[q]], M);
    }
    const int schur = walls && s->wall_schur;
    int rc = sj_res_factor_solve(&s->sol.res, s->w.b, s->x, schur, st);
    s->solve_iters = 0;
    s->solve_excess = NAN;
    s->solve_path = SJ_PATH_CHOLMOD;
    s->n_cholmod++;
    if (rc) {
        const int d = s->sol.res.not_posdef_dof, part = d / 3;
        if (!st) return rc;
        if (d >= 0 && part < nm) {
            size_t l = strlen(st->msg);
            snprintf(st->msg + l, sizeof st->msg - l, " (particle id %d)", p->id[part]);
        } else if (d >= 0) {
            size_t l = strlen(st->msg);
            snprintf(st->msg + l, sizeof st->msg - l, " (top wall)");
        }
        return sj_status_wrap(st, rc, "step %lld, strain %.6g", s->step, s->strain);
    }
    /* residual of the returned solution, in the thread buffer (free between the pair loops) */
    if ((rc = ensure_tbuf(s, (size_t)nd, st))) return rc;
    double *y = s->w.tbuf;
    sj_res_apply(&s->sol.res, s->x, y);
    double rr = 0.0, bb = 0.0;
    for (int k = 0; k < nd; k++) {
        rr += (s->w.b[k] - y[k]) * (s->w.b[k] - y[k]);
        bb += s->w.b[k] * s->w.b[k];
    }
    s->solve_resid = bb > 0 ? sqrt(rr / bb) : sqrt(rr);
    return SJ_OK;
}

/* The fallback reason of a failed set-up step. */
static int setup_reason(int code)
{
    return code == SJ_ERR_NOMEM ? SJ_FB_SETUP_NOMEM : SJ_FB_SETUP_OPERATOR;
}

/* The operator, its diagonal blocks and the block-Jacobi inverses of the current geometry, and
 * the PCG work vectors. Returns 0, or the SJ_FB_SETUP_* reason when one of them cannot be built
 * (no memory, more radii than the operator handles, a diagonal block not SPD), with the detail
 * in st. */
static int pcg_setup(sj_sim *s, int wall_dof, sj_status *st)
{
    sj_particles *p = &s->p;
    int nm = p->n_mob, nd = 3 * nm + wall_dof;
    /* the step's gap functions (gap_functions), also used by the right-hand side, and the
     * implicit spring blocks of the contacts (pair_stiff) in the stream */
    const sj_op_springs sp = {s->w.pimp, s->w.pst, &s->cp, s->dt_imp};
    SJ_TIMER_START(setup_op_build);
    int orc = sj_op_build_springs(&s->sol.op, p, &s->pl, s->w.ig, s->w.L, s->prm.delta,
                                  s->prm.h_cut, wall_dof, s->dt_imp > 0.0 ? &sp : NULL, st);
    SJ_TIMER_STOP(setup_op_build);
    if (orc) return setup_reason(orc);
    if (s->w.cap_blocks < 9 * nm) {
        free(s->w.blocks);
        s->w.blocks = malloc((size_t)9 * nm * sizeof(double));
        s->w.cap_blocks = s->w.blocks ? 9 * nm : 0;
        if (!s->w.blocks)
            return setup_reason(sj_fail(st, SJ_ERR_NOMEM, "out of memory for %d diagonal blocks",
                                        nm));
    }
    double wdiag = 0.0;
    SJ_TIMER_START(setup_diag);
    orc = sj_op_diag_blocks(&s->sol.op, s->w.blocks, &wdiag, st);
    SJ_TIMER_STOP(setup_diag);
    if (orc) return setup_reason(orc);
    s->w.wdiag = wdiag;
    if (!s->sol.bj || s->sol.bj->nb != nm || s->sol.bj->tail != wall_dof) {
        sj_bjacobi3_free(&s->sol.bj);
        s->sol.bj = sj_bjacobi3_alloc(nm, wall_dof);
    }
    if (!s->sol.pw || s->sol.pw->n < nd) {
        sj_pcg_work_free(&s->sol.pw);
        s->sol.pw = sj_pcg_work_alloc(nd);
    }
    if (!s->sol.bj || !s->sol.pw)
        return setup_reason(sj_fail(st, SJ_ERR_NOMEM, "out of memory for the preconditioner and "
                                    "PCG vectors (%d unknowns)", nd));
    SJ_TIMER_START(setup_bjacobi);
    int brc = sj_bjacobi3_build(s->sol.bj, s->w.blocks, wdiag, st);
    SJ_TIMER_STOP(setup_bjacobi);
    return brc ? SJ_FB_SETUP_PRECOND : 0;
}

const char *sj_fallback_name(int reason)
{
    switch (reason) {
    case SJ_FB_NONE: return "none";
    case SJ_PCG_MAXIT: return "PCG reached pcg_maxit";
    case SJ_PCG_INDEFINITE_A: return "PCG: operator not positive definite";
    case SJ_PCG_INDEFINITE_M: return "PCG: preconditioner not positive definite";
    case SJ_PCG_NAN: return "PCG: NaN/Inf";
    case SJ_PCG_BREAKDOWN: return "PCG breakdown (attainable accuracy above pcg_tol)";
    case SJ_PCG_BADARG: return "PCG: bad argument";
    case SJ_FB_SETUP_NOMEM: return "out of memory in the PCG set-up";
    case SJ_FB_SETUP_OPERATOR: return "the matrix-free operator refused the pair data";
    case SJ_FB_SETUP_PRECOND: return "a block-Jacobi block is not positive definite";
    default: return "unknown";
    }
}

/* The stopping test of a PCG solve (docs/numerics.md "Stopping test"). With pcg_force_tol = 0,
 * the relative 2-norm test at pcg_tol. Else the bound is eps = pcg_force_tol times the largest
 * force on one particle of the right-hand side, fmax = max_k |(b_x, b_y)_k| (springs, strain
 * coupling, the walls' motion), and pcg_force_norm says what must stay below it:
 *   2    the residual 2-norm over every particle's force and torque and the top wall's;
 *   max  each body's: particle k's |(r_x, r_y, r_theta)_k| (torque in units of F_u a), and the
 *        top wall's |r_wall| below eps max(fmax, |b_wall|) (the wall carries the load of a whole
 *        row, so its own load sets its scale where that is larger).
 * With max, the block-Jacobi CG tests every body itself (sj_pcg_opts.force_bound). SSOR-CG stops
 * on a relative 2-norm: its target is a prediction, 0.9 eps fmax rho / |b| with rho the ratio the
 * last solve had (sim.h pcg_rho); the returned residual is checked (sj_pcg_body_excess) and CG
 * goes on with a lower target where it misses. */
typedef struct {
    int max;           /* the per-body test */
    double bound;      /* eps fmax (0: the relative test at pcg_tol) */
    double bound_wall; /* max: the top wall's bound */
    double bnorm;      /* |b|_2 */
} stop_test;

static stop_test stop_test_of(const sj_sim *s, int nd)
{
    stop_test t = {s->force_norm_max, 0.0, 0.0, 0.0};
    const double *b = s->w.b;
    double fmax2 = 0.0, bb = 0.0;
    for (int k = 0; k < s->p.n_mob; k++)
        fmax2 = fmax(fmax2, b[3 * k] * b[3 * k] + b[3 * k + 1] * b[3 * k + 1]);
    for (int k = 0; k < nd; k++) bb += b[k] * b[k];
    t.bnorm = sqrt(bb);
    if (!(s->prm.pcg_force_tol > 0.0) || !(bb > 0.0) || !(fmax2 > 0.0)) {
        t.max = 0;
        return t;
    }
    t.bound = s->prm.pcg_force_tol * sqrt(fmax2);
    t.bound_wall = nd > 3 * s->p.n_mob ? fmax(t.bound, s->prm.pcg_force_tol * fabs(b[nd - 1]))
                                       : t.bound;
    return t;
}

/* The relative 2-norm target of the solver for test t. */
static double stop_tol(const sj_sim *s, const stop_test *t)
{
    if (!(t->bound > 0.0)) return s->prm.pcg_tol;
    const double rho = t->max && s->pcg_rho > 1.0 ? s->pcg_rho : 1.0;
    /* 0.9: the next solve's ratio is not quite the last one's (solve_pcg checks) */
    return fmin(1.0, (t->max ? 0.9 * rho : 1.0) * t->bound / t->bnorm);
}

/* solver = auto on one thread: SSOR-CG (serial sweeps) below this many mobile particles, the
 * block-Jacobi PCG from here. Measured 2026-12-17 (README "SSOR in auto",
 * bench_step, one pinned thread, medians of 3, ms per step SSOR vs PCG): N = 2000 Lees-Edwards
 * frictionless 2.69 vs 3.21, frictional 3.69 vs 4.45, walls 2.74 vs 2.71 and 3.55 vs 3.87;
 * N = 5000 7.07 vs 7.77 and 10.65 vs 14.02; N = 20 000 42.0 vs 29.6 and 64.6 vs 65.1. */
#define SJ_AUTO_SSOR_MAX_MOBILE 5000
/* ssor_order = auto on more threads: the multicolour order from this many mobile particles, the
 * serial natural sweeps below. Between the measured sizes (README "Multicolour SSOR and auto on
 * more threads": two threads, Lees-Edwards frictional, natural / colour ms per step N = 2000
 * 4.65 / 5.27, 5000 8.74 / 9.16, 10 000 22.9 / 16.7, 20 000 47.3 / 32.9). */
#define SJ_AUTO_COLOUR_MIN_MOBILE 7500

/* The sweep order of pcg_ssor: ssor_order, with auto the natural order on one thread. */
static sj_ssor_order ssor_order_now(const sj_sim *s)
{
    if (s->ssor_order >= 0) return (sj_ssor_order)s->ssor_order;
    return omp_get_max_threads() == 1 || s->p.n_mob < SJ_AUTO_COLOUR_MIN_MOBILE ? SJ_SSOR_NATURAL
                                                                               : SJ_SSOR_COLOUR;
}

/* Fast path: matrix-free R, 3x3 block-Jacobi PCG (or, ssor = 1, SSOR-CG by Eisenstat's trick on
 * the step's stored blocks) warm-started from the previous step's solution (s->x). Returns
 * SJ_OK, or the SJ_FB_* reason when PCG did not deliver (the caller falls back to CHOLMOD and
 * records it). */
static int solve_pcg(sj_sim *s, int ssor)
{
    int nm = s->p.n_mob, wall_dof = s->box.kind == SJ_GEOM_WALLS ? 1 : 0, nd = 3 * nm + wall_dof;
    SJ_TIMER_START(pcg_setup);
    sj_status_clear(&s->fallback_detail);
    int bad = pcg_setup(s, wall_dof, &s->fallback_detail);
    SJ_TIMER_STOP(pcg_setup);
    if (bad) return bad;
    const stop_test t = stop_test_of(s, nd);
    sj_pcg_opts o = sj_pcg_defaults();
    o.tol = stop_tol(s, &t);
    o.maxit = s->prm.pcg_maxit;
    if (t.max && !ssor) { /* the block-Jacobi CG tests every body itself */
        o.force_bound = t.bound;
        o.tail_bound = t.bound_wall;
        o.force_nb = s->p.n_mob;
    }
    sj_pcg_result r;
    sj_pcg_reason why;
    if (ssor) { /* the blocks of this step, then Eisenstat */
        SJ_TIMER_START(ssor_setup);
        /* the multicolour order colours the pair list once per list (every block's pair is in
         * it until the next rebuild) */
        sj_ssor_set_superset(&s->sol.ssor, s->pl.np, s->pl.i, s->pl.j, s->n_rebuild);
        int rc = sj_ssor_build(&s->sol.ssor, &s->sol.op, s->w.blocks, s->w.wdiag, s->sol.bj,
                               ssor_order_now(s), &s->fallback_detail);
        SJ_TIMER_STOP(ssor_setup);
        if (rc) return setup_reason(rc);
    }
    int iters = 0;
    double excess = NAN;
    for (int pass = 0;; pass++) {
        if (ssor) why = sj_ssor_solve(&s->sol.ssor, &s->sol.op, &o, s->w.b, s->x, &r, s->sol.pw);
        /* one parallel region per CG cycle (solver/pcg_op.h); sj_pcg_solve is its reference */
        else why = sj_pcg_solve_op(&o, &s->sol.op, s->sol.bj, s->w.b, s->x, &r, s->sol.pw);
        iters += r.iterations;
        if (why != SJ_PCG_CONVERGED) break;
        if (!t.max) {
            excess = t.bound > 0.0 ? r.relres * t.bnorm / t.bound : r.relres / o.tol;
            break;
        }
        /* the solvers leave the true residual of x in pw->r (solver/pcg.h) */
        excess = sj_pcg_body_excess(s->sol.pw->r, s->p.n_mob, nd - 3 * s->p.n_mob, t.bound,
                                    t.bound_wall);
        /* the 2-norm over the largest body residual, in units of their bounds, for the next
         * solve's target; at most sqrt(bodies) */
        const double rho = r.relres * t.bnorm / (excess * t.bound);
        if (isfinite(rho)) s->pcg_rho = fmin(fmax(rho, 1.0), sqrt((double)(s->p.n_mob + 1)));
        if (excess < 1.0) break;
        if (pass == 2 || iters >= s->prm.pcg_maxit) {
            why = SJ_PCG_BREAKDOWN; /* the 2-norm kept meeting targets that did not hold */
            break;
        }
        /* the 2-norm this x has, scaled down to what would have met the test, with a margin */
        o.tol = fmin(o.tol, r.relres) * 0.7 / excess;
        o.maxit = s->prm.pcg_maxit - iters;
    }
    s->solve_iters = iters;
    s->solve_resid = r.relres;
    s->solve_excess = excess;
    if (why != SJ_PCG_CONVERGED) {
        memset(s->x, 0, (size_t)nd * sizeof(double)); /* no warm start from a failed solve */
        sj_fail(&s->fallback_detail, SJ_ERR_NUMERIC, "%s after %d iterations, relative residual "
                "%.3g (tolerance %g, largest body residual over its bound %.3g)",
                sj_pcg_reason_str(why), iters, r.relres, o.tol, excess);
        return (int)why;
    }
    s->solve_path = SJ_PATH_PCG;
    s->n_pcg++;
    return SJ_OK;
}

/* solver = auto: the matrix-free path from this many unknowns on. Measured crossover on the
 * 2-core CI machine (README "Crossover", 2026-12-14): walls N = 600 (1801 unknowns) ties, N = 300
 * CHOLMOD is 2.2x faster, N = 1000 PCG 1.9x; Lees-Edwards PCG is already 1.3x faster at
 * N = 600 and CHOLMOD 1.5x at N = 300. */
#define SJ_AUTO_PCG_MIN_DOF 1800
/* The path of this solve: s->solver, with auto resolved by the size and the thread count. On
 * more threads the block-Jacobi PCG: once the implicit contact blocks were applied in the row
 * partitions (solver/operator.c; since then they are stream entries, which made pcg faster
 * still) it was ahead of SSOR-CG or level with it in both regimes (README "Multicolour SSOR and
 * auto on more threads": two threads, Lees-Edwards frictional, pcg / pcg_ssor ms per step
 * N = 2000 3.71 / 4.00, 5000 8.39 / 9.41, 10 000 17.3 / 17.1, 20 000 31.5 / 34.0). */
static int solver_now(const sj_sim *s, int nd)
{
    if (s->solver != SJ_SOLVER_AUTO) return s->solver;
    if (nd < SJ_AUTO_PCG_MIN_DOF) return SJ_SOLVER_CHOLMOD;
    return omp_get_max_threads() == 1 && s->p.n_mob < SJ_AUTO_SSOR_MAX_MOBILE ? SJ_SOLVER_PCG_SSOR
                                                                              : SJ_SOLVER_PCG;
}

/* One solve of R x = b with the current implicit blocks (build_rhs, the path of solver_now, a
 * failed PCG answered by CHOLMOD), its NaN check, and the lab-frame velocities of every particle
 * and of the top wall (s->box.vy_top) from x. */
static int solve_once(sj_sim *s, int nd, sj_status *st)
{
    sj_particles *p = &s->p;
    int nm = p->n_mob, walls = s->box.kind == SJ_GEOM_WALLS;
    SJ_TIMER_START(step_rhs);
    int rc = build_rhs(s, st);
    SJ_TIMER_STOP(step_rhs);
    if (rc) return rc;
    const int path = solver_now(s, nd);
    int pcg = path == SJ_SOLVER_PCG || path == SJ_SOLVER_PCG_SSOR;
    rc = 1;
    if (pcg) {
        SJ_TIMER_START(solve_pcg);
        rc = solve_pcg(s, path == SJ_SOLVER_PCG_SSOR);
        SJ_TIMER_STOP(solve_pcg);
        if (rc) { /* counted and named in the outputs (solver_fallbacks, solver_fallback_reason) */
            s->n_fallback++;
            s->fallback_reason = rc;
        }
    }
    if (rc) {
        SJ_TIMER_START(solve_cholmod);
        rc = solve_cholmod(s, st);
        SJ_TIMER_STOP(solve_cholmod);
    }
    if (rc) return rc;
    for (int k = 0; k < nd; k++)
        if (!isfinite(s->x[k]))
            return sj_fail(st, SJ_ERR_NUMERIC, "step %lld, strain %.6g: NaN/Inf velocity of %s %d",
                           s->step, s->strain, k / 3 < nm ? "particle id" : "the top wall",
                           k / 3 < nm ? p->id[k / 3] : 0);

    /* lab-frame velocities */
    SJ_TIMER_START(step_forces);
    double vy_top = walls ? s->x[3 * nm] : 0.0;
    s->box.vy_top = vy_top;
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nm; k++) {
        p->vx[k] = s->gdot * p->y[k] + s->x[3 * k];
        p->vy[k] = s->x[3 * k + 1];
        p->w[k] = -0.5 * s->gdot + s->x[3 * k + 2];
    }
    for (int k = nm; k < p->n; k++) {
        int top = p->kind[k] == SJ_WALL_TOP;
        p->vx[k] = top ? s->gdot * s->box.y_top : 0.0;
        p->vy[k] = top ? vy_top : 0.0;
        p->w[k] = 0.0;
    }
    SJ_TIMER_STOP(step_forces);
    return SJ_OK;
}

int sj_sim_solve(sj_sim *s, sj_status *st)
{
    sj_particles *p = &s->p;
    sj_pairs *pl = &s->pl;
    int nm = p->n_mob, walls = s->box.kind == SJ_GEOM_WALLS;
    if (!s->w.fs && !(s->w.fs = malloc((size_t)3 * p->n * sizeof(double))))
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the forces of %d particles", p->n);
    int rc = grow_arrays(s, st);
    if (rc) return rc;
    /* the implicit spring blocks of this solve use the step the last one allowed (sj_sim_dt) */
    s->dt_imp = s->prm.spring_implicit ? s->dt_imp_next : 0.0;
    SJ_TIMER_START(step_geometry);
    SJ_TIMER_START(geo_sep);
    sj_sim_geometry(s);
    SJ_TIMER_STOP(geo_sep);
    SJ_TIMER_START(geo_gap);
    gap_functions(s);
    SJ_TIMER_STOP(geo_gap);
    SJ_TIMER_START(geo_classify);
    classify_pairs(s);
    SJ_TIMER_STOP(geo_classify);
    SJ_TIMER_STOP(step_geometry);
    SJ_TIMER_START(step_springs);
    rc = springs(s, st);
    SJ_TIMER_START(spr_implicit);
    if (!rc) implicit_contacts(s);
    SJ_TIMER_STOP(spr_implicit);
    SJ_TIMER_STOP(step_springs);
    if (rc) return rc;
    int nd = 3 * nm + (walls ? 1 : 0);
    rc = sj_sim_reserve_dof(s, nd, st);
    if (rc) return rc;
    double t0 = omp_get_wtime();
    s->spring_passes = 0;
    s->springs_released = 0;
    int iters_all = 0;
    s->fallback_reason = SJ_FB_NONE;
    for (;;) { /* one solve, then again while implicit blocks break the contact law */
        rc = solve_once(s, nd, st);
        s->solve_seconds = omp_get_wtime() - t0;
        if (rc) return rc;
        iters_all += s->solve_iters;
        if (s->dt_imp <= 0.0 || s->spring_passes >= s->prm.spring_release) break;
        const int released = release_springs(s);
        if (!released) break;
        s->springs_released += released;
        s->spring_passes++;
    }
    s->solve_iters = iters_all;
    const double vy_top = s->box.vy_top;
    SJ_TIMER_START(step_forces);
    /* total pair forces on i (springs + lubrication + dashpots) */
#pragma omp parallel for schedule(static)
    for (int q = 0; q < pl->np; q++) {
        int i = pl->i[q], j = pl->j[q];
        double fx = s->w.pfs[2 * q], fy = s->w.pfs[2 * q + 1];
        if (pl->h[q] < s->prm.h_cut) {
            double fi[3] = {0, 0, 0}, fj[3] = {0, 0, 0}, vj[3];
            const double vi[3] = {s->x[3 * i], s->x[3 * i + 1], s->x[3 * i + 2]};
            if (p->kind[j] == SJ_MOBILE) {
                for (int a = 0; a < 3; a++) vj[a] = s->x[3 * j + a];
            } else {
                pair_v0_wall(s, q, vj);
                if (p->kind[j] == SJ_WALL_TOP) vj[1] += vy_top;
            }
            pair_hydro(s, q, vi, vj, fi, fj);
            sj_lub_coef cs; /* the springs' change over the step, at the lab-frame velocities */
            if (pair_stiff(s, q, &cs)) stiff_change(s, &cs, q, fi, fj);
            fx += fi[0];
            fy += fi[1];
        }
        s->w.pf[2 * q] = fx;
        s->w.pf[2 * q + 1] = fy;
    }
    /* the top-wall balance after the solve: pressure, pair forces and the wall's drag */
    double fwall = walls ? -s->P_ext * s->box.lx : 0.0;
    if (walls) {
        for (int q = 0; q < pl->np; q++)
            if (p->kind[pl->j[q]] == SJ_WALL_TOP) fwall -= s->w.pf[2 * q + 1];
        for (int k = nm; k < p->n; k++)
            if (p->kind[k] == SJ_WALL_TOP) fwall -= p->a[k] * vy_top;
    }
    s->wall_force_y = fwall;
    SJ_TIMER_STOP(step_forces);
    return SJ_OK;
}

/* Stability bound of the explicit spring update for contact q (docs/physics.md §6): a contact
 * relaxes its normal overlap at the rate k_n,dist / zeta_n with k_n,dist = 2 kn / (ai + aj) (the
 * spring acts on the reduced gap h = 2 (dist - ai - aj) / (ai + aj)) and zeta_n = xa, the normal
 * dashpot; Euler is stable for dt < 2 zeta_n / k_n,dist. A frictional contact relaxes its
 * tangential spring at kt / zeta_t, where the sliding speed collects the relative translation
 * (dashpot ya) and both rotations (dashpot + Stokes drag: C_i = c1 + (4/3) ai^3) in parallel:
 * 1 / zeta_t = 1 / ya + ai^2 / C_i + aj^2 / C_j. Single-pair bounds: a particle with several
 * contacts adds stiffness and damping alike, so the ratio holds. Returns 2 zeta / k (the
 * smaller). */
static double spring_dt_bound(const sj_sim *s, int q)
{
    int i = s->pl.i[q], j = s->pl.j[q];
    double ai = s->p.a[i], aj = s->p.a[j];
    sj_lub_coef c;
    pair_coef_gap(s, q, &c);
    double kn, kt;
    sj_contact_k(&s->cp, ai, aj, &kn, &kt);
    double dt = c.xa * (ai + aj) / kn;
    if (s->w.pst[q] == SJ_CT_STICK || s->w.pst[q] == SJ_CT_SLIDE) {
        double Ci = c.c1 + sj_drag_rot(ai);
        double Cj = s->p.kind[j] == SJ_MOBILE ? c.c2 + sj_drag_rot(aj)
                                              : INFINITY; /* walls do not rotate */
        double zt = 1.0 / (1.0 / c.ya + ai * ai / Ci + aj * aj / Cj);
        dt = fmin(dt, 2.0 * zt / kt);
    }
    return dt;
}

double sj_sim_dt(sj_sim *s, double dt_cap)
{
    const sj_particles *p = &s->p;
    const sj_pairs *pl = &s->pl;
    double vmax = fabs(s->box.vy_top), dts = INFINITY;
    /* max and min are exact: the result does not depend on the thread count */
#pragma omp parallel for schedule(static) reduction(max : vmax)
    for (int k = 0; k < p->n_mob; k++) {
        double ux = s->x[3 * k], uy = s->x[3 * k + 1];
        vmax = fmax(vmax, sqrt(ux * ux + uy * uy));
    }
    /* the explicit-spring bound, only where it caps this step (no implicit blocks this solve) */
    const int cfl = s->prm.spring_cfl > 0.0 && s->dt_imp <= 0.0;
#pragma omp parallel for schedule(static) reduction(max : vmax) reduction(min : dts)
    for (int q = 0; q < pl->np; q++) {
        if (pl->h[q] > 0.0) continue;
        int i = pl->i[q], j = pl->j[q];
        double vi[3] = {p->vx[i], p->vy[i], p->w[i]};
        double vj[3] = {p->vx[j] + pl->dvx_inf[q], p->vy[j], p->w[j]};
        const double vt = sj_contact_vt(pl->nx[q], pl->ny[q], p->a[i], p->a[j], vi, vj);
        s->w.vt[q] = vt; /* integrated by sj_sim_advance */
        vmax = fmax(vmax, fabs(vt));
        if (cfl) dts = fmin(dts, spring_dt_bound(s, q));
    }
    double dt = s->prm.dt_max;
    if (vmax > 0.0) dt = fmin(dt, s->prm.disp_max / vmax);
    if (s->gdot > 0.0) dt = fmin(dt, s->prm.dgamma_max / s->gdot);
    /* the next solve's implicit spring blocks are built for this displacement-limited step */
    s->dt_imp_next = dt;
    if (s->dt_imp > 0.0) {
        /* at most f dt_imp, f = min(1.5, 0.75 / spring_cfl): an implicit contact then relaxes
         * by a factor in [-0.5, 1) per step, an explicit one (dt_imp <= spring_cfl 2 zeta / k)
         * by 1 - dt k / zeta >= -0.5 (docs/physics.md §6) */
        const double f = s->prm.spring_cfl > 0.0 ? fmin(1.5, 0.75 / s->prm.spring_cfl) : 1.5;
        dt = fmin(dt, f * s->dt_imp);
    } else if (cfl) {
        dt = fmin(dt, s->prm.spring_cfl * dts);
    }
    return fmin(dt, dt_cap);
}

int sj_sim_advance(sj_sim *s, double dt, sj_status *st)
{
    sj_particles *p = &s->p;
    sj_pairs *pl = &s->pl;
    int nm = p->n_mob;
    /* tangential springs: relative surface sliding over the step (docs/physics.md §4) */
    double hmin = 0.0;
    int qmin = -1;
    for (int q = 0; q < pl->np; q++)
        if (pl->h[q] < hmin) { hmin = pl->h[q]; qmin = q; }
    /* the sliding velocities sj_sim_dt computed for every contact (a frictional one has h <= 0) */
#pragma omp parallel for schedule(static)
    for (int q = 0; q < pl->np; q++) {
        if (s->w.pst[q] == SJ_CT_NONE || s->w.pst[q] == SJ_CT_FRICTIONLESS) continue;
        pl->xi[q] += dt * s->w.vt[q];
    }
    if (-hmin > s->prm.overlap_max)
        return sj_fail(st, SJ_ERR_NUMERIC, "step %lld, strain %.6g: runaway overlap h = %.4g "
                       "between particles id %d and id %d (overlap_max = %g; raise kn or lower "
                       "disp_max)", s->step, s->strain, hmin, p->id[pl->i[qmin]],
                       p->id[pl->j[qmin]], s->prm.overlap_max);
#pragma omp parallel for schedule(static)
    for (int k = 0; k < nm; k++) {
        p->x[k] += p->vx[k] * dt;
        p->y[k] += p->vy[k] * dt;
        p->theta[k] += p->w[k] * dt;
        p->dxa[k] += s->x[3 * k] * dt;
        p->dya[k] += s->x[3 * k + 1] * dt;
    }
    if (s->box.kind == SJ_GEOM_WALLS) {
        double dxw = s->gdot * s->box.y_top * dt, dyw = s->box.vy_top * dt;
        for (int k = nm; k < p->n; k++)
            if (p->kind[k] == SJ_WALL_TOP) {
                p->x[k] += dxw;
                p->y[k] += dyw;
                p->dya[k] += dyw;
                p->x[k] -= s->box.lx * floor(p->x[k] / s->box.lx);
            }
        s->box.y_top += dyw;
        s->box.x_top += dxw;
    } else {
        s->box.le_shift += s->gdot * s->box.ly * dt;
        s->box.le_shift -= s->box.lx * floor(s->box.le_shift / s->box.lx);
        for (int k = 0; k < nm; k++) {
            if (p->y[k] >= s->box.ly) { p->y[k] -= s->box.ly; p->x[k] -= s->box.le_shift; }
            else if (p->y[k] < 0.0) { p->y[k] += s->box.ly; p->x[k] += s->box.le_shift; }
        }
    }
    for (int k = 0; k < nm; k++) p->x[k] -= s->box.lx * floor(p->x[k] / s->box.lx);
    s->strain += s->gdot * dt;
    s->time += dt;
    s->dgamma_rebuild += s->gdot * dt;
    s->dt = dt;
    s->step++;
    s->step_total++;
    SJ_TIMER_START(step_pairs);
    int rc = sj_sim_update_pairs(s, 0, st);
    SJ_TIMER_STOP(step_pairs);
    return rc;
}
