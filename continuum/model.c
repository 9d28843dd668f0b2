/* Darcy–Reynolds model: BVP Newton solver and TR-BDF2 transient (see continuum/model.h for the
 * equations, their derivation and the discretisation). */
#include "continuum/model.h"
#include "io/units.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* LAPACK (OpenBLAS): general tridiagonal solve with partial pivoting. The Jacobian is symmetric
 * but indefinite where phi_st decreases with P (the frictional transition), so no dptsv. */
extern void dgtsv_(const int *n, const int *nrhs, double *dl, double *d, double *du, double *b,
                   const int *ldb, int *info);

#define SJ_PI 3.14159265358979323846
#define SJ_SQRT2 1.41421356237309504880
#define SJ_ETA0 SJ_UNITS_ETA0
/* phi_st is floored here (not in the flow rules) so the stage quadratic stays well posed even
 * for P -> 0 (J -> ∞), where the Wyart–Cates form turns negative; inactive in practice. */
#define SJ_PHI_FLOOR 1e-3

/* TR-BDF2 constants: g = 2 - sqrt 2; both stages have the implicit weight (1 - 1/sqrt 2) dt. */
#define TRB_G (2.0 - SJ_SQRT2)
#define TRB_W (1.0 - 0.5 * SJ_SQRT2)

struct sj_model {
    sj_model_setup su;
    int n;                 /* nodes; node n-1 is the top wall */
    double M, dm;          /* total mass, node spacing in m */
    double kappa;          /* 6 eta0 / a */
    double gdot, g;        /* shear rate after the step, gdot / gamma0 */
    double t;              /* time since the step */
    double wall;           /* gap from the integrated top-wall speed */
    double v_top;          /* top-wall speed of the current state */
    double dt_next;        /* proposed next time step */
    int have_rates;        /* P, f consistent with s at gdot (0⁺ solved) */
    long long steps, rejected, newton, continuations;
    /* state (length n) */
    double *s, *P, *f;
    /* stage storage */
    double *sg, *Pg, *fg, *s1, *P1, *f1, *c; /* stage 1 (g), stage 2 (1), stage constants */
    /* Newton work: tridiagonal, residual, trial, per-node source values */
    double *dl, *d, *du, *b, *R, *Pt, *src, *dsrc, *st;
    double *save2, *bz;    /* merit scales; second RHS column after b */
    double *mp[7], *Pw;    /* march points of cold starts (march_pt shapes); bordered Newton's P */
};

/* ---- local source: one node's dilatancy balance ---------------------------------------- */

/* Per-stage context: s = c + h f(s, P), f = g(P) (s - s^2 phi_st(J(P), P̂(P))), with
 * g(P) = gdot / gamma0(J(P)) and gamma0(J) = gmin + (gamma0 - gmin) (J / J_ref)^alpha
 * (g = gdot / gamma0; alpha = 0: constant). h = 0 is the instantaneous solve (s = c given). */
typedef struct stage_ctx {
    const sj_flowrule *fr;
    const double *c;
    double h, g, sigma_v, P_rep;
    double alpha, J_ref, gdot, gamma0, gmin;
} stage_ctx;

/* g(P) and dg/dP of the stage. With q = (J / J_ref)^alpha, J = sigma_v / P:
 * gamma0(J) = gmin + (gamma0 - gmin) q, dgamma0/dP = -alpha (gamma0 - gmin) q / P, and
 * dg/dP = -g dgamma0/dP / gamma0(J). */
static double rate_of_P(const stage_ctx *x, double P, double *dg_dP)
{
    if (x->alpha == 0.0) {
        *dg_dP = 0.0;
        return x->g;
    }
    double q = pow(x->sigma_v / (P * x->J_ref), x->alpha);
    double g0 = x->gmin + (x->gamma0 - x->gmin) * q;
    double g = x->gdot / g0;
    *dg_dP = g * x->alpha * (x->gamma0 - x->gmin) * q / (g0 * P);
    return g;
}

/* phi_st and dphi_st/dP at pressure P, with J = sigma_v / P and P̂ = P / P_rep. */
static double phi_of_P(const stage_ctx *x, double P, double *dphi_dP)
{
    sj_flowrule_eval e;
    double J = x->sigma_v / P;
    sj_flowrule_phi_st_eval(x->fr, J, P / x->P_rep, &e);
    if (e.phi < SJ_PHI_FLOOR) {
        *dphi_dP = 0.0;
        return SJ_PHI_FLOOR;
    }
    *dphi_dP = -e.dphi_dJ * J / P + e.dphi_dPhat / x->P_rep;
    return e.phi;
}

/* Solve s = c + h g (s - s^2 phi) for s > 0; return s, the rate f = g (s - s^2 phi) and
 * df/dP through phi(P) and g(P). a2 s^2 + a1 s - c = 0 with a2 = h g phi, a1 = 1 - h g: the
 * positive root in the cancellation-free form 2c / (a1 + sqrt(a1^2 + 4 a2 c)). */
static void node_source(const stage_ctx *x, int j, double P, double *s, double *f, double *dfdP)
{
    double dphi, dg;
    double phi = phi_of_P(x, P, &dphi);
    double g = rate_of_P(x, P, &dg);
    double c = x->c[j];
    double a1 = 1.0 - x->h * g, a2 = x->h * g * phi;
    double root = sqrt(a1 * a1 + 4.0 * a2 * c);
    double sv = (x->h > 0.0) ? 2.0 * c / (a1 + root) : c;
    if (x->h <= 0.0) root = 1.0;
    *s = sv;
    /* Two exact forms of the same rate; take the better conditioned: for h g > 1 (large steps
     * near steady state) (s - c)/h, which also keeps s = c + h f to one ulp so the wall-speed
     * bookkeeping stays at round-off, else the direct form (no cancellation for small h). */
    *f = (x->h * g > 1.0) ? (sv - c) / x->h : g * (sv - sv * sv * phi);
    /* implicit differentiation of the quadratic (root = a1 + 2 a2 s): df/dphi = -g s^2 / root,
     * df/dg = (s - s^2 phi) / root */
    *dfdP = -g * sv * sv / root * dphi + (sv - sv * sv * phi) / root * dg;
}

