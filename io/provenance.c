/* Build and run provenance (docs/style.md practice 12). SJ_GIT_HASH and SJ_CFLAGS come from the Makefile. */
#include <stdio.h>
#include <time.h>
#include <unistd.h>

#include "io/h5.h"

#ifndef SJ_GIT_HASH
#define SJ_GIT_HASH "unknown"
#endif
#ifndef SJ_CFLAGS
#define SJ_CFLAGS "unknown"
#endif

const char *sj_prov_git(void) { return SJ_GIT_HASH; }
const char *sj_prov_compiler(void) { return "gcc " __VERSION__; }
const char *sj_prov_flags(void) { return SJ_CFLAGS; }

void sj_prov_host(char *buf, size_t len)
{
    if (gethostname(buf, len) != 0) snprintf(buf, len, "unknown");
    buf[len - 1] = '\0';
}

void sj_prov_date(char *buf, size_t len)
{
    time_t t = time(NULL);
    struct tm tm;
    gmtime_r(&t, &tm);
    strftime(buf, len, "%Y-%m-%dT%H:%M:%SZ", &tm);
}
