/* The DEM state in a checkpoint (see sim/checkpoint.h). */
#include "sim/checkpoint.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* The scalars: the box fields and sj_sim's persistent ones (core/state.h, sim/sim.h), by name. */
#define SJ_SIM_CKPT_SCALARS(X)                                                                   \
    SJ_BOX_FIELDS(CKPT_BOX) SJ_SIM_PERSISTENT(CKPT_SIM)
#define CKPT_BOX(type, name, doc) X(name, s->box.name)
#define CKPT_SIM(type, name, doc) X(name, s->name)

/* Scalar v fits lvalue lv: any finite value for a floating-point field, a whole number within the
 * type's range (and below 2^53, where doubles are exact) for an integer one. */
#define FITS(lv, v)                                                                              \
    (isfinite(v) && ((__typeof__(lv))0.5 != 0 ||                                                \
                     sj_ckpt_whole(v, sizeof(lv) < 8 ? -2147483648.0 : -9007199254740992.0,     \
                                   sizeof(lv) < 8 ? 2147483647.0 : 9007199254740992.0)))

static int n_dof(const sj_sim *s) { return 3 * s->p.n_mob + (s->box.kind == SJ_GEOM_WALLS ? 1 : 0); }

void sj_sim_ckpt_write(sj_ckpt *c, const sj_sim *s)
{
#define X(name, lv) sj_ckpt_put(c, #name, (double)(lv));
    SJ_SIM_CKPT_SCALARS(X)
#undef X
    const size_t n = (size_t)s->p.n, np = (size_t)s->pl.np;
    sj_ckpt_put(c, "n", (double)n);
    sj_ckpt_put(c, "n_mob", s->p.n_mob);
    sj_ckpt_put(c, "np", (double)np);
#define SJ_X(name, type, tag, persist) \
    if (persist) sj_ckpt_put_##tag(c, "particle_" #name, s->p.name, n);
    SJ_PARTICLE_FIELDS(SJ_X)
#undef SJ_X
    sj_ckpt_put_i32(c, "pair_i", s->pl.i, np);
    sj_ckpt_put_i32(c, "pair_j", s->pl.j, np);
#define SJ_X(name, type, tag, width, orient, cls) \
    if (SJ_PAIR_HISTORY_##cls) sj_ckpt_put_##tag(c, "pair_" #name, s->pl.name, np * (width));
    SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
    sj_ckpt_put_u64(c, "rng", s->rng, 4);
    /* the PCG warm start: zero until the first solve */
    int nd = n_dof(s);
    if (s->x && s->cap_dof >= nd) sj_ckpt_put_f64(c, "warm_start", s->x, (size_t)nd);
    /* and the ratio that sets its next target (sim.h; absent before 2026-12-17: none yet) */
    sj_ckpt_put(c, "pcg_rho", s->pcg_rho);
}

int sj_sim_ckpt_read(sj_ckpt *c, sj_sim *s, sj_status *st)
{
    double v, vn, vm, vp;
    const char *miss = NULL;
    if (sj_ckpt_get(c, "n", &vn) || sj_ckpt_get(c, "n_mob", &vm) || sj_ckpt_get(c, "np", &vp)) {
        miss = "n";
        goto missing;
    }
    /* sizes first (at most 2^26 particles and 2^28 pairs, n_mob <= n), and the arrays must hold
     * them, before anything is allocated */
    if (!sj_ckpt_whole(vn, 1, 67108864.0) || !sj_ckpt_whole(vm, 0, vn) ||
        !sj_ckpt_whole(vp, 0, 268435456.0) ||
        sj_ckpt_len(c, "particle_x") != (long long)vn || sj_ckpt_len(c, "pair_i") != (long long)vp) {
        return sj_fail(st, SJ_ERR_INPUT, "%s: checkpoint sizes n = %g, n_mob = %g, np = %g out of "
                       "range", c->dst, vn, vm, vp);
    }
    const int n = (int)vn, np = (int)vp;
    s->box.kind = strcmp(s->prm.geometry, "walls") == 0 ? SJ_GEOM_WALLS : SJ_GEOM_LE;
#define X(name, lv)                                                                              \
    if (sj_ckpt_get(c, #name, &v) || !FITS(lv, v)) { miss = #name; goto missing; }               \
    lv = (__typeof__(lv))v;
    SJ_SIM_CKPT_SCALARS(X)
#undef X
    int rc = sj_particles_alloc(&s->p, n, st);
    if (rc) return rc;
    s->p.n_mob = (int)vm;
#define SJ_X(name, type, tag, persist)                                                           \
    if (persist && sj_ckpt_get_##tag(c, "particle_" #name, s->p.name, (size_t)n)) {             \
        miss = "particle_" #name;                                                                \
        goto missing;                                                                            \
    }
    SJ_PARTICLE_FIELDS(SJ_X)
#undef SJ_X
    for (int k = 0; k < n; k++)
        if (s->p.kind[k] > SJ_WALL_TOP || (k < s->p.n_mob) != (s->p.kind[k] == SJ_MOBILE) ||
            s->p.id[k] < 0 || s->p.id[k] >= n || !(s->p.a[k] > 0.0) || !isfinite(s->p.x[k]) ||
            !isfinite(s->p.y[k])) {
            return sj_fail(st, SJ_ERR_INPUT, "%s: checkpoint particle %d is invalid (kind %d, id "
                           "%d, radius %g)", c->dst, k, s->p.kind[k], s->p.id[k], s->p.a[k]);
        }
    if ((rc = sj_pairs_reserve(&s->pl, np, n, st))) return rc;
    s->pl.np = np;
    if (sj_ckpt_get_i32(c, "pair_i", s->pl.i, (size_t)np) ||
        sj_ckpt_get_i32(c, "pair_j", s->pl.j, (size_t)np)) {
        miss = "pair_i";
        goto missing;
    }
#define SJ_X(name, type, tag, width, orient, cls)                                                \
    if (SJ_PAIR_HISTORY_##cls &&                                                                 \
        sj_ckpt_get_##tag(c, "pair_" #name, s->pl.name, (size_t)np * (width))) {                \
        miss = "pair_" #name;                                                                    \
        goto missing;                                                                            \
    }
    SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
    /* CSR offsets of the restored list */
    memset(s->pl.start, 0, (size_t)(n + 1) * sizeof(int));
    for (int q = 0; q < np; q++) {
        /* the list a rebuild carries history from: i < j, sorted by (i, j) */
        if (s->pl.i[q] < 0 || s->pl.i[q] >= s->pl.j[q] || s->pl.j[q] >= n ||
            (q > 0 && (s->pl.i[q] < s->pl.i[q - 1] ||
                       (s->pl.i[q] == s->pl.i[q - 1] && s->pl.j[q] <= s->pl.j[q - 1])))) {
            return sj_fail(st, SJ_ERR_INPUT, "%s: pair %d (%d, %d) of %d particles is out of "
                           "order or range", c->dst, q, s->pl.i[q], s->pl.j[q], n);
        }
        s->pl.start[s->pl.i[q] + 1]++;
    }
    for (int k = 0; k < n; k++) s->pl.start[k + 1] += s->pl.start[k];
    if (sj_ckpt_get_u64(c, "rng", s->rng, 4)) { miss = "rng"; goto missing; }
    int nd = n_dof(s);
    if ((rc = sj_sim_reserve_dof(s, nd, st))) return rc;
    if (sj_ckpt_len(c, "warm_start") == nd && sj_ckpt_get_f64(c, "warm_start", s->x, (size_t)nd)) {
        miss = "warm_start";
        goto missing;
    }
    if (sj_ckpt_get(c, "pcg_rho", &v)) v = 0.0;
    if (!(v >= 0.0 && v < 1e9)) { miss = "pcg_rho"; goto missing; }
    s->pcg_rho = v;
    s->sol.pattern_dirty = 1;
    return SJ_OK;
missing:
    return sj_fail(st, SJ_ERR_INPUT, "%s: checkpoint entry '%s' missing, of the wrong size or out "
                   "of range", c->dst, miss);
}
