/* Benchmark report: a printed table and machine-readable JSON lines (docs/style.md practices 10, 12).
 *
 *   sj_report_new("op_apply", 3, {"N", "us", "GB/s"})
 *   sj_report_row(r, "lean N=2000", {2000, 20.1, 9.5}, "VALID")     (status: VALID / INVALID)
 *   sj_report_print(r, stdout)                 aligned table, machine header first
 *   sj_report_append_json(r, "out/bench.jsonl") one JSON object per row, appended:
 *     {"bench":..,"label":..,"status":..,"values":{"N":2000,"us":20.1,"GB/s":9.5},
 *      "host":..,"cpu":..,"ncpu":..,"threads":..,"compiler":..,"flags":..,"git":..,"date":..}
 * Provenance comes from io/h5.h's sj_prov_* (git hash and flags baked in by the Makefile), the
 * CPU model from /proc/cpuinfo ("model name"), threads from omp_get_max_threads(). Non-finite
 * values are written as JSON null.
 */
#ifndef SJ_REPORT_H
#define SJ_REPORT_H
#include <stdio.h>

#include "core/status.h"

typedef struct sj_machine {
    char host[128];
    char cpu[128];
    char compiler[128];
    char flags[256];
    char git[64];
    char date[32];
    int ncpu;    /* online CPUs */
    int threads; /* omp_get_max_threads() */
} sj_machine;

/* sj_report_machine -- fill m for this process ("unknown" where a field cannot be read). */
void sj_report_machine(sj_machine *m);

typedef struct sj_report sj_report;

/* sj_report_new -- a report named bench with ncols numeric columns (names copied, at most 31
 * characters each). NULL on bad arguments or out of memory. Free with sj_report_free. */
sj_report *sj_report_new(const char *bench, int ncols, const char *const *cols);
void sj_report_free(sj_report **r);

/* sj_report_row -- add a row: label (<= 63 chars), ncols values, status (NULL: ""). SJ_OK, or
 * SJ_ERR_INPUT / SJ_ERR_NOMEM (st). */
int sj_report_row(sj_report *r, const char *label, const double *vals, const char *status,
                  sj_status *st);

/* sj_report_print -- the table with a machine header line. */
void sj_report_print(const sj_report *r, FILE *f);

/* sj_report_append_json -- append one JSON line per row to path (created if absent).
 * Returns SJ_OK, or SJ_ERR_IO (st) if the file cannot be written. */
int sj_report_append_json(const sj_report *r, const char *path, sj_status *st);

#endif
