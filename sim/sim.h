/* A shearjam DEM run: state, one time step, measurements, protocol (docs/physics.md §3–8).
 *
 * Call order of one step (sj_sim_step, sim/step.c; run.c, bench_step and the tests call it):
 *   rebuild pair list if the skin is used up, after a Morton reorder (kernels/cells.c,
 *     sim/reorder.c)                                   -> pattern changes: CHOLMOD re-analyses
 *   pair geometry: n, dist, h, affine image offset  (sj_sim_geometry)
 *   gap functions 1/g, log(1/g) of every pair          (kernels/pairs*, dispatched)
 *   contact springs + critical load on xi              (kernels/pairs*, dispatched)
 *   right-hand side b = P^T (F_springs - R_L V_0 + R_FE:E_inf) - P_ext l_x e_wall (SM3)
 *   solve R x = b, x = (V' of the mobile particles, [v_y of the top wall]):
 *     pcg     matrix-free R (solver/operator.c) + block-Jacobi PCG, warm start; on failure ->
 *     cholmod R assembled on the fixed pattern (solver/resistance.c), CHOLMOD factor + solve
 *   velocities V = V_inf + V', dt from the displacement and spring-stability rules (docs/physics.md §6)
 *   [measurements at output strains: they use this step's forces and velocities]
 *   Euler update: positions, rotations, xi += v_t dt, walls, Lees–Edwards shift, strain, time
 */
#ifndef SJ_SIM_H
#define SJ_SIM_H
#include <stdint.h>

#include "io/params.h"
#include "kernels/cells.h"
#include "kernels/contact.h"
#include "kernels/lubrication.h"
#include "sim/reorder.h"
#include "core/state.h"
#include "solver/operator.h"
#include "solver/pcg.h"
#include "solver/pcg_op.h"
#include "solver/resistance.h"
#include "solver/ssor.h"

/* Solver contexts of a run (rebuilt on demand from the state; not in the checkpoint). */
typedef struct sj_sim_solvers {
    sj_cells cells;         /* cell list of the pair-list builds */
    sj_resistance res;      /* assembled R + CHOLMOD (reference path) */
    sj_op op;               /* matrix-free R (fast path) */
    sj_bjacobi3 *bj;        /* its 3x3 block-Jacobi preconditioner */
    sj_ssor ssor;           /* the stored blocks of solver = pcg_ssor (solver/ssor.h) */
    sj_pcg_work *pw;
    sj_reorder_work reo;    /* Morton reordering scratch (sim/reorder.c) */
    int pattern_dirty;      /* pair list rebuilt: the solver must re-analyse */
} sj_sim_solvers;

/* Per-step work arrays (recomputed every step from the state; not in the checkpoint). */
enum { SJ_SIM_MAX_CLASS = 32, SJ_SIM_NO_CLASS = 255 };
typedef struct sj_sim_work {
    double *blocks;       /* 9 per mobile particle: diagonal blocks of R */
    double wdiag;         /* and its top-wall diagonal entry */
    int cap_blocks;
    double *fs;           /* spring force/torque per particle [3 n] */
    double *pf;           /* total pair force on i per pair [2 np] (springs + lub + dashpot) */
    double *pfs;          /* spring force on i per pair [2 np] */
    unsigned char *pst;   /* SJ_CT_* state per pair */
    unsigned char *pimp;  /* 1: the pair's implicit spring block is in this solve (sim.c) */
    double *vt;           /* per contact (h <= 0) the sliding velocity of the solution, from
                           * sj_sim_dt, which sj_sim_advance integrates into xi */
    double *ig, *L;       /* per pair 1/g and log(1/g), g = max(h,0) + delta (0 beyond h_cut) */
    unsigned char *pcls;  /* per pair its radius class below (SJ_SIM_NO_CLASS: beyond the table) */
    int cap_pair;
    /* the radius classes (a_i, a_j) of the step's pairs with their Jeffrey–Onishi prefactors,
     * evaluated once per step instead of twice per pair (right-hand side, forces) */
    int n_cls;
    double cls_a[SJ_SIM_MAX_CLASS][2];
    sj_lub_class cls_lub[SJ_SIM_MAX_CLASS];
    sj_lub_strain cls_str[SJ_SIM_MAX_CLASS];
    double *tbuf;         /* per-thread accumulation buffers (see sim.c) */
    size_t cap_tbuf, tbuf_len;
    int tbuf_threads;
    double *b;            /* right-hand side [n_dof] */
} sj_sim_work;

/* The persistent scalars of a run, X(type, name, meaning): members of sj_sim below and the
 * checkpoint's scalar entries (sim/checkpoint.c), from this one list. Together with the box,
 * the particle and pair tables (core/state.h), the RNG and the warm start x, they are the state
 * a bit-for-bit restart needs. */