/* ---- the BVP: Newton with tridiagonal LAPACK solves ------------------------------------- */

/* Residual of the nodal balances, scaled by dm^2 (node 0 by dm^2/2, which makes the Jacobian
 * symmetric):  R_0 = (P_1 - P_0) + lambda (dm^2/2) kappa f_0,
 *              R_j = (P_{j+1} - 2 P_j + P_{j-1}) + lambda dm^2 kappa f_j,  P_{n-1} = P_top.
 * Fills m->src, m->dsrc, m->st (s per node). The merit is sqrt(mean_j (R_j / D_j)^2) with
 * scales D fixed over one Newton iteration (the pressures of the iterate: the residual relative
 * to the local pressure, so the layer near P_ext counts as much as the bulk). */
static void residual(sj_model *m, const stage_ctx *x, double lambda, const double *P, double *R)
{
    int nu = m->n - 1;
    double q = lambda * m->dm * m->dm * m->kappa;
    for (int j = 0; j < nu; j++) {
        node_source(x, j, P[j], &m->st[j], &m->src[j], &m->dsrc[j]);
        double up = (j + 1 < nu) ? P[j + 1] : m->su.P_ext;
        R[j] = (j == 0) ? (up - P[0]) + 0.5 * q * m->src[0]
                        : (up - 2.0 * P[j] + P[j - 1]) + q * m->src[j];
    }
}

static double merit_of(int nu, const double *R, const double *D)
{
    double sum = 0.0;
    for (int j = 0; j < nu; j++) sum += (R[j] / D[j]) * (R[j] / D[j]);
    return isfinite(sum) ? sqrt(sum / nu) : NAN;
}

/* Damped Newton from the guess in P (length n, P[n-1] = P_top on return). The Newton step is a
 * descent direction of the merit with scales fixed over the iteration, so the backtracking
 * (Armijo, halving) terminates; if it reaches 2^-12 the iteration gives up (the caller then
 * falls back to continuation). */

/* Relative Newton updates r = dP / P over nodes [j0, j1): raises *rel to max |r| and lowers the
 * damping *alpha so that no node loses more than 90 % of its pressure in one step nor gains more
 * than a factor 100 (positivity). Returns 1 on a non-finite update. */
static int newton_damping(const double *dP, const double *P, int j0, int j1, double *rel,
                          double *alpha)
{
    for (int j = j0; j < j1; j++) {
        double r = dP[j] / P[j];
        if (!isfinite(r)) return 1;
        if (fabs(r) > *rel) *rel = fabs(r);
        if (r < -0.9) *alpha = fmin(*alpha, 0.9 / -r);
        if (r > 100.0) *alpha = fmin(*alpha, 100.0 / r);
    }
    return 0;
}

static sj_model_status newton(sj_model *m, const stage_ctx *x, double lambda, double *P,
                              int maxit)
{
    int nu = m->n - 1, one = 1, info = 0;
    double q = lambda * m->dm * m->dm * m->kappa;
    double *D = m->save2;
    P[nu] = m->su.P_ext;
    memcpy(D, P, (size_t)nu * sizeof *P);
    residual(m, x, lambda, P, m->R);
    double merit = merit_of(nu, m->R, D);
    if (!isfinite(merit)) return SJ_MODEL_NAN;
    for (int it = 0; it < maxit; it++) {
        m->newton++;
        for (int j = 0; j < nu; j++) {
            m->d[j] = (j == 0 ? -1.0 + 0.5 * q * m->dsrc[0] : -2.0 + q * m->dsrc[j]);
            m->b[j] = -m->R[j];
            if (j + 1 < nu) m->du[j] = m->dl[j] = 1.0;
        }
        dgtsv_(&nu, &one, m->dl, m->d, m->du, m->b, &nu, &info);
        if (info != 0) return SJ_MODEL_LAPACK;
        double rel = 0.0, alpha = 1.0;
        if (newton_damping(m->b, P, 0, nu, &rel, &alpha)) return SJ_MODEL_NAN;
        if (rel < m->su.newton_tol) {
            for (int j = 0; j < nu; j++) P[j] += m->b[j];
            /* leave m->st, m->src consistent with the returned P */
            residual(m, x, lambda, P, m->R);
            return isfinite(merit_of(nu, m->R, P)) ? SJ_MODEL_OK : SJ_MODEL_NAN;
        }
        double mt = NAN;
        int k = 0;
        for (;; k++) {
            for (int j = 0; j < nu; j++) m->Pt[j] = P[j] + alpha * m->b[j];
            residual(m, x, lambda, m->Pt, m->R);
            mt = merit_of(nu, m->R, D);
            if (isfinite(mt) && mt <= (1.0 - 1e-4 * alpha) * merit) break;
            if (k == 12) return SJ_MODEL_NEWTON_MAXIT;
            alpha *= 0.5;
        }
        memcpy(P, m->Pt, (size_t)nu * sizeof *P);
        /* new scales for the next iteration; R and the sources are those of P already */
        memcpy(D, P, (size_t)nu * sizeof *P);
        merit = merit_of(nu, m->R, D);
    }
    return SJ_MODEL_NEWTON_MAXIT;
}

/* Newton on the bordered problem: P_0 = p fixed, unknowns (lambda, P_1 .. P_{n-2}). The Jacobian
 * is tridiagonal except for the dense lambda column c_j = ∂R_j/∂lambda; with the lambda unknown
 * in the slot of P_0 it is T + u e_0^T (T tridiagonal, T_00 = -1, T_10 = 0, u = c - T e_0), solved
 * by Sherman–Morrison from one dgtsv with two right-hand sides. */
