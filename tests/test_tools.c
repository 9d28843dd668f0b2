/* The python tools: layout checker and plotters on synthetic files of every kind (walls
 * transient, Lees–Edwards steady, model, walls solve), including 42 deliberately broken files the
 * checker must reject (tools/h5schema.py smoke). Run from the repository root. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdlib.h>

static void test_tools_smoke(void **st)
{
    (void)st;
    assert_int_equal(system("mkdir -p build/testout/tools && /usr/bin/python3 tools/h5schema.py smoke "
                            "build/testout/tools > build/testout/tools/smoke.log 2>&1"), 0);
}

/* real model files (transient and sweep) pass the layout checker */
static void test_model_files_layout(void **st)
{
    (void)st;
    assert_int_equal(system("mkdir -p build/testout/tools && "
                            "build/shearjam model configs/model_fig2.ini --set output=build/testout/tools/m2.h5 "
                            "--set strain_end=0.5 >/dev/null 2>&1 && "
                            "/usr/bin/python3 tools/check_h5.py build/testout/tools/m2.h5 >/dev/null"), 0);
    assert_int_equal(system("build/shearjam model configs/model_fig3.ini --sweep H --set sweep_H=25,100 "
                            "--set output=build/testout/tools/sw.h5 >/dev/null 2>&1 && "
                            "/usr/bin/python3 tools/check_h5.py build/testout/tools/sw.h5 >/dev/null"), 0);
}

/* real mode = solve files (walls from the packing generator, and Lees–Edwards) pass the checker */
static void test_solve_files_layout(void **st)
{
    (void)st;
    assert_int_equal(system("mkdir -p build/testout/tools && "
                            "build/shearjam run configs/demo.ini --set mode=solve --set progress=0 "
                            "--set output=build/testout/tools/solve_w.h5 >/dev/null 2>&1 && "
                            "/usr/bin/python3 tools/check_h5.py build/testout/tools/solve_w.h5 >/dev/null"), 0);
    assert_int_equal(system("build/shearjam run configs/demo.ini --set mode=solve --set progress=0 "
                            "--set geometry=lees_edwards --set n_particles=200 --set solver=pcg "
                            "--set output=build/testout/tools/solve_le.h5 >/dev/null 2>&1 && "
                            "/usr/bin/python3 tools/check_h5.py build/testout/tools/solve_le.h5 >/dev/null"), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_tools_smoke),
                                       cmocka_unit_test(test_model_files_layout),
                                       cmocka_unit_test(test_solve_files_layout)};
    return cmocka_run_group_tests_name("tools", tests, NULL, NULL);
}
