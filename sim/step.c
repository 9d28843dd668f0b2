/* One time step of the DEM (see sim/sim.h, sj_sim_step). */
#include <math.h>

#include "sim/sim.h"

int sj_sim_step(sj_sim *s, double dt_cap, sj_step_observer observe, void *ctx, char *err,
                size_t errlen)
{
    int rc = sj_sim_solve(s, err, errlen);
    if (rc) return rc;
    if (observe) {
        rc = observe(ctx, s, &dt_cap);
        if (rc == 1) return SJ_STEP_STOPPED;
        if (rc) return rc;
    }
    return sj_sim_advance(s, sj_sim_dt(s, dt_cap > 0.0 ? dt_cap : INFINITY), err, errlen);
}
