/* Darcy–Reynolds continuum model of a dilating suspension layer (docs/physics.md §9; paper Eqs.
 * massparticle, SBM, PP_model; Wyart–Cates flow rules of SM2 in continuum/flowrules.h).
 *
 * Equations (code units, docs/physics.md §2: a = 1, eta0 = 1/(6 pi), kappa = eta0 R / a^2, which
 * is 1/pi for the paper's R = 6a):
 *     ∂t phi + ∂y(phi v) = 0                                   mass (massparticle)
 *     ∂y P = -kappa phi v                                       SBM (R = 6a: 2D Stokes drag)
 *     ∂t phi + v ∂y phi = -(gdot/gamma0) [phi - phi_st(J, P̂)]  Reynolds dilatancy (PP_model)
 *     J = eta0 gdot a / P,  P̂ = P / P_rep;  v(0) = 0,  P(H(t)) = P_ext,  dH/dt = v(H)
 *
 * Lagrangian mass coordinate m = ∫_0^y phi dy' ∈ [0, M], M = phi_i H fixed. Mass conservation
 * makes m a material label (Dm/Dt = ∂t m + v ∂y m = -phi v + v phi = 0) and, with the specific
 * volume s = 1/phi, reads ∂t s|_m = ∂m v. The SBM gives v = -(1/kappa) ∂m P, and the dilatancy
 * law becomes a local ODE, ∂t s|_m = (gdot/gamma0) (s - s^2 phi_st(P)). Eliminating ∂t s:
 *
 *     ∂²P/∂m² = -kappa (gdot/gamma0) (s - s² phi_st(J(P), P̂(P))),   ∂m P(0) = 0,  P(M) = P_ext
 *
 * (in y: phi ∂y v = (gdot/gamma0)(phi - phi_st), i.e. ∂y(∂y P / phi) = -(kappa gdot/gamma0)
 * (1 - phi_st/phi)), a nonlinear second-order boundary-value problem for P at every instant,
 * given s(m). P(0⁺) is its solution for the initial s = 1/phi_st(J_i, P̂_ext) with gdot = gdot_f.
 * Only kappa / gamma0 enters it. Beyond the paper, gamma0 may depend on the local viscous number,
 * gamma0(J) = gamma0_min + (gamma0 - gamma0_min) (J / J_ref)^alpha (docs/physics.md §9, measured
 * in the DEM by
 * tools/gamma0_local.py); the source then carries 1/gamma0(J(P)) and its P-derivative.
 *
 * Discretisation (vertex-centred finite volumes on a uniform mass grid, second order):
 *
 *   node   0 (bottom wall)   1  ...  j  ...  n-2     n-1 (top wall, P = P_ext)
 *   mass   0                 dm      j dm            M = (n-1) dm
 *   cell   [0, dm/2]         [m_j - dm/2, m_j + dm/2]        [M - dm/2, M]
 *   face velocity v_{j+1/2} = -(P_{j+1} - P_j) / (kappa dm),  v_{-1/2} = 0
 *   cell balance  w_j dm ds_j/dt = v_{j+1/2} - v_{j-1/2},  w = 1/2 at both walls, else 1
 *   top wall speed v_top = v_{n-3/2} + (dm/2) ds_{n-1}/dt,   wall position H = Σ w_j dm s_j
 *
 * The three-point operator is exact for quadratics, so a constant source gives the exact
 * parabola P = P_ext + S (M² - m²)/2 at the nodes (tested). The BVP is solved by Newton on the
 * nodal pressures with a tridiagonal LAPACK solve (dgtsv), positivity damping and backtracking
 * on a pressure-scaled residual (covers P_ext to > 1e5 P_ext). Cold starts (the 0⁺ solve) and
 * failed warm starts march the bottom pressure p = P_0 away from P_ext (up where the layer
 * dilates) with the source scale lambda free (lambda ~ (M'/M)², the layer size; a bordered
 * tridiagonal system, Sherman–Morrison), and take the first p where lambda reaches 1: the
 * solution nearest P_ext, connected to the thin
 * layer, so P_b(0⁺) never decreases with H. Where size -> P_b is S-shaped (three solutions;
 * frictional transition with J_f just above J_i) lambda(p) has a maximum, the fold, which the
 * march locates; where a constant-volume state exists lambda(p) grows without bound as p nears
 * its pressure, and the march steps in lambda there (docs/physics.md §9 "Which solution at 0⁺").
 *
 * Transient: TR-BDF2 (gamma = 2 - sqrt 2; L-stable, second order) on the nodal s. Each stage is
 * s = c + h f(s, P) with h = (1 - 1/sqrt 2) dt; per node this is a quadratic in s for given P,
 * so each stage is again one tridiagonal Newton BVP in P. The local error is estimated from the
 * second divided difference of f over the three stage times (LTE = -C dt³ s''' with
 * C = (-3g² + 4g - 2) / (12 (2 - g))), controlling dt against model.rtol. The wall position is
 * integrated with the same TR-BDF2 weights from v_top (Darcy flux at the top wall), so the
 * mass inside the moving wall, Σ w dm s / H_wall, is conserved to round-off (tested).
 *
 * HDF5 layout (io/h5.h; shared with the DEM so that one plotting tool reads both):
 *   /                          attribute source = "model"
 *   /parameters, /provenance   sj_h5_write_params (all table rows)
 *   transient (`shearjam model CONFIG.ini`):
 *   /observables               attributes source = "model", P_bottom_0plus, P_ext, P_rep,
 *                              gdot (after the step), phi_i, phi_st_f, M, n_nodes,
 *                              steps_accepted, steps_rejected, newton_iterations,
 *                              P_constant_volume (the flow rules' P at J_f and phi_i; inf
 *                              where no flowing state has that phi)
 *   /observables/<name>/{step,time,value}  scalar series, entry 0 = strain 0⁺ (just after step):
 *        strain (1), wall_position (a, gap H + dH), phi (1, mean = M / gap),
 *        P_bottom (F_u/a), tau (F_u/a, gap average of mu_st(J, P̂) P)
 *   /observables/profiles/<name>/{step,time,value}  value [n_out, n_nodes], nodes bottom -> top:
 *        y_centre (a), P (F_u/a), phi (1), v (a/t0), frictional_fraction (1, f(P̂))
 *   sweeps (`--sweep H` or `--sweep Jf`), instantaneous 0⁺ solves only:
 *   /sweep                     attributes kind = "H" | "J_f", source = "model", P_hat, J_i, J_f
 *                              (H sweep), gamma0
 *   /sweep/H [nH] (a),  /sweep/J_f [nJ] (1)   (nJ = 1 for an H sweep)
 *   /sweep/<branch>/P_bottom_0plus  [nH] (H sweep) or [nH, nJ] (J_f sweep), F_u/a;
 *        <branch> = frictional | frictionless (model.frictionless forced to 0 / 1)
 *   /sweep/<branch>/P_constant_volume [nJ] (J_f sweep): P with phi_st(J(P), P̂(P)) = phi_i (phi_init, else the flow rule at J_i) at
 *        gdot_f (the constant-volume prediction; inf where none exists: shear jamming)
 *   /sweep/<branch>/<k>/{y_centre,P,phi,v,frictional_fraction} [n_nodes_k] the 0⁺ profile of
 *        case k = iH * nJ + iJ, with attributes H, J_f, P_bottom_0plus, n_nodes
 * Library code: returns status codes, never exits.
 */
