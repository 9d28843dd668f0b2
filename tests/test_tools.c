/* The python tools: layout checker and plotters on synthetic files of every kind (walls
 * transient, Lees–Edwards steady, model, walls solve), including 42 deliberately broken files the
 * checker must reject (tools/h5schema.py smoke); the MDAnalysis view (tools/check_mdanalysis.py);
 * the LF_DEM export and its round trip through system.init (tools/to_lfdem.py); job lists; the
 * gamma0 calibration recovering a known gamma0 (tools/calibrate_gamma0.py --selftest); the
 * flow-rule fits and their bootstrap file (tools/plot_steady.py --selftest); the P_b(0+)
 * estimator on runs cut before and after their peak (tools/pb_early.py --selftest); gamma0,
 * its J law and the drag read off the model's own transients (tools/gamma0_local.py --selftest);
 * one region of a layer beside boxes (tools/layer_region.py --selftest).
 * Run from the repository root. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/wait.h>

static void test_tools_smoke(void **state)
{
    (void)state;
    assert_int_equal(system("mkdir -p build/testout/tools && /usr/bin/python3 tools/h5schema.py smoke "
                            "build/testout/tools > build/testout/tools/smoke.log 2>&1"), 0);
}

/* real model files (transient and sweep) pass the layout checker */
static void test_model_files_layout(void **state)
{
    (void)state;
    assert_int_equal(system("mkdir -p build/testout/tools && "
                            "build/shearjam model configs/model_fig2.ini --set output=build/testout/tools/m2.h5 "
                            "--set strain_end=0.5 >/dev/null 2>&1 && "
                            "/usr/bin/python3 tools/check_h5.py build/testout/tools/m2.h5 >/dev/null"), 0);
    assert_int_equal(system("build/shearjam model configs/model_fig3.ini --sweep H --set sweep_H=25,100 "
                            "--set output=build/testout/tools/sw.h5 >/dev/null 2>&1 && "
                            "/usr/bin/python3 tools/check_h5.py build/testout/tools/sw.h5 >/dev/null"), 0);
}

/* tools/model_scan.py: the paper's rules at P̂ = 0.75 through the constant-volume case (J_f =
 * 0.0015) and the fold (0.002) pass (P_b(0⁺) monotone in H, every solve done: docs/physics.md
 * §9 "Which solution at 0⁺"); bad input is exit 2 with one line naming the option */
static void test_model_scan(void **state)
{
    (void)state;
    assert_int_equal(system("mkdir -p build/testout/tools && /usr/bin/python3 tools/model_scan.py "
                            "--P-hat 0.75 --phi flow --J-f 0.0015,0.002 --H 25:1600:13 > "
                            "build/testout/tools/scan.log 2>&1 && grep -q '^model_scan.py: 2 sweeps "
                            "of 13 H (25 to 1600), 0 failed$' build/testout/tools/scan.log"),
                     0);
    assert_int_equal(system("/usr/bin/python3 tools/model_scan.py --H 10:5:3 2> "
                            "build/testout/tools/scan.err; test $? = 2 && test $(wc -l < "
                            "build/testout/tools/scan.err) = 1 && grep -q -- '--H 10:5:3' "
                            "build/testout/tools/scan.err"),
                     0);
}

/* gamma0 calibration (tools/calibrate_gamma0.py --selftest): a synthetic walls transient whose top
 * wall follows the model at gamma0 = 0.3 plus 0.5 % noise; the shape fit and the early value fit
 * must return 0.3 to 3 % inside an interval that brackets it */
static void test_calibrate_gamma0(void **state)
{
    (void)state;
    assert_int_equal(system("mkdir -p build/testout/tools && /usr/bin/python3 tools/calibrate_gamma0.py "
                            "--selftest build/testout/tools > build/testout/tools/cal_selftest.log 2>&1"),
                     0);
}

/* flow-rule fits and their bootstrap file (tools/plot_steady.py --selftest): on laws with seeded
 * noise the point fits return the laws within 3 bootstrap sd, and the resample file (what the
 * report's model band runs on) holds every resample, both branches' laws of one resample a line */
static void test_plot_steady_bootstrap(void **state)
{
    (void)state;
    assert_int_equal(system("mkdir -p build/testout/tools && /usr/bin/python3 tools/plot_steady.py "
                            "--selftest build/testout/tools > build/testout/tools/steady_selftest.log "
                            "2>&1"),
                     0);
}

/* the DEM P_b(0+) estimator (tools/pb_early.py --selftest): on a synthetic P_b(gamma) with a peak
 * at strain 0.03 and the runs' output strains, the estimator is the largest complete 5-output
 * mean (never one padded past the run's end); a run cut while P_b still rises is flagged at_end,
 * runs cut after the peak are not */
static void test_pb_early_estimator(void **state)
{
    (void)state;
    assert_int_equal(system("mkdir -p build/testout/tools && /usr/bin/python3 tools/pb_early.py "
                            "--selftest build/testout/tools > build/testout/tools/pb_selftest.log "
                            "2>&1"),
                     0);
}

