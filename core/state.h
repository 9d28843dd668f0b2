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

#include "core/status.h"

enum { SJ_MOBILE = 0, SJ_WALL_BOT = 1, SJ_WALL_TOP = 2 };
typedef enum { SJ_GEOM_WALLS = 0, SJ_GEOM_LE = 1 } sj_geom_kind;

/* The box's persistent fields: X(type, name, meaning); members of sj_box and checkpoint entries
 * (sim/checkpoint.c). The geometry kind is not among them: it follows system.geometry. */
#define SJ_BOX_FIELDS(X)                                                                        \
    X(double, lx, "periodic length in x")                                                       \
    X(double, ly, "Lees-Edwards period in y; unused with walls")                                \
    X(double, le_shift, "Lees-Edwards image offset in [0, lx)")                                 \
    X(double, y_bot, "bottom wall centre line (walls)")                                         \
    X(double, y_top, "top wall centre line (walls)")                                            \
    X(double, x_top, "accumulated horizontal displacement of the top wall")                     \
    X(double, vy_top, "top-wall vertical speed of the last solve")

typedef struct sj_box {
    sj_geom_kind kind;
#define SJ_X(type, name, doc) type name;
    SJ_BOX_FIELDS(SJ_X)
#undef SJ_X
} sj_box;

/* The state described once (X-macro tables, in the style of io/params.def). From these tables
 * come the struct members below, allocation and release (core/state.c), the Morton-reorder
 * gathers (sim/reorder.c), the history carry-over of a pair-list rebuild (kernels/cells.c) and
 * the checkpoint (sim/checkpoint.c), so a persistent field cannot be left out of any of them.
 *
 * SJ_PARTICLE_FIELDS(X): X(name, C type, tag, persist), one value per particle.
 *   tag      f64 / i32 / u8: element type (the typed gathers and checkpoint readers)
 *   persist  1: part of the state a bit-for-bit restart needs (every particle field is: the
 *            velocities of the last solve are re-solved before use, but they are the frame
 *            content and cost 3 doubles per particle)
 * SJ_PAIR_FIELDS(X): X(name, C type, tag, width, orient, class), width values per pair.
 *   orient   even: unchanged when the pair is turned round (i <-> j); odd: negated
 *   class    history: persistent, in the topology arrays (capacity cap), carried over from the
 *                     previous list by a rebuild, in the checkpoint;
 *            geom:    geometry of the current step (capacity gcap), recomputed by
 *                     sj_sim_geometry before every use, not in the checkpoint
 * The pair ends i, j and the CSR row starts are the topology itself (not in the table). */
#define SJ_PARTICLE_FIELDS(X)                                                                   \
    X(x, double, f64, 1) X(y, double, f64, 1) X(a, double, f64, 1) X(theta, double, f64, 1)     \
    X(vx, double, f64, 1) X(vy, double, f64, 1) X(w, double, f64, 1)                             \
    X(dxa, double, f64, 1) X(dya, double, f64, 1) X(kind, unsigned char, u8, 1) X(id, int, i32, 1)
#define SJ_PAIR_FIELDS(X)                                                                       \
    X(xi, double, f64, 1, even, history) X(contact, unsigned char, u8, 1, even, history)         \
    X(nx, double, f64, 1, odd, geom) X(ny, double, f64, 1, odd, geom)                           \
    X(dist, double, f64, 1, even, geom) X(h, double, f64, 1, even, geom)                        \
    X(dvx_inf, double, f64, 1, odd, geom)

typedef struct sj_particles {
    int n, n_mob;
#define SJ_X(name, type, tag, persist) type *name;
    SJ_PARTICLE_FIELDS(SJ_X)
#undef SJ_X
} sj_particles;

typedef struct sj_pairs {
    int np, cap;      /* pairs; capacity of the topology arrays (i, j and the history fields) */
    int *i, *j;
#define SJ_X(name, type, tag, width, orient, cls) type *name;
    SJ_PAIR_FIELDS(SJ_X)
#undef SJ_X
    int gcap;         /* capacity of the geometry arrays (0 in a pair-list build scratch) */
    int *start;       /* n + 1 entries */
    int n_start;      /* allocated length of start */
} sj_pairs;

/* The class and orientation words as constants, for X bodies: SJ_PAIR_HISTORY_##cls is 1 for a
 * history field, SJ_PAIR_SIGN_##orient the factor of turning the pair round. */
#define SJ_PAIR_HISTORY_history 1
#define SJ_PAIR_HISTORY_geom 0
#define SJ_PAIR_SIGN_even 1
#define SJ_PAIR_SIGN_odd (-1)

/* Returns SJ_OK or SJ_ERR_NOMEM (in st; *p then partly allocated: sj_particles_free it). */
int sj_particles_alloc(sj_particles *p, int n, sj_status *st);
void sj_particles_free(sj_particles *p);
/* sj_pairs_reserve -- capacity >= cap for every pair array (topology and geometry) and n + 1
 * row starts; the first np entries are kept. A capacity that must grow grows to at least 1.25x
 * (a list filled one pair at a time reallocates O(log n) times); from zero it is cap exactly.
 * sj_pairs_reserve_topo grows only i, j, xi, contact and start (a list under construction,
 * whose geometry lives elsewhere: kernels/cells.c); sj_pairs_reserve_geom grows only the
 * geometry arrays to gcap >= cap. Return SJ_OK, or SJ_ERR_NOMEM in st (the list stays usable,
 * its contents kept). */
int sj_pairs_reserve(sj_pairs *pl, int cap, int n, sj_status *st);
int sj_pairs_reserve_topo(sj_pairs *pl, int cap, int n, sj_status *st);
int sj_pairs_reserve_geom(sj_pairs *pl, int cap, sj_status *st);
void sj_pairs_free(sj_pairs *pl);

/* The list distance of a pair (docs/physics.md §6): a pair is listed while its centre distance
 * is below (a_i + a_j)(1 + h_cut / 2) + skin. fac = sj_list_fac(h_cut). */
static inline double sj_list_fac(double h_cut) { return 1.0 + 0.5 * h_cut; }
static inline double sj_list_distance(double ai, double aj, double fac, double skin)
{
    return (ai + aj) * fac + skin;
}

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
