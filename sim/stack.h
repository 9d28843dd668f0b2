/* Restacking a prepared walls layer to a thicker one (system.init_height; docs/physics.md §8,
 * "A thick layer from a thinner one").
 *
 * A preparation from the random packing starts far from the steady state and compacts under
 * Darcy back-flow, diffusively in H^2; a steady thinner layer, stacked, is already at the flow
 * rule's phi of J_i everywhere but at its seams. The file's layer is cut into pieces, one above
 * the other, each with its own periodic x offset:
 *
 *     top       the file's [gap - h_top, gap]   (its top-wall zone; shifted with the top wall)
 *     middle    the file's [m, gap - m]          k times, k >= 0
 *     bottom    the file's [0, gap - m)          (its bottom-wall zone; on the bottom wall)
 *
 * with m = SJ_STACK_MARGIN beyond the layered wall zones, the pieces abutting, and k, h_top chosen
 * so that the new wall gap is exactly the height asked. A particle belongs to the
 * piece that holds its centre. At each seam the mobile particles within SJ_STACK_BAND of it are
 * then moved apart, in Jacobi sweeps, to undo the overlaps the cut made (the particles beyond
 * stay fixed), until no reduced overlap in the band exceeds SJ_STACK_OVERLAP or SJ_STACK_SWEEPS
 * sweeps have passed; the run's first steps relax what is left. Nothing is removed (the mobile
 * count is the sum of the pieces') and no gap is left between pieces: either would leave the
 * layer below the source's phi_bulk, a deficit that drains only diffusively (in H^2) through the
 * top wall.
 */
#ifndef SJ_STACK_H
#define SJ_STACK_H
#include <stdint.h>

#include "core/status.h"

#define SJ_STACK_MARGIN 12.0   /* a: cut this far inside each wall (the layered zone is ~8 a) */
#define SJ_STACK_BAND 8.0      /* a: particles this close to a seam are moved */
#define SJ_STACK_OVERLAP 0.005 /* reduced overlap -h the seam relaxation aims below */
#define SJ_STACK_SWEEPS 3000

/* A walls configuration: mobile and wall particles in one list (kind SJ_MOBILE, SJ_WALL_BOT at
 * y = 0, SJ_WALL_TOP at y = gap), 0 <= x < lx periodic. */
typedef struct sj_layer {
    int n;
    double *x, *y, *a;
    int *kind;
    double lx, gap;
} sj_layer;

/* What a restacking did, for the run's log line. */
typedef struct sj_stack_info {
    int pieces;          /* bottom + middle + top */
    double worst;        /* the largest reduced overlap -h left in a seam band */
    int n_mob;
    double top_from;     /* the top piece: the file's centres y >= top_from */
} sj_stack_info;

/* The smallest height a layer of wall gap `gap` can be restacked to (its top piece must reach
 * past the top-wall zone), and the thinnest layer that can be restacked at all (a middle piece
 * must be at least SJ_STACK_MARGIN thick). */
double sj_stack_min_height(double gap);
#define SJ_STACK_MIN_GAP (3.0 * SJ_STACK_MARGIN)

/* sj_stack_layer -- the layer `in` restacked to wall gap `height`.
 *
 * Inputs:  in      the configuration (walls rows at exactly y = 0 and y = in->gap)
 *          height  the new gap, >= sj_stack_min_height(in->gap); in->gap >= SJ_STACK_MIN_GAP
 *          rng     xoshiro256** state: each piece above the bottom one takes a uniform x offset
 * Outputs: *out    a new configuration (allocated; free with sj_layer_free): the pieces' mobile
 *                  particles bottom to top in the file order within each piece, then the bottom
 *                  wall rows, then the top wall rows; out->lx = in->lx, out->gap = height
 *          *info   pieces, worst seam overlap, mobile count
 * Errors:  SJ_ERR_INPUT (height or gap out of range; the message names init_height),
 *          SJ_ERR_NOMEM. On error *out holds nothing to free.
 */
int sj_stack_layer(const sj_layer *in, double height, uint64_t rng[4], sj_layer *out,
                   sj_stack_info *info, sj_status *st);

void sj_layer_free(sj_layer *l);

#endif
