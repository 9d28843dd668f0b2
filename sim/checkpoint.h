/* The DEM state in a checkpoint (io/checkpoint.h): everything sj_sim carries from one step to the
 * next, so a run continued from it repeats the uninterrupted one bit for bit (same thread count):
 *   the persistent particle fields and the pair topology with its history fields (the tables of
 *   core/state.h), the box, strain / time / step counters, the implicit-spring step dt_imp_next,
 *   the solver counters, the packing generator's RNG and the PCG warm start (s->x).
 * Per-step work arrays, cell lists, the operator and CHOLMOD's factor are rebuilt by the next
 * step; the first solve after a restore re-analyses the sparsity pattern (pattern_dirty), which
 * gives the same ordering as the analysis the uninterrupted run did at its last rebuild.
 */
#ifndef SJ_SIM_CHECKPOINT_H
#define SJ_SIM_CHECKPOINT_H
#include "io/checkpoint.h"
#include "sim/sim.h"

void sj_sim_ckpt_write(sj_ckpt *c, const sj_sim *s);
/* s: zeroed, with s->prm set (the checkpoint's parameters); returns SJ_OK, SJ_ERR_NOMEM or
 * SJ_ERR_INPUT (an entry missing, of the wrong size or out of range: st names it). */
int sj_sim_ckpt_read(sj_ckpt *c, sj_sim *s, sj_status *st);

#endif
