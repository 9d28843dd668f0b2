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
#include "sim/sim.h"

/* Scalar observables: X(name, unit, help). Field names of struct sj_meas. */
#define SJ_OBSERVABLES(X)                                                                      \
    X(strain, "1", "shear strain of the phase")                                                \
    X(wall_position, "a", "gap between the wall centre lines H + dH (walls), l_y (Lees-Edwards)") \
    X(phi, "1", "area fraction of the mobile particles")                                       \
    X(phi_bulk, "1", "area fraction away from the walls: the slab bulk_margin from each wall line") \
    X(tau, "F_u/a", "shear stress: top-wall tangential force / l_x (walls), pair sigma_xy (LE)") \
    X(tau_layer, "F_u/a", "mean pair shear stress sigma_xy over the layer")                    \
    X(P_bottom, "F_u/a", "particle pressure on the bottom wall (walls), mean P (LE)")          \
    X(P_mean, "F_u/a", "mean pair particle pressure -sigma_yy over the layer")                 \
    X(mu, "1", "tau_layer / P_mean")                                                           \
    X(frictional_fraction, "1", "fraction of contacts with |f_n| > f_rep")                     \
    X(contacts_per_particle, "1", "contacts per mobile particle (wall contacts count once)")   \
    X(max_overlap, "1", "largest reduced overlap -h")                                          \
    X(dt, "t0", "time step of this step")                                                      \
    X(wall_velocity, "a/t0", "top-wall vertical speed (walls)")                                \
    X(wall_force_residual, "F_u", "total vertical force on the top wall after the solve")     \
    X(solver_iterations, "1", "solver iterations (0 for CHOLMOD)")                             \
    X(solver_residual, "1", "relative residual of the solve")                                  \
    X(solver_fallbacks, "1", "PCG failures answered by CHOLMOD so far in the run")              \
    X(solver_fallback_reason, "1", "why this step's PCG fell back to CHOLMOD: 0 none, 1-6 the PCG reason (maxit, indefinite A, indefinite M, NaN, breakdown, bad argument), 10 out of memory in the set-up, 11 operator set-up refused, 12 preconditioner block not positive definite") \
    X(solve_seconds, "s", "wall-clock seconds of the solve")

/* Profiles: X(name, unit). */
#define SJ_PROFILES(X)                 \
    X(y_centre, "a")                   \
    X(P, "F_u/a")                      \
    X(P_force_balance, "F_u/a")        \
    X(sigma_xy, "F_u/a")               \
    X(phi, "1")                        \
    X(frictional_fraction, "1")

typedef struct sj_meas {
#define SJ_X(name, unit, help) double name;
    SJ_OBSERVABLES(SJ_X)
#undef SJ_X
    int n_bins;
    struct {
#define SJ_X(name, unit) double *name;
        SJ_PROFILES(SJ_X)
#undef SJ_X
    } prof;
} sj_meas;

int sj_meas_alloc(sj_meas *m, int n_bins);
void sj_meas_free(sj_meas *m);

/* Measure the state of the last sj_sim_solve. */
void sj_measure(const sj_sim *s, sj_meas *m);

#endif
