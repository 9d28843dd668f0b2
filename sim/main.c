/* shearjam command line:
 *   shearjam run CONFIG.ini [--set key=value]...     DEM run (protocol of the config)
 *   shearjam run --restart FILE.h5 [--set key=value]...
 *   shearjam model CONFIG.ini [--set key=value]...   Darcy–Reynolds continuum model
 *   shearjam --help | help                           keys of the parameter table
 * Exit status: 0 success, 2 bad input (nothing written), 3 numerical failure, 4 I/O, 5 memory,
 * 130 / 143 stopped by SIGINT / SIGTERM after a checkpoint (the message names the restart).
 */
#include <malloc.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "continuum/model.h"
#include "io/params.h"
#include "sim/run.h"
#include "sim/sim.h"

static void usage(FILE *out)
{
    fprintf(out,
            "usage: shearjam run CONFIG.ini [--set key=value]...\n"
            "       shearjam run --restart FILE.h5 [--set key=value]...\n"
            "       shearjam model CONFIG.ini [--set key=value]... [--sweep H|J_f]\n"
            "       shearjam --help\n"
            "Units: length a (small radius), force F_u, time t0 = 6 pi eta0 a^2 / F_u;\n"
            "P_rep = f_rep / (6 pi a), P_hat = P / P_rep, J = eta0 gdot a / P (docs/physics.md).\n"
            "Keys (section, default, range, unit, meaning); --set takes key=value or section.key=value:\n");
    sj_params_help(out);
}

static int cmd_run(int argc, char **argv)
{
    sj_status st = SJ_STATUS_INIT;
    const char *config = NULL, *restart = NULL;
    char **sets = calloc((size_t)argc, sizeof(char *));
    int nsets = 0, abort_ck = 0;
    for (int k = 2; k < argc; k++) {
        if (strcmp(argv[k], "--set") == 0 && k + 1 < argc) sets[nsets++] = argv[++k];
        else if (strncmp(argv[k], "--set=", 6) == 0) sets[nsets++] = argv[k] + 6;
        else if (strcmp(argv[k], "--restart") == 0 && k + 1 < argc) restart = argv[++k];
        else if (strcmp(argv[k], "--abort-after-checkpoint") == 0) abort_ck = 1;
        else if (strncmp(argv[k], "--abort-after-checkpoint=", 25) == 0 && atoi(argv[k] + 25) > 0)
            abort_ck = atoi(argv[k] + 25);
        else if (argv[k][0] != '-' && !config) config = argv[k];
        else {
            fprintf(stderr, "shearjam: unknown or incomplete argument '%s' (see shearjam --help)\n", argv[k]);
            free(sets);
            return 2;
        }
    }
    if (!config && !restart) {
        fprintf(stderr, "shearjam run: missing CONFIG.ini (see shearjam --help)\n");
        free(sets);
        return 2;
    }
    char cmdline[2048] = "";
    for (int k = 0; k < argc; k++) {
        size_t l = strlen(cmdline);
        snprintf(cmdline + l, sizeof cmdline - l, "%s%s", k ? " " : "", argv[k]);
    }
    sj_params prm;
    sj_params_defaults(&prm);
    int rc = 0;
    if (!restart) {
        rc = sj_params_load_ini(&prm, config, &st);
        for (int k = 0; !rc && k < nsets; k++) rc = sj_params_set(&prm, sets[k], &st);
        if (!rc) rc = sj_params_check(&prm, &st);
        if (rc) {
            sj_status_print(stderr, &st);
            free(sets);
            return sj_exit_status(rc);
        }
    }
    sj_run_opts o = {cmdline, restart, abort_ck, 0};
    rc = sj_run(&prm, &o, restart ? sets : NULL, restart ? nsets : 0, &st);
    free(sets);
    if (rc == SJ_STOP_ABORTED) {
        fprintf(stderr, "shearjam: stopped after checkpoint %d (--abort-after-checkpoint)\n", abort_ck);
        return 0;
    }
    if (rc == SJ_STOP_SIGNAL) { /* 128 + signal: 130 SIGINT, 143 SIGTERM */
        sj_status_print(stderr, &st);
        return 128 + sj_run_signal();
    }
    if (rc) sj_status_print(stderr, &st);
    return sj_exit_status(rc);
}

int main(int argc, char **argv)
{
    /* OpenBLAS (used by CHOLMOD's supernodal factorisation) starts its own thread pool when the
     * library loads, beside our OpenMP threads: unless the user chose, run it single-threaded.
     * The variable is read at load time, so the process re-executes itself once with it set. */
    if (!getenv("OPENBLAS_NUM_THREADS")) {
        setenv("OPENBLAS_NUM_THREADS", "1", 1);
        execv("/proc/self/exe", argv);
        /* exec failed (no /proc): carry on with OpenBLAS's default */
    }
    /* CHOLMOD allocates and frees its factor workspace every step: keep freed memory in the
     * process instead of returning it to the kernel (brk/munmap + page faults were ~15 % of a
     * step at N = 300) */
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "help") == 0 || strcmp(argv[1], "-h") == 0) {
        usage(stdout);
        return 0;
    }
    if (strcmp(argv[1], "--help-markdown") == 0) {
        sj_params_markdown(stdout);
        return 0;
    }
    if (strcmp(argv[1], "run") == 0) return cmd_run(argc, argv);
    if (strcmp(argv[1], "model") == 0) return sj_model_main(argc - 1, argv + 1);
    fprintf(stderr, "shearjam: unknown command '%s' (expected run, model or --help)\n", argv[1]);
    return 2;
}
