/* Pair lubrication / contact-dashpot resistance in the 2D in-plane form (docs/physics.md §4).
 *
 * A pair (i, j), radii ai, aj, lab-frame unit vector n = (nx, ny) from i to j, t = (-ny, nx),
 * centre distance dist, reduced gap h = 2 (dist - ai - aj) / (ai + aj). Unknowns per particle
 * (vx, vy, w) with w the rotation rate about z. Resistance convention: the pair's hydrodynamic
 * force/torque ON the particles is  -M . (V_i, V_j)  with M the symmetric positive semi-definite
 * 6x6 block below (order vx_i, vy_i, w_i, vx_j, vy_j, w_j); code units 6 pi eta0 = 1 (eta0 =
 * 1/(6 pi)), so the docs/physics.md §4 formulas "in units of 6 pi eta0" are used as they stand.
 *
 * For h < h_cut the coefficients use the gap g = max(h, 0) + delta (for h <= 0, contact, these
 * are the dashpots: the lubrication frozen at h = 0). With lambda = aj / ai, L = log(1/g):
 *   xa  = ai g1(lambda) / g                          (X^A_11 = X^A_22 = -X^A_12)
 *   ya  = ai g2A(lambda) L                           (Y^A_11 = Y^A_22 = -Y^A_12)
 *   b1  = (2/3) ai^2 g2B(lambda) L                   (Y^B_11 = -Y^B_12 = b1)
 *   b2  = (2/3) aj^2 g2B(1/lambda) L                 (Y^B_22 = -Y^B_21 = -b2)
 *   c1  = (4/3) ai^3 g2C(lambda) L,  c2 = (4/3) aj^3 g2C(1/lambda) L
 *   c12 = ((ai + aj)^3 / 6) g4C(lambda) L            (Y^C_12 = Y^C_21)
 * In the local frame, u = V.n (normal), v = V.t (tangential), q = (v_j - v_i).t the relative
 * tangential translation (SM3's relative surface velocity v_j - v_i - (ai w_i + aj w_j) x n,
 * with no lever factor (ai + aj)/dist: docs/physics.md §4):
 *   F_n,i = xa (u_i - u_j)          F_n,j = -F_n,i
 *   F_t,i = -ya q - b1 w_i - b2 w_j      F_t,j = -F_t,i
 *   T_i   = b1 q + c1 w_i + c12 w_j
 *   T_j   = b2 q + c12 w_i + c2 w_j
 * (these are the "force on the fluid" resistances R V; the force on the particles is minus them).
 * At the Jeffrey–Onishi leading order ya (ai+aj) + b1 + b2 = 0 and b1 (ai+aj) + c1 + c12 = 0 hold
 * identically (and b2 (ai+aj) + c12 + c2 = 0), so a rigid rotation is force- and torque-free at
 * contact separation dist = ai + aj; at a finite gap h it is not: a unit rigid rotation about
 * the pair's midpoint gives q = dist, hence the O(h) torque T_i = b1 (ai + aj) h / 2 (and
 * F_t,i = -ya (ai + aj) h / 2). That is the leading-order model of SM3 (and LF_DEM).
 *
 * Equivalently M = P^T K P with the generalised relative coordinates z = P V =
 * (u_i - u_j, q, w_i, w_j) and K = [[xa,0,0,0],[0,ya,b1,b2],[0,b1,c1,c12],[0,b2,c12,c2]]; K is
 * positive semi-definite for L >= 0 (g <= 1), so M is symmetric PSD (null space: the two
 * translations and the rotation at contact separation).
 *
 * Strain coupling (SM3): the hydrodynamic force is -R_FV.(V - V_inf) + R_FE:E_inf. R_FE:E_inf
 * is built from the Jeffrey–Onishi X^G, Y^G, Y^H leading terms; contracted with an in-plane
 * traceless E for an in-plane n (tensor forms in tests/test_lubrication.c):
 *   F_i = (X^G_11 + X^G_21) (n.E.n) n + 2 (Y^G_11 + Y^G_21) ((E n).t) t,      F_j = -F_i
 *   T_i = 2 (Y^H_11 + Y^H_21) (E n).t,     T_j = 2 (Y^H_12 + Y^H_22) (E n).t
 * (force ON the particles). At this order it equals -M . V_E, the resistance acting on the
 * pair's affine straining motion at contact separation, V_E,j - V_E,i = E (ai + aj) n
 * (tests/test_lubrication.c checks both codings agree to rounding for every lambda).
 */