static sj_model_status newton_pb(sj_model *m, const stage_ctx *x, double p, double *P,
                                 double *lam, int maxit, double tol)
{
    int nu = m->n - 1, two = 2, ldb = m->n, info = 0;
    double q = m->dm * m->dm * m->kappa;
    double *D = m->save2, *z = m->bz; /* second column of the n x 2 right-hand side: bz = b + n */
    P[0] = p;
    P[nu] = m->su.P_ext;
    double L = *lam;
    residual(m, x, L, P, m->R);
    memcpy(D, P, (size_t)nu * sizeof *P);
    double merit = merit_of(nu, m->R, D);
    if (!isfinite(merit)) return SJ_MODEL_NAN;
    for (int it = 0; it < maxit; it++) {
        m->newton++;
        for (int j = 0; j < nu; j++) {
            double cj = (j == 0 ? 0.5 : 1.0) * q * m->src[j];
            m->d[j] = (j == 0) ? -1.0 : -2.0 + L * q * m->dsrc[j];
            if (j + 1 < nu) {
                m->du[j] = 1.0;
                m->dl[j] = (j == 0) ? 0.0 : 1.0;
            }
            m->b[j] = -m->R[j];
            z[j] = (j == 0) ? cj + 1.0 : cj;
        }
        dgtsv_(&nu, &two, m->dl, m->d, m->du, m->b, &ldb, &info);
        if (info != 0 || !(fabs(1.0 + z[0]) > 1e-300)) return SJ_MODEL_LAPACK;
        double w = m->b[0] / (1.0 + z[0]);
        for (int j = 0; j < nu; j++) m->b[j] -= w * z[j];
        double dlam = m->b[0], rel = fabs(dlam) / fmax(L, 1e-300), alpha = 1.0;
        if (!isfinite(rel)) return SJ_MODEL_NAN;
        if (dlam / L < -0.9) alpha = 0.9 * L / -dlam;
        if (newton_damping(m->b, P, 1, nu, &rel, &alpha)) return SJ_MODEL_NAN;
        if (rel < tol) {
            for (int j = 1; j < nu; j++) P[j] += m->b[j];
            *lam = L + dlam;
            return SJ_MODEL_OK;
        }
        double mt = NAN, Lt = L;
        for (int k = 0;; k++) {
            m->Pt[0] = p;
            for (int j = 1; j < nu; j++) m->Pt[j] = P[j] + alpha * m->b[j];
            Lt = L + alpha * dlam;
            residual(m, x, Lt, m->Pt, m->R);
            mt = merit_of(nu, m->R, D);
            if (isfinite(mt) && mt <= (1.0 - 1e-4 * alpha) * merit) break;
            if (k == 12) return SJ_MODEL_NEWTON_MAXIT;
            alpha *= 0.5;
        }
        memcpy(P, m->Pt, (size_t)nu * sizeof *P);
        L = Lt;
        memcpy(D, P, (size_t)nu * sizeof *P);
        merit = merit_of(nu, m->R, D);
    }
    return SJ_MODEL_NEWTON_MAXIT;
}

/* ---- cold starts: continuation in the bottom pressure ------------------------------------ */

/* With the bottom pressure p = P_0 fixed and lambda free, the discrete 0⁺ problem is a march
 * from the bottom (each f_j depends on P_j alone) whose lambda stretches one trajectory, so
 * p -> lambda(p) is single valued; it is undefined where the trajectory from p never comes down
 * to P_top (no layer of any size has that bottom pressure). A point of the march is kept as
 * u = log |p - P_top|, the amplitude A = e^u, r = lambda / A and the shape S = (P - P_top) / A
 * (S_0 = dir, S_{n-1} = 0): at small A, r and S tend to those of the linear response, and both
 * vary slowly along the march. */
typedef struct march_pt {
    double u, r;
    double *S;
} march_pt;

static double march_lam(const march_pt *a) { return a->r * exp(a->u); }

static void march_swap(march_pt *a, march_pt *b)
{
    march_pt t = *a;
    *a = *b;
    *b = t;
}

static void march_copy(int n, march_pt *dst, const march_pt *src)
{
    dst->u = src->u;
    dst->r = src->r;
    memcpy(dst->S, src->S, (size_t)n * sizeof *dst->S);
}

/* The predictor at u into m->Pw: P_top + e^u (a.S + t (b.S - a.S)) (b = NULL: a alone; t outside
 * [0, 1] extrapolates), with a positive floor for a poor prediction. */
static double *march_predict(sj_model *m, double dir, double u, const march_pt *a,
                             const march_pt *b, double t)
{
    double Ptop = m->su.P_ext, A = exp(u), floor = 1e-3 * fmin(Ptop, Ptop + dir * A);
    for (int j = 0; j < m->n; j++) {
        m->Pw[j] = Ptop + A * (b ? a->S[j] + t * (b->S[j] - a->S[j]) : a->S[j]);
        if (!(m->Pw[j] > 0.0)) m->Pw[j] = floor;
    }
    return m->Pw;
}

/* out from the solution in m->Pw with its lambda; fails unless lambda > 0 and the bottom
 * pressure lies on the march's side of P_top. */
static sj_model_status march_store(sj_model *m, double dir, double lam, march_pt *out)
{
    double Ptop = m->su.P_ext, d = dir * (m->Pw[0] - Ptop);
    if (!(lam > 0.0) || !isfinite(lam) || !(d > 0.0)) return SJ_MODEL_NEWTON_MAXIT;
    out->u = log(d);
    out->r = lam / d;
    for (int j = 0; j < m->n; j++) out->S[j] = (m->Pw[j] - Ptop) / d;
    out->S[m->n - 1] = 0.0;
    return SJ_MODEL_OK;
}

/* The bordered solution (p fixed, lambda free) at u into out, from the predictor a + t (b - a)
 * in r and S. The march's points need not be converged to newton_tol: 1e-8 (at most). */
static sj_model_status march_solve(sj_model *m, const stage_ctx *x, double dir, double u,
                                   const march_pt *a, const march_pt *b, double t, march_pt *out)
{
    double *P = march_predict(m, dir, u, a, b, t), r = b ? a->r + t * (b->r - a->r) : a->r;
    double lam = ((r > 0.0) ? r : a->r) * exp(u);
    sj_model_status st = newton_pb(m, x, m->su.P_ext + dir * exp(u), P, &lam, 25,
                                   fmax(m->su.newton_tol, 1e-8));
    return st != SJ_MODEL_OK ? st : march_store(m, dir, lam, out);
}

/* The solution at fixed lambda = lam into out (Newton on the nodal pressures, in m->Pw), from the
 * predictor a + t (b - a) placed at u: where lambda(p) is too steep for the bordered Newton at
 * fixed p (a layer that lingers near a constant-volume pressure), this one converges. */