/* gamma0 inside a layer (tools/gamma0_local.py --selftest): on the continuum model's transients,
 * which obey the dilation law and the drag exactly, the slab estimate returns a constant gamma0
 * (0.3, 0.12) to 3 % per window, the fitted gamma0(J) the model's law (exponent 0.4 to 0.06,
 * gamma0 at J_ref to 6 %, floor 0.06 to 0.01), and the Darcy ratio the model's drag_R / 6 to
 * 1 % */
static void test_gamma0_local(void **state)
{
    (void)state;
    assert_int_equal(system("mkdir -p build/testout/tools && /usr/bin/python3 tools/gamma0_local.py "
                            "--selftest build/testout/tools > build/testout/tools/g0local_selftest.log "
                            "2>&1"),
                     0);
}

/* one region of a layer beside boxes (tools/layer_region.py): on a synthetic layer whose lower
 * region has a uniform P and a band of twice the nominal shear rate, the tool returns the uniform
 * P, the slope of the linear P above it and the band's rate; bad input exits 2 with one line */
static void test_layer_region(void **state)
{
    (void)state;
    const char *D = "build/testout/tools";
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "mkdir -p %s && /usr/bin/python3 tools/layer_region.py --selftest %s "
             "> %s/region_selftest.log 2>&1 && "
             "/usr/bin/python3 tools/layer_region.py %s/no_such.h5 2> %s/region_missing.err; "
             "test $? = 2 && test $(wc -l < %s/region_missing.err) = 1 && "
             "/usr/bin/python3 tools/layer_region.py %s/region_box.h5 2> %s/region_le.err; "
             "test $? = 2 && grep -q 'not a walls transient run' %s/region_le.err && "
             "/usr/bin/python3 tools/layer_region.py %s/region_run.h5 --from 0.7 --to 0.2 "
             "2> /dev/null; test $? = 2",
             D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
}

/* real mode = solve files (walls from the packing generator, and Lees–Edwards) pass the checker */
static void test_solve_files_layout(void **state)
{
    (void)state;
    assert_int_equal(system("mkdir -p build/testout/tools && "
                            "build/shearjam run configs/demo.ini --set mode=solve --set progress=0 "
                            "--set output=build/testout/tools/solve_w.h5 >/dev/null 2>&1 && "
                            "/usr/bin/python3 tools/check_h5.py build/testout/tools/solve_w.h5 >/dev/null"), 0);
    assert_int_equal(system("build/shearjam run configs/demo.ini --set mode=solve --set progress=0 "
                            "--set geometry=lees_edwards --set n_particles=200 --set solver=pcg "
                            "--set output=build/testout/tools/solve_le.h5 >/dev/null 2>&1 && "
                            "/usr/bin/python3 tools/check_h5.py build/testout/tools/solve_le.h5 >/dev/null"), 0);
}

/* The 3D H5MD view (io/h5md_view.h) opened by MDAnalysis and checked against the run file
 * (tools/check_mdanalysis.py): a finished walls transient, a finished Lees–Edwards steady run,
 * and a steady walls run stopped by SIGTERM whose run file is still virtual over its segments. The
 * checker runs from the repository root, so the view's relative source name must resolve
 * against the view's own directory. */
static void test_mdanalysis_view(void **state)
{
    (void)state;
    const char *D = "build/testout/tools";
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "mkdir -p %s && rm -rf %s/mda_* && "
             "build/shearjam run configs/demo.ini --set progress=0 --set strain_end=0.06 "
             "--set snap_dgamma=0.02 --set output=%s/mda_w.h5 >/dev/null 2>&1 && "
             "/usr/bin/python3 tools/check_mdanalysis.py %s/mda_w.h5 > %s/mda.log 2>&1", D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd,
             "build/shearjam run configs/demo.ini --set progress=0 --set geometry=lees_edwards "
             "--set n_particles=200 --set mode=steady --set strain_end=0.05 "
             "--set snap_dgamma=0.01 --set output=%s/mda_le.h5 >/dev/null 2>&1 && "
             "/usr/bin/python3 tools/check_mdanalysis.py %s/mda_le.h5 >> %s/mda.log 2>&1", D, D, D);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd,
             "timeout --preserve-status -s TERM 3 build/shearjam run configs/demo.ini --set progress=0 --set mode=steady --set strain_end=5 "
             "--set checkpoint_dgamma=0.01 --set snap_dgamma=0.01 --set output=%s/mda_k.h5 "
             ">/dev/null 2>&1; test $? = 143 && test -d %s/mda_k.h5.d && "
             "/usr/bin/python3 tools/check_mdanalysis.py %s/mda_k.h5 >> %s/mda.log 2>&1", D, D, D, D);
    assert_int_equal(system(cmd), 0);
}

/* tools/to_lfdem.py writes a Lees–Edwards frame as an LF_DEM configuration, and system.init
 * reads it back with the frame's positions, radii, box and offset exactly; a walls run is
 * refused with exit 2 */
