/* Units and reduced parameters of shearjam (docs/physics.md §2) — the one place in the C code
 * where the paper's reduced numbers are turned into code quantities.
 *
 *   length  a   the radius of the SMALL particle (code radii 1 and size_ratio, default 1.4)
 *   force   F_u the code force unit; the critical load f_rep is an input in F_u
 *   time    t0 = 6 pi eta0 a^2 / F_u, i.e. eta0 = 1/(6 pi): the Stokes drag coefficient of a
 *           particle of radius a_i is a_i, its rotational one (4/3) a_i^3
 *   stress  2D stresses are forces per unit length, F_u / a
 *
 *   P_rep = f_rep / (6 pi a)            the thickening pressure scale (critical-load stress unit of
 *                                       the paper's DEM: eta0 gdot* with 6 pi eta0 a^2 gdot* = f_rep)
 *   P_hat = P / P_rep                   reduced pressure (P_hat = 0.75 is the paper's preparation)
 *   J     = eta0 gdot a / P             viscous number, so gdot = J P / (eta0 a) = 6 pi J P
 *
 * With a = 1 and eta0 = 1/(6 pi): P_ext = P_hat f_rep / (6 pi) and gdot = J P_hat f_rep. The
 * continuum model uses the same functions, so H/a, R = 6 a and P/P_rep mean the same in both. */
#ifndef SJ_UNITS_H
#define SJ_UNITS_H

#define SJ_UNITS_PI 3.14159265358979323846
/* eta0 in code units */
#define SJ_UNITS_ETA0 (1.0 / (6.0 * SJ_UNITS_PI))
/* the length unit a (small radius) in code units */
#define SJ_UNITS_A 1.0

/* sj_units_P_rep -- P_rep = f_rep / (6 pi a) in F_u / a, for f_rep in F_u. */
static inline double sj_units_P_rep(double f_rep) { return f_rep / (6.0 * SJ_UNITS_PI * SJ_UNITS_A); }

/* sj_units_P -- the pressure P = P_hat P_rep (F_u / a) of a reduced pressure P_hat. */
static inline double sj_units_P(double P_hat, double f_rep) { return P_hat * sj_units_P_rep(f_rep); }

/* sj_units_P_hat -- the reduced pressure P / P_rep of a pressure P (F_u / a). */
static inline double sj_units_P_hat(double P, double f_rep) { return P / sj_units_P_rep(f_rep); }

/* sj_units_gdot -- the shear rate (1/t0) of viscous number J at pressure P: J = eta0 gdot a / P. */
static inline double sj_units_gdot(double J, double P) { return J * P / (SJ_UNITS_ETA0 * SJ_UNITS_A); }

/* sj_units_J -- the viscous number eta0 gdot a / P of shear rate gdot at pressure P. */
static inline double sj_units_J(double gdot, double P) { return SJ_UNITS_ETA0 * gdot * SJ_UNITS_A / P; }

/* sj_units_radii -- the small and large radii of a bidisperse mixture of size ratio r (a = 1). */
static inline void sj_units_radii(double r, double *a_small, double *a_large)
{
    *a_small = SJ_UNITS_A;
    *a_large = SJ_UNITS_A * r;
}

#endif
