/* Measurements of a DEM state (docs/physics.md §7): scalar observables and layer profiles.
 *
 * Stress of the pair forces (contacts + lubrication + dashpots): with r = r_j - r_i and f the
 * force on i from j, sigma = (1/A) sum_pairs r (x) f (tensile positive); the particle pressure is
 * P = -sigma_yy and the shear stress tau = sigma_xy (symmetric part). Profiles distribute each
 * pair's dipole over the layers along the segment r_i -> r_j (Irving–Kirkwood): the layer average
 * equals the method-of-planes stress averaged over the layer, so the second, independent profile
 *   P_fb(Y) = P_ext + (1/l_x) sum_{k above Y, mobile and top wall} a_k v_y,k
 * (force balance of everything above the plane Y, docs/physics.md §7) agrees with P to solver precision.
 */
#ifndef SJ_MEASURE_H
#define SJ_MEASURE_H
#include "io/observables.h"
#include "sim/sim.h"

/* Scalar observables and profiles of the DEM: X(name, unit, help), the rows of the table in
 * io/observables.h that the DEM writes (field names of struct sj_meas, in table order). */
#define SJ_OBSERVABLES(X) SJ_OBS_TABLE(SJ_OBS_DEM_ROW, X)
#define SJ_PROFILES(X) SJ_PROF_TABLE(SJ_OBS_DEM_ROW, X)

typedef struct sj_meas {
#define SJ_X(name, unit, help) double name;
    SJ_OBSERVABLES(SJ_X)
#undef SJ_X
    int n_bins;
    struct {
#define SJ_X(name, unit, help) double *name;
        SJ_PROFILES(SJ_X)
#undef SJ_X
    } prof;
} sj_meas;

/* Profile arrays of n_bins bins. SJ_OK or SJ_ERR_NOMEM (st). */
int sj_meas_alloc(sj_meas *m, int n_bins, sj_status *st);
void sj_meas_free(sj_meas *m);

/* Measure the state of the last sj_sim_solve. */
void sj_measure(const sj_sim *s, sj_meas *m);

#endif
