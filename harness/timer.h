/* Named wall-clock timers that compile out (docs/style.md practice 9, CoMD performance timers).
 *
 *   SJ_TIMER_START(apply);  ...  SJ_TIMER_STOP(apply);      (only with -DSJ_TIMERS)
 *        |                                 |
 *        +-- name -> id once per call site (cached in a function-local static)
 *   registry: { name, calls, total seconds }[SJ_TIMER_MAX]  -> sj_timer_report(stdout)
 *
 * Without SJ_TIMERS the macros expand to nothing, so instrumented hot paths cost nothing in
 * production builds; the functions below are always compiled (benchmarks call them directly).
 * A call is one START/STOP pair; nested START of a running timer only deepens it (recursion-safe:
 * the outermost pair is timed and counted). The registry is process-global and is meant for
 * serial code: calls made by any thread but thread 0 of a parallel region are ignored.
 * Clock: clock_gettime(CLOCK_MONOTONIC).
 */
#ifndef SJ_TIMER_H
#define SJ_TIMER_H
#include <stdio.h>

#define SJ_TIMER_MAX 128
#define SJ_TIMER_NAME 48

/* sj_wtime -- monotonic wall time in seconds (arbitrary origin). */
double sj_wtime(void);

/* sj_timer_id -- id of the timer called name, registering it on first use. Names longer than
 * SJ_TIMER_NAME - 1 are truncated. Returns -1 when the registry is full. */
int sj_timer_id(const char *name);
/* sj_timer_start_id / sj_timer_stop_id -- start / stop timer id (no-op for id < 0, for an
 * unmatched stop, and off thread 0). */
void sj_timer_start_id(int id);
void sj_timer_stop_id(int id);

/* sj_timer_get -- calls and total seconds of the named timer. Returns SJ_OK, or SJ_ERR_INPUT if
 * it is unknown. */
int sj_timer_get(const char *name, long *calls, double *seconds);
/* sj_timer_reset -- zero every count and total (names stay registered). */
void sj_timer_reset(void);
/* sj_timer_report -- one line per timer with calls > 0: name, calls, total s, mean us/call. */
void sj_timer_report(FILE *f);

#ifdef SJ_TIMERS
#define SJ_TIMER_START(t)                                                                        \
    do {                                                                                         \
        static int sj_timer_site_ = -2;                                                          \
        if (sj_timer_site_ == -2) sj_timer_site_ = sj_timer_id(#t);                              \
        sj_timer_start_id(sj_timer_site_);                                                       \
    } while (0)
#define SJ_TIMER_STOP(t)                                                                         \
    do {                                                                                         \
        static int sj_timer_site_ = -2;                                                          \
        if (sj_timer_site_ == -2) sj_timer_site_ = sj_timer_id(#t);                              \
        sj_timer_stop_id(sj_timer_site_);                                                        \
    } while (0)
#else
#define SJ_TIMER_START(t) ((void)0)
#define SJ_TIMER_STOP(t) ((void)0)
#endif

#endif
