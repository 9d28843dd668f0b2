/* The one status type of the library (docs/style.md practice 6; docs/numerics.md "Errors").
 *
 *   int f(..., sj_status *st)      every library function that can fail returns an sj_code:
 *                                  SJ_OK (0) or an SJ_ERR_* / SJ_STOP_*; on failure it fills *st
 *        |                         with the code, the file and line that detected it and a
 *        v                         one-line message (st may be NULL: the caller wants the code)
 *   caller: if ((rc = f(..., st))) return rc;                         pass it up unchanged
 *           if ((rc = f(..., st))) return sj_status_wrap(st, rc, "ctx");  or with context in front
 *   main:   prints "shearjam: <msg>" and exits with sj_exit_status(code)
 *
 * Library code never prints errors and never exits. Solver outcomes that the caller decides
 * on (PCG's sj_pcg_reason, the continuum model's sj_model_status, the fallback reason SJ_FB_*)
 * are results, not statuses. Functions that return a handle, an index or a count keep their
 * value with -1 (HDF5 hid_t < 0) for "none"; they are not statuses either.
 */
#ifndef SJ_STATUS_H
#define SJ_STATUS_H
#include <stdio.h>

typedef enum {
    SJ_OK = 0,
    SJ_STOPPED = 1,      /* not an error: an observer asked to stop (sj_sim_step) */
    SJ_ERR_INPUT = 2,    /* bad input: a key, a file, an argument, a state that does not fit */
    SJ_ERR_NUMERIC = 3,  /* numerical failure: not positive definite, NaN, runaway overlap */
    SJ_ERR_IO = 4,       /* a file could not be created, written, synced, renamed or read */
    SJ_ERR_NOMEM = 5,    /* out of memory */
    SJ_ERR_LIMIT = 6,    /* a fixed capacity exceeded (e.g. the operator's radius classes) */
    SJ_STOP_ABORTED = 10, /* stopped on purpose after a checkpoint (--abort-after-checkpoint) */
    SJ_STOP_SIGNAL = 11   /* stopped by SIGINT / SIGTERM after writing a checkpoint */
} sj_code;

typedef struct sj_status {
    int code;          /* an sj_code; SJ_OK: nothing recorded */
    const char *file;  /* source file and line that detected the failure */
    int line;
    char msg[512];     /* one line, no trailing newline */
} sj_status;

#define SJ_STATUS_INIT {SJ_OK, "", 0, ""}

/* Record a failure: code, where and a printf-style message. Returns code (so that
 * `return sj_fail(st, SJ_ERR_INPUT, "...")` reads as one statement). st may be NULL. */
#define sj_fail(st, code, ...) sj_fail_at((st), (code), __FILE__, __LINE__, __VA_ARGS__)
int sj_fail_at(sj_status *st, int code, const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));

/* Put context in front of the recorded message ("ctx: message"). Returns code (the failure being
 * passed up: also when st is NULL). */
int sj_status_wrap(sj_status *st, int code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Forget a recorded failure (an outcome the caller handled, e.g. a fallback). */
void sj_status_clear(sj_status *st);

/* The one line main prints for a failed status: "shearjam: MESSAGE", and for a failure that is
 * not bad input its kind and where it was detected, "[numeric error at sim/sim.c:712]" (for bug
 * reports). For main() and the command entry points only: library code never prints. */
void sj_status_print(FILE *out, const sj_status *st);

/* "input", "numeric", "io", "out of memory", ... */
const char *sj_code_name(int code);

/* The process exit status main gives for a code: SJ_OK/SJ_STOP_ABORTED 0, SJ_ERR_* its value
 * (2 bad input, 3 numerical, 4 I/O, 5 out of memory, 6 limit), SJ_STOP_SIGNAL 128 + signal is
 * main's business. */
int sj_exit_status(int code);

#endif
