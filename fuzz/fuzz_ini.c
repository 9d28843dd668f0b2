/* Fuzz harness: the configuration reader. The input is a config file for sj_params_load_ini
 * (inih + the parameter table, io/params.c); a loaded file is then checked (sj_params_check), and
 * every line of the input is also given to sj_params_set as a --set assignment. Nothing may
 * crash, leak or trip a sanitizer; errors are the expected outcome of most inputs. */
#include <stdint.h>
#include <string.h>

#include "fuzz/fuzz_common.h"
#include "io/params.h"

int sj_fuzz_ini(const uint8_t *data, size_t size)
{
    char path[512];
    sj_status st = SJ_STATUS_INIT;
    if (sj_fuzz_write(path, sizeof path, "ini", data, size)) return 0;
    sj_params p;
    sj_params_defaults(&p);
    if (sj_params_load_ini(&p, path, &st) == 0) sj_params_check(&p, &st);
    unlink(path);
    /* the --set path: one assignment per line (at most 4 KiB each) */
    char line[4096];
    size_t k = 0;
    while (k < size) {
        size_t e = k;
        while (e < size && data[e] != '\n' && e - k < sizeof line - 1) e++;
        memcpy(line, data + k, e - k);
        line[e - k] = '\0';
        sj_params_defaults(&p);
        sj_params_set(&p, line, &st);
        k = e + 1;
    }
    return 0;
}

#ifdef SJ_LIBFUZZER
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return sj_fuzz_ini(data, size); }
#endif