static void test_lfdem_roundtrip(void **state)
{
    (void)state;
    const char *D = "build/testout/tools";
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "mkdir -p %s && build/shearjam run configs/le_frictional.ini --set n_particles=300 "
             "--set strain_end=0.2 --set snap_dgamma=0.1 --set progress=0 --set output=%s/lf_a.h5 "
             ">/dev/null 2>&1 && /usr/bin/python3 tools/to_lfdem.py %s/lf_a.h5 %s/lf_a.dat && "
             "build/shearjam run configs/le_frictional.ini --set mode=solve --set init=%s/lf_a.dat "
             "--set progress=0 --set output=%s/lf_b.h5 >/dev/null 2>&1 && /usr/bin/python3 -c \""
             "import h5py, numpy as np, sys\n"
             "a = h5py.File('%s/lf_a.h5', 'r')['particles/all']\n"
             "b = h5py.File('%s/lf_b.h5', 'r')['particles/all']\n"
             "same = [np.array_equal(a[k][-1], b[k][0]) for k in ('position/value', 'box/edges/value', "
             "'box/le_shift/value')] + [np.array_equal(a['radius'][()], b['radius'][()])]\n"
             "sys.exit(0 if all(same) else 1)\"", D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 tools/to_lfdem.py out/no_such.h5 %s/x.dat 2>/dev/null", D);
    assert_int_equal(WEXITSTATUS(system(cmd)), 2);
    snprintf(cmd, sizeof cmd, "/usr/bin/python3 tools/to_lfdem.py %s/mda_w.h5 %s/x.dat 2>/dev/null; "
             "test $? = 2 || test ! -f %s/mda_w.h5", D, D, D);
    assert_int_equal(system(cmd), 0);
}

/* job lists (tools/jobs.sh, tools/run_job.sh): GNU parallel runs the lines, a failing line is
 * reported by the exit status and does not stop the others, a re-run skips the finished ones and
 * retries the failed one, and reruns a finished one whose line or input changed; the Slurm export
 * runs line k as array task k. */
/* The two-stage job lists (tools/fig3a_jobs.sh, tools/cal_jobs.sh; docs/physics.md §8 "One
 * preparation, several steps"): every step starts from the output of a preparation line, the
 * preparations keep their own springs and the steps take layer_kn_step's, with disp_max lowered
 * above kn = 102400, or above 25600 for a step to J_f < 0.01 (layer_disp_step); the stiffness
 * ladder (tools/kn_jobs.sh) steps one preparation on K 4^k. */