static sj_model_status march_solve_lam(sj_model *m, const stage_ctx *x, double dir, double lam,
                                       double u, const march_pt *a, const march_pt *b, double t,
                                       march_pt *out)
{
    sj_model_status st = newton(m, x, lam, march_predict(m, dir, u, a, b, t), 40);
    return st != SJ_MODEL_OK ? st : march_store(m, dir, lam, out);
}

/* A lambda step's result nw lies ahead of cur (p moved away from P_top, up to round-off) and
 * within 4 times the predicted move up - cur.u (plus 1e-6): the same branch, not a jump. */
static int march_ahead(const march_pt *cur, const march_pt *nw, double up)
{
    double slack = 1e-12 * fmax(1.0, fabs(cur->u));
    return nw->u >= cur->u - slack && nw->u - cur->u <= 4.0 * fmax(up - cur->u, 0.0) + 1e-6;
}

/* A step of the march in lambda, to lt, from cur with the predictor extrapolated in log lambda
 * through prev and cur (lambda(prev) < lambda(cur)), into nw: OK only if march_ahead holds. */
static sj_model_status march_step_lam(sj_model *m, const stage_ctx *x, double dir, double lt,
                                      const march_pt *prev, const march_pt *cur, march_pt *nw)
{
    double lp = march_lam(prev), t = log(lt / lp) / log(march_lam(cur) / lp);
    double up = prev->u + t * (cur->u - prev->u);
    sj_model_status st = march_solve_lam(m, x, dir, lt, up, prev, cur, t, nw);
    if (st != SJ_MODEL_OK) return st;
    return march_ahead(cur, nw, up) ? SJ_MODEL_OK : SJ_MODEL_NEWTON_MAXIT;
}

/* The fixed-lambda solution at lam (ll <= lam <= lh, the bracket's lambdas) into w, from the
 * bracket's profiles interpolated linearly in lambda; OK only if its u falls inside the bracket
 * (slack 1e-9). */
static sj_model_status march_inside(sj_model *m, const stage_ctx *x, double dir, double lam,
                                    const march_pt *lo, const march_pt *hi, march_pt *w)
{
    double ll = march_lam(lo), t = (lam - ll) / (march_lam(hi) - ll);
    double u = lo->u + t * (hi->u - lo->u), slack = 1e-9 * fmax(1.0, fabs(u));
    sj_model_status st = march_solve_lam(m, x, dir, lam, u, lo, hi, t, w);
    if (st != SJ_MODEL_OK) return st;
    return (w->u >= lo->u - slack && w->u <= hi->u + slack) ? SJ_MODEL_OK : SJ_MODEL_NEWTON_MAXIT;
}

/* lambda(lo) < 1 <= lambda(hi): the solution at lambda = 1 between them, into P (w scratch).
 * The first round, each round once the bracket is within 5 % of 1, and a round after a failed
 * split try march_inside at lambda = 1. Otherwise a round splits the bracket at an Illinois step
 * in u on lambda - 1 (bordered Newton), or, where that fails, at lambda halfway (march_inside). */
static sj_model_status march_cross(sj_model *m, const stage_ctx *x, double dir, march_pt *lo,
                                   march_pt *hi, march_pt *w, double *P)
{
    double fl = march_lam(lo) - 1.0, fh = march_lam(hi) - 1.0;
    int side = 0, split_failed = 0;
    for (int it = 0; it < 200; it++) {
        double ll = march_lam(lo), lh = march_lam(hi);
        if ((it == 0 || fmin(1.0 - ll, lh - 1.0) < 0.05 || split_failed) &&
            march_inside(m, x, dir, 1.0, lo, hi, w) == SJ_MODEL_OK) {
            memcpy(P, m->Pw, (size_t)m->n * sizeof *P); /* m->src, m->st are of this P */
            return SJ_MODEL_OK;
        }
        double du = hi->u - lo->u;
        if (!(fabs(du) > 1e-15 * fmax(1.0, fabs(lo->u)))) return SJ_MODEL_NEWTON_MAXIT;
        double t = fmin(fmax(fl / (fl - fh), 0.01), 0.99);
        sj_model_status st = march_solve(m, x, dir, lo->u + t * du, lo, hi, t, w);
        if (st != SJ_MODEL_OK) st = march_inside(m, x, dir, 0.5 * (ll + lh), lo, hi, w);
        if (st != SJ_MODEL_OK) {
            if (split_failed) return st;
            split_failed = 1;
            continue;
        }
        split_failed = 0;
        double fw = march_lam(w) - 1.0;
        if (fw < 0.0) {
            march_swap(lo, w);
            fl = fw;
            if (side < 0) fh *= 0.5; /* Illinois: the retained end's value is halved */
            side = -1;
        } else {
            march_swap(hi, w);
            fh = fw;
            if (side > 0) fl *= 0.5;
            side = 1;
        }
    }
    return SJ_MODEL_NEWTON_MAXIT;
}

/* lambda has a local maximum in (a.u, c.u), b inside with lambda(b) >= lambda(a), lambda(c):
 * golden-section search for it (d scratch), stopped as soon as a point reaches lambda >= 1:
 * then 1 with (lo, hi) the bracket of the first crossing; 0 when the maximum stays below 1 (a
 * fold of the lower solutions before this layer size), or where the bordered Newton fails inside
 * (the march then goes on: a maximum it cannot resolve is taken to stay below 1). */
static int march_peak(sj_model *m, const stage_ctx *x, double dir, march_pt *a, march_pt *b,
                      march_pt *c, march_pt *d, march_pt **lo, march_pt **hi)
{
    const double g = 0.38196601125010515; /* 2 - golden ratio */
    for (int it = 0; it < 80 && c->u - a->u > 1e-7 * fmax(1.0, fabs(b->u)); it++) {
        int right = (c->u - b->u) > (b->u - a->u);
        march_pt *e = right ? c : a;
        double u = b->u + g * (e->u - b->u);
        /* the predictor interpolated, else from b or e alone */
        sj_model_status st = march_solve(m, x, dir, u, b, e, g, d);
        if (st != SJ_MODEL_OK) st = march_solve(m, x, dir, u, b, NULL, 0.0, d);
        if (st != SJ_MODEL_OK) st = march_solve(m, x, dir, u, e, NULL, 0.0, d);
        if (st != SJ_MODEL_OK) return 0;
        if (march_lam(d) >= 1.0) {
            /* the point left of d is below 1 (a and b are: no crossing yet) */
            *lo = right ? b : a;
            *hi = d;
            return 1;
        }
        if (march_lam(d) > march_lam(b)) { /* d is the new inner point */
            if (right) march_swap(a, b); /* (b, d, c) */
            else march_swap(c, b);       /* (a, d, b) */
            march_swap(b, d);
        } else if (right) {
            march_swap(c, d); /* (a, b, d) */
        } else {
            march_swap(a, d); /* (d, b, c) */
        }
    }
    return 0;
}

