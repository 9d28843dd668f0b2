/* The 3D H5MD view of a run's particle frames (README "Output layout", "MDAnalysis").
 *
 * The run file stores the monolayer as what it is: H5MD frames of dimension 2. Readers of the
 * molecular-dynamics world (MDAnalysis, VMD's H5MD plugin) take 3D frames only, the way LAMMPS
 * writes a 2D run: z = 0 and a 3D box. The view OUT.h5md (beside OUT.h5) is such a file without
 * copying the frames: every per-particle dataset is an HDF5 virtual dataset over the run file's
 * own, mapped into 3 columns where the quantity is a vector,
 *
 *   position, velocity, nonaffine_velocity   [T, N, 3]  (x, y, 0)
 *   angular_velocity, nonaffine_omega        [T, N, 3]  (0, 0, w): the spin is along z
 *   angle, frictional                        [T, N]
 *   radius, id, kind                         [N]
 *   box: dimension 3, boundary (periodic, none|periodic, none), edges [T, 3, 3] diagonal
 *        (l_x, l_y, l_z), l_z = 2 a_max (the diameter of the largest particle: the layer's
 *        thickness; z is not periodic). The edges are the view's only copied data.
 *
 * The view has no /observables: MDAnalysis reads observable k at row `frame` of every
 * /observables entry, and the run's series are sampled on the output grid, not at the frames
 * (and are grouped in subgroups). It carries no unit attributes either: its quantities are in
 * the reduced units of the run file (lengths a, times t0; the run file's datasets name them),
 * and MDAnalysis refuses unit strings it does not know; open it with convert_units=False.
 * The source file is named relative to the view's directory, so the two move together.
 */
#ifndef SJ_H5MD_VIEW_H
#define SJ_H5MD_VIEW_H
#include <stddef.h>

#include "core/status.h"

/* The view's path for run file path: OUT.h5 -> OUT.h5md, anything else -> path + ".h5md". */
void sj_h5md_view_path(const char *run_path, char *out, size_t len);

/* Write the view of the run file run_path (closed, published) atomically (temporary name,
 * fsync, rename). SJ_OK, or SJ_ERR_IO / SJ_ERR_NOMEM with st naming the file. */
int sj_h5md_view_write(const char *run_path, sj_status *st);

#endif
