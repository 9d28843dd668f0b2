/* HDF5 writer: files, groups with intermediates, attributes with units, fixed datasets, and
 * H5MD-style appendable series ({step, time, value} groups, value of shape [n, dims...]).
 *
 *   /h5md                 H5MD 1.1 metadata (written by sj_h5_create)
 *   /parameters           every row of the parameter table as an attribute (sj_h5_write_params)
 *   /provenance           git hash, compiler, flags, host, date, command line
 *   /particles/all/...    particle snapshots (sim/output.c)
 *   /observables/...      time series and profiles
 * Library code: returns an sj_code (core/status.h) and never exits. File-level calls take an
 * sj_status for the message; the attribute writers over an open handle return SJ_ERR_IO only
 * (the caller knows the file).
 */
#ifndef SJ_H5_H
#define SJ_H5_H
#include <hdf5.h>
#include <stddef.h>

#include "core/status.h"
#include "io/params.h"

typedef struct sj_h5 {
    hid_t file;
    char path[1024];
} sj_h5;

typedef struct sj_h5_series {
    hid_t value, step, time;
    int rank;          /* rank of value = 1 + number of extra dims */
    hsize_t dims[4];   /* dims[0] = number of entries written */
} sj_h5_series;

/* Create (truncate) path with the /h5md metadata. */
int sj_h5_create(sj_h5 *f, const char *path, sj_status *st);
/* The /h5md metadata of an open file (sj_h5_create writes it). */
int sj_h5_h5md(sj_h5 *f, sj_status *st);
void sj_h5_close(sj_h5 *f);

/* Open group at path, creating it and its parents; caller closes with H5Gclose. A negative
 * handle on failure (HDF5's convention for handles). */
hid_t sj_h5_group(sj_h5 *f, const char *path);

int sj_h5_attr_str(hid_t loc, const char *name, const char *v);
/* An array of n strings (variable length), e.g. H5MD's box boundary. */
int sj_h5_attr_strs(hid_t loc, const char *name, const char *const *v, size_t n);
int sj_h5_attr_double(hid_t loc, const char *name, double v);
int sj_h5_attr_int(hid_t loc, const char *name, long long v);
int sj_h5_attr_doubles(hid_t loc, const char *name, const double *v, size_t n);

/* Create dataset path of the open file (or group) with the given type, space and creation
 * properties (a virtual layout, chunking), parents created and an existing one replaced;
 * caller closes. A negative handle on failure. */
hid_t sj_h5_create_dataset(hid_t file, const char *path, hid_t type, hid_t space, hid_t dcpl);

/* A fixed dataset of any HDF5 type at path (parents created; an existing one replaced), with
 * attribute "unit" when unit is non-empty: sj_h5_create_typed leaves it unwritten and returns it
 * open (caller closes), sj_h5_write_typed writes v (rank 1..4; nothing for zero elements). */
hid_t sj_h5_create_typed(sj_h5 *f, const char *path, hid_t type, int rank, const hsize_t *dims,
                         const char *unit);
int sj_h5_write_typed(sj_h5 *f, const char *path, hid_t type, int rank, const hsize_t *dims,
                      const void *v, const char *unit, sj_status *st);
/* Write a fixed double dataset (rank 1..4) at path (parents created) with attribute "unit". */
int sj_h5_write_array(sj_h5 *f, const char *path, const double *v, int rank, const hsize_t *dims,
                      const char *unit, sj_status *st);
int sj_h5_write_int_array(sj_h5 *f, const char *path, const int *v, int rank, const hsize_t *dims,
                          sj_status *st);

/* Echo all parameters into /parameters and provenance into /provenance. cmdline may be NULL. */
int sj_h5_write_params(sj_h5 *f, const sj_params *p, const char *cmdline, sj_status *st);
/* Only the /parameters echo (rewritten: a restart's effective parameters). */
int sj_h5_write_param_table(sj_h5 *f, const sj_params *p, sj_status *st);
/* Append /provenance/invocations/NNN (001 the first) with attributes kind ("new", "restart"),
 * command, overrides (the --set of a restart, space-separated), date, git, host. */
int sj_h5_add_invocation(sj_h5 *f, const char *kind, const char *cmdline, const char *overrides,
                         sj_status *st);

/* Appendable series in group path: datasets step (int64), time (unit "t0"), value (double,
 * shape [n, extra...], attribute "unit"). nextra = 0 for a scalar series. */
int sj_h5_series_create(sj_h5 *f, const char *path, int nextra, const hsize_t *extra,
                        const char *unit, sj_h5_series *s, sj_status *st);
/* Append one entry: v holds prod(extra) doubles. */
int sj_h5_series_append(sj_h5_series *s, long long step, double time, const double *v,
                        sj_status *st);
void sj_h5_series_close(sj_h5_series *s);

/* Provenance strings (io/provenance.c). */
const char *sj_prov_git(void);
const char *sj_prov_compiler(void);
const char *sj_prov_flags(void);
void sj_prov_host(char *buf, size_t len);
void sj_prov_date(char *buf, size_t len);

/* ---- reading (restart) ---- */
/* Open read-only (SJ_ERR_INPUT: the file is the user's input). */
int sj_h5_open_ro(sj_h5 *f, const char *path, sj_status *st);
/* Read a whole dataset of exactly n elements as type (sj_h5_read_typed), or as double.
 * Returns SJ_OK or SJ_ERR_INPUT (missing, another size, unreadable: st names file and path). */
int sj_h5_read_typed(sj_h5 *f, const char *path, hid_t type, void *v, size_t n, sj_status *st);
int sj_h5_read_doubles(sj_h5 *f, const char *path, double *v, size_t n, sj_status *st);
/* *n = the number of elements of a dataset; SJ_ERR_INPUT (and *n = -1) if there is none. */
int sj_h5_dataset_size(sj_h5 *f, const char *path, long long *n, sj_status *st);
/* Read attribute name of the object obj into a double / a string of fewer than len bytes. */
int sj_h5_read_attr_double(sj_h5 *f, const char *obj, const char *name, double *v, sj_status *st);
int sj_h5_read_attr_str(sj_h5 *f, const char *obj, const char *name, char *buf, size_t len,
                        sj_status *st);
/* Load every /parameters attribute of the file into p (table order). With missing != NULL, a key
 * the file does not have (written before the key existed) keeps its default and is listed in
 * missing (space-separated, at most len bytes); with missing == NULL it is an error. */
int sj_h5_read_params(sj_h5 *f, sj_params *p, char *missing, size_t len, sj_status *st);

#endif
