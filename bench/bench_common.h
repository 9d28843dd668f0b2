/* Shared set-up of the shearjam benchmark programs (bench/bench_NAME.c; docs/style.md practices 9, 10, 12).
 *
 * Header-only: the Makefile builds every C file of bench/ into its own program, so shared
 * code cannot live in one. Everything here is static and uses only the public library API.
 *
 *   bench_case_params(geometry, regime, N)   the benchmark parameter sets (below)
 *   bench_prepare(s, prm, steps, ...)        sj_sim_init + `steps` sheared steps (the solver of
 *                                            prm), then a frozen state and, per delta, the
 *                                            previous step's solution (warm starts)
 *   bench_tile(base, mx, my, big)            exact periodic tiling of a state (large N)
 *   bench_json_path / bench_banner / bench_vmhwm_mb / bench_rel_maxdiff
 *
 * Benchmark cases (docs/numerics.md protocol: phi = 0.78, bidisperse 1.4, equal area, h_cut = 0.5):
 *   lees_edwards frictionless  rate 1, f_rep 1e4  (f_rep >> hydrodynamic force rate * a^2),
 *                              kn 2000,  kt 1000   (configs/le_frictionless.ini)
 *   lees_edwards frictional    rate 1, f_rep 1e-4 (f_rep << rate), kn 2e4, kt 1e4
 *                              (configs/le_frictional.ini)
 *   lees_edwards lfdem_frictionless / lfdem_frictional   LF_DEM's shipped 2D physics: f_rep 100 /
 *                              0.01, kn 1e4, kt 5e3 scaled with pair size, explicit springs
 *                              without the spring cap (configs/lfdem_n2000_*.ini)
 *   walls frictionless         P_hat 0.75 (the paper's frictionless preparation; contact forces
 *                              ~ P a << f_rep with P = P_hat f_rep / (6 pi a)), J 1e-2
 *   walls frictional           P_hat 300, J 1e-2, kn 2e4, kt 1e4 (P ~ 16 f_rep / a: nearly
 *                              every contact frictional, overlap ~ 1e-3)
 *   walls boxes are square at the base size: H (H - 2 a_wall) = (area of the discs) / phi.
 * The shearing uses delta = 1e-3 (the default); the benchmarks vary delta on the frozen state.
 *
 * Tiling (docs/numerics.md: "exact periodic tilings"): copies (kx, ky) of every mobile particle at
 * (x + kx l_x + ky s, y + ky l_y), s the Lees–Edwards shift; the tiled box has l_x' = mx l_x,
 * l_y' = my l_y and shift my s (mod l_x'), which reproduces every image of the base system, so
 * the tiled solution is the periodic copy of the base solution (checked by bench_solve). Walls:
 * copies in x only (my = 1), wall rows copied with the particles: a strip of height H.
 * Contact history (xi, contact) is copied pair by pair from the base list.
 */
#ifndef SJ_BENCH_COMMON_H
#define SJ_BENCH_COMMON_H

#include <errno.h>
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "harness/timer.h"
#include "io/params.h"
#include "io/units.h"
#include "sim/sim.h"

#define BENCH_NDELTA 3
static const double bench_deltas[BENCH_NDELTA] = {1e-2, 1e-3, 1e-4};
#define BENCH_PREP_DELTA 1e-3

/* ---------------------------------------------------------------- small utilities */

/* Output file of the JSON lines: $SJ_BENCH_JSON, else out/bench/results.jsonl (its folder is
 * created when missing). */
static inline const char *bench_json_path(void)
{
    const char *e = getenv("SJ_BENCH_JSON");
    if (e && *e) return e;
    if (mkdir("out", 0777) && errno != EEXIST) return "results.jsonl";
    if (mkdir("out/bench", 0777) && errno != EEXIST) return "results.jsonl";
    return "out/bench/results.jsonl";
}

/* The noise statement every program prints before its tables. */
static inline void bench_banner(FILE *f, const char *prog, int reps)
{
    fprintf(f, "# %s: medians of %d repeats. The machine is shared and noisy: times vary by "
               "+-30-50 %% between runs;\n# iteration counts, byte models and VALID/INVALID do "
               "not. %d OpenMP threads.\n",
            prog, reps, omp_get_max_threads());
}

