/* Tests of the one status type (core/status.h): where a failure is recorded, context in front,
 * a NULL status, truncation, the exit statuses main gives, the printed line; and that failures
 * of different layers arrive with their own file and line. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/status.h"
#include "io/h5.h"
#include "io/params.h"
#include "solver/pcg.h"

static void test_fail_records_where(void **state)
{
    (void)state;
    sj_status st = SJ_STATUS_INIT;
    assert_int_equal(st.code, SJ_OK);
    const int line = __LINE__ + 1;
    int rc = sj_fail(&st, SJ_ERR_NUMERIC, "block %d of %d", 3, 7);
    assert_int_equal(rc, SJ_ERR_NUMERIC);
    assert_int_equal(st.code, SJ_ERR_NUMERIC);
    assert_string_equal(st.msg, "block 3 of 7");
    assert_non_null(strstr(st.file, "tests/test_status.c"));
    assert_int_equal(st.line, line);
    /* context in front, the code kept */
    assert_int_equal(sj_status_wrap(&st, SJ_ERR_NUMERIC, "step %d", 12), SJ_ERR_NUMERIC);
    assert_string_equal(st.msg, "step 12: block 3 of 7");
    sj_status_clear(&st);
    assert_int_equal(st.code, SJ_OK);
    assert_string_equal(st.msg, "");
    /* a NULL status: the code only */
    assert_int_equal(sj_fail(NULL, SJ_ERR_IO, "x"), SJ_ERR_IO);
    assert_int_equal(sj_status_wrap(NULL, SJ_ERR_IO, "y"), SJ_ERR_IO);
    sj_status_clear(NULL);
}

static void test_truncation(void **state)
{
    (void)state;
    sj_status st = SJ_STATUS_INIT;
    char big[2000];
    memset(big, 'a', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    sj_fail(&st, SJ_ERR_INPUT, "%s", big);
    assert_int_equal(strlen(st.msg), sizeof st.msg - 1);
    sj_status_wrap(&st, st.code, "%s", big); /* the context alone fills the buffer */
    assert_int_equal(strlen(st.msg), sizeof st.msg - 1);
    sj_fail(&st, SJ_ERR_INPUT, "short");
    sj_status_wrap(&st, st.code, "%.*s", 505, big); /* "aaa...: sh", cut to the buffer */
    assert_int_equal(strlen(st.msg), sizeof st.msg - 1);
    assert_int_equal(strncmp(st.msg + 505, ": sh", 4), 0);
}

static void test_exit_status(void **state)
{
    (void)state;
    assert_int_equal(sj_exit_status(SJ_OK), 0);
    assert_int_equal(sj_exit_status(SJ_STOPPED), 0);
    assert_int_equal(sj_exit_status(SJ_STOP_ABORTED), 0);
    assert_int_equal(sj_exit_status(SJ_ERR_INPUT), 2);
    assert_int_equal(sj_exit_status(SJ_ERR_NUMERIC), 3);
    assert_int_equal(sj_exit_status(SJ_ERR_IO), 4);
    assert_int_equal(sj_exit_status(SJ_ERR_NOMEM), 5);
    assert_int_equal(sj_exit_status(SJ_ERR_LIMIT), 6);
    assert_string_equal(sj_code_name(SJ_ERR_NUMERIC), "numeric");
    assert_string_equal(sj_code_name(999), "unknown");
}

/* The printed line: bad input as the message alone, any other failure with its kind and place. */
static void test_print(void **state)
{
    (void)state;
    char buf[1024];
    sj_status st = SJ_STATUS_INIT;
    FILE *f = tmpfile();
    assert_non_null(f);
    sj_fail(&st, SJ_ERR_INPUT, "key 'H' = -1 is out of range");
    sj_status_print(f, &st);
    const int line = __LINE__ + 1;
    sj_fail(&st, SJ_ERR_NUMERIC, "not positive definite");
    sj_status_print(f, &st);
    rewind(f);
    assert_non_null(fgets(buf, sizeof buf, f));
    assert_string_equal(buf, "shearjam: key 'H' = -1 is out of range\n");
    assert_non_null(fgets(buf, sizeof buf, f));
    char want[256];
    snprintf(want, sizeof want, "shearjam: not positive definite [numeric error at %s:%d]\n",
             st.file, line);
    assert_string_equal(buf, want);
    fclose(f);
}

/* Failures of three layers (parameters, HDF5 reader, preconditioner) come back through the one
 * type, each from its own module. */
static void test_layers(void **state)
{
    (void)state;
    sj_status st = SJ_STATUS_INIT;
    sj_params p;
    sj_params_defaults(&p);
    assert_int_equal(sj_params_set(&p, "H=-3", &st), SJ_ERR_INPUT);
    assert_non_null(strstr(st.msg, "'H'"));
    assert_non_null(strstr(st.file, "io/params.c"));
    sj_h5 f;
    assert_int_equal(sj_h5_open_ro(&f, "/nonexistent/none.h5", &st), SJ_ERR_INPUT);
    assert_non_null(strstr(st.msg, "/nonexistent/none.h5"));
    assert_non_null(strstr(st.file, "io/h5.c"));
    sj_bjacobi3 *P = sj_bjacobi3_alloc(1, 0);
    double B[9] = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
    assert_int_equal(sj_bjacobi3_build(P, B, 0.0, &st), SJ_ERR_NUMERIC);
    assert_non_null(strstr(st.file, "solver/pcg.c"));
    sj_bjacobi3_free(&P);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fail_records_where),
        cmocka_unit_test(test_truncation),
        cmocka_unit_test(test_exit_status),
        cmocka_unit_test(test_print),
        cmocka_unit_test(test_layers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
