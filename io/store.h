/* Crash-safe run file (README "Crash safety and restart", docs/numerics.md "Crash safety").
 *
 * A kill at any instant must leave every file readable and lose at most the work since the last
 * checkpoint. HDF5 updates its metadata in place, so a file that is being written when the process
 * dies can be unreadable as a whole; SWMR avoids that but marks a crashed file "open for writing"
 * until h5clear resets it, and forbids new objects after it starts. This module instead never
 * modifies a published file: every file is written under a temporary name, fsync'd and renamed.
 *
 *   OUT.h5               the published run file, replaced atomically at each commit:
 *                          while running: the static part (parameters, provenance, fixed arrays,
 *                          attributes) + every series as a virtual dataset (HDF5 VDS) over
 *                          the sealed segments; h5py and the HDF5 library read it like any file
 *                          finished: one self-contained file (the series copied in), OUT.h5.d
 *                          removed
 *   OUT.h5.d/NNNNNN.h5   sealed segments: the rows appended between two commits, at the series'
 *                        own paths ({step, time, value} of H5MD)
 *   OUT.h5.d/checkpoint.h5  written by the caller between sj_store_seal and sj_store_publish
 *
 * The static part lives in an in-memory HDF5 file (core driver) that the caller writes with the
 * io/h5.h helpers; its image goes into every published file and into the checkpoint, from which
 * sj_store_resume rebuilds the store. Series rows are buffered in memory until sj_store_seal.
 * Library code: returns an sj_code with the message in an sj_status (core/status.h), never exits.
 */
#ifndef SJ_STORE_H
#define SJ_STORE_H
#include <stddef.h>

#include "io/h5.h"

typedef struct sj_store_series {
    char path[256];
    char unit[32];
    int rank;                /* rank of value: 1 + extra dims */
    hsize_t dims[4];         /* dims[1..] the row shape; dims[0] unused */
    size_t row;              /* doubles per row */
    long long n_sealed;      /* rows in sealed segments */
    long long *bstep;        /* buffered rows (not yet sealed) */
    double *btime, *bvalue;
    long long nbuf, capbuf;
} sj_store_series;

typedef struct sj_store {
    char path[1024];         /* the run file */
    char dir[1100];          /* its segment directory, path + ".d" */
    sj_h5 stat;              /* the static part (in memory) */
    sj_store_series *ser;
    int nser, cap_ser;
    int width;               /* row width of seg_rows: nser, fixed at the first seal (0 before) */
    int nseg;                /* sealed segments */
    long long *seg_rows;     /* [nseg][width]: rows of series k in segment s */
    int capseg;
} sj_store;

/* New run: the segment directory path.d is created (emptied if it exists), the static part gets
 * the /h5md metadata. Nothing is published until the first sj_store_publish. */
int sj_store_create(sj_store *sto, const char *path, sj_status *st);
/* Continue a run from its checkpoint: the static part from image (len bytes, as
 * sj_store_static_image gave), nseg sealed segments with their rows (nseg x width, row-major;
 * the store's width field at the checkpoint).
 * Segments above nseg and temporary files in path.d are removed. The caller then registers the
 * same series in the same order (sj_store_series) and checks sj_store_check_resume. */
int sj_store_resume(sj_store *sto, const char *path, const void *image, size_t len, int nseg,
                    int width, const long long *seg_rows, sj_status *st);
/* After re-registering the series on resume: SJ_OK if they match the checkpoint's count, else
 * SJ_ERR_INPUT. */
int sj_store_check_resume(const sj_store *sto, int nser_ckpt, sj_status *st);
void sj_store_free(sj_store *sto);

/* The static part, for the io/h5.h writers (groups, attributes, fixed arrays). */
sj_h5 *sj_store_static(sj_store *sto);
/* Its file image (malloc'd, caller frees), for the checkpoint. */
int sj_store_static_image(sj_store *sto, void **image, size_t *len, sj_status *st);

/* Register a series at path (nextra <= 3 extra dims; unit of value); *index is its number.
 * SJ_ERR_INPUT after the first seal or on resume beyond the checkpoint's series (the series are
 * fixed once segments exist), SJ_ERR_NOMEM. */
int sj_store_series_add(sj_store *sto, const char *path, int nextra, const hsize_t *extra,
                        const char *unit, int *index, sj_status *st);
/* Buffer one row of series k (v: its row of doubles). SJ_OK or SJ_ERR_NOMEM. */
int sj_store_append(sj_store *sto, int k, long long step, double time, const double *v,
                    sj_status *st);
/* Rows of series k (sealed + buffered). */
long long sj_store_rows(const sj_store *sto, int k);

/* Write the buffered rows as the next segment (nothing when no row is buffered). */
int sj_store_seal(sj_store *sto, sj_status *st);
/* Publish the run file: static part + virtual series over the sealed segments. image, len: the
 * static part's current image if the caller already took it (sj_store_static_image, e.g. for
 * the checkpoint), else NULL, 0. */
int sj_store_publish(sj_store *sto, const void *image, size_t len, sj_status *st);
/* Finish: seal, then write the self-contained run file under a temporary name and open it in
 * *out for the caller's last attributes; sj_store_finish_end closes, publishes it and removes
 * the segment directory. */
int sj_store_finish_begin(sj_store *sto, sj_h5 *out, sj_status *st);
int sj_store_finish_end(sj_store *sto, sj_h5 *out, sj_status *st);

/* The checkpoint's path for run file path: path.d/checkpoint.h5 (the store's directory). */
void sj_store_checkpoint_path(const char *path, char *buf, size_t len);

/* Atomic file helpers (also for the checkpoint): fsync a closed file by path, rename it over
 * dst and fsync dst's directory. SJ_OK or SJ_ERR_IO. */
int sj_file_commit(const char *tmp, const char *dst, sj_status *st);

#endif
