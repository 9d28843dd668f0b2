/* Parameter table, INI loading, --set overrides, checks, --help, HDF5 echo.
 *
 *   io/params.def  --X-macros-->  struct sj_params  (one field per row)
 *                                 sj_params_defaults()      defaults
 *                                 sj_params_load_ini()      inih, [section] key = value
 *                                 sj_params_set()           one "key=value" (--set)
 *                                 sj_params_help()          --help listing
 *                                 sj_params_foreach()       visitor (HDF5 echo, README table)
 */
#ifndef SJ_PARAMS_H
#define SJ_PARAMS_H
#include <stdio.h>

#include "core/status.h"

#define SJ_STR_MAX 256

typedef struct sj_params {
#define SJ_D(sec, key, def, lo, hi, bnd, unit, help) double key;
#define SJ_I(sec, key, def, lo, hi, unit, help) int key;
#define SJ_S(sec, key, def, choices, help) char key[SJ_STR_MAX];
#include "io/params.def"
#undef SJ_D
#undef SJ_I
#undef SJ_S
} sj_params;

typedef enum { SJ_PT_DOUBLE, SJ_PT_INT, SJ_PT_STRING } sj_ptype;

/* One row of the table, as data (for visitors). */
typedef struct sj_param_info {
    const char *section, *key, *unit, *help, *choices, *bounds, *def_text;
    sj_ptype type;
    double lo, hi;
    size_t offset;
} sj_param_info;

/* Fill p with the table defaults. */
void sj_params_defaults(sj_params *p);

/* Load an INI file into p (on top of what p holds). Returns 0, or 2 with a one-line message in
 * err (naming the file, line and key) for a missing file, unknown section/key, malformed or
 * out-of-range value. */
int sj_params_load_ini(sj_params *p, const char *path, sj_status *st);

/* Apply one "key=value" or "section.key=value" override. Returns 0 or 2 (message in err). */
int sj_params_set(sj_params *p, const char *assignment, sj_status *st);

/* Cross-parameter checks after all values are in. Returns 0 or 2 (message in err). */
int sj_params_check(const sj_params *p, sj_status *st);

/* Print the --help table of all keys. */
void sj_params_help(FILE *out);

/* Print the table as a Markdown table (README config keys). */
void sj_params_markdown(FILE *out);

/* Number of rows and row k of the table. */
int sj_params_count(void);
const sj_param_info *sj_params_row(int k);

/* Value of row k of p as text (for the HDF5 echo and provenance). */
void sj_params_value_text(const sj_params *p, const sj_param_info *row, char *buf, size_t len);

#endif
