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
 * Checkpoints (group /checkpoint of the output file, overwritten) are written during the main
 * phase; `--restart FILE` continues FILE from its checkpoint, truncating what was written
 * after it, and gives the trajectory of the uninterrupted run bit for bit (same thread count).
 */
#ifndef SJ_RUN_H
#define SJ_RUN_H
#include <stddef.h>

#include "io/params.h"

typedef struct sj_run_opts {
    const char *cmdline;          /* echoed into /provenance */
    const char *restart;          /* NULL, or the file to continue */
    int abort_after_checkpoint;   /* stop (status SJ_RUN_ABORTED) right after the first
                                     checkpoint: simulates an interrupted run, for tests */
    int quiet;                    /* no summary on stdout */
} sj_run_opts;

enum { SJ_RUN_ABORTED = 10 };

/* Run the protocol of prm (ignored with o->restart, whose file holds the parameters; overrides
 * in `sets` (n_sets "key=value") are applied on top of the file's parameters). Returns SJ_OK,
 * SJ_ERR_* (message in err) or SJ_RUN_ABORTED. */
int sj_run(const sj_params *prm, const sj_run_opts *o, char **sets, int n_sets, char *err,
           size_t errlen);

#endif
