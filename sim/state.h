/* System state of a shearjam DEM run (docs/physics.md §3–6).
 *
 *   sj_particles (struct of arrays, length n)            sj_pairs (struct of arrays, length np)
 *   [0, n_mob)    mobile particles: unknowns vx,vy,w      i, j       particle indices (i < j)
 *   [n_mob, n)    wall particles (frozen, kind = 1 / 2)   xi         tangential spring (history)
 *   x, y          position (x wrapped into [0, lx))       contact    1 while h <= 0
 *   a             radius                                  geometry of the current step:
 *   theta         accumulated rotation (movies)           nx, ny     unit vector i -> j
 *   vx, vy, w     lab-frame velocity of the last solve     dist, h    centre distance, reduced gap
 *   dxa, dya      non-affine displacement since the       dvx_inf    affine velocity of j's image
 *                 last neighbour-list rebuild                        relative to i (gdot * dy)
 *   kind          0 mobile, 1 bottom wall, 2 top wall     start[]    CSR: pairs of i in
 *   id            original id (stable under reorder)                 [start[i], start[i+1]), sorted j
 *
 *   sj_box: lx periodic; walls: y_bot, y_top centre lines, top wall horizontal offset x_top;
 *           Lees–Edwards: ly period, le_shift = x offset of the image above (mod lx).
 *   gdot: the imposed shear rate; v_inf(y) = (gdot y, 0), w_inf = -gdot/2 (docs/physics.md §3).
 */
#ifndef SJ_STATE_H
#define SJ_STATE_H
#include <stddef.h>
#include <stdint.h>

enum { SJ_MOBILE = 0, SJ_WALL_BOT = 1, SJ_WALL_TOP = 2 };
typedef enum { SJ_GEOM_WALLS = 0, SJ_GEOM_LE = 1 } sj_geom_kind;

typedef struct sj_box {
    sj_geom_kind kind;
    double lx, ly;      /* ly: Lees–Edwards period; unused with walls */
    double le_shift;    /* Lees–Edwards image offset in [0, lx) */
    double y_bot, y_top; /* wall centre lines (walls) */
    double x_top;       /* accumulated horizontal displacement of the top wall */
    double vy_top;      /* top-wall vertical speed of the last solve */
} sj_box;

typedef struct sj_particles {
    int n, n_mob;
    double *x, *y, *a, *theta;
    double *vx, *vy, *w;
    double *dxa, *dya;
    unsigned char *kind;
    int *id;
} sj_particles;

typedef struct sj_pairs {
    int np, cap;      /* pairs; capacity of the topology arrays i, j, xi, contact */
    int *i, *j;
    double *xi;
    unsigned char *contact;
    double *nx, *ny, *dist, *h, *dvx_inf;  /* per-step geometry: gcap >= np entries */
    int gcap;         /* capacity of the geometry arrays (0 in a pair-list build scratch) */
    int *start;       /* n + 1 entries */
    int n_start;      /* allocated length of start */
} sj_pairs;

int sj_particles_alloc(sj_particles *p, int n);
void sj_particles_free(sj_particles *p);
/* sj_pairs_reserve -- capacity >= cap for every pair array (topology and geometry) and n + 1
 * row starts; the first np entries are kept. A capacity that must grow grows to at least 1.25x
 * (a list filled one pair at a time reallocates O(log n) times); from zero it is cap exactly.
 * sj_pairs_reserve_topo grows only i, j, xi, contact and start (a list under construction,
 * whose geometry lives elsewhere: kernels/cells.c); sj_pairs_reserve_geom grows only the
 * geometry arrays to gcap >= cap. Return 0, or -1 when out of memory (the list stays usable,
 * its contents kept). */
int sj_pairs_reserve(sj_pairs *pl, int cap, int n);
int sj_pairs_reserve_topo(sj_pairs *pl, int cap, int n);
int sj_pairs_reserve_geom(sj_pairs *pl, int cap);
void sj_pairs_free(sj_pairs *pl);

/* Minimum-image separation r_j - r_i (and the affine velocity offset of j's image relative to
 * i's frame: gdot * (image shift in y), zero for walls). */
static inline void sj_box_sep(const sj_box *b, double xi, double yi, double xj, double yj,
                              double gdot, double *dx, double *dy, double *dvx_img)
{
    double ddx = xj - xi, ddy = yj - yi, dv = 0.0;
    if (b->kind == SJ_GEOM_LE) {
        if (ddy > 0.5 * b->ly) { ddy -= b->ly; ddx -= b->le_shift; dv = -gdot * b->ly; }
        else if (ddy < -0.5 * b->ly) { ddy += b->ly; ddx += b->le_shift; dv = gdot * b->ly; }
    }
    ddx -= b->lx * __builtin_floor(ddx / b->lx + 0.5);
    *dx = ddx;
    *dy = ddy;
    *dvx_img = dv;
}

#endif
