/* Protocol runs (docs/physics.md §8) with HDF5 output, snapshots, checkpoints and restart.
 *
 *   transient:  prepare at J_i (outputs in /observables/prep, every out_dgamma) until the
 *               phi drift over prep_window < prep_tol phi (after prep_strain_min, at most
 *               prep_strain_max), then step to J_f at strain 0: outputs log-spaced from
 *               out_log_start (out_log_per_decade per decade) then every out_dgamma, in
 *               /observables; snapshots every snap_dgamma; checkpoints every checkpoint_dgamma.
 *   steady:     one phase at J (walls) or rate (Lees–Edwards), outputs every out_dgamma; the
 *               averages over strain >= steady_from * strain_end go to /observables/steady.
 *   solve:      one resistance solve of the initial configuration (packing or system.init,
 *               sim/init_file.h) at J (walls) or rate (Lees–Edwards): one row of /observables,
 *               one particle frame with nonaffine_velocity / nonaffine_omega, the pair table
 *               /solve/pairs, the stress split /solve/stress and the solver statistics (/solve
 *               attributes); layout in README "One-solve mode". No checkpoint.
 * Output and checkpoints (README "Crash safety", io/store.h): the run file OUT.h5 is replaced
 * atomically at each checkpoint, its series virtual over the sealed segments in OUT.h5.d/; the
 * checkpoint OUT.h5.d/checkpoint.h5 is written at the start, every checkpoint_dgamma of strain
 * and every checkpoint_seconds of wall time (both phases) and on SIGINT / SIGTERM; a finished run
 * is one self-contained OUT.h5. `--restart OUT.h5` continues from the checkpoint (whatever the
 * state of OUT.h5) and gives the trajectory of the uninterrupted run bit for bit (same thread
 * count, either solver path, from the preparation or the main phase).
 */
#ifndef SJ_RUN_H
#define SJ_RUN_H
#include <stddef.h>

#include "core/status.h"
#include "io/params.h"

typedef struct sj_run_opts {
    const char *cmdline;          /* echoed into /provenance */
    const char *restart;          /* NULL, or the file to continue */
    int abort_after_checkpoint;   /* K > 0: stop (status SJ_STOP_ABORTED) right after the K-th
                                     strain-triggered checkpoint: an interrupted run, for tests */
    int quiet;                    /* no summary on stdout */
} sj_run_opts;

/* Load the checkpoint of run file `file` as --restart would, then release it (the restart
 * reader's fuzz harness, fuzz/fuzz_restart.c). Note: like a restart it removes the segments in
 * file.d that the checkpoint does not list. Returns SJ_OK or an SJ_ERR_* (st). */
int sj_run_restore_check(const char *file, sj_status *st);

/* The signal (SIGINT / SIGTERM) that stopped the last sj_run with SJ_STOP_SIGNAL. */
int sj_run_signal(void);

/* Run the protocol of prm (ignored with o->restart, whose file holds the parameters; overrides
 * in `sets` (n_sets "key=value") are applied on top of the file's parameters). Returns SJ_OK,
 * SJ_ERR_* (st), SJ_STOP_ABORTED, or SJ_STOP_SIGNAL (a checkpoint was written; st's message
 * holds the restart command). */
int sj_run(const sj_params *prm, const sj_run_opts *o, char **sets, int n_sets, sj_status *st);

#endif