#ifndef SJ_LUBRICATION_H
#define SJ_LUBRICATION_H

/* The regularised gap g = max(h, 0) + delta of the lubrication functions: a contact (h <= 0)
 * keeps the lubrication of h = 0, the dashpots of docs/physics.md §4. */
static inline double sj_lub_gap(double h, double delta) { return (h > 0.0 ? h : 0.0) + delta; }

/* The Stokes drag of a disc of radius a (docs/physics.md §3, units of 6 pi eta0): a on each
 * translation, (4/3) a^3 on the rotation. */
static inline double sj_drag_rot(double a) { return (4.0 / 3.0) * a * a * a; }

typedef struct sj_lub_coef {
    double xa, ya, b1, b2, c1, c2, c12;
} sj_lub_coef;

/* Gap-independent prefactors of a size-class pair (ai, aj): at gap g the coefficients are
 * xa = k.xa / g and ya = k.ya L, b1 = k.b1 L, ... (L = log(1/g)). One per (class_i, class_j)
 * for the fast path: with two radii there are four. */
typedef struct sj_lub_class {
    double xa, ya, b1, b2, c1, c2, c12;
} sj_lub_class;

/* Jeffrey–Onishi leading-order functions of lambda (docs/physics.md §4; Jeffrey & Onishi 1984,
 * Jeffrey 1992). Resistance (A, B, C): */
double sj_jo_g1(double lam);
double sj_jo_g2A(double lam);
double sj_jo_g2B(double lam);
double sj_jo_g2C(double lam);
double sj_jo_g4C(double lam);
/* Strain couplings (G, H): X^G_11 = (2/3) ai^2 g1G / g, Y^G_11 = (2/3) ai^2 g2G L,
 * Y^H_11 = (4/3) ai^3 g2H L, Y^H_12 = (4/3) ai^3 g5H L (docs/physics.md §4). */
double sj_jo_g1G(double lam);
double sj_jo_g2G(double lam);
double sj_jo_g2H(double lam);
double sj_jo_g5H(double lam);

/* sj_lub_coef_ref — coefficients of the pair (ai, aj) at reduced gap h.
 *   ai, aj > 0 radii; h reduced gap (h <= 0: contact, dashpot values at h = 0); delta > 0 the
 *   regularisation (g = max(h,0) + delta). Writes *c. No range check on h_cut: the caller
 *   decides whether the pair is in range. Requires g <= 1 for a PSD block (L >= 0). */
void sj_lub_coef_ref(double ai, double aj, double h, double delta, sj_lub_coef *c);

/* sj_lub_class_ref — the lambda-dependent prefactors of (ai, aj) (see sj_lub_class). */
void sj_lub_class_ref(double ai, double aj, sj_lub_class *k);

/* sj_lub_coef_from_class — coefficients at reduced gap h from precomputed prefactors; equals
 * sj_lub_coef_ref(ai, aj, h, delta) to rounding. */
void sj_lub_coef_from_class(const sj_lub_class *k, double h, double delta, sj_lub_coef *c);

/* sj_lub_pair_matrix_ref — the 6x6 block M (row-major, M[r*6+c]) of the pair in the lab frame.
 *   c coefficients; (nx, ny) unit vector i -> j. "Force on the fluid" sign: force on particles
 *   -M V. */
