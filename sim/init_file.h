/* Start a DEM run from a given configuration (system.init = FILE) instead of the random packing
 * generator (README "Starting from a configuration", docs/physics.md §3).
 *
 *   FILE is an HDF5 file (recognised by its signature, H5Fis_hdf5)
 *     a shearjam output: frame init_frame (negative: from the end, -1 the last) of
 *       /particles/all/position/value [n_frames, N, 2]      positions, row = particle id
 *       /particles/all/radius [N], /particles/all/kind [N]
 *       /particles/all/box/edges/value [n_frames, 2]        l_x, gap (walls) or l_y
 *       /particles/all/box/wall_top/value [n_frames]        top-wall centre line (walls)
 *       /particles/all/box/le_shift/value [n_frames]        Lees–Edwards offset
 *   or a text file
 *       '#' starts a comment (to the end of the line); blank lines are ignored
 *       first data line   lx ly [le_shift]
 *       one line each     x y radius [kind]       kind 0 mobile (default), 1 bottom wall, 2 top wall
 *     code length units (docs/physics.md §2). Lees–Edwards: the periodic box [0, lx] x [0, ly],
 *     le_shift the x offset of the image above (default 0, taken mod lx). Walls: ly is the gap
 *     between the wall centre lines: every bottom-wall particle has y = 0 and every top-wall
 *     particle y = ly (to 1e-9 ly; they are then set exactly), every mobile centre lies in
 *     (0, ly); le_shift must be absent or 0.
 *   or an LF_DEM configuration (first line '#' with names including vf lx ly lz)
 *       line 2            '#' and one value per name (lx, ly, lz required; dispx or disp)
 *       one line each     x y z radius
 *     2D Lees-Edwards only: ly = 0 and every y = 0 (LF_DEM's x-z plane -> our x-y plane, box
 *     (lx, lz), dispx -> le_shift); wall (np_wall1) and Couette (radius_in) headers refused.
 *
 *   Both: 0 <= x <= lx; radii > 0; values finite; system.geometry must match (walls: particles of
 *   kind 1 and 2 present; lees_edwards: none); no pair may overlap by more than
 *   integrator.overlap_max in reduced overlap -h = -2 (d - a_i - a_j) / (a_i + a_j) (wall-wall
 *   pairs are not checked: wall rows may overlap, they do not interact). system.n_particles is
 *   ignored: the file's mobile count replaces it in s->prm (and so in /parameters).
 *   Walls, system.init_height > 0: the file's layer is then restacked to that wall gap
 *   (sim/stack.h): its bottom part, bulk slabs and top part one above the other, each with its
 *   own x offset from the RNG, the seams relaxed; ids are then the new order (pieces bottom to
 *   top), and messages name the particle by that id. The height must be at least the file's gap
 *   + 12 a, and the file's gap at least 36 a.
 *   Particle ids are the file order (row of an HDF5 frame, particle line of a text file); in
 *   memory the mobile particles come first (core/state.h), walls after them in file order.
 *   The file holds no contact history: every tangential spring starts at xi = 0, and the run
 *   starts at strain 0, time 0, with the top wall's horizontal offset x_top = 0.
 */
#ifndef SJ_INIT_FILE_H
#define SJ_INIT_FILE_H
#include <stddef.h>

#include "io/params.h"
#include "sim/sim.h"

/* sj_sim_init_from_file -- set up *s from the configuration in prm->init (format above).
 *
 * Inputs:  prm   parameters; prm->init the file, prm->init_frame the HDF5 frame, prm->geometry
 *                the geometry the file must have, prm->overlap_max the overlap bound.
 * Outputs: *s    the same fields sj_sim_init fills: prm (n_particles = the file's mobile count),
 *                box, particles (x, y, a, kind, id), contact parameters, the RNG seeded from
 *                prm->seed, gdot and P_ext (sj_sim_set_initial_rate: walls J_i for mode transient,
 *                else J; Lees–Edwards: gdot = rate, P_ext = 0) and the pair list (built with
 *                sj_sim_update_pairs(s, 1), so the Morton order of reorder = 1 applies).
 * Errors:  SJ_ERR_INPUT with one line in err naming the file and the line (text) or the dataset
 *          (HDF5): unreadable file, missing or extra columns, non-numeric or non-finite values,
 *          radius <= 0, a kind outside {0, 1, 2}, a position outside the box, a wall row off its
 *          line or a mobile particle outside the walls, a geometry mismatch, a frame out of
 *          range, an overlap beyond overlap_max, tile > 1, init_height out of range or with
 *          geometry = lees_edwards; SJ_ERR_NOMEM. On error *s holds what
 *          was allocated (release with sj_sim_free). Never prints, never exits.
 */
int sj_sim_init_from_file(sj_sim *s, const sj_params *prm, sj_status *st);

#endif
