/* One time step of the DEM (see sim/sim.h, sj_sim_step). */
#include <math.h>

#include "sim/sim.h"

int sj_sim_step(sj_sim *s, double dt_cap, sj_step_observer observe, void *ctx, sj_status *st)
{
    int rc = sj_sim_solve(s, st);
    if (rc) return rc;
    if (observe) {
        rc = observe(ctx, s, &dt_cap, st);
        if (rc) return rc; /* SJ_STOPPED, or a failure the observer recorded in st */
    }
    return sj_sim_advance(s, sj_sim_dt(s, dt_cap > 0.0 ? dt_cap : INFINITY), st);
}