/* Cold start into P: the solution of lambda = 1 with the bottom pressure nearest P_top, the first
 * crossing of a march in p away from the flat state (P ≡ P_top, lambda = 0). It is the solution
 * connected to the small-layer limit, and P_b(0⁺) cannot decrease with H (a thicker layer's first
 * crossing lies beyond a thinner one's). docs/physics.md §9 "Which solution at 0⁺" and
 * docs/numerics.md "Continuum model" describe the branches and the march:
 * - it starts from the linear response (the flat profile's source held fixed), at lambda <= 1/2;
 * - it steps u by up to log 4, the secant predictor's error in lambda setting the step, halves
 *   the step where the bordered Newton fails, and gives up past 1e14 P_top;
 * - a maximum of lambda(p) that it passes (a fold: the S-shaped case) is searched for lambda >= 1
 *   (march_peak), so the lower solution is found up to the fold's layer size;
 * - where lambda(p) is steep (a constant-volume state exists: lambda grows without bound as p
 *   nears its pressure) it steps in lambda instead, and back in u once d ln lambda / du < 4. */
static sj_model_status march_p(sj_model *m, const stage_ctx *x, double *P)
{
    int n = m->n, nu = n - 1, one = 1, info = 0;
    double Ptop = m->su.P_ext, q = m->dm * m->dm * m->kappa;
    for (int j = 0; j < n; j++) P[j] = Ptop;
    residual(m, x, 1.0, P, m->R);
    double fmax = 0.0;
    for (int j = 0; j < nu; j++) fmax = fmax > fabs(m->src[j]) ? fmax : fabs(m->src[j]);
    if (!isfinite(fmax)) return SJ_MODEL_NAN;
    if (fmax == 0.0) return SJ_MODEL_OK; /* no source: the flat state solves it */
    /* linear response delta: T delta = -q w f(P_top), delta_{n-1} = 0 */
    for (int j = 0; j < nu; j++) {
        m->d[j] = (j == 0) ? -1.0 : -2.0;
        m->b[j] = -(j == 0 ? 0.5 : 1.0) * q * m->src[j];
        if (j + 1 < nu) m->du[j] = m->dl[j] = 1.0;
    }
    dgtsv_(&nu, &one, m->dl, m->d, m->du, m->b, &nu, &info);
    if (info != 0) return SJ_MODEL_LAPACK;
    double d0 = m->b[0], A1 = fabs(d0);
    if (!(A1 > 0.0) || !isfinite(A1)) return SJ_MODEL_NEWTON_MAXIT;
    double dir = d0 > 0.0 ? 1.0 : -1.0;
    march_pt pt[7];
    for (int k = 0; k < 7; k++) pt[k] = (march_pt){0.0, 0.0, m->mp[k]};
    march_pt *lin = &pt[0], *prev = &pt[1], *cur = &pt[2], *nw = &pt[3];
    lin->r = 1.0 / A1;
    for (int j = 0; j < nu; j++) lin->S[j] = m->b[j] / A1;
    lin->S[nu] = 0.0;
    if (A1 < 1e-6 * Ptop) {
        /* a source too weak to move P_0 off P_top by more than 1e-6: the solution is the linear
         * response to that order, and Newton from it finds it (the bordered march is singular
         * as the source vanishes: lambda is then undetermined) */
        for (int j = 0; j < n; j++) P[j] = Ptop + A1 * lin->S[j];
        sj_model_status s0 = newton(m, x, 1.0, P, 40);
        if (s0 == SJ_MODEL_OK && fabs(P[0] - Ptop) <= 2.0 * A1) return SJ_MODEL_OK;
    }
    /* first point: lambda about 1/2 or less (p within 25 % of P_top), smaller until lambda < 1 */
    double u0 = log(fmin(0.5 * A1, (dir > 0.0 ? 0.25 : 0.01) * Ptop));
    sj_model_status st = SJ_MODEL_NEWTON_MAXIT;
    for (int k = 0; k < 60; k++, u0 -= log(4.0)) {
        st = march_solve(m, x, dir, u0, lin, NULL, 0.0, cur);
        if (st == SJ_MODEL_OK && march_lam(cur) < 1.0) break;
        st = (st == SJ_MODEL_OK) ? SJ_MODEL_NEWTON_MAXIT : st;
    }
    if (st != SJ_MODEL_OK) return st;
    int have_prev = 0, lam_mode = 0;
    double du = log(1.25), dl = log(1.5);
    double umax = dir > 0.0 ? log(1e14 * Ptop) : log((1.0 - 1e-9) * Ptop);
    for (int k = 0; k < 4000; k++) {
        int lam_step = 0;
        double lam_pred = NAN, lt = NAN;
        if (lam_mode) {
            lt = fmin(1.0, march_lam(cur) * exp(dl));
            st = march_step_lam(m, x, dir, lt, prev, cur, nw);
            if (st != SJ_MODEL_OK) {
                dl *= 0.5;
                if (dl < 1e-12) return st;
                continue;
            }
            lam_step = 1;
            dl = fmin(2.0 * dl, log(4.0));
        } else {
            double u = fmin(cur->u + du, umax);
            if (!(u > cur->u)) return SJ_MODEL_NEWTON_MAXIT; /* at the end of the range */
            double t = have_prev ? (u - prev->u) / (cur->u - prev->u) : 0.0;
            double rp = have_prev ? prev->r + t * (cur->r - prev->r) : cur->r;
            lam_pred = (rp > 0.0 ? rp : cur->r) * exp(u);
            st = have_prev ? march_solve(m, x, dir, u, prev, cur, t, nw)
                           : march_solve(m, x, dir, u, cur, NULL, 0.0, nw);
            double lc = march_lam(cur), ll = have_prev ? log(lc / march_lam(prev)) : 0.0;
            if (st != SJ_MODEL_OK && ll > 0.0) {
                /* lambda(p) steep: the bordered Newton at fixed p fails; go on in lambda, the
                 * first step no longer than the secant slope gives for du, nor than x 1.5 */
                double sl = ll / (cur->u - prev->u);
                lt = fmin(1.0, lc * exp(fmin(sl * du, log(1.5))));
                if (march_step_lam(m, x, dir, lt, prev, cur, nw) == SJ_MODEL_OK) {
                    st = SJ_MODEL_OK;
                    lam_step = lam_mode = 1;
                    dl = log(lt / lc);
                }
            }
            if (st != SJ_MODEL_OK) {
                du *= 0.5;
                if (du < 1e-12) return st;
                continue;
            }
        }
        if (lam_step && lt == 1.0) { /* the crossing itself; m->src, m->st are of this P */
            memcpy(P, m->Pw, (size_t)n * sizeof *P);
            return SJ_MODEL_OK;
        }
        if (!lam_step && march_lam(nw) >= 1.0) return march_cross(m, x, dir, cur, nw, prev, P);
        if (!lam_step && have_prev && march_lam(cur) >= march_lam(prev) &&
            march_lam(nw) < march_lam(cur)) {
            /* a maximum of lambda in (prev, nw), searched on copies: the march keeps its points */
            march_pt *a = &pt[4], *b = &pt[5], *c = &pt[6], *lo = NULL, *hi = NULL;
            march_copy(n, a, prev);
            march_copy(n, b, cur);
            march_copy(n, c, nw);
            if (march_peak(m, x, dir, a, b, c, lin, &lo, &hi))
                return march_cross(m, x, dir, lo, hi, (lin == lo || lin == hi) ? prev : lin, P);
        }
        march_swap(prev, cur);
        march_swap(cur, nw);
        have_prev = 1;
        if (lam_mode) {
            /* back to steps in u once lambda(u) is no longer steep (before a fold, say) */
            double sl = log(march_lam(cur) / march_lam(prev)) / (cur->u - prev->u);
            if (isfinite(sl) && sl > 0.0 && sl < 4.0) {
                lam_mode = 0;
                du = fmin(dl / sl, log(4.0));
            }
        } else {
            /* step control on the secant predictor's lambda: long steps where lambda(u) is
             * smooth, short ones where it bends (near a fold, or where it steepens) */
            double err = fabs(log(march_lam(cur) / lam_pred));
            du = (err > 0.2) ? 0.5 * du : (err > 0.05) ? du : fmin(2.0 * du, log(4.0));
        }
    }
    return SJ_MODEL_NEWTON_MAXIT;
}

