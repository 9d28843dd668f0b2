/* Shared by the fuzz harnesses (fuzz/fuzz_*.c): the loaders under test read files, so each input
 * is written to a scratch file first, in $SJ_FUZZ_DIR (default /tmp), named by the process id so
 * parallel fuzzing jobs do not collide. */
#ifndef SJ_FUZZ_COMMON_H
#define SJ_FUZZ_COMMON_H
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

/* path <- DIR/sj_fuzz_PID.TAG (or DIR/sj_fuzz_PID_TAG/NAME with a directory); data written to
 * it. Returns 0, or -1 when the file cannot be written. */
static inline int sj_fuzz_write(char *path, size_t len, const char *tag, const uint8_t *data,
                                size_t size)
{
    const char *dir = getenv("SJ_FUZZ_DIR");
    snprintf(path, len, "%s/sj_fuzz_%ld.%s", dir && *dir ? dir : "/tmp", (long)getpid(), tag);
    FILE *f = fopen(path, "wb");
    if (!f) return -1;
    size_t w = size ? fwrite(data, 1, size, f) : 0;
    return (fclose(f) == 0 && w == size) ? 0 : -1;
}

/* Every HDF5 object the code under test opened must be closed again: a handle left open is a
 * leak (LeakSanitizer sees it only as memory inside libhdf5) and, on a long run, a file that
 * stays open. Aborts naming the counts. */
#include <hdf5.h>
static inline void sj_fuzz_no_open_hdf5(const char *harness)
{
    ssize_t nf = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_FILE);
    ssize_t na = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL);
    if (na > 0) {
        fprintf(stderr, "%s: %zd HDF5 objects left open (%zd files)\n", harness, na, nf);
        abort();
    }
}

#endif