/* Peak resident set size of this process (VmHWM of /proc/self/status) in MB; NaN if unknown. */
static inline double bench_vmhwm_mb(void)
{
    FILE *f = fopen("/proc/self/status", "r");
    if (!f) return NAN;
    char line[256];
    double mb = NAN;
    while (fgets(line, sizeof line, f))
        if (strncmp(line, "VmHWM:", 6) == 0) {
            mb = strtod(line + 6, NULL) / 1024.0; /* kB */
            break;
        }
    fclose(f);
    return mb;
}

/* max_k |a_k - ref_k| / max_k |ref_k| (0 / 0 = 0; NaN anywhere gives NaN). */
static inline double bench_rel_maxdiff(const double *a, const double *ref, long n)
{
    double d = 0.0, m = 0.0;
    for (long k = 0; k < n; k++) {
        double e = fabs(a[k] - ref[k]);
        if (isnan(e)) return NAN;
        d = e > d ? e : d;
        m = fabs(ref[k]) > m ? fabs(ref[k]) : m;
    }
    return m > 0.0 ? d / m : d;
}

static inline double bench_rel(double a, double ref)
{
    return ref != 0.0 ? fabs(a - ref) / fabs(ref) : fabs(a - ref);
}

/* Median of x[0..n-1] (n >= 1); x is sorted in place. */
static inline int bench_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}
static inline double bench_median(double *x, int n)
{
    if (n < 1) return NAN;
    qsort(x, (size_t)n, sizeof *x, bench_cmp_double);
    return n % 2 ? x[n / 2] : 0.5 * (x[n / 2 - 1] + x[n / 2]);
}

/* Parse a comma-separated list of positive integers into v (at most cap); returns the count. */
static inline int bench_parse_list(const char *s, int *v, int cap)
{
    int n = 0;
    while (s && *s && n < cap) {
        char *end;
        long x = strtol(s, &end, 10);
        if (end == s || x <= 0) break;
        v[n++] = (int)x;
        s = *end == ',' ? end + 1 : end;
    }
    return n;
}

/* ---------------------------------------------------------------- cases */

/* Fill prm for a benchmark case. geometry "lees_edwards" | "walls", regime "frictionless" |
 * "frictional". Returns 0, or -1 for an unknown case. */
static inline int bench_case_params(sj_params *prm, const char *geometry, const char *regime, int n)
{
    sj_params_defaults(prm);
    int fr, lfdem = 0;
    if (strcmp(regime, "frictionless") == 0) fr = 0;
    else if (strcmp(regime, "frictional") == 0) fr = 1;
    else if (strcmp(regime, "lfdem_frictionless") == 0) fr = 0, lfdem = 1;
    else if (strcmp(regime, "lfdem_frictional") == 0) fr = 1, lfdem = 1;
    else return -1;
    if (lfdem && strcmp(geometry, "lees_edwards") != 0) return -1;
    prm->n_particles = n;
    prm->phi = 0.78;
    prm->seed = 1;
    prm->mu_p = 0.5;
    prm->delta = BENCH_PREP_DELTA;
    prm->h_cut = 0.5;
    prm->disp_max = 2e-3;
    prm->kn = fr ? 2e4 : 2000.0;
    prm->kt = fr ? 1e4 : 1000.0;
    prm->progress = 0;
    snprintf(prm->mode, sizeof prm->mode, "steady");
    snprintf(prm->solver, sizeof prm->solver, "cholmod");
    snprintf(prm->cholmod_mode, sizeof prm->cholmod_mode, "auto");
    if (strcmp(geometry, "lees_edwards") == 0) {
        snprintf(prm->geometry, sizeof prm->geometry, "lees_edwards");
        prm->aspect = 1.0;
        prm->rate = 1.0;
        prm->f_rep = fr ? 1e-4 : 1e4;
        if (lfdem) {
            /* LF_DEM's shipped 2D physics (configs/lfdem_n2000_*.ini, README "From LF_DEM") */
            prm->f_rep = fr ? 0.01 : 100.0;
            prm->kn = 1e4;
            prm->kt = 5e3;
            snprintf(prm->kn_scaling, sizeof prm->kn_scaling, "pair_size");
            prm->spring_implicit = 0;
            prm->spring_cfl = 0.0;
        }
    } else if (strcmp(geometry, "walls") == 0) {
        snprintf(prm->geometry, sizeof prm->geometry, "walls");
        prm->f_rep = 1.0;
        prm->P_hat = fr ? 300.0 : 0.75;
        prm->J = 1e-2;
        /* square box: l_x = H with l_x = A / (phi (H - 2 a_wall)), a_wall = (a_s + a_l) / 2;
         * A = 2 pi n_l a_l^2 for the equal-area mixture (sim.c's sizes, io/units.h) */
        double r = prm->size_ratio, as, al;
        sj_units_radii(r, &as, &al);
        double aw = 0.5 * (as + al), area = 2.0 * M_PI * al * al * n / (1.0 + r * r);
        prm->H = aw + sqrt(aw * aw + area / prm->phi);
    } else {
        return -1;
    }
    return 0;
}