/* Solve the BVP (lambda = 1) into P. warm: first try Newton from the guess in P; otherwise (cold
 * start, or the warm Newton failed) march_p. */
static sj_model_status solve_bvp(sj_model *m, const stage_ctx *x, double *P, int warm)
{
    if (warm && newton(m, x, 1.0, P, 40) == SJ_MODEL_OK) return SJ_MODEL_OK;
    m->continuations++;
    return march_p(m, x, P);
}

/* The top node's own balance at P = P_ext (its s is not a BVP unknown). */
static void top_source(sj_model *m, const stage_ctx *x, double *s, double *f)
{
    double dfdP;
    node_source(x, m->n - 1, m->su.P_ext, s, f, &dfdP);
}

/* Top-wall speed: Darcy flux through the last interior face plus the top half cell's dilation. */
static double top_speed(const sj_model *m, const double *P, const double *f)
{
    int n = m->n;
    return -(m->su.P_ext - P[n - 2]) / (m->kappa * m->dm) + 0.5 * m->dm * f[n - 1];
}

/* One implicit stage s = c + h f(s, P): P (guess in, solution out), s and f out. */
static sj_model_status stage(sj_model *m, const double *c, double h, double *P, double *s,
                             double *f, int warm)
{
    stage_ctx x = {.fr = &m->su.fr,
                   .c = c,
                   .h = h,
                   .g = m->g,
                   .sigma_v = SJ_ETA0 * m->gdot,
                   .P_rep = m->su.P_rep,
                   .alpha = m->su.g0_alpha,
                   .J_ref = m->su.g0_Jref,
                   .gdot = m->gdot,
                   .gamma0 = m->su.gamma0,
                   .gmin = m->su.g0_min};
    sj_model_status st = solve_bvp(m, &x, P, warm);
    if (st != SJ_MODEL_OK) return st;
    int n = m->n;
    memcpy(s, m->st, (size_t)(n - 1) * sizeof *s);
    memcpy(f, m->src, (size_t)(n - 1) * sizeof *f);
    top_source(m, &x, &s[n - 1], &f[n - 1]);
    P[n - 1] = m->su.P_ext;
    return SJ_MODEL_OK;
}

/* ---- public API ------------------------------------------------------------------------- */

double sj_model_phi_start(const sj_model_setup *su)
{
    return su->phi_init > 0.0 ? su->phi_init
                              : sj_flowrule_phi_st(&su->fr, su->J_i, su->P_ext / su->P_rep);
}

void sj_model_setup_from_params(const sj_params *p, sj_model_setup *su)
{
    memset(su, 0, sizeof *su);
    sj_flowrule_from_params(p, &su->fr);
    su->H = p->H;
    su->P_rep = sj_units_P_rep(p->f_rep); /* f_rep / (6 pi a), docs/physics.md §2 */
    su->P_ext = sj_units_P(p->P_hat, p->f_rep);
    su->J_i = p->J_i;
    su->J_f = p->J_f;
    su->gamma0 = p->gamma0;
    su->g0_alpha = p->gamma0_J_exp;
    su->g0_Jref = p->gamma0_J_ref;
    su->g0_min = p->gamma0_min;
    su->drag_R = p->drag_R;
    su->phi_init = p->phi_init;
    su->rtol = p->rtol;
    su->newton_tol = p->newton_tol;
    if (p->n_nodes > 0) {
        su->n_nodes = p->n_nodes;
    } else {
        double nn = ceil(p->H / p->dy) + 1.0;
        su->n_nodes = nn < 65.0 ? 65 : (nn > 1e8 ? 100000000 : (int)nn);
    }
}

