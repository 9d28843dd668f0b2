/* Reference pair lubrication / dashpot resistance and strain coupling, 2D in-plane form
 * (docs/physics.md §4, SM3). The physics and conventions are documented in kernels/lubrication.h. */
#include "kernels/lubrication.h"

#include <math.h>

/* ---- Jeffrey–Onishi (1984) / Jeffrey (1992) leading singular terms, docs/physics.md §4 ---------------- */

double sj_jo_g1(double lam)
{
    double p = 1.0 + lam;
    return 2.0 * lam * lam / (p * p * p);
}

double sj_jo_g2A(double lam)
{
    double p = 1.0 + lam;
    return (4.0 / 15.0) * lam * (2.0 + lam + 2.0 * lam * lam) / (p * p * p);
}

double sj_jo_g2B(double lam)
{
    double p = 1.0 + lam;
    return -0.2 * lam * (4.0 + lam) / (p * p);
}

double sj_jo_g2C(double lam)
{
    return 0.4 * lam / (1.0 + lam);
}

double sj_jo_g4C(double lam)
{
    double p = 1.0 + lam;
    return 0.8 * lam * lam / (p * p * p * p);
}

double sj_jo_g1G(double lam)
{
    double p = 1.0 + lam;
    return 3.0 * lam * lam / (p * p * p);
}

double sj_jo_g2G(double lam)
{
    double p = 1.0 + lam;
    return 0.1 * lam * (4.0 - lam + 7.0 * lam * lam) / (p * p * p);
}

double sj_jo_g2H(double lam)
{
    double p = 1.0 + lam;
    return 0.1 * lam * (2.0 - lam) / (p * p);
}

double sj_jo_g5H(double lam)
{
    double p = 1.0 + lam;
    return 0.05 * lam * lam * (1.0 + 7.0 * lam) / (p * p);
}

/* ---- coefficients ------------------------------------------------------------------------ */

void sj_lub_coef_ref(double ai, double aj, double h, double delta, sj_lub_coef *c)
{
    double lam = aj / ai, inv = ai / aj;
    double g = sj_lub_gap(h, delta);
    double L = log(1.0 / g);
    double as = ai + aj;
    /* 2-2 entries from the 1-1 ones with lambda -> 1/lambda, ai <-> aj (docs/physics.md §4); for X^A, Y^A
     * they coincide with the 1-1 ones (ai g(lambda) = aj g(1/lambda)), so one xa, one ya. */
    c->xa = ai * sj_jo_g1(lam) / g;
    c->ya = ai * sj_jo_g2A(lam) * L;
    c->b1 = (2.0 / 3.0) * ai * ai * sj_jo_g2B(lam) * L;
    c->b2 = (2.0 / 3.0) * aj * aj * sj_jo_g2B(inv) * L;
    c->c1 = (4.0 / 3.0) * ai * ai * ai * sj_jo_g2C(lam) * L;
    c->c2 = (4.0 / 3.0) * aj * aj * aj * sj_jo_g2C(inv) * L;
    c->c12 = (as * as * as / 6.0) * sj_jo_g4C(lam) * L;
}

void sj_lub_class_ref(double ai, double aj, sj_lub_class *k)
{
    double lam = aj / ai, inv = ai / aj;
    double as = ai + aj;
    k->xa = ai * sj_jo_g1(lam);
    k->ya = ai * sj_jo_g2A(lam);
    k->b1 = (2.0 / 3.0) * ai * ai * sj_jo_g2B(lam);
    k->b2 = (2.0 / 3.0) * aj * aj * sj_jo_g2B(inv);
    k->c1 = (4.0 / 3.0) * ai * ai * ai * sj_jo_g2C(lam);
    k->c2 = (4.0 / 3.0) * aj * aj * aj * sj_jo_g2C(inv);
    k->c12 = (as * as * as / 6.0) * sj_jo_g4C(lam);
}

void sj_lub_coef_from_class(const sj_lub_class *k, double h, double delta, sj_lub_coef *c)
{
    double g = sj_lub_gap(h, delta);
    double L = log(1.0 / g);
    c->xa = k->xa / g;
    c->ya = k->ya * L;
    c->b1 = k->b1 * L;
    c->b2 = k->b2 * L;
    c->c1 = k->c1 * L;
    c->c2 = k->c2 * L;
    c->c12 = k->c12 * L;
}

/* ---- the 6x6 block ------------------------------------------------------------------------ */

/* M = P^T K P (header): P maps (vx_i, vy_i, w_i, vx_j, vy_j, w_j) to z = (u_i - u_j, q, w_i,
 * w_j) with q = (v_j - v_i).t, t = (-ny, nx). Built explicitly (not from the apply) so that
 * the apply-vs-matrix test compares two independent codings. */
void sj_lub_pair_matrix_ref(const sj_lub_coef *c, double nx, double ny, double *M)
{
    const double P[4][6] = {
        {nx, ny, 0.0, -nx, -ny, 0.0},
        {ny, -nx, 0.0, -ny, nx, 0.0},
        {0.0, 0.0, 1.0, 0.0, 0.0, 0.0},
        {0.0, 0.0, 0.0, 0.0, 0.0, 1.0},
    };
    const double K[4][4] = {
        {c->xa, 0.0, 0.0, 0.0},
        {0.0, c->ya, c->b1, c->b2},
        {0.0, c->b1, c->c1, c->c12},
        {0.0, c->b2, c->c12, c->c2},
    };
    for (int r = 0; r < 6; r++) {
        for (int q = 0; q < 6; q++) {
            double sum = 0.0;
            for (int a = 0; a < 4; a++) {
                if (P[a][r] == 0.0)
                    continue;
                for (int b = 0; b < 4; b++)
                    sum += P[a][r] * K[a][b] * P[b][q];
            }
            M[r * 6 + q] = sum;
        }
    }
}

/* ---- strain coupling R_FE:E_inf ------------------------------------------------------------ */

void sj_lub_strain_class_ref(double ai, double aj, sj_lub_strain *k)
{
    double lam = aj / ai, inv = ai / aj;
    /* X^G_11 + X^G_21 and Y^G_11 + Y^G_21 with X_21(lambda) = -X_12(1/lambda) = X_11(1/lambda)
     * at ai <-> aj (docs/physics.md §4 symmetries); the force on j is minus the force on i */
    k->xg = (2.0 / 3.0) * (ai * ai * sj_jo_g1G(lam) + aj * aj * sj_jo_g1G(inv));
    k->yg = (2.0 / 3.0) * (ai * ai * sj_jo_g2G(lam) + aj * aj * sj_jo_g2G(inv));
    /* Y^H_11 + Y^H_21 (torque on i) and Y^H_12 + Y^H_22 (torque on j), Y_21(lambda) =
     * Y_12(1/lambda), Y_22(lambda) = Y_11(1/lambda) at ai <-> aj */
    k->hi = (4.0 / 3.0) * (ai * ai * ai * sj_jo_g2H(lam) + aj * aj * aj * sj_jo_g5H(inv));
    k->hj = (4.0 / 3.0) * (ai * ai * ai * sj_jo_g5H(lam) + aj * aj * aj * sj_jo_g2H(inv));
}