#ifndef SJ_MODEL_H
#define SJ_MODEL_H
#include <stddef.h>

#include "continuum/flowrules.h"
#include "io/params.h"

/* Inputs of one model layer. */
typedef struct sj_model_setup {
    sj_flowrule fr;
    double H;          /* initial gap (a), > 0 */
    double P_ext;      /* imposed top pressure (F_u/a) */
    double P_rep;      /* f_rep / (6 pi a) (F_u/a), io/units.h */
    double J_i, J_f;   /* viscous numbers before / after the step, eta0 gdot a / P_ext */
    double gamma0;     /* dilatancy strain scale (model input; calibrate from DEM transients) */
    double g0_alpha;   /* gamma0(J) = g0_min + (gamma0 - g0_min) (J / g0_Jref)^g0_alpha;
                        * 0: constant gamma0 */
    double g0_Jref;    /* reference J of gamma0(J) (used when g0_alpha != 0) */
    double g0_min;     /* the floor of gamma0(J) at J -> 0, in [0, gamma0) */
    double drag_R;     /* SBM resistance R / a (6: the paper's); <= 0 is taken as 6 */
    double phi_init;   /* initial uniform phi; <= 0: phi_st(J_i, P̂_ext) (steady preparation) */
    int n_nodes;       /* grid nodes including both walls, >= 3 */
    double rtol;       /* TR-BDF2 error tolerance */
    double newton_tol; /* max relative Newton update at convergence */
} sj_model_setup;

/* Reason codes of the solves (docs/style.md practice 5). */
typedef enum {
    SJ_MODEL_OK = 0,
    SJ_MODEL_NEWTON_MAXIT = 1, /* no convergence, also after continuation */
    SJ_MODEL_NAN = 2,          /* non-finite residual or pressure */
    SJ_MODEL_LAPACK = 3,       /* singular tridiagonal Jacobian (dgtsv info > 0) */
    SJ_MODEL_STEP_TOO_SMALL = 4,
    SJ_MODEL_BAD_INPUT = 5
} sj_model_status;