static void test_stage_lists(void **state)
{
    (void)state;
    const char *D = "build/testout/tools/stages";
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "rm -rf %s && mkdir -p %s && for g in fig3a cal; do "
             "OUT=%s/$g HS='25 400' SEEDS='1 2' STAGE=prep sh tools/${g}_jobs.sh | grep -v '^#' > %s/$g.prep && "
             "OUT=%s/$g HS='25 400' SEEDS='1 2' STAGE=main sh tools/${g}_jobs.sh | grep -v '^#' > %s/$g.main && "
             "sed 's/.*output=\\([^ ]*\\).*/\\1/' %s/$g.prep | sort > %s/$g.out && "
             "sed 's/.*init=\\([^ ]*\\).*/\\1/' %s/$g.main | sort > %s/$g.in && cmp %s/$g.out %s/$g.in || exit 1; done",
             D, D, D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* 2 H x (2 seeds + the mu_p = 0 run) for Fig 3a, 2 H for the gamma0 runs; the springs */
    snprintf(cmd, sizeof cmd,
             "test $(wc -l < %s/fig3a.main) = 6 && test $(wc -l < %s/cal.main) = 2 && "
             "test $(grep -c 'mu_p=0' %s/fig3a.main) = 2 && "
             "grep 'H=400 ' %s/fig3a.prep | grep -q -- '--set kn=6400 --set kt=1600 ' && "
             "test $(grep 'H=400 ' %s/fig3a.main | grep -c -- '--set kn=409600 --set kt=102400 ') = 3 && "
             "grep 'H=25 ' %s/fig3a.main | grep -q -- '--set kn=6400 ' && "
             "grep 'H=400 ' %s/cal.main | grep -q -- '--set kn=1.6384e+06 ' && "
             "grep 'H=400 ' %s/cal.main | grep -q -- '--set disp_max=0.000125 ' && "
             "test $(grep 'H=400 ' %s/fig3a.main | grep -c -- '--set disp_max=0.0005 ') = 3 && "
             "! grep 'H=25 ' %s/fig3a.main | grep -q disp_max && ! grep -q disp_max %s/fig3a.prep && "
             "test $(grep -c 'strain_end=0.6 ' %s/fig3a.main) = 6 && "
             "grep -q -- '--set init_frame=0 ' %s/cal.main && ! grep -q init %s/fig3a.prep",
             D, D, D, D, D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd,
             ". tools/layer.sh && test $(layer_kn_step 12.5) = 6400 && test $(layer_kn_step 100) = 25600 "
             "&& test $(layer_kn_step 100 4) = 102400 && test $(layer_kn 100) = 400 && test $(cal_kn 240) = 6400 && "
             "test -z \"$(layer_disp_step 102400)\" && "
             "test \"$(layer_disp_step 409600)\" = '--set disp_max=0.0005 ' && "
             /* below J_f = 0.01 the transition rule: a quarter, from kn = 25600 */
             "test \"$(layer_disp_step 163840 0.005)\" = '--set disp_max=0.0003125 ' && "
             "test \"$(layer_disp_step 163840 0.01)\" = '--set disp_max=0.00125 ' && "
             "test -z \"$(layer_disp_step 25600 0.002)\" && "
             "test $(layer_step_end 400) = 0.6 && test $(layer_step_end 800) = 0.04 && "
             "OUT=%s/kn PREP3A=%s/fig3a PREPCAL=%s/cal CASES='fig3a:25:2 cal:240:3' sh tools/kn_jobs.sh "
             "| grep -v '^#' > %s/kn.txt && test $(wc -l < %s/kn.txt) = 5 && "
             "test \"$(grep -o 'set kn=[0-9.e+]*' %s/kn.txt | tr '\\n' ' ')\" = "
             "'set kn=400 set kn=1600 set kn=6400 set kn=25600 set kn=102400 ' && "
             "grep -q 'init=%s/cal/cal_H240.h5 ' %s/kn.txt && grep -q 'output=%s/kn/fig3a_H25_kn1600.h5' %s/kn.txt",
             D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* the gamma0-against-pressure lines (tools/cal_jobs.sh JFS): one H, other J_f, their springs */
    snprintf(cmd, sizeof cmd,
             "OUT=%s/jf OUT_PREP=%s/cal_prep HS=60 JFS='0.03 0.3' sh tools/cal_jobs.sh | grep -v '^#' "
             "> %s/jf.txt && test $(wc -l < %s/jf.txt) = 2 && "
             "grep -q -- '--set H=60 --set J_f=0.03 --set kn=11059.2 .*output=%s/jf/cal_H60_J0.03.h5' %s/jf.txt && "
             "grep -q -- '--set J_f=0.3 --set kn=110592 .*--set disp_max=0.00185 --set output=%s/jf/cal_H60_J0.3.h5' %s/jf.txt && "
             "test $(grep -c 'init=%s/cal_prep/cal_H60.h5 ' %s/jf.txt) = 2",
             D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* Fig 3c steps on the same rule (J_f = 1: kn = 1.6e7 at H = 400; below J_f = 0.01 the
     * transition rule, as the stiff boxes' steps), and the Fig 3a steps beyond the paper stop at
     * strain 0.04 */
    snprintf(cmd, sizeof cmd,
             "HS='100 400' JFS='0.005 0.1 1' sh tools/fig3c_jobs.sh | grep -v '^#' > %s/c.txt && "
             "grep 'H=400 ' %s/c.txt | grep -q -- '--set kn=1.6384e+07 .*--set disp_max=1.25e-05 ' && "
             "grep 'H=400 ' %s/c.txt | grep -q -- '--set J_f=0.005 --set kn=81920 .*--set disp_max=0.000625 ' && "
             "! grep 'J_f=0.1 ' %s/c.txt | grep 'H=100 ' | grep -q disp_max && "
             "! grep 'J_f=0.005 ' %s/c.txt | grep 'H=100 ' | grep -q disp_max && "
             /* the stiff boxes: the pre-shear on the first rule, each step on its J_f's */
             "STAGE=step STEPS=0.819:0.005:0.01 SEEDS=1 sh tools/cv_jobs.sh | grep -v '^#' > %s/cvs.txt && "
             "grep ' [^ ]*/pre/phi0.819_s1 ' %s/cvs.txt | grep -q -- '--set disp_max=0.00125 ' && "
             "grep '_J0.005_s1 ' %s/cvs.txt | grep -q -- '--set disp_max=0.0003125 ' && "
             "grep '_J0.01_s1 ' %s/cvs.txt | grep -q -- '--set disp_max=0.00125 ' && "
             "HS=1600 SEEDS=1 MU0=0 sh tools/fig3a_jobs.sh | grep -v '^#' | grep -q -- "
             "'--set kn=6.5536e+06 --set kt=1.6384e+06 --set strain_end=0.04 .*--set disp_max=3.13e-05 '",
             D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* the stiff rungs are named and set as integers (cal_H30_kn6553600, not 6.5536e+06) */
    assert_int_equal(system("CASES=cal:30:8 sh tools/kn_jobs.sh | tail -1 | "
                            "grep -q 'set kn=6553600 --set kt=1638400 .*cal_H30_kn6553600.h5'"),
                     0);
    /* an unknown case kind is bad input */
    assert_int_equal(system("CASES=fig3b:25 sh tools/kn_jobs.sh > /dev/null 2>&1") >> 8, 2);
}

static void test_job_list(void **state)
{
    (void)state;
    const char *D = "build/testout/tools/jobs";
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "rm -rf %s && mkdir -p %s && printf '%%s\n' '# a comment' '' "
             "'sh tools/run_job.sh %s/a sh -c \"echo a >> %s/count_a\"' "
             "'sh tools/run_job.sh %s/b sh -c \"echo b >> %s/count_b\"' "
             "'sh tools/run_job.sh %s/c sh -c \"test -f %s/ok_c\"' > %s/list.txt",
             D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd, "test \"$(sh tools/jobs.sh count %s/list.txt)\" = 3", D);
    assert_int_equal(system(cmd), 0);
    /* first pass: c fails, a and b run */
    snprintf(cmd, sizeof cmd, "sh tools/jobs.sh run %s/list.txt 2 > %s/run1.log 2>&1", D, D);
    assert_true(system(cmd) != 0);
    snprintf(cmd, sizeof cmd, "test -f %s/a.done && test -f %s/b.done && test ! -f %s/c.done", D, D, D);
    assert_int_equal(system(cmd), 0);
    /* second pass: a and b skipped (ran once), c retried and now succeeds */
    snprintf(cmd, sizeof cmd, "touch %s/ok_c && sh tools/jobs.sh run %s/list.txt 2 > %s/run2.log 2>&1 && "
             "test -f %s/c.done && test $(wc -l < %s/count_a) = 1 && test $(wc -l < %s/count_b) = 1 && "
             "grep -q 'skip a' %s/run2.log", D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* a finished job runs again when its line changed (the marker holds the command), not
     * when it is the same; and when an input it names (init=FILE) is newer than its marker */
    snprintf(cmd, sizeof cmd, "sed -i 's|count_a\"|count_a; true\"|' %s/list.txt && grep -q 'a; true' "
             "%s/list.txt && sh tools/jobs.sh run %s/list.txt 2 > %s/run3.log 2>&1 && "
             "grep -q 'rerun a: its command line changed' %s/run3.log && grep -q 'skip b' %s/run3.log && "
             "test $(wc -l < %s/count_a) = 2 && test $(wc -l < %s/count_b) = 1 && grep -q '^cmd: sh -c' %s/a.done",
             D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* status: what a run would do, and nothing runs (DRY=1) */
    snprintf(cmd, sizeof cmd, "sed -i 's|count_b\"|count_b; true\"|' %s/list.txt && sh tools/jobs.sh status "
             "%s/list.txt > %s/status.log && grep -q '^skip a (done)$' %s/status.log && "
             "grep -q '^rerun b: its command line changed since it ran$' %s/status.log && "
             "grep -q '^2 skip$' %s/status.log && grep -q '^1 rerun$' %s/status.log && "
             "test $(wc -l < %s/count_b) = 1 && sed -i 's|count_b; true\"|count_b\"|' %s/list.txt",
             D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* the same line with the program elsewhere (a copy of the binary) is the same case */
    snprintf(cmd, sizeof cmd, "sed -i 's|/b sh -c|/b /bin/sh -c|' %s/list.txt && sh tools/jobs.sh run "
             "%s/list.txt 2 > %s/run4.log 2>&1 && grep -q 'skip b' %s/run4.log && "
             "test $(wc -l < %s/count_b) = 1", D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd, "touch %s/prep.h5 && J='sh -c \"echo d >> %s/count_d\" x --set init=%s/prep.h5' && "
             "eval sh tools/run_job.sh %s/d $J > /dev/null && eval sh tools/run_job.sh %s/d $J | grep -q 'skip d' && "
             "touch -d @$(( $(date +%%s) + 5 )) %s/prep.h5 && eval sh tools/run_job.sh %s/d $J | "
             "grep -q 'rerun d: its input %s/prep.h5 is newer' && test $(wc -l < %s/count_d) = 2",
             D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* one runner of a case at a time: a second runner of e waits for the first (status says
     * running meanwhile), then finds it done; e ran once */
    snprintf(cmd, sizeof cmd, "J='sh -c \"sleep 2; echo e >> %s/count_e\"' && "
             "{ eval sh tools/run_job.sh %s/e $J > %s/e1.log & } && p=$! && "
             "until [ -f %s/e.log ]; do sleep 0.1; done && "
             "eval DRY=1 sh tools/run_job.sh %s/e $J | grep -q '^running e (another runner holds' && "
             "eval sh tools/run_job.sh %s/e $J > %s/e2.log && wait $p && grep -q '^done e' %s/e1.log && "
             "grep -q '^wait e: another runner holds' %s/e2.log && grep -q '^skip e (done)$' %s/e2.log && "
             "test $(wc -l < %s/count_e) = 1",
             D, D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* Slurm: task 2 runs line 2 (b) again with REDO=1 */
    snprintf(cmd, sizeof cmd, "sh tools/jobs.sh slurm %s/list.txt --time=00:10:00 > %s/array.sh && "
             "grep -q '^#SBATCH --array=1-3$' %s/array.sh && grep -q '^#SBATCH --time=00:10:00$' %s/array.sh && "
             "REDO=1 SLURM_ARRAY_TASK_ID=2 sh %s/array.sh > /dev/null 2>&1 && test $(wc -l < %s/count_b) = 2 "
             "&& test $(wc -l < %s/count_a) = 2", D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* a missing list is bad input */
    assert_int_equal(system("sh tools/jobs.sh run build/testout/tools/jobs/none.txt 2>/dev/null") >> 8, 2);
}

/* jobs.sh status on runs stopped after a checkpoint (--abort-after-checkpoint: the first one in
 * the preparation, the third in the main phase): resume, with where the checkpoint stands */
static void test_job_status_progress(void **state)
{
    (void)state;
    const char *D = "build/testout/tools/jobs_ck";
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "rm -rf %s && mkdir -p %s && printf '%%s\n' '[system]' 'geometry = walls' "
             "'n_particles = 60' 'H = 12' 'seed = 3' '[physics]' 'P_hat = 0.75' 'J_i = 1e-3' "
             "'J_f = 1e-1' '[protocol]' 'mode = transient' 'prep_strain_min = 0.004' "
             "'prep_strain_max = 0.01' 'prep_window = 0.002' 'strain_end = 0.012' "
             "'out_dgamma = 0.002' 'checkpoint_dgamma = 0.005' 'n_bins = 5' '[output]' "
             "'progress = 0' > %s/w.ini && for k in 1 3; do build/shearjam run %s/w.ini "
             "--set output=%s/w$k.h5 --abort-after-checkpoint=$k > /dev/null 2>&1 || exit 1; "
             "echo \"sh tools/run_job.sh %s/w$k build/shearjam run %s/w.ini --set output=%s/w$k.h5\"; "
             "done > %s/list.txt && sh tools/jobs.sh status %s/list.txt > %s/status.log && "
             "grep -q '^resume w1 from %s/w1.h5.d/checkpoint.h5: preparation at strain 0.00[0-9]* of "
             "at most 0.01, [0-9]* s of run$' %s/status.log && grep -q '^resume w3 from "
             "%s/w3.h5.d/checkpoint.h5: strain 0.0[0-9]* of 0.012, [0-9]* s of run$' %s/status.log && "
             "grep -q '^2 resume$' %s/status.log",
             D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* continued, a run's .done marker counts the seconds its checkpoint had reached (set to
     * 5000 s here) with this attempt's, and the runner says both; a fresh run only its own */
    snprintf(cmd, sizeof cmd,
             "/usr/bin/python3 -c \"import h5py; f = h5py.File('%s/w3.h5.d/checkpoint.h5', 'r+'); "
             "f.attrs['run_wall_seconds'] = 5000.0\" && sh tools/jobs.sh run %s/list.txt 1 > "
             "%s/run.log 2>&1 && s=$(head -n 1 %s/w3.done | cut -d' ' -f1) && "
             "test \"$s\" -ge 5000 && test \"$s\" -lt 5060 && "
             "grep -q \"^done w3 ($s s of run, [0-9]* s in this attempt)$\" %s/run.log && "
             "test $(head -n 1 %s/w1.done | cut -d' ' -f1) -lt 60 && "
             "sh tools/run_job.sh %s/w4 build/shearjam run %s/w.ini --set output=%s/w4.h5 | "
             "grep -q '^done w4 ([0-9]* s)$'",
             D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
}

/* The local order of the paper tier (tools/figures.sh, tools/jobs.sh order): the size tiers hold
 * exactly the lines of the two lists, the SM1 grid and the thin layers come first, H/a = 1600
 * last and Fig 2 with H/a = 800, first among its steps; the frictionless comparison steps on
 * its own up to H/a = 800 and no further (tools/layer.sh layer_mu0_step); every step's
 * preparation runs in an earlier list (the tier lists one after the other, and the stages that
 * run them: a tier's steps beside the next tier's preparations), and the same check refuses a
 * list order that starts a step before its preparation, and an output written by two lines. */
static void test_tier_order(void **state)
{
    (void)state;
    const char *D = "build/testout/tools/tiers";
    char cmd[4096]; /* the first command is ~1.9 kB */
    snprintf(cmd, sizeof cmd,
             "rm -rf %s && FIGURES=paper JOBS_ONLY=1 FIGURES_OUT=%s sh tools/figures.sh > /dev/null && "
             "cat %s/tiers/[0-9]*.txt | sort > %s/t.sorted && "
             "cat %s/jobs_prep.txt %s/jobs.txt | grep -v '^#' | sort > %s/l.sorted && "
             "cmp %s/t.sorted %s/l.sorted && test $(wc -l < %s/t.sorted) -gt 150 && "
             "test $(grep -c '/sm1/' %s/tiers/1.txt) = $(grep -c '/sm1/' %s/jobs.txt) && "
             "test $(cat %s/tiers/4.prep.txt %s/tiers/4.txt | grep -c '_H1600\\|/H1600') = "
             "$(grep -c 'H=1600 ' %s/t.sorted) && "
             "head -n 1 %s/tiers/3.txt | grep -q '/fig2_dem ' && "
             /* the constant-volume boxes (no H in their names) with tier 1's steps */
             "test $(grep -c ' %s/cv/' %s/tiers/1.txt) = $(sh tools/cv_jobs.sh | grep -vc '^#') && "
             /* the stiff boxes' pre-shear with them, their steps with tier 2's */
             "test $(grep -c 'run_job.sh %s/cv_step/pre/' %s/tiers/1.txt) = "
             "$(STAGE=step sh tools/cv_jobs.sh | grep -c 'run_job.sh [^ ]*/cv_step/pre/') && "
             "test $(grep -c 'run_job.sh %s/cv_step/H400_' %s/tiers/2.txt) = "
             "$(STAGE=step sh tools/cv_jobs.sh | grep -c 'run_job.sh [^ ]*/cv_step/H400_') && "
             /* the transition on the steps' fixed springs ("H400" names) with them too */
             "test $(grep -c 'run_job.sh %s/sm1_kn/H400_' %s/tiers/2.txt) = "
             "$(SPRINGS=step sh tools/sm1_jobs.sh | grep -vc '^#') && "
             "! grep -q 'H=400 ' %s/tiers/1.prep.txt %s/tiers/1.txt && "
             /* mu_p = 0: a step of its own up to H/a = 800, above it its preparation's step;
              * the job lines' threshold (tools/layer.sh) is the report's (h5schema) */
             "hm=$(/usr/bin/python3 -c 'import sys; sys.path.insert(0, \"tools\"); "
             "import h5schema; print(\"%%g\" %% h5schema.MU0_STEP_HMAX)') && "
             "test \"$(. tools/layer.sh; layer_mu0_step $hm)$(. tools/layer.sh; "
             "layer_mu0_step $((hm + 1)))\" = 10 && "
             /* and the steps' time step on stiff springs (report "The transition on the steps'
              * springs") */
             "for kj in 102400: 163840: 409600: 25600:0.002 32768:0.002 81920:0.005 163840:0.005 "
             "163840:0.01; do k=${kj%%%%:*} j=${kj#*:}; "
             "test \"$(. tools/layer.sh; layer_disp_step $k $j)\" = "
             "\"$(/usr/bin/python3 -c \"import sys; sys.path.insert(0, 'tools'); import h5schema; "
             "d = h5schema.layer_disp_max($k, ${j:-None}); "
             "print('' if d == 2e-3 else '--set disp_max=%%g ' %% d, end='')\")\" || exit 1; done && "
             "grep -q ' %s/fig3a/H400_mu0 ' %s/jobs.txt && grep -q ' %s/fig3a/H800_mu0 ' %s/jobs.txt && "
             "! grep -q '/fig3a/H1600_mu0 ' %s/jobs.txt && "
             "grep -q ' %s/fig3a_prep/H1600_mu0 .*strain_end=0.6 ' %s/jobs_prep.txt && "
             /* the soft step: 0.6 but for the frictional preparations above H/a = 800 */
             "test $(grep -c ' %s/fig3a_prep/H800_s[1-4] .*strain_end=0.6 ' %s/jobs_prep.txt) = 4 && "
             "test $(grep -c ' %s/fig3a_prep/H1600_s[1-3] .*strain_end=0.001 ' %s/jobs_prep.txt) = 3 && "
             /* their springs: soft for the frictional preparations above H/a = 800 alone
              * (layer_kn_prep), the preparations' own below and for mu0 */
             "test $(grep -c ' %s/fig3a_prep/H1600_s[1-3] .*--set kn=400 --set kt=100 ' "
             "%s/jobs_prep.txt) = 3 && "
             "grep -q ' %s/fig3a_prep/H1600_mu0 .*--set kn=102400 --set kt=25600 ' %s/jobs_prep.txt && "
             "test $(grep -c ' %s/fig3a_prep/H800_s[1-4] .*--set kn=25600 --set kt=6400 ' "
             "%s/jobs_prep.txt) = 4 && test \"$(. tools/layer.sh; echo $(layer_kn_prep 1600 s2) "
             "$(layer_kn_prep 1600 mu0) $(layer_kn_prep 800 s1) $(layer_kn_prep 50 s1))\" = "
             "'400 102400 25600 400'",
             D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D,
             D, D, D, D, D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* the steps' re-preparation without friction above H/a = 800 alone (layer_step_prep_mu),
     * the fill 0.818 at every Fig 3a H from 300 a (layer_phi) */
    snprintf(cmd, sizeof cmd,
             "test $(grep -c ' %s/fig3a/H1600_s[1-3] .*--set seed=[1-3] --set prep_mu_p=0 ' "
             "%s/jobs.txt) = 3 && test $(cat %s/jobs_prep.txt %s/jobs.txt | grep -c prep_mu_p) = 3 && "
             "test $(grep -c ' %s/fig3a_prep/H\\(400\\|800\\|1600\\)_\\(s[1-4]\\|mu0\\) .*--set "
             "phi=0.818 ' %s/jobs_prep.txt) = 13 && "
             "test \"$(. tools/layer.sh; echo \"$(layer_step_prep_mu 800)|$(layer_step_prep_mu 1600)\")\" = "
             "'|--set prep_mu_p=0 '",
             D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    /* the restacked check: H/a = 400 from the fresh 200 preparations, in tier 2 after them;
     * every figure series is prepared fresh (no other line restacks) */
    snprintf(cmd, sizeof cmd,
             "test $(grep -c 'fig3a_prep/H200_s[123].h5 --set init_frame=0 --set init_height=400 ' "
             "%s/tiers/2.prep.txt) = 3 && test $(cat %s/tiers/[0-9]*.txt | grep -c init_height) = 3 && "
             "test $(grep -c 'fig3a_stack/H400_s[123] .*fig3a_stack_prep/H400_s[123].h5' "
             "%s/tiers/2.txt) = 3 && "
             "sh tools/jobs.sh order %s/tiers/2.prep.txt %s/tiers/1.prep.txt "
             "2> %s/stack.err; test $? = 2 && "
             "grep -q 'fig3a_stack_prep/H400_s1 (.*2.prep.txt) starts from .*fig3a_prep/H200_s1.h5' "
             "%s/stack.err && "
             /* an input that no list writes must exist (a path built wrong is caught) */
             "sed 's#fig3a_prep/H200_#fig3a_prep/nowhere_H200_#' %s/tiers/2.prep.txt > %s/bad.txt && "
             "sh tools/jobs.sh order %s/tiers/1.prep.txt %s/bad.txt 2> %s/bad.err; test $? = 2 && "
             "grep -q 'nowhere_H200_s1.h5, which no list writes and which does not exist' %s/bad.err",
             D, D, D, D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd,
             "sh tools/jobs.sh order %s/tiers/1.prep.txt %s/tiers/1.txt %s/tiers/2.prep.txt %s/tiers/2.txt "
             "%s/tiers/3.prep.txt %s/tiers/3.txt %s/tiers/4.prep.txt %s/tiers/4.txt", D, D, D, D, D, D,
             D, D);
    assert_int_equal(system(cmd), 0);
    /* the stages that run: tier 1's preparations; the steps of tier k - 1 (first) with the
     * preparations of tier k; tier 4's steps; they pass the order check as they run */
    snprintf(cmd, sizeof cmd,
             "cmp %s/tiers/stage1.txt %s/tiers/1.prep.txt && "
             "cat %s/tiers/1.txt %s/tiers/2.prep.txt | cmp - %s/tiers/stage2.txt && "
             "cat %s/tiers/2.txt %s/tiers/3.prep.txt | cmp - %s/tiers/stage3.txt && "
             "cat %s/tiers/3.txt %s/tiers/4.prep.txt | cmp - %s/tiers/stage4.txt && "
             "cmp %s/tiers/stage5.txt %s/tiers/4.txt && test ! -e %s/tiers/stage6.txt && "
             "sh tools/jobs.sh order %s/tiers/stage1.txt %s/tiers/stage2.txt %s/tiers/stage3.txt "
             "%s/tiers/stage4.txt %s/tiers/stage5.txt",
             D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
    snprintf(cmd, sizeof cmd,
             "sh tools/jobs.sh order %s/tiers/1.txt %s/tiers/1.prep.txt 2> %s/order.err; test $? = 2 && "
             "grep -q 'cal/cal_H30 (.*1.txt) starts from .*cal_prep/cal_H30.h5' %s/order.err && "
             "sh tools/jobs.sh order %s/tiers/3.txt %s/tiers/2.prep.txt 2> /dev/null; test $? = 2 && "
             "sh tools/jobs.sh order %s/tiers/1.prep.txt %s/tiers/1.prep.txt 2> %s/twice.err; test $? = 2 && "
             "grep -q 'cal_prep/cal_H30.h5 is written by two lines' %s/twice.err",
             D, D, D, D, D, D, D, D, D, D);
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_tools_smoke),
                                       cmocka_unit_test(test_model_files_layout),
                                       cmocka_unit_test(test_model_scan),
                                       cmocka_unit_test(test_calibrate_gamma0),
                                       cmocka_unit_test(test_plot_steady_bootstrap),
                                       cmocka_unit_test(test_pb_early_estimator),
                                       cmocka_unit_test(test_gamma0_local),
                                       cmocka_unit_test(test_layer_region),
                                       cmocka_unit_test(test_solve_files_layout),
                                       cmocka_unit_test(test_mdanalysis_view),
                                       cmocka_unit_test(test_lfdem_roundtrip),
                                       cmocka_unit_test(test_job_list),
                                       cmocka_unit_test(test_job_status_progress),
                                       cmocka_unit_test(test_stage_lists),
                                       cmocka_unit_test(test_tier_order)};
    return cmocka_run_group_tests_name("tools", tests, NULL, NULL);
}
