#include "sim/state.h"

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

int sj_particles_alloc(sj_particles *p, int n)
{
    memset(p, 0, sizeof *p);
    p->n = n;
    double **d[] = {&p->x, &p->y, &p->a, &p->theta, &p->vx, &p->vy, &p->w, &p->dxa, &p->dya};
    for (size_t k = 0; k < sizeof d / sizeof d[0]; k++)
        if (!(*d[k] = zalloc((size_t)n, sizeof(double)))) return -1;
    if (!(p->kind = zalloc((size_t)n, 1)) || !(p->id = zalloc((size_t)n, sizeof(int)))) return -1;
    for (int k = 0; k < n; k++) p->id[k] = k;
    return 0;
}

void sj_particles_free(sj_particles *p)
{
    double *d[] = {p->x, p->y, p->a, p->theta, p->vx, p->vy, p->w, p->dxa, p->dya};
    for (size_t k = 0; k < sizeof d / sizeof d[0]; k++) free(d[k]);
    free(p->kind);
    free(p->id);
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
    if (!q) return -1;
    if (*a) memcpy(q, *a, keep * sz);
    free(*a);
    *a = q;
    return 0;
}

int sj_pairs_reserve_topo(sj_pairs *pl, int cap, int n)
{
    if (n + 1 > pl->n_start) {
        free(pl->start);
        if (!(pl->start = zalloc((size_t)n + 1, sizeof(int)))) return -1;
        pl->n_start = n + 1;
    }
    if (cap <= pl->cap) return 0;
    const size_t newcap = (size_t)grown(pl->cap, cap);
    const size_t keep = (size_t)(pl->np < pl->cap ? pl->np : pl->cap);
    if (regrow((void **)&pl->i, keep, newcap, sizeof(int)) ||
        regrow((void **)&pl->j, keep, newcap, sizeof(int)) ||
        regrow((void **)&pl->xi, keep, newcap, sizeof(double)) ||
        regrow((void **)&pl->contact, keep, newcap, 1))
        return -1;
    pl->cap = (int)newcap;
    return 0;
}

int sj_pairs_reserve_geom(sj_pairs *pl, int cap)
{
    if (cap <= pl->gcap) return 0;
    const size_t newcap = (size_t)grown(pl->gcap, cap);
    const size_t keep = (size_t)(pl->np < pl->gcap ? pl->np : pl->gcap);
    double **dv[] = {&pl->nx, &pl->ny, &pl->dist, &pl->h, &pl->dvx_inf};
    for (size_t k = 0; k < sizeof dv / sizeof dv[0]; k++)
        if (regrow((void **)dv[k], keep, newcap, sizeof(double))) return -1;
    pl->gcap = (int)newcap;
    return 0;
}

int sj_pairs_reserve(sj_pairs *pl, int cap, int n)
{
    return sj_pairs_reserve_topo(pl, cap, n) || sj_pairs_reserve_geom(pl, cap) ? -1 : 0;
}

void sj_pairs_free(sj_pairs *pl)
{
    free(pl->i); free(pl->j); free(pl->xi); free(pl->contact);
    free(pl->nx); free(pl->ny); free(pl->dist); free(pl->h); free(pl->dvx_inf); free(pl->start);
    memset(pl, 0, sizeof *pl);
}
