#include "core/status.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

int sj_fail_at(sj_status *st, int code, const char *file, int line, const char *fmt, ...)
{
    if (!st) return code;
    st->code = code;
    st->file = file;
    st->line = line;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(st->msg, sizeof st->msg, fmt, ap);
    va_end(ap);
    return code;
}

int sj_status_wrap(sj_status *st, int code, const char *fmt, ...)
{
    if (!st) return code;
    char old[sizeof st->msg];
    memcpy(old, st->msg, sizeof old);
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(st->msg, sizeof st->msg, fmt, ap);
    va_end(ap);
    size_t at = n < 0 ? 0 : (size_t)n < sizeof st->msg ? (size_t)n : sizeof st->msg - 1;
    /* "context: old message", cut to the buffer */
    for (size_t k = 0; at + 1 < sizeof st->msg && k < 2; k++) st->msg[at++] = ": "[k];
    for (size_t k = 0; at + 1 < sizeof st->msg && old[k]; k++) st->msg[at++] = old[k];
    st->msg[at] = '\0';
    return code;
}

void sj_status_clear(sj_status *st)
{
    if (!st) return;
    st->code = SJ_OK;
    st->file = "";
    st->line = 0;
    st->msg[0] = '\0';
}

void sj_status_print(FILE *out, const sj_status *st)
{
    if (st->code == SJ_ERR_INPUT || st->code == SJ_STOP_SIGNAL || !st->file || !st->file[0])
        fprintf(out, "shearjam: %s\n", st->msg);
    else
        fprintf(out, "shearjam: %s [%s error at %s:%d]\n", st->msg, sj_code_name(st->code),
                st->file, st->line);
}

const char *sj_code_name(int code)
{
    switch (code) {
    case SJ_OK: return "ok";
    case SJ_STOPPED: return "stopped";
    case SJ_ERR_INPUT: return "input";
    case SJ_ERR_NUMERIC: return "numeric";
    case SJ_ERR_IO: return "io";
    case SJ_ERR_NOMEM: return "out of memory";
    case SJ_ERR_LIMIT: return "limit";
    case SJ_STOP_ABORTED: return "aborted after checkpoint";
    case SJ_STOP_SIGNAL: return "signal";
    default: return "unknown";
    }
}

int sj_exit_status(int code)
{
    if (code == SJ_OK || code == SJ_STOPPED || code == SJ_STOP_ABORTED) return 0;
    if (code >= SJ_ERR_INPUT && code <= SJ_ERR_LIMIT) return code;
    return 1;
}
