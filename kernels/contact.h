/* Cundall–Strack contact springs with the critical-load friction model (docs/physics.md §4, SM3).
 *
 * For a pair (i, j) with reduced gap h <= 0 (contact), n from i to j, t = (-ny, nx):
 *   normal spring on i:      f_n,i = kn h n                (h < 0 pushes i away from j)
 *   tangential spring on i:  f_t,i = kt xi t,  torque on i = ai kt xi,  on j: aj kt xi
 *   (the spring stretch xi is the accumulated tangential displacement of j's surface relative
 *    to i's at the contact point, a scalar along t in 2D: d xi/dt = sj_contact_vt; with this
 *    rule the tangential spring power on the particles is -kt xi vt, i.e. it stores kt xi^2/2)
 *   critical load:  |kt xi| <= mu_p max(|kn h| - f_rep, 0)
 *     |kn h| <= f_rep : frictionless, xi reset to 0
 *     otherwise, if the bound is exceeded: Coulomb sliding, xi rescaled onto the cone
 * Dashpots are not here: they are the lubrication resistance at h = 0 (kernels/lubrication.h)
 * and live in the resistance matrix.
 *
 * Lever arms: SM3 uses a_i, a_j (not dist/2) for the contact torques and in vt. At h = 0 this is
 * exact; at an overlap h < 0 (dist < ai + aj) a rigid rotation Om of the pair gives
 * vt = Om (ai + aj) h / 2 and the spring pair carries a net torque kt xi (ai + aj - dist),
 * both O(h) (~1 % for the overlaps docs/physics.md §2 allows). Tested in tests/test_contact.c.
 * (The paper's printed v^n = (I - n n).(v_j - v_i) is a typo for n n.(v_j - v_i).)
 */
#ifndef SJ_CONTACT_H
#define SJ_CONTACT_H

#include "kernels/lubrication.h"

enum { SJ_CT_NONE = 0, SJ_CT_FRICTIONLESS = 1, SJ_CT_STICK = 2, SJ_CT_SLIDE = 3 };

typedef struct sj_contact_params {
    double kn, kt, mu_p, f_rep;
    int pair_size; /* kn_scaling = pair_size: the stiffnesses of pair (i, j) are kn r^2, kt r */
} sj_contact_params;

/* The spring stiffnesses of a pair of radii ai, aj (docs/physics.md §4): kn and kt as given
 * (kn_scaling = constant, SM3), or scaled with the pair's mean radius r = (ai + aj)/2 as LF_DEM
 * does (kn_scaling = pair_size): kn r^2 on the reduced gap, i.e. a force kn r (dist - ai - aj),
 * and kt r on the tangential stretch. r = 1 for two small particles, so the two agree there. */
static inline void sj_contact_k(const sj_contact_params *cp, double ai, double aj, double *kn,
                                double *kt)
{
    if (cp->pair_size) {
        double r = 0.5 * (ai + aj);
        *kn = cp->kn * (r * r);
        *kt = cp->kt * r;
    } else {
        *kn = cp->kn;
        *kt = cp->kt;
    }
}

/* sj_contact_spring_ref — apply the critical-load rule to *xi (reset / rescale) and return the
 * spring forces: fi, fj = (fx, fy, torque) on i and on j (overwritten, not accumulated).
 * Returns the SJ_CT_* state; for h > 0 returns SJ_CT_NONE, sets *xi = 0 and zero forces.
 * A contact is "frictional" (docs/physics.md §4 output) when the state is SJ_CT_STICK or SJ_CT_SLIDE. */
int sj_contact_spring_ref(const sj_contact_params *cp, double ai, double aj, double h, double nx,
                          double ny, double *xi, double *fi, double *fj);

/* sj_contact_vt — tangential relative surface velocity of j with respect to i at the contact
 * point, along t: (V_j - V_i).t - (ai w_i + aj w_j). vi, vj = (vx, vy, w) (with any image
 * velocity offset already added to vj). */
double sj_contact_vt(double nx, double ny, double ai, double aj, const double *vi,
                     const double *vj);

/* sj_contact_stiffness — the linearly implicit spring term of a contact (docs/physics.md §6):
 * over a step dt the springs change by dt times their stiffness acting on the pair's lab-frame
 * velocities, f_spring(t + dt) = f_spring(t) - dt K_s V, and K_s has exactly the structure of a
 * lubrication block (kernels/lubrication.h, z = (u_i - u_j, q, w_i, w_j)):
 *   normal (every contact, state != SJ_CT_NONE):  xa = dt 2 kn / (ai + aj)   (h is the reduced gap)
 *   tangential (sticking contacts, SJ_CT_STICK):  dt kt s s^T with s.z = vt = q - ai w_i - aj w_j:
 *     ya = dt kt, b1 = -ai dt kt, b2 = -aj dt kt, c1 = ai^2 dt kt, c2 = aj^2 dt kt,
 *     c12 = ai aj dt kt
 * (a sliding contact's tangential force is fixed by the Coulomb bound, a frictionless one has
 * none: no tangential stiffness). Writes *c (all zero for SJ_CT_NONE or dt = 0); apply it with
 * sj_lub_pair_apply_ref / sj_lub_pair_matrix_ref to lab-frame velocities. */
void sj_contact_stiffness(const sj_contact_params *cp, double ai, double aj, int state, double dt,
                          sj_lub_coef *c);

/* sj_contact_stiffness_scales -- the block above as a column times two scalars: the normal
 * coefficient is xa(dt = 1) * *sn, the tangential ones (ya, b1, ..., c12) those of dt = 1 and
 * SJ_CT_STICK times *st. *sn = dt for a contact (state != SJ_CT_NONE), *st = dt for a sticking
 * one, else 0 (and both 0 for dt <= 0). sj_contact_stiffness is computed this way, so the
 * operator's class form (solver/operator.h sj_op_build_springs) is the same product. */
static inline void sj_contact_stiffness_scales(int state, double dt, double *sn, double *st)
{
    const int on = state != SJ_CT_NONE && dt > 0.0;
    *sn = on ? dt : 0.0;
    *st = on && state == SJ_CT_STICK ? dt : 0.0;
}

#endif
