/* The DEM state in a checkpoint (see sim/checkpoint.h). */
#include "sim/checkpoint.h"

#include <stdio.h>
#include <string.h>

/* Scalars of sj_sim carried from step to step: X(name, lvalue). */
#define SJ_SIM_CKPT_SCALARS(X)                                                                   \
    X(strain, s->strain) X(time, s->time) X(step, s->step) X(step_total, s->step_total)           \
    X(gdot, s->gdot) X(P_ext, s->P_ext) X(lx, s->box.lx) X(ly, s->box.ly)                          \
    X(le_shift, s->box.le_shift) X(y_bot, s->box.y_bot) X(y_top, s->box.y_top)                     \
    X(x_top, s->box.x_top) X(vy_top, s->box.vy_top) X(dgamma_rebuild, s->dgamma_rebuild)           \
    X(n_rebuild, s->n_rebuild) X(dt, s->dt) X(dt_imp_next, s->dt_imp_next)                         \
    X(n_fallback, s->n_fallback) X(n_pcg, s->n_pcg) X(n_cholmod, s->n_cholmod)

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
}

int sj_sim_ckpt_read(sj_ckpt *c, sj_sim *s, char *err, size_t errlen)
{
    double v, vn, vm, vp;
    const char *miss = NULL;
    if (sj_ckpt_get(c, "n", &vn) || sj_ckpt_get(c, "n_mob", &vm) || sj_ckpt_get(c, "np", &vp)) {
        miss = "n";
        goto missing;
    }
    const int n = (int)vn, np = (int)vp;
    s->box.kind = strcmp(s->prm.geometry, "walls") == 0 ? SJ_GEOM_WALLS : SJ_GEOM_LE;
#define X(name, lv)                                                                              \
    if (sj_ckpt_get(c, #name, &v)) { miss = #name; goto missing; }                               \
    lv = (__typeof__(lv))v;
    SJ_SIM_CKPT_SCALARS(X)
#undef X
    if (sj_particles_alloc(&s->p, n)) return SJ_ERR_NOMEM;
    s->p.n_mob = (int)vm;
#define SJ_X(name, type, tag, persist)                                                           \
    if (persist && sj_ckpt_get_##tag(c, "particle_" #name, s->p.name, (size_t)n)) {             \
        miss = "particle_" #name;                                                                \
        goto missing;                                                                            \
    }
    SJ_PARTICLE_FIELDS(SJ_X)
#undef SJ_X
    if (sj_pairs_reserve(&s->pl, np, n)) return SJ_ERR_NOMEM;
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
        if (s->pl.i[q] < 0 || s->pl.i[q] >= n || s->pl.j[q] < 0 || s->pl.j[q] >= n) {
            snprintf(err, errlen, "%s: pair %d refers to particle %d / %d of %d", c->dst, q,
                     s->pl.i[q], s->pl.j[q], n);
            return SJ_ERR_INPUT;
        }
        s->pl.start[s->pl.i[q] + 1]++;
    }
    for (int k = 0; k < n; k++) s->pl.start[k + 1] += s->pl.start[k];
    if (sj_ckpt_get_u64(c, "rng", s->rng, 4)) { miss = "rng"; goto missing; }
    int nd = n_dof(s);
    if (sj_sim_reserve_dof(s, nd)) return SJ_ERR_NOMEM;
    if (sj_ckpt_len(c, "warm_start") == nd && sj_ckpt_get_f64(c, "warm_start", s->x, (size_t)nd)) {
        miss = "warm_start";
        goto missing;
    }
    s->pattern_dirty = 1;
    return SJ_OK;
missing:
    snprintf(err, errlen, "%s: checkpoint entry '%s' missing or of the wrong size", c->dst, miss);
    return SJ_ERR_INPUT;
}