#define SJ_SIM_PERSISTENT(X)                                                                    \
    X(double, gdot, "imposed shear rate (1/t0)")                                                \
    X(double, P_ext, "imposed pressure (walls), F_u / a")                                       \
    X(double, strain, "strain of the current phase")                                            \
    X(double, time, "time of the current phase (t0)")                                           \
    X(long long, step, "steps of the current phase")                                            \
    X(long long, step_total, "all steps of the run")                                            \
    X(double, dgamma_rebuild, "strain since the last pair-list rebuild")                        \
    X(double, dt_imp_next, "step the next solve's implicit spring blocks use (sj_sim_dt; 0: none yet)") \
    X(double, dt, "the last step taken (the dt observable of the next output)")                 \
    X(int, n_rebuild, "pair-list rebuilds so far")                                              \
    X(long, n_fallback, "PCG failures answered by the CHOLMOD solve (counted, in outputs)")     \
    X(long, n_pcg, "solves by PCG")                                                             \
    X(long, n_cholmod, "solves by CHOLMOD")

typedef struct sj_sim {
    /* ---- persistent state (sim/checkpoint.c writes all of it) */
    sj_params prm;
    sj_box box;
    sj_particles p;
    sj_pairs pl;
#define SJ_X(type, name, doc) type name;
    SJ_SIM_PERSISTENT(SJ_X)
#undef SJ_X
    uint64_t rng[4];      /* xoshiro256** state (packing) */
    double *x;            /* solution vector [n_dof]: the PCG warm start of the next solve */
    int cap_dof;
    double pcg_rho;       /* pcg_force_norm = max: the last PCG solve's residual 2-norm over its
                             largest body residual, both in units of their bounds (>= 1; 0: none
                             yet); it sets the next solve's 2-norm target (sim/sim.c) */

    sj_contact_params cp;   /* derived from prm (sj_sim_derive) */
    int solver;             /* SJ_SOLVER_*, derived from prm.solver (sj_sim_derive) */
    int ssor_order;         /* sj_ssor_order of prm.ssor_order, -1 for auto (sj_sim_derive) */
    int wall_schur;         /* prm.wall_solve is "schur" (sj_sim_derive) */
    int force_norm_max;     /* prm.pcg_force_norm is "max" (sj_sim_derive) */
    sj_sim_solvers sol;     /* solver contexts: rebuilt on demand, not persistent */
    sj_sim_work w;          /* per-step work arrays: recomputed every step */
    int init_pieces;        /* a restacked init (system.init_height): its pieces; 0: none */
    double init_worst;      /* and the largest reduced overlap its seams kept (sim/stack.h) */

    /* ---- the last solve (recomputed by every solve) */
    double dt_imp;        /* step of this solve's implicit spring blocks (0: explicit springs) */
    int spring_passes;    /* solves of this step beyond the first: implicit blocks released */
    int springs_released; /* implicit blocks (or their tangential parts) this step released */
    double solve_seconds;
    int solve_iters;
    int solve_path;       /* SJ_PATH_* of the last solve */
    double solve_resid;   /* ||b - A x|| / ||b|| of the last solve */
    double solve_excess;  /* the last PCG solve's stopping measure over its bound (< 1: met; the
                             largest body residual over its bound with pcg_force_norm = max);
                             NaN after a CHOLMOD solve */
    double wall_force_y;  /* total vertical force on the top wall after the solve (walls) */
    int fallback_reason;  /* SJ_FB_* of this solve (0: PCG converged, or not tried) */
    sj_status fallback_detail; /* why, in words (which block, how many iterations, ...) */
} sj_sim;

enum { SJ_PATH_CHOLMOD = 0, SJ_PATH_PCG = 1 };

/* Why the last solve's PCG attempt fell back to CHOLMOD (s->fallback_reason, the observable
 * solver_fallback_reason; 0: no fallback): 1-6 the PCG reason (solver/pcg.h sj_pcg_reason:
 * maxit, indefinite A, indefinite M, NaN, breakdown, bad argument), or a set-up failure. */
enum {
    SJ_FB_NONE = 0,
    SJ_FB_SETUP_NOMEM = 10,   /* out of memory building the operator or the preconditioner */
    SJ_FB_SETUP_OPERATOR = 11, /* the operator refused the pair data (radii, arguments) */
    SJ_FB_SETUP_PRECOND = 12  /* a 3x3 diagonal block is not positive definite */
};
/* A short name of a fallback reason, for messages. */
const char *sj_fallback_name(int reason);

