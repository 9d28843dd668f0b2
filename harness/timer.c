/* Named timers (see harness/timer.h). */
#include "harness/timer.h"

#include "core/status.h"

#include <omp.h>
#include <string.h>
#include <time.h>

typedef struct sj_timer_entry {
    char name[SJ_TIMER_NAME];
    long calls;
    double total, t0;
    int depth;
} sj_timer_entry;

/* The one registry of the process: harness code, not a kernel (docs/style.md practice 3 keeps globals
 * out of kernels; a timer registry is global by nature). */
static sj_timer_entry registry[SJ_TIMER_MAX];
static int n_timers;

double sj_wtime(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int find(const char *name)
{
    for (int i = 0; i < n_timers; i++)
        if (strncmp(registry[i].name, name, SJ_TIMER_NAME - 1) == 0) return i;
    return -1;
}

int sj_timer_id(const char *name)
{
    if (!name) return -1;
    int id = find(name);
    if (id >= 0 || n_timers >= SJ_TIMER_MAX) return id;
    id = n_timers++;
    memset(&registry[id], 0, sizeof registry[id]);
    strncpy(registry[id].name, name, SJ_TIMER_NAME - 1);
    return id;
}

static int usable(int id) { return id >= 0 && id < n_timers && omp_get_thread_num() == 0; }

void sj_timer_start_id(int id)
{
    if (!usable(id)) return;
    sj_timer_entry *e = &registry[id];
    if (e->depth++ == 0) e->t0 = sj_wtime();
}

void sj_timer_stop_id(int id)
{
    if (!usable(id)) return;
    sj_timer_entry *e = &registry[id];
    if (e->depth == 0) return;
    if (--e->depth == 0) {
        e->total += sj_wtime() - e->t0;
        e->calls++;
    }
}

int sj_timer_get(const char *name, long *calls, double *seconds)
{
    int id = name ? find(name) : -1;
    if (id < 0) return SJ_ERR_INPUT;
    if (calls) *calls = registry[id].calls;
    if (seconds) *seconds = registry[id].total;
    return SJ_OK;
}

void sj_timer_reset(void)
{
    for (int i = 0; i < n_timers; i++) {
        registry[i].calls = 0;
        registry[i].total = 0.0;
        registry[i].depth = 0;
    }
}

void sj_timer_report(FILE *f)
{
    fprintf(f, "%-32s %10s %12s %12s\n", "timer", "calls", "total s", "us/call");
    for (int i = 0; i < n_timers; i++) {
        const sj_timer_entry *e = &registry[i];
        if (e->calls == 0) continue;
        fprintf(f, "%-32s %10ld %12.6f %12.3f\n", e->name, e->calls, e->total,
                1e6 * e->total / (double)e->calls);
    }
}
