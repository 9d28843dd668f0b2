/* Replay of the fuzz corpus (every file of fuzz/corpus/HARNESS/, README "Fuzzing"): every stored input runs
 * through its harness (fuzz/fuzz_*.c, the same code libFuzzer drives) without a crash; under
 * `make test SAN=1` also without an ASan / UBSan report. The corpus holds the seeds and the
 * inputs the fuzzing runs found interesting, crashes that were fixed included. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fuzz/fuzz_ini.c"
#include "fuzz/fuzz_init.c"
#include "fuzz/fuzz_restart.c"

/* Run every file of fuzz/corpus/name through fn; returns the number of files run. */
static int replay(const char *name, int (*fn)(const uint8_t *, size_t))
{
    char dir[256];
    snprintf(dir, sizeof dir, "fuzz/corpus/%s", name);
    DIR *d = opendir(dir);
    if (!d) fail_msg("%s: missing corpus directory", dir);
    struct dirent *e;
    int n = 0;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.') continue;
        char p[600];
        snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
        FILE *f = fopen(p, "rb");
        if (!f) continue;
        fseek(f, 0, SEEK_END);
        long len = ftell(f);
        fseek(f, 0, SEEK_SET);
        uint8_t *buf = malloc((size_t)len + 1);
        size_t got = buf ? fread(buf, 1, (size_t)len, f) : 0;
        fclose(f);
        if (!buf || got != (size_t)len) fail_msg("%s: cannot read", p);
        assert_int_equal(fn(buf, (size_t)len), 0);
        free(buf);
        n++;
    }
    closedir(d);
    return n;
}

static void setup_scratch(void)
{
    mkdir("build", 0755);
    mkdir("build/testout", 0755);
    mkdir("build/testout/fuzz", 0755);
    setenv("SJ_FUZZ_DIR", "build/testout/fuzz", 1);
}

static void test_corpus_ini(void **state)
{
    (void)state;
    setup_scratch();
    assert_true(replay("ini", sj_fuzz_ini) >= 5);
}

static void test_corpus_init(void **state)
{
    (void)state;
    setup_scratch();
    assert_true(replay("init", sj_fuzz_init) >= 4);
}

static void test_corpus_restart(void **state)
{
    (void)state;
    setup_scratch();
    assert_true(replay("restart", sj_fuzz_restart) >= 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corpus_ini),
        cmocka_unit_test(test_corpus_init),
        cmocka_unit_test(test_corpus_restart),
    };
    return cmocka_run_group_tests_name("fuzz corpus", tests, NULL, NULL);
}
