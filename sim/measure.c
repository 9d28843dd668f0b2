/* Measurements (see sim/measure.h). */
#include "sim/measure.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

int sj_meas_alloc(sj_meas *m, int n_bins, sj_status *st)
{
    memset(m, 0, sizeof *m);
    m->n_bins = n_bins;
#define SJ_X(name, unit, help)                                                                  \
    if (!(m->prof.name = calloc((size_t)n_bins, sizeof(double))))                               \
        return sj_fail(st, SJ_ERR_NOMEM, "out of memory for the profile %s of %d bins", #name, \
                       n_bins);
    SJ_PROFILES(SJ_X)
#undef SJ_X
    return SJ_OK;
}

void sj_meas_free(sj_meas *m)
{
#define SJ_X(name, unit, help) free(m->prof.name);
    SJ_PROFILES(SJ_X)
#undef SJ_X
    memset(m, 0, sizeof *m);
}

/* Add w spread uniformly over [ylo, yhi] to the bins of width bw starting at y0 (periodic with
 * period nb bins when periodic, else clamped to the ends). A segment of zero height goes whole to
 * the bin of ylo. */
static void spread(double *bins, int nb, double y0, double bw, int periodic, double ylo,
                   double yhi, double w)
{
    if (yhi < ylo) { double t = ylo; ylo = yhi; yhi = t; }
    double u0 = (ylo - y0) / bw, u1 = (yhi - y0) / bw;
    if (u1 - u0 < 1e-12) {
        long k = (long)floor(u0);
        if (periodic) k = ((k % nb) + nb) % nb;
        else k = k < 0 ? 0 : (k >= nb ? nb - 1 : k);
        bins[k] += w;
        return;
    }
    double per = w / (u1 - u0);
    for (long k = (long)floor(u0); k <= (long)floor(u1); k++) {
        double lo = fmax(u0, (double)k), hi = fmin(u1, (double)k + 1.0);
        if (hi <= lo) continue;
        long kk = k;
        if (periodic) kk = ((kk % nb) + nb) % nb;
        else kk = kk < 0 ? 0 : (kk >= nb ? nb - 1 : kk);
        bins[kk] += per * (hi - lo);
    }
}

/* Area of the disc (centre yc, radius a) below height y. */
static double disc_below(double yc, double a, double y)
{
    double u = (y - yc) / a;
    if (u <= -1.0) return 0.0;
    if (u >= 1.0) return M_PI * a * a;
    return a * a * (asin(u) + u * sqrt(1.0 - u * u) + 0.5 * M_PI);
}

