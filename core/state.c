#include "core/state.h"

#include <stdlib.h>
#include <string.h>

static void *zalloc(size_t n, size_t sz)
{
    void *q = NULL;
    size_t bytes = (n ? n : 1) * sz;
    bytes = (bytes + 63) & ~(size_t)63;
    if (posix_memalign(&q, 64, bytes)) return NULL;
    memset(q, 0, bytes);
    return q;
}

int sj_particles_alloc(sj_particles *p, int n, sj_status *st)
{
    memset(p, 0, sizeof *p);
    p->n = n;
#define SJ_X(name, type, tag, persist)                                                          \
    if (!(p->name = zalloc((size_t)n, sizeof(type))))                                           \
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for %d particles (field %s)", n, #name);
    SJ_PARTICLE_FIELDS(SJ_X)
#undef SJ_X
    for (int k = 0; k < n; k++) p->id[k] = k;
    return SJ_OK;
}

void sj_particles_free(sj_particles *p)
{
#define SJ_X(name, type, tag, persist) free(p->name);
    SJ_PARTICLE_FIELDS(SJ_X)
#undef SJ_X
    memset(p, 0, sizeof *p);
}

/* A capacity that must hold cap: cap from zero, else at least 1.25x the old one. */
static int grown(int old, int cap)
{
    if (old == 0) return cap;
    int g = old + old / 4 + 16;
    return g > cap ? g : cap;
}

/* Replace *a by a zeroed array of newcap elements of sz bytes holding its first keep ones. */
static int regrow(void **a, size_t keep, size_t newcap, size_t sz)
{
    void *q = zalloc(newcap, sz);
    if (!q) return SJ_ERR_NOMEM;
    if (*a) memcpy(q, *a, keep * sz);
    free(*a);
    *a = q;
    return SJ_OK;
}

static int nomem_pairs(sj_status *st, size_t cap)
{
    return sj_fail(st, SJ_ERR_NOMEM, "out of memory for a pair list of %zu pairs", cap);
}

int sj_pairs_reserve_topo(sj_pairs *pl, int cap, int n, sj_status *st)
{
    if (n + 1 > pl->n_start) {
        free(pl->start);
        if (!(pl->start = zalloc((size_t)n + 1, sizeof(int)))) {
            pl->n_start = 0;
            return nomem_pairs(st, (size_t)cap);
        }
        pl->n_start = n + 1;
    }
    if (cap <= pl->cap) return SJ_OK;
    const size_t newcap = (size_t)grown(pl->cap, cap);
    const size_t keep = (size_t)(pl->np < pl->cap ? pl->np : pl->cap);
    if (regrow((void **)&pl->i, keep, newcap, sizeof(int)) ||
        regrow((void **)&pl->j, keep, newcap, sizeof(int)))
        return nomem_pairs(st, newcap);
#define SJ_X(name, type, tag, width, orient, cls)                                                \
    if (SJ_PAIR_HISTORY_##cls && regrow((void **)&pl->name, keep * (width), newcap * (width),   \
                                        sizeof(type)))                                           \
        return nomem_pairs(st, newcap);
    SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
    pl->cap = (int)newcap;
    return SJ_OK;
}

int sj_pairs_reserve_geom(sj_pairs *pl, int cap, sj_status *st)
{
    if (cap <= pl->gcap) return SJ_OK;
    const size_t newcap = (size_t)grown(pl->gcap, cap);
    const size_t keep = (size_t)(pl->np < pl->gcap ? pl->np : pl->gcap);
#define SJ_X(name, type, tag, width, orient, cls)                                                \
    if (!SJ_PAIR_HISTORY_##cls && regrow((void **)&pl->name, keep * (width), newcap * (width),  \
                                         sizeof(type)))                                          \
        return nomem_pairs(st, newcap);
    SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
    pl->gcap = (int)newcap;
    return SJ_OK;
}

int sj_pairs_reserve(sj_pairs *pl, int cap, int n, sj_status *st)
{
    int rc = sj_pairs_reserve_topo(pl, cap, n, st);
    return rc ? rc : sj_pairs_reserve_geom(pl, cap, st);
}

void sj_pairs_free(sj_pairs *pl)
{
    free(pl->i); free(pl->j); free(pl->start);
#define SJ_X(name, type, tag, width, orient, cls) free(pl->name);
    SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
    memset(pl, 0, sizeof *pl);
}