/* Every fallible function below returns an sj_code and fills its sj_status (core/status.h). */

/* Set up the system from the parameters: box, walls, random packing (seeded), compaction of the
 * radii to the target area fraction. Returns SJ_OK or an SJ_ERR_* (st). */
/* The settings derived from s->prm once instead of every step: the contact parameters (kn, kt,
 * mu_p, f_rep and the kn_scaling rule) and the solver choice. Call after changing s->prm (the
 * set-up functions do). */
enum { SJ_SOLVER_CHOLMOD, SJ_SOLVER_PCG, SJ_SOLVER_PCG_SSOR, SJ_SOLVER_AUTO };
void sj_sim_derive(sj_sim *s);
int sj_sim_init(sj_sim *s, const sj_params *prm, sj_status *st);
void sj_sim_free(sj_sim *s);

/* Shear rate and pressure of the first phase of the run's mode (docs/physics.md §8), the one rule
 * for the packing generator and system.init: walls: J_i for mode transient (the preparation),
 * else J (steady, solve); Lees–Edwards: gdot = rate, P_ext = 0. */
void sj_sim_set_initial_rate(sj_sim *s);

/* Shear rate and pressure for a viscous number J (walls): P_ext = P_hat f_rep / (6 pi a),
 * gdot = J P_ext / (eta0 a) (io/units.h, docs/physics.md §2). */
void sj_sim_set_J(sj_sim *s, double J);

/* sj_sim_step -- one time step in the order documented at the top of this file:
 *   sj_sim_solve; observe(ctx, s, &dt_cap) if given (the solved state: forces, velocities;
 *   measurements and outputs go here; it may lower *dt_cap, e.g. to land on an output strain);
 *   dt = sj_sim_dt(s, dt_cap) (dt_cap <= 0 or INFINITY: no cap); sj_sim_advance(s, dt).
 * observe returns SJ_OK (go on), SJ_STOPPED (stop: the step ends solved but not moved) or an
 * SJ_ERR_* it recorded in st (returned as is). Returns SJ_OK (moved), SJ_STOPPED, or an SJ_ERR_*
 * (st). */
typedef int (*sj_step_observer)(void *ctx, sj_sim *s, double *dt_cap, sj_status *st);
int sj_sim_step(sj_sim *s, double dt_cap, sj_step_observer observe, void *ctx, sj_status *st);

/* Forces, solve and velocities of the current configuration (no motion). Used by the step and
 * by the tests on frozen states. With the implicit springs, a contact whose block would break
 * the contact law at the end of the step (pull, or a sticking one exceed the Coulomb bound)
 * loses the block (its tangential part) and the system is solved again, up to
 * prm.spring_release times (s->spring_passes, s->springs_released; docs/physics.md §6). Returns
 * SJ_OK, SJ_ERR_NUMERIC or SJ_ERR_NOMEM (st). */
int sj_sim_solve(sj_sim *s, sj_status *st);

/* After sj_sim_solve: the contacts whose implicit block breaks the contact law at the end of the
 * step at the solved velocities (0 once the release has converged). */
int sj_sim_spring_violations(const sj_sim *s);

/* Time step from the docs/physics.md §6 rule for the velocities of the last solve, capped by
 * dt_cap; it also keeps each contact's sliding velocity (w.vt) for sj_sim_advance. */
double sj_sim_dt(sj_sim *s, double dt_cap);

/* Euler update by dt of positions, springs, walls, strain, time (after sj_sim_solve and then
 * sj_sim_dt, whose sliding velocities it integrates). */
int sj_sim_advance(sj_sim *s, double dt, sj_status *st);

/* Rebuild the pair list if needed (or if force); sets pattern_dirty. */
int sj_sim_update_pairs(sj_sim *s, int force, sj_status *st);

/* Geometry of every listed pair (n, dist, h, image velocity offset). */
void sj_sim_geometry(sj_sim *s);

/* Room for n unknowns in the solution / right-hand side (s->x, s->b; zeroed when they grow). */
int sj_sim_reserve_dof(sj_sim *s, int n, sj_status *st);

/* Area of the layer / box used for stresses. */
double sj_sim_area(const sj_sim *s);
/* Gap between the wall centre lines (walls) or ly (Lees–Edwards). */
double sj_sim_gap(const sj_sim *s);
/* Area fraction sum(pi a_i^2) / area, mobile particles. */
double sj_sim_phi(const sj_sim *s);

/* xoshiro256** (public domain algorithm by Blackman & Vigna), seeded by splitmix64. */
void sj_rng_seed(uint64_t st[4], uint64_t seed);
double sj_rng_uniform(uint64_t st[4]);

#endif