void sj_lub_pair_matrix_ref(const sj_lub_coef *c, double nx, double ny, double *M);

/* sj_lub_pair_apply_ref — add M . (vi, vj) to (fi, fj): fi, fj are 3-vectors (fx, fy, torque),
 * "force on the fluid" sign as M. Matrix-free; equals the product with sj_lub_pair_matrix_ref.
 * vi, vj = (vx, vy, w). Inline: it runs per pair in the step's loops. */
static inline void sj_lub_pair_apply_ref(const sj_lub_coef *c, double nx, double ny,
                                         const double *vi, const double *vj, double *fi,
                                         double *fj)
{
    double tx = -ny, ty = nx;
    double du = (vi[0] - vj[0]) * nx + (vi[1] - vj[1]) * ny;
    double q = (vj[0] - vi[0]) * tx + (vj[1] - vi[1]) * ty;
    double fn = c->xa * du;
    /* Q is the generalised force conjugate to q; dq/dv_i.t = -1, dq/dv_j.t = +1. */
    double Q = c->ya * q + c->b1 * vi[2] + c->b2 * vj[2];
    double ft = -Q;
    fi[0] += fn * nx + ft * tx;
    fi[1] += fn * ny + ft * ty;
    fi[2] += c->b1 * q + c->c1 * vi[2] + c->c12 * vj[2];
    fj[0] -= fn * nx + ft * tx;
    fj[1] -= fn * ny + ft * ty;
    fj[2] += c->b2 * q + c->c12 * vi[2] + c->c2 * vj[2];
}

/* Gap-independent prefactors of the strain coupling of a pair (ai, aj): at gap g,
 *   X^G_11 + X^G_21 = xg / g,  Y^G_11 + Y^G_21 = yg L,  Y^H_11 + Y^H_21 = hi L,
 *   Y^H_12 + Y^H_22 = hj L     (L = log(1/g)). */
typedef struct sj_lub_strain {
    double xg, yg, hi, hj;
} sj_lub_strain;

/* sj_lub_strain_class_ref — the strain-coupling prefactors of (ai, aj), ai, aj > 0. */
void sj_lub_strain_class_ref(double ai, double aj, sj_lub_strain *k);

/* sj_lub_strain_apply_ref — add R_FE:E_inf, the force/torque ON the particles of the pair held
 * in the straining flow E = [[exx, exy], [exy, -exx]], to fi, fj (3-vectors fx, fy, torque).
 *   ginv = 1/g, L = log(1/g) of the pair's gap (the same g as the resistance: contacts use
 *   g = delta); (nx, ny) unit vector i -> j. Simple shear v_inf = (gdot y, 0): exx = 0,
 *   exy = gdot / 2. Inline, as sj_lub_pair_apply_ref. */
static inline void sj_lub_strain_apply_ref(const sj_lub_strain *k, double ginv, double L,
                                           double nx, double ny, double exx, double exy,
                                           double *fi, double *fj)
{
    double tx = -ny, ty = nx;
    /* E n with E = [[exx, exy], [exy, -exx]] (in-plane, traceless) */
    double enx = exx * nx + exy * ny, eny = exy * nx - exx * ny;
    double enn = enx * nx + eny * ny, ent = enx * tx + eny * ty;
    /* the contraction of G, H with E for in-plane n: F = X^G (n.E.n) n + 2 Y^G (E n).t t,
     * T_z = 2 Y^H (E n).t (kernels/lubrication.h) */
    double fn = k->xg * ginv * enn, ft = 2.0 * k->yg * L * ent;
    double fx = fn * nx + ft * tx, fy = fn * ny + ft * ty;
    fi[0] += fx;
    fi[1] += fy;
    fi[2] += 2.0 * k->hi * L * ent;
    fj[0] -= fx;
    fj[1] -= fy;
    fj[2] += 2.0 * k->hj * L * ent;
}

#endif