int sj_model_create(sj_model **out, const sj_model_setup *su, sj_status *st)
{
    *out = NULL;
    if (!(su->H > 0.0) || !(su->P_ext > 0.0) || !(su->P_rep > 0.0) || !(su->J_i > 0.0) ||
        !(su->J_f > 0.0) || !(su->gamma0 > 0.0) || !(su->rtol > 0.0) || !(su->newton_tol > 0.0))
        return sj_fail(st, SJ_ERR_INPUT, "model: H, P_ext, P_rep, J_i, J_f, gamma0, rtol and "
                       "newton_tol must be > 0 (H = %g, P_ext = %g, J_i = %g, J_f = %g, gamma0 = "
                       "%g)", su->H, su->P_ext, su->J_i, su->J_f, su->gamma0);
    if (su->n_nodes < 3)
        return sj_fail(st, SJ_ERR_INPUT, "model: n_nodes = %d, need at least 3", su->n_nodes);
    if (su->g0_alpha != 0.0 && !(su->g0_Jref > 0.0))
        return sj_fail(st, SJ_ERR_INPUT, "model: gamma0_J_ref = %g must be > 0 with gamma0_J_exp "
                       "= %g", su->g0_Jref, su->g0_alpha);
    if (su->g0_alpha != 0.0 && !(su->g0_min >= 0.0 && su->g0_min < su->gamma0))
        return sj_fail(st, SJ_ERR_INPUT, "model: 'gamma0_min' = %g must lie in [0, gamma0 = %g) "
                       "with gamma0_J_exp = %g", su->g0_min, su->gamma0, su->g0_alpha);
    double phi = sj_model_phi_start(su);
    if (!(phi > 0.0 && phi < 1.0))
        return sj_fail(st, SJ_ERR_INPUT, "model: initial phi = %g is outside (0, 1) (phi_st(J_i = "
                       "%g, P_hat = %g))", phi, su->J_i, su->P_ext / su->P_rep);
    sj_model *m = calloc(1, sizeof *m);
    int n = su->n_nodes;
    enum { NARR = 29 };
    double *blk = m ? malloc((size_t)NARR * (size_t)n * sizeof *blk) : NULL;
    if (!blk) {
        free(m);
        return sj_fail(st, SJ_ERR_NOMEM, "model: out of memory for %d nodes", n);
    }
    m->su = *su;
    m->su.phi_init = phi;
    m->n = n;
    /* b and bz adjacent: the n x 2 right-hand side of the bordered solve (ldb = n) */
    double **arr[NARR] = {&m->s,     &m->P,     &m->f,     &m->sg,    &m->Pg,  &m->fg,
                          &m->s1,    &m->P1,    &m->f1,    &m->c,     &m->dl,  &m->d,
                          &m->du,    &m->b,     &m->bz,    &m->R,     &m->Pt,  &m->src,
                          &m->dsrc,  &m->st,    &m->save2, &m->mp[0], &m->mp[1], &m->mp[2],
                          &m->mp[3], &m->mp[4], &m->mp[5], &m->mp[6], &m->Pw};
    for (int k = 0; k < NARR; k++) *arr[k] = blk + (size_t)k * (size_t)n;
    m->M = phi * su->H;
    m->dm = m->M / (n - 1);
    /* kappa = eta0 R / a^2 with a the small radius, a = 1; R = 6a the paper's */
    m->kappa = (su->drag_R > 0.0 ? su->drag_R : 6.0) * SJ_ETA0;
    m->gdot = sj_units_gdot(su->J_f, su->P_ext);
    m->g = m->gdot / su->gamma0;
    for (int j = 0; j < n; j++) {
        m->s[j] = 1.0 / phi;
        m->P[j] = su->P_ext;
        m->f[j] = 0.0;
    }
    m->wall = su->H;
    m->dt_next = 1e-5 * su->gamma0 / m->gdot;
    *out = m;
    return SJ_OK;
}

void sj_model_free(sj_model **m)
{
    if (!m || !*m) return;
    free((*m)->s); /* the block */
    free(*m);
    *m = NULL;
}

sj_model_status sj_model_solve_instant(sj_model *m)
{
    memcpy(m->Pg, m->P, (size_t)m->n * sizeof *m->P);
    sj_model_status st = stage(m, m->s, 0.0, m->Pg, m->sg, m->fg, m->have_rates);
    if (st != SJ_MODEL_OK) return st;
    memcpy(m->P, m->Pg, (size_t)m->n * sizeof *m->P);
    memcpy(m->f, m->fg, (size_t)m->n * sizeof *m->f);
    m->v_top = top_speed(m, m->P, m->f);
    m->have_rates = 1;
    return SJ_MODEL_OK;
}

/* One TR-BDF2 step of size dt. Returns the status and the error ratio (<= 1: accept). */
static sj_model_status trbdf2(sj_model *m, double dt, double *err_ratio)
{
    int n = m->n;
    const double G = TRB_G, h = TRB_W * dt;
    const double a = 1.0 / (G * (2.0 - G)), b = (1.0 - G) * (1.0 - G) / (G * (2.0 - G));
    const double C = fabs((-3.0 * G * G + 4.0 * G - 2.0) / (12.0 * (2.0 - G)));
    /* stage 1, trapezoidal rule to t + G dt */
    for (int j = 0; j < n; j++) m->c[j] = m->s[j] + h * m->f[j];
    memcpy(m->Pg, m->P, (size_t)n * sizeof *m->P);
    sj_model_status st = stage(m, m->c, h, m->Pg, m->sg, m->fg, 1);
    if (st != SJ_MODEL_OK) return st;
    /* stage 2, BDF2 through t, t + G dt, t + dt */
    for (int j = 0; j < n; j++) {
        m->c[j] = a * m->sg[j] - b * m->s[j];
        m->P1[j] = m->Pg[j] + (m->Pg[j] - m->P[j]) * (1.0 - G) / G; /* linear predictor */
        if (!(m->P1[j] > 0.0)) m->P1[j] = m->Pg[j];
    }
    st = stage(m, m->c, h, m->P1, m->s1, m->f1, 1);
    if (st != SJ_MODEL_OK) return st;
    double e = 0.0;
    for (int j = 0; j < n; j++) {
        double est = 2.0 * C * dt *
                     ((m->f1[j] - m->fg[j]) / (1.0 - G) - (m->fg[j] - m->f[j]) / G);
        double r = fabs(est) / (m->su.rtol * m->s1[j]);
        if (!(r == r)) return SJ_MODEL_NAN;
        if (r > e) e = r;
    }
    *err_ratio = e;
    return SJ_MODEL_OK;
}

