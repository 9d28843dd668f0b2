/* The observables of a run file, one table for every writer and reader (README "Output layout"):
 * the DEM (sim/measure.h: the fields of sj_meas, written by sim/run.c), the continuum model
 * (continuum/model_cli.c) and the Python layout checker and plotters (tools/h5schema.py reads
 * this file). Each is an H5MD series /observables/NAME/{step,time,value} (profiles:
 * /observables/profiles/NAME, one value per layer).
 *
 *   SJ_OBS_TABLE(R, X):  R(X, name, unit, dem, model, meaning)     scalar series
 *   SJ_PROF_TABLE(R, X): R(X, name, unit, dem, model, meaning)     profiles
 *     dem, model   0: that source does not write it, 1: writes it, 2: writes it and every file
 *                  of that source must have it (tools/check_h5.py; wall_position is required of
 *                  walls files only)
 * Rows keep one line each: tools/h5schema.py parses them.
 */
#ifndef SJ_OBSERVABLES_H
#define SJ_OBSERVABLES_H

/* clang-format off */
#define SJ_OBS_TABLE(R, X) \
R(X, strain, "1", 2, 2, "shear strain of the phase") \
R(X, wall_position, "a", 1, 2, "gap between the wall centre lines H + dH (walls), l_y (Lees-Edwards)") \
R(X, phi, "1", 2, 2, "area fraction of the mobile particles (model: mean over the layer)") \
R(X, phi_bulk, "1", 2, 0, "area fraction away from the walls: the slab bulk_margin from each wall line") \
R(X, tau, "F_u/a", 2, 1, "shear stress: top-wall tangential force / l_x (walls), pair sigma_xy (LE)") \
R(X, tau_layer, "F_u/a", 2, 0, "mean pair shear stress sigma_xy over the layer") \
R(X, P_bottom, "F_u/a", 2, 2, "particle pressure on the bottom wall (walls), mean P (LE)") \
R(X, P_mean, "F_u/a", 2, 0, "mean pair particle pressure -sigma_yy over the layer") \
R(X, mu, "1", 2, 0, "tau_layer / P_mean") \
R(X, frictional_fraction, "1", 2, 0, "fraction of contacts with |f_n| > f_rep") \
R(X, contacts_per_particle, "1", 2, 0, "contacts per mobile particle (wall contacts count once)") \
R(X, max_overlap, "1", 2, 0, "largest reduced overlap -h") \
R(X, dt, "t0", 2, 0, "time step of this step") \
R(X, wall_velocity, "a/t0", 1, 0, "top-wall vertical speed (walls)") \
R(X, wall_force_residual, "F_u", 1, 0, "total vertical force on the top wall after the solve") \
R(X, solver_iterations, "1", 2, 0, "solver iterations (0 for CHOLMOD)") \
R(X, solver_residual, "1", 2, 0, "relative residual of the solve") \
R(X, solver_fallbacks, "1", 1, 0, "PCG failures answered by CHOLMOD so far in the run") \
R(X, solver_fallback_reason, "1", 1, 0, "why this step's PCG fell back to CHOLMOD: 0 none, 1-6 the PCG reason (maxit, indefinite A, indefinite M, NaN, breakdown, bad argument), 10 out of memory in the set-up, 11 operator set-up refused, 12 preconditioner block not positive definite") \
R(X, solve_seconds, "s", 1, 0, "wall-clock seconds of the solve") \
R(X, wall_time, "s", 1, 0, "wall-clock seconds of the run up to this output, its restarts added (throughput over a strain window)")

#define SJ_PROF_TABLE(R, X) \
R(X, y_centre, "a", 2, 2, "layer centres from the bottom wall centre line (they move with the wall)") \
R(X, P, "F_u/a", 2, 2, "particle pressure: pair force dipoles (DEM, Irving-Kirkwood), P_p (model)") \
R(X, P_force_balance, "F_u/a", 2, 0, "P_ext + the vertical drag above y (docs/physics.md section 7)") \
R(X, sigma_xy, "F_u/a", 2, 0, "pair shear stress") \
R(X, phi, "1", 2, 1, "area fraction (exact disc-slab areas in the DEM)") \
R(X, frictional_fraction, "1", 2, 1, "fraction of frictional contacts (model: f(P_p))") \
R(X, v, "a/t0", 0, 1, "vertical particle velocity (model)")
/* clang-format on */

/* Row filters: SJ_OBS_IF_<0|1|2>(...) keeps its arguments for 1 and 2. */
#define SJ_OBS_IF_0(...)
#define SJ_OBS_IF_1(...) __VA_ARGS__
#define SJ_OBS_IF_2(...) __VA_ARGS__
/* X(name, unit, meaning) for the rows the DEM writes / the model writes */
#define SJ_OBS_DEM_ROW(X, name, unit, dem, model, help) SJ_OBS_IF_##dem(X(name, unit, help))
#define SJ_OBS_MODEL_ROW(X, name, unit, dem, model, help) SJ_OBS_IF_##model(X(name, unit, help))

#endif