/* ---------------------------------------------------------------- preparation */

/* One Euler step with the solver of s->prm. */
static inline int bench_step(sj_sim *s, sj_status *st)
{
    return sj_sim_step(s, INFINITY, NULL, NULL, st);
}

/* A frozen sheared state and the previous step's solution at every benchmark delta.
 *   xprev[d] (n_dof doubles each, allocated here) solves the state one step before the frozen
 *   one at delta bench_deltas[d] (CHOLMOD), for the warm starts of bench_solve; NULL: skipped.
 * The last step is one without a pair-list rebuild, so xprev and the frozen state share the
 * particle order. The state is left solved at BENCH_PREP_DELTA; prm.delta is restored. From the
 * frozen-state solves on, the implicit spring blocks are off (s->prm.spring_implicit = 0): the
 * benchmarks compare the matrix-free operator of the pair stream with the assembled R, which
 * would otherwise hold the contacts' implicit blocks that sj_op_build alone does not. */
static inline int bench_prepare(sj_sim *s, const sj_params *prm, int steps, double **xprev,
                                sj_status *st)
{
    int rc = sj_sim_init(s, prm, st);
    if (rc) return rc;
    for (int k = 0; k < steps; k++)
        if ((rc = bench_step(s, st))) return rc;
    s->prm.spring_implicit = 0;
    for (int tries = 0; tries < 50; tries++) {
        char solver[SJ_STR_MAX];
        snprintf(solver, sizeof solver, "%s", s->prm.solver);
        if (xprev) {
            snprintf(s->prm.solver, sizeof s->prm.solver, "cholmod");
            sj_sim_derive(s);
            for (int d = 0; d < BENCH_NDELTA; d++) {
                s->prm.delta = bench_deltas[d];
                if ((rc = sj_sim_solve(s, st))) return rc;
                int nd = 3 * s->p.n_mob + (s->box.kind == SJ_GEOM_WALLS);
                free(xprev[d]);
                xprev[d] = malloc((size_t)nd * sizeof(double));
                if (!xprev[d]) return SJ_ERR_NOMEM;
                memcpy(xprev[d], s->x, (size_t)nd * sizeof(double));
            }
            s->prm.delta = prm->delta;
            snprintf(s->prm.solver, sizeof s->prm.solver, "%s", solver);
            sj_sim_derive(s);
        }
        int nreb = s->n_rebuild;
        if ((rc = bench_step(s, st))) return rc;
        if (s->n_rebuild == nreb) return sj_sim_solve(s, st);
    }
    return sj_fail(st, SJ_ERR_NUMERIC, "bench_prepare: every step rebuilt the pair list");
}

/* ---------------------------------------------------------------- tiling */

/* Index in the base system of particle k of a tiled system, from its id (stable under the
 * library's reordering): ids [0, T nm) are mobile copies t nm + i, then T blocks of nw walls. */
static inline int bench_tile_base_index(int id, int nm, int nw, int T)
{
    return id < T * nm ? id % nm : nm + (id - T * nm) % nw;
}

static inline int bench_find_pair(const sj_pairs *pl, int i, int j)
{
    int lo = pl->start[i], hi = pl->start[i + 1] - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (pl->j[mid] == j) return mid;
        if (pl->j[mid] < j) lo = mid + 1;
        else hi = mid - 1;
    }
    return -1;
}

/* Build big as the (mx, my) tiling of base (walls: my must be 1). The base must be in a
 * solved state (pair list current). Fills what sj_sim_init fills (parameters, contact
 * parameters, RNG, box, rates, particles) and builds the pair list as sj_sim_init does, then
 * copies the contact history. Returns SJ_OK or an SJ_ERR_* (st). */