void sj_measure(const sj_sim *s, sj_meas *m)
{
    const sj_particles *p = &s->p;
    const sj_pairs *pl = &s->pl;
    int nm = p->n_mob, nb = m->n_bins, walls = s->box.kind == SJ_GEOM_WALLS;
    double lx = s->box.lx, gap = sj_sim_gap(s), area = lx * gap;
    double y0 = walls ? s->box.y_bot : 0.0, bw = gap / nb;
    double *Pb = m->prof.P, *Sxy = m->prof.sigma_xy, *Fr = m->prof.frictional_fraction;
    double *Ph = m->prof.phi, *Pfb = m->prof.P_force_balance;
    double *ncont = calloc((size_t)nb, sizeof(double));
    for (int k = 0; k < nb; k++) {
        m->prof.y_centre[k] = y0 + (k + 0.5) * bw;
        Pb[k] = Sxy[k] = Fr[k] = Ph[k] = 0.0;
        Pfb[k] = walls ? s->P_ext : NAN;
    }
    double syy = 0.0, sxy = 0.0, fwall_x = 0.0, fbot_y = 0.0, hmin = 0.0;
    long nc = 0, nfric = 0, nc_wall = 0;
    for (int q = 0; q < pl->np; q++) {
        int i = pl->i[q], j = pl->j[q];
        double rx = pl->dist[q] * pl->nx[q], ry = pl->dist[q] * pl->ny[q];
        double fx = s->w.pf[2 * q], fy = s->w.pf[2 * q + 1];
        double cyy = ry * fy, cxy = 0.5 * (rx * fy + ry * fx);
        syy += cyy;
        sxy += cxy;
        spread(Pb, nb, y0, bw, !walls, p->y[i], p->y[i] + ry, -cyy);
        spread(Sxy, nb, y0, bw, !walls, p->y[i], p->y[i] + ry, cxy);
        if (p->kind[j] == SJ_WALL_TOP) fwall_x += fx;
        if (p->kind[j] == SJ_WALL_BOT) fbot_y += fy;
        if (pl->h[q] <= 0.0) {
            hmin = fmin(hmin, pl->h[q]);
            nc++;
            nc_wall += p->kind[j] != SJ_MOBILE;
            int fr = s->w.pst[q] == SJ_CT_STICK || s->w.pst[q] == SJ_CT_SLIDE;
            nfric += fr;
            double ym = p->y[i] + 0.5 * ry;
            spread(ncont, nb, y0, bw, !walls, ym, ym, 1.0);
            spread(Fr, nb, y0, bw, !walls, ym, ym, fr);
        }
    }
    for (int k = 0; k < nb; k++) {
        Pb[k] /= lx * bw;
        Sxy[k] /= lx * bw;
        Fr[k] = ncont[k] > 0 ? Fr[k] / ncont[k] : 0.0;
    }
    free(ncont);
    /* area fraction per layer: exact disc–slab areas (periodic images for Lees–Edwards) */
    for (int k = 0; k < nm; k++) {
        double a = p->a[k];
        for (int img = walls ? 0 : -1; img <= (walls ? 0 : 1); img++) {
            double yc = p->y[k] + img * gap;
            int b0 = (int)floor((yc - a - y0) / bw), b1 = (int)floor((yc + a - y0) / bw);
            for (int bb = b0 < 0 ? 0 : b0; bb <= b1 && bb < nb; bb++) {
                double lo = y0 + bb * bw;
                Ph[bb] += disc_below(yc, a, lo + bw) - disc_below(yc, a, lo);
            }
        }
    }
    for (int k = 0; k < nb; k++) Ph[k] /= lx * bw;
    /* phi_bulk (docs/physics.md §7): the same exact disc–slab areas over the slab that leaves out
     * bulk_margin (at most a quarter of the gap) next to each wall centre line, where the wall
     * roughness orders the packing; Lees–Edwards has no walls: phi_bulk = phi */
    double phi_bulk = NAN;
    if (walls) {
        double mg = fmin(s->prm.bulk_margin, 0.25 * gap), lo = y0 + mg, hi = y0 + gap - mg;
        double ab = 0.0;
        for (int k = 0; k < nm; k++)
            ab += disc_below(p->y[k], p->a[k], hi) - disc_below(p->y[k], p->a[k], lo);
        phi_bulk = ab / (lx * (hi - lo));
    }
    /* force-balance pressure (walls): P_ext + drag of everything above each plane */
    if (walls) {
        for (int k = 0; k < p->n; k++) {
            if (p->kind[k] == SJ_WALL_BOT) continue;
            double w = p->a[k] * p->vy[k] / lx;
            for (int bb = 0; bb < nb; bb++) {
                double frac = (p->y[k] - (y0 + bb * bw)) / bw;
                Pfb[bb] += w * fmin(1.0, fmax(0.0, frac));
            }
        }
    }
    m->strain = s->strain;
    m->wall_position = gap;
    m->phi = sj_sim_phi(s);
    m->phi_bulk = walls ? phi_bulk : m->phi;
    m->P_mean = -syy / area;
    m->tau_layer = sxy / area;
    m->tau = walls ? fwall_x / lx : m->tau_layer;
    m->P_bottom = walls ? fbot_y / lx : m->P_mean;
    m->mu = m->P_mean != 0.0 ? m->tau_layer / m->P_mean : 0.0;
    m->frictional_fraction = nc ? (double)nfric / nc : 0.0;
    m->contacts_per_particle = nm ? (2.0 * (nc - nc_wall) + nc_wall) / nm : 0.0;
    m->max_overlap = -hmin;
    m->dt = s->dt;
    m->wall_velocity = s->box.vy_top;
    m->wall_force_residual = s->wall_force_y;
    m->solver_iterations = s->solve_iters;
    m->solver_residual = s->solve_resid;
    m->solver_fallbacks = (double)s->n_fallback;
    m->solver_fallback_reason = s->fallback_reason;
    m->solve_seconds = s->solve_seconds;
}