/* Scalar observables of the current state. */
typedef struct sj_model_obs {
    double time, strain; /* since the step (t0, 1) */
    double wall;         /* gap H + dH (a), from the integrated top-wall speed */
    double wall_mass;    /* Σ w dm s: the gap implied by the nodal phi (equals wall) */
    double phi_mean;     /* M / wall */
    double P_bottom;     /* P at the bottom wall */
    double tau;          /* gap average of mu_st P */
    double v_top;        /* top-wall speed (a/t0) */
} sj_model_obs;

typedef struct sj_model sj_model;

/* sj_model_setup_from_params — fill su from the table: H, P_rep = f_rep / (6 pi a),
 * P_ext = P_hat P_rep (io/units.h),
 * J_i, J_f, gamma0 (and its J law), drag_R, flow rules, rtol, newton_tol, and n_nodes = n_nodes or
 * max(65, ceil(H / dy) + 1), phi_init (0: the steady flow-rule phi at J_i). */
void sj_model_setup_from_params(const sj_params *p, sj_model_setup *su);

/* sj_model_phi_start — the uniform phi a layer of su starts at: phi_init when > 0, else the
 * steady flow-rule phi_st(J_i, P̂_ext) (the layer's, and the J_f sweep's constant volume). */
double sj_model_phi_start(const sj_model_setup *su);

/* sj_model_create — allocate a layer in the prepared steady state: uniform phi (phi_init or
 * phi_st(J_i, P̂_ext)), P = P_ext, strain 0, shear rate gdot_f = J_f P_ext / eta0 from now on.
 * *out is the new layer; returns SJ_OK, or SJ_ERR_INPUT (H, P_ext, P_rep, J, gamma0 <= 0,
 * n_nodes < 3, phi outside (0, 1)) or SJ_ERR_NOMEM in st (*out then NULL). */
int sj_model_create(sj_model **out, const sj_model_setup *su, sj_status *st);

/* sj_model_free — release and NULL *m. */
void sj_model_free(sj_model **m);

/* sj_model_solve_instant — the pressure profile of the current phi(m) at the current shear rate
 * (the BVP above). At creation this is P(0⁺). Returns a reason code; the previous pressures
 * are kept on failure. */
sj_model_status sj_model_solve_instant(sj_model *m);

/* sj_model_advance — integrate the transient (TR-BDF2, adaptive) until strain reaches
 * strain_target exactly (solving the 0⁺ profile first if not yet done). Returns a reason code. */
sj_model_status sj_model_advance(sj_model *m, double strain_target);

/* sj_model_observe — scalar observables of the current state. */
void sj_model_observe(const sj_model *m, sj_model_obs *o);

/* sj_model_nodes — number of grid nodes n (length of the profile arrays). */
int sj_model_nodes(const sj_model *m);

/* sj_model_profiles — nodal profiles, bottom to top (any pointer may be NULL): positions y (a),
 * P (F_u/a), phi, v (a/t0), frictional fraction f(P̂). */
void sj_model_profiles(const sj_model *m, double *y, double *P, double *phi, double *v,
                       double *frac);

/* sj_model_stats — work counters: accepted and rejected steps, Newton iterations (all solves),
 * continuation solves used. Any pointer may be NULL. */
void sj_model_stats(const sj_model *m, long long *steps, long long *rejected, long long *newton,
                    long long *continuations);

/* sj_model_phi_steady — phi_st(J, P̂_ext) of the layer's flow rules at J (e.g. J_f: the final
 * steady state), and sj_model_mass — M. */
double sj_model_phi_steady(const sj_model *m, double J);
double sj_model_mass(const sj_model *m);

/* sj_model_P_constant_volume — the pressure P >= P_lo at which phi_st(sigma_v / P, P / P_rep)
 * = phi (sigma_v = eta0 gdot a): the constant-volume (no dilation) prediction of the flow rules.
 * Returns the smallest such P up to 1e12 P_rep, or INFINITY if there is none (shear jamming). */
double sj_model_P_constant_volume(const sj_flowrule *fr, double phi, double sigma_v, double P_rep,
                                  double P_lo);

/* sj_model_main — `shearjam model CONFIG.ini [--set key=value]... [--sweep H|Jf]`
 * (argv[0] = "model"). Loads the table (io/params.h), checks it, then writes output.output:
 * a transient from the step J_i -> J_f to protocol.strain_end (outputs at strain 0⁺, at
 * protocol.out_log_per_decade log-spaced strains from protocol.out_log_start and every
 * protocol.out_dgamma), or an H / J_f sweep of the 0⁺ solve for both branches (layout above).
 * The output goes through io/store.h like a DEM run's and appears whole at the end. Returns the
 * exit status (core/status.h sj_exit_status): 0; 2 for bad input; 3 for a solve that failed;
 * 4 for a failed write; 5 out of memory. A failure prints one line "shearjam: ..." on stderr and
 * leaves no output file (a sweep whose cases partly failed keeps the file, NaN where a case
 * failed, and exits 3). */
int sj_model_main(int argc, char **argv);

#endif
