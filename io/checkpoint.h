/* Checkpoint files: one HDF5 file of named scalars and arrays, written under a temporary name,
 * fsync'd and renamed over the previous checkpoint (io/store.h sj_file_commit), so a kill at any
 * instant leaves either the old or the new checkpoint, whole. The content (what a bit-for-bit
 * restart needs) is the caller's: sim/checkpoint.c writes the DEM state from the tables of
 * core/state.h, sim/run.c adds the protocol's counters and the run file's segment table.
 *
 *   scalars   attributes of "/" (double, exact for the integers of a run: |v| < 2^53)
 *   arrays    datasets "/NAME", typed by the suffix of the call: f64, i32, u8, i64, u64
 * Library code: returns an sj_code (core/status.h), never exits.
 */
#ifndef SJ_CHECKPOINT_H
#define SJ_CHECKPOINT_H
#include <stddef.h>
#include <stdint.h>

#include "io/h5.h"

typedef struct sj_ckpt {
    sj_h5 f;
    char dst[1100], tmp[1120];
    int failed;      /* a write failed: sj_ckpt_end discards the file */
    char bad[64];    /* the first entry that failed */
} sj_ckpt;

/* Start dst's replacement (dst.tmp). SJ_OK or SJ_ERR_IO. */
int sj_ckpt_begin(sj_ckpt *c, const char *dst, sj_status *st);
/* Close, fsync, rename over dst. SJ_OK, or SJ_ERR_IO naming the first entry that failed (the
 * puts record failures; the temporary file is then removed and dst left as it was). */
int sj_ckpt_end(sj_ckpt *c, sj_status *st);

void sj_ckpt_put(sj_ckpt *c, const char *name, double v);
void sj_ckpt_put_f64(sj_ckpt *c, const char *name, const double *v, size_t n);
void sj_ckpt_put_i32(sj_ckpt *c, const char *name, const int *v, size_t n);
void sj_ckpt_put_u8(sj_ckpt *c, const char *name, const unsigned char *v, size_t n);
void sj_ckpt_put_i64(sj_ckpt *c, const char *name, const long long *v, size_t n);
void sj_ckpt_put_u64(sj_ckpt *c, const char *name, const uint64_t *v, size_t n);

/* v is a whole number in [lo, hi]: the check of every integer read back from a checkpoint, made
 * before any cast (a damaged checkpoint may hold anything; NaN fails). */
static inline int sj_ckpt_whole(double v, double lo, double hi)
{
    return v >= lo && v <= hi && v == __builtin_floor(v);
}

/* Reading: sj_ckpt_open fills c->f (read-only; SJ_ERR_INPUT if it does not open); every getter
 * returns SJ_OK, or SJ_ERR_INPUT when the entry is missing or its length is not n (the caller
 * names the entry in its message); sj_ckpt_len is an array's length, -1 when it is missing. */
int sj_ckpt_open(sj_ckpt *c, const char *path, sj_status *st);
void sj_ckpt_close(sj_ckpt *c);
int sj_ckpt_get(sj_ckpt *c, const char *name, double *v);
long long sj_ckpt_len(sj_ckpt *c, const char *name);
int sj_ckpt_get_f64(sj_ckpt *c, const char *name, double *v, size_t n);
int sj_ckpt_get_i32(sj_ckpt *c, const char *name, int *v, size_t n);
int sj_ckpt_get_u8(sj_ckpt *c, const char *name, unsigned char *v, size_t n);
int sj_ckpt_get_i64(sj_ckpt *c, const char *name, long long *v, size_t n);
int sj_ckpt_get_u64(sj_ckpt *c, const char *name, uint64_t *v, size_t n);

#endif
