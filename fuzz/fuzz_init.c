/* Fuzz harness: the configuration reader of system.init (sim/init_file.c), text and HDF5 alike
 * (H5Fis_hdf5 decides, as in a run). The first input byte picks the geometry (bit 0: walls or
 * lees_edwards) and the HDF5 frame (bits 1-2: init_frame -1, 0, 1, -2); the rest is the file. A
 * configuration that loads is set up completely (pair list included) and released. */
#include <stdint.h>
#include <string.h>

#include "fuzz/fuzz_common.h"
#include "io/params.h"
#include "sim/init_file.h"
#include "sim/sim.h"

int sj_fuzz_init(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    char path[200];
    sj_status st = SJ_STATUS_INIT;
    if (sj_fuzz_write(path, sizeof path, "init", data + 1, size - 1)) return 0;
    sj_params p;
    sj_params_defaults(&p);
    snprintf(p.geometry, sizeof p.geometry, "%s", (data[0] & 1) ? "walls" : "lees_edwards");
    snprintf(p.mode, sizeof p.mode, "%s", (data[0] & 1) ? "transient" : "steady");
    const int frames[4] = {-1, 0, 1, -2};
    p.init_frame = frames[(data[0] >> 1) & 3];
    snprintf(p.init, sizeof p.init, "%s", path);
    sj_sim s;
    sj_sim_init_from_file(&s, &p, &st);
    sj_sim_free(&s);
    unlink(path);
    sj_fuzz_no_open_hdf5("fuzz_init");
    return 0;
}

#ifdef SJ_LIBFUZZER
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) { return sj_fuzz_init(data, size); }
#endif