static inline int bench_tile(const sj_sim *base, int mx, int my, sj_sim *big, sj_status *st)
{
    memset(big, 0, sizeof *big);
    int walls = base->box.kind == SJ_GEOM_WALLS;
    if (mx < 1 || my < 1 || (walls && my != 1))
        return sj_fail(st, SJ_ERR_INPUT, "bench_tile: bad tiling %d x %d", mx, my);
    const sj_particles *bp = &base->p;
    int nm = bp->n_mob, nw = bp->n - nm, T = mx * my;
    big->prm = base->prm;
    big->prm.n_particles = T * nm;
    sj_sim_derive(big);
    memcpy(big->rng, base->rng, sizeof big->rng);
    big->gdot = base->gdot;
    big->P_ext = base->P_ext;
    big->strain = base->strain;
    big->time = base->time;
    big->box = base->box;
    big->box.lx = mx * base->box.lx;
    if (!walls) {
        big->box.ly = my * base->box.ly;
        big->box.le_shift = fmod(my * base->box.le_shift, big->box.lx);
    }
    int rc = sj_particles_alloc(&big->p, T * bp->n, st);
    if (rc) return rc;
    sj_particles *p = &big->p;
    p->n_mob = T * nm;
    for (int t = 0; t < T; t++) {
        int kx = t % mx, ky = t / mx;
        for (int i = 0; i < bp->n; i++) {
            int k = i < nm ? t * nm + i : T * nm + t * nw + (i - nm);
            double x = bp->x[i] + kx * base->box.lx + (walls ? 0.0 : ky * base->box.le_shift);
            p->x[k] = x - big->box.lx * floor(x / big->box.lx);
            p->y[k] = bp->y[i] + (walls ? 0.0 : ky * base->box.ly);
            p->a[k] = bp->a[i];
            p->theta[k] = bp->theta[i];
            p->vx[k] = bp->vx[i];
            p->vy[k] = bp->vy[i];
            p->w[k] = bp->w[i];
            p->kind[k] = bp->kind[i];
            p->id[k] = k;
        }
    }
    if ((rc = sj_sim_update_pairs(big, 1, st))) return rc;
    /* contact history: pair (I, J) is a copy of the base pair of their base indices */
    sj_pairs *pl = &big->pl;
    long missing = 0;
    for (int q = 0; q < pl->np; q++) {
        int bi = bench_tile_base_index(p->id[pl->i[q]], nm, nw, T);
        int bj = bench_tile_base_index(p->id[pl->j[q]], nm, nw, T);
        int lo = bi < bj ? bi : bj, hi = bi < bj ? bj : bi;
        int o = bench_find_pair(&base->pl, lo, hi);
        if (o < 0) {
            /* the base list is from its last rebuild; the new one holds every pair within the
             * list distance now, so pairs beyond the base's cutoff may be new: history 0. A
             * pair in contact must have been in the base list. */
            int i = pl->i[q], j = pl->j[q];
            double dx, dy, dv;
            sj_box_sep(&big->box, p->x[i], p->y[i], p->x[j], p->y[j], 0.0, &dx, &dy, &dv);
            if (sqrt(dx * dx + dy * dy) <= p->a[i] + p->a[j]) missing++;
            continue;
        }
        pl->xi[q] = base->pl.xi[o]; /* xi is symmetric in (i, j): contact.h */
        pl->contact[q] = base->pl.contact[o];
    }
    if (missing)
        return sj_fail(st, SJ_ERR_NUMERIC, "bench_tile: %ld tiled contacts have no base pair",
                       missing);
    return SJ_OK;
}

/* The tiled copy of a base vector of n_dof values (3 per mobile particle [+ the wall v_y]). */
static inline double *bench_tile_vector(const sj_sim *big, int nm_base, int nw_base, const double *v)
{
    const sj_particles *p = &big->p;
    int T = p->n_mob / nm_base, walls = big->box.kind == SJ_GEOM_WALLS;
    long nd = 3L * p->n_mob + walls;
    double *out = malloc((size_t)nd * sizeof(double));
    if (!out) return NULL;
    for (int k = 0; k < p->n_mob; k++) {
        int b = bench_tile_base_index(p->id[k], nm_base, nw_base, T);
        for (int c = 0; c < 3; c++) out[3 * k + c] = v[3 * b + c];
    }
    if (walls) out[3 * p->n_mob] = v[3 * nm_base];
    return out;
}

/* Tiling (mx, my) with mx * my = T and mx >= my as close as possible (Lees–Edwards), or
 * (T, 1) for walls. */
static inline void bench_tiling_of(int T, int walls, int *mx, int *my)
{
    *mx = T;
    *my = 1;
    if (walls) return;
    for (int d = (int)floor(sqrt((double)T)); d >= 1; d--)
        if (T % d == 0) {
            *my = d;
            *mx = T / d;
            return;
        }
}

#endif