sj_model_status sj_model_advance(sj_model *m, double strain_target)
{
    if (!m->have_rates) {
        sj_model_status st = sj_model_solve_instant(m);
        if (st != SJ_MODEL_OK) return st;
    }
    const double G = TRB_G, h_w = TRB_W;
    const double a = 1.0 / (G * (2.0 - G)), b = (1.0 - G) * (1.0 - G) / (G * (2.0 - G));
    double t_end = strain_target / m->gdot;
    while (m->t < t_end * (1.0 - 1e-14)) {
        double dt = m->dt_next, left = t_end - m->t;
        int clamped = 0;
        if (dt >= left * (1.0 - 1e-10)) {
            dt = left;
            clamped = 1;
        }
        if (dt < 1e-14 * (m->t + m->su.gamma0 / m->gdot)) return SJ_MODEL_STEP_TOO_SMALL;
        double err = 0.0;
        sj_model_status st = trbdf2(m, dt, &err);
        if (st != SJ_MODEL_OK || err > 1.0) {
            m->rejected++;
            m->dt_next = (st != SJ_MODEL_OK) ? 0.25 * dt
                                             : dt * fmax(0.2, 0.9 * pow(err, -1.0 / 3.0));
            continue;
        }
        /* accept: wall position with the same TR-BDF2 weights as the nodal s */
        double v0 = m->v_top, vg = top_speed(m, m->Pg, m->fg), v1 = top_speed(m, m->P1, m->f1);
        double wg = m->wall + h_w * dt * (v0 + vg);
        m->wall = a * wg - b * m->wall + h_w * dt * v1;
        m->v_top = v1;
        memcpy(m->s, m->s1, (size_t)m->n * sizeof *m->s);
        memcpy(m->P, m->P1, (size_t)m->n * sizeof *m->P);
        memcpy(m->f, m->f1, (size_t)m->n * sizeof *m->f);
        m->t = clamped ? t_end : m->t + dt;
        m->steps++;
        double prop = dt * fmin(5.0, fmax(0.2, 0.9 * pow(fmax(err, 1e-12), -1.0 / 3.0)));
        m->dt_next = clamped ? fmax(m->dt_next, prop) : prop;
    }
    return SJ_MODEL_OK;
}

void sj_model_observe(const sj_model *m, sj_model_obs *o)
{
    int n = m->n;
    double sw = 0.0, tw = 0.0, sigma_v = SJ_ETA0 * m->gdot;
    for (int j = 0; j < n; j++) {
        double w = (j == 0 || j == n - 1) ? 0.5 : 1.0;
        double mu = sj_flowrule_mu_st(&m->su.fr, sigma_v / m->P[j], m->P[j] / m->su.P_rep);
        sw += w * m->s[j];
        tw += w * m->s[j] * mu * m->P[j];
    }
    o->time = m->t;
    o->strain = m->gdot * m->t;
    o->wall = m->wall;
    o->wall_mass = sw * m->dm;
    o->phi_mean = m->M / m->wall;
    o->P_bottom = m->P[0];
    o->tau = tw / sw;
    o->v_top = m->v_top;
}

int sj_model_nodes(const sj_model *m) { return m->n; }
double sj_model_mass(const sj_model *m) { return m->M; }

double sj_model_phi_steady(const sj_model *m, double J)
{
    return sj_flowrule_phi_st(&m->su.fr, J, m->su.P_ext / m->su.P_rep);
}

void sj_model_profiles(const sj_model *m, double *y, double *P, double *phi, double *v,
                       double *frac)
{
    int n = m->n;
    for (int j = 0; j < n; j++) {
        if (y) y[j] = (j == 0) ? 0.0 : y[j - 1] + 0.5 * m->dm * (m->s[j - 1] + m->s[j]);
        if (P) P[j] = m->P[j];
        if (phi) phi[j] = 1.0 / m->s[j];
        if (frac) frac[j] = sj_flowrule_frac(&m->su.fr, m->P[j] / m->su.P_rep, NULL);
        if (v) {
            /* face velocities -(P_{j+1} - P_j) / (kappa dm); nodes: mean of the two faces */
            if (j == 0) v[j] = 0.0;
            else if (j == n - 1) v[j] = m->v_top;
            else v[j] = -(m->P[j + 1] - m->P[j - 1]) / (2.0 * m->kappa * m->dm);
        }
    }
}

void sj_model_stats(const sj_model *m, long long *steps, long long *rejected, long long *newton,
                    long long *continuations)
{
    if (steps) *steps = m->steps;
    if (rejected) *rejected = m->rejected;
    if (newton) *newton = m->newton;
    if (continuations) *continuations = m->continuations;
}

double sj_model_P_constant_volume(const sj_flowrule *fr, double phi, double sigma_v, double P_rep,
                                  double P_lo)
{
    /* scan 40 points per decade for the first crossing phi_st = phi, then bisect in log P */
    double lo = P_lo, glo = sj_flowrule_phi_st(fr, sigma_v / lo, lo / P_rep) - phi;
    if (glo >= 0.0) return P_lo;
    double P_max = 1e12 * P_rep, step = pow(10.0, 1.0 / 40.0);
    for (double hi = lo * step; lo < P_max; lo = hi, hi *= step) {
        double ghi = sj_flowrule_phi_st(fr, sigma_v / hi, hi / P_rep) - phi;
        if (ghi >= 0.0) {
            for (int it = 0; it < 200 && hi / lo - 1.0 > 1e-15; it++) {
                double mid = sqrt(lo * hi);
                if (sj_flowrule_phi_st(fr, sigma_v / mid, mid / P_rep) - phi >= 0.0) hi = mid;
                else lo = mid;
            }
            return 0.5 * (lo + hi);
        }
    }
    return INFINITY;
}
