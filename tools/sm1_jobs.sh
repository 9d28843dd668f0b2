#!/bin/sh
# Job list of the SM Fig 1 steady flow rules (docs/physics.md §7): walls geometry, pressure
# imposed, one steady run per (branch, J, seed), printed on stdout (run it with tools/jobs.sh run).
#   frictionless branch  P_hat = 0.2  (no frictional contact: README "Measured")
#   frictional branch    P_hat = 100  (94-99 % of the contacts frictional)
#   J: $JS_FL / $JS_FR; seeds $SEEDS; N = 400, H = 30 a, strain $STRAIN, averages over strains
#   >= 0.4 STRAIN; springs kn = 40 max(P_hat, 1) (frictional J > 0.1: 4x), kt = kn / 4; STIFF=1 adds one run per branch
#   with both springs doubled (stiffness convergence) at J = 1e-2.
#   the transition (TRANS=1, the default): one run per (J, P_hat, seed) at J in $JS_TR (3e-4 ...
#   1e-2), P_hat in $PHATS (0.3 ... 100) and seeds $SEEDS_TR, strain 4, averages over strains
#   >= 2: the points on which A of f = exp(-A / P_hat) is fitted and the transition is compared
#   with the model's mixture law (seed 1 has the runs and names of tools/steady_sweep.sh, so that
#   its files can stand in for them; seeds 2, 3 add _s2, _s3). P_hat = 100 only for seed 1 at
#   J = 1e-3 and 1e-2 (the first scan's runs): the frictional branch's runs stand there.
# Environment: OUT (default out/figures/sm1), BIN (default build/shearjam); JS_FL="" or JS_FR=""
# leaves a branch out; SEEDS, STRAIN, STIFF, TRANS, JS_TR, PHATS, SEEDS_TR as above.
# SPRINGS=step prints instead the transition on one fixed pair of springs (docs/physics.md §9
# "The transition on the steps' springs, and their time step"): a layer steps on one k_n
# whatever its pressure, where SM1 scales k_n with P_hat; at the steps' time step phi_bulk comes
# out 0.006 to 0.019 above SM1's at P_hat = 7-15, which the time step, not the springs, makes
# (below). One run per (J, P_hat) of $JS_KN x $PHATS_KN (J = 1e-3; P_hat = 4.5 ... 100), seed 1,
# and per J:P_hat:seed of $EXTRA_KN, on KN (default the H/a = 400 Fig 3c step's to J_f = 0.01,
# tools/layer.sh layer_kn_step_jf: 163 840; kt = KN / 4, disp_max by layer_disp_step KN), strain 4,
# averages over strains >= 2; named H400_J..._P..._s.. after those springs (tools/figures.sh:
# tier 2), in OUT (default out/figures/sm1_kn). A run costs 470-670 s at J = 1e-3 and 1340-1600 s
# at 3e-4. These runs take the steps' high-pressure time step (layer_disp_step without J_f: the
# steps' to J_f >= 0.01, and every step's before 2026-12-24), and across the transition it is
# too coarse on such springs: at J = 1e-3, P_hat = 10 phi_bulk is 0.8134,
# 0.8089, 0.7930 and 0.7951 with disp_max 1.25e-3, 6.25e-4, 3.125e-4 and 1.5625e-4 (seed 1;
# seed 2 0.8100, 0.8034, 0.7964), SM1's 0.7982 +- 0.0040 on its springs, where it does not move
# with disp_max (2026-12-24). $DT_KN adds that ladder, J:P_hat:seed:disp_max ..., named
# H400_J..._P..._s.._dmD. Its converged rung, 3.125e-4, is the transition rule's on KN, which
# the steps to J_f < 0.01 take since.
set -eu
BIN=${BIN:-build/shearjam}
if [ "${SPRINGS:-sm1}" = step ]; then
  . "$(dirname "$0")/layer.sh"
  OUT=${OUT:-out/figures/sm1_kn}
  KN=${KN:-$(layer_kn_step_jf 400 0.01)}
  # J = 3e-4 only at P_hat = 7 and 10, and no P_hat = 3: once the ladder had shown the scan to be
  # the coarse step's, its remaining points (about 9000 s) were left out of the campaign
  JS_KN=${JS_KN:-"1e-3"}
  PHATS_KN=${PHATS_KN:-"4.5 7 10 15 30 100"}
  EXTRA_KN=${EXTRA_KN-"3e-4:7:1 3e-4:10:1 1e-3:10:2 6e-4:7.5:1 6e-4:7.5:2"}
  DT_KN=${DT_KN-"1e-3:10:1:0.000625 1e-3:10:1:0.0003125 1e-3:10:1:0.00015625 1e-3:10:2:0.000625 1e-3:10:2:0.0003125"}
  echo "# SM Fig 1 transition on fixed springs: SPRINGS=step tools/sm1_jobs.sh (OUT=$OUT KN=$KN)"
  specs=""
  for J in $JS_KN; do for P in $PHATS_KN; do specs="$specs $J:$P:1"; done; done
  kt=$(layer_kt "$KN") dm_steps=$(layer_disp_step "$KN")
  for spec in $specs $EXTRA_KN $DT_KN; do
    # J:P_hat:seed[:disp_max]
    J=${spec%%:*} rest=${spec#*:}; P=${rest%%:*} rest=${rest#*:}; s=${rest%%:*}
    n=H400_J${J}_P${P}_s$s dm=$dm_steps
    if [ "$s" != "$rest" ]; then n=${n}_dm${rest#*:} dm="--set disp_max=${rest#*:} "; fi
    echo "sh tools/run_job.sh $OUT/$n $BIN run configs/steady_walls.ini --set n_particles=400 --set H=30 --set J=$J --set P_hat=$P --set seed=$s --set kn=$KN --set kt=$kt $dm--set strain_end=4 --set steady_from=0.5 --set progress=0 --set output=$OUT/$n.h5"
  done
  exit 0
fi
OUT=${OUT:-out/figures/sm1}
JS_FL=${JS_FL-"1e-4 3e-4 1e-3 3e-3 1e-2 3e-2 0.1 0.3"}
JS_FR=${JS_FR-"1e-5 3e-5 1e-4 3e-4 1e-3 2e-3 5e-3 1e-2 2e-2 5e-2 0.1 0.3"}
SEEDS=${SEEDS:-"1 2 3"}
STRAIN=${STRAIN:-5}
STIFF=${STIFF:-1}
TRANS=${TRANS:-1}
JS_TR=${JS_TR:-"3e-4 1e-3 3e-3 1e-2"}
PHATS=${PHATS:-"0.3 0.75 1.5 3 4.5 7 10 15 30 100"}
SEEDS_TR=${SEEDS_TR:-"1 2 3"}
line() { # name P_hat J seed kn kt
  echo "sh tools/run_job.sh $OUT/$1 $BIN run configs/steady_walls.ini --set P_hat=$2 --set J=$3 --set seed=$4 --set kn=$5 --set kt=$6 --set strain_end=$STRAIN --set steady_from=0.4 --set progress=0 --set output=$OUT/$1.h5"
}
echo "# SM Fig 1 steady flow rules: tools/sm1_jobs.sh (OUT=$OUT STRAIN=$STRAIN)"
for J in $JS_FL; do for s in $SEEDS; do line "fl_J${J}_s$s" 0.2 "$J" "$s" 40 10; done; done
# at J > 0.1 the frictional branch needs 4x stiffer springs: with kn = 4000 the overlaps of the
# J = 0.3 runs ran away (h < -0.2) after strain 4.5
for J in $JS_FR; do
  kn=$(awk -v j="$J" 'BEGIN { print (j > 0.1) ? 16000 : 4000 }')
  for s in $SEEDS; do line "fr_J${J}_s$s" 100 "$J" "$s" "$kn" "$((kn / 4))"; done
done
if [ "$STIFF" = 1 ]; then
  line "fl_J1e-2_s1_stiff" 0.2 1e-2 1 80 20
  line "fr_J1e-2_s1_stiff" 100 1e-2 1 8000 2000
fi
if [ "$TRANS" = 1 ]; then
  for s in $SEEDS_TR; do
    for J in $JS_TR; do
      for P in $PHATS; do
        # the frictional branch's runs stand at P_hat = 100 (seed 1 of 1e-3 and 1e-2 kept: the
        # first transition scan)
        if [ "$P" = 100 ]; then
          case "$s:$J" in 1:1e-3|1:1e-2) ;; *) continue ;; esac
        fi
        kn=$(awk -v p="$P" 'BEGIN { printf "%.6g", 40 * (p > 1 ? p : 1) }')
        kt=$(awk -v k="$kn" 'BEGIN { printf "%.6g", k / 4 }')
        # seed 1 is the config's default: its lines stay those of the first scan
        n=steady_J${J}_P$P sd=""
        if [ "$s" != 1 ]; then n=${n}_s$s sd=" --set seed=$s"; fi
        echo "sh tools/run_job.sh $OUT/$n $BIN run configs/steady_walls.ini --set n_particles=400 --set H=30 --set J=$J --set P_hat=$P$sd --set kn=$kn --set kt=$kt --set strain_end=4 --set steady_from=0.5 --set progress=0 --set output=$OUT/$n.h5"
      done
    done
  done
fi
