#!/bin/sh
# Job list of the contact-stiffness ladder of the transients (docs/physics.md §8, report "Contact
# stiffness"): one prepared packing per case, stepped to J_f on springs kn = K 4^k (kt = kn / 4)
# for k = 0 .. R - 1, from the preparation's own K (layer_kn H, cal_kn H: tools/layer.sh), in
# $OUT/<kind>_H<H>_kn<kn>.h5. Each run starts from the first frame of the
# step phase of a preparation run (system.init, init_frame = 0: the prepared packing), re-prepares
# at J_i for 0.02 strain on the rung's springs and steps, with disp_max = layer_disp_step kn
# (tools/layer.sh). Cases ($CASES, each KIND:H or KIND:H:R, R rungs,
# default $RUNGS):
#   fig3a:H  P_hat = 0.2, J_i = 1e-3 -> 0.1, strain 0.5, from $PREP3A/H<H>_s1.h5 (tools/fig3a_jobs.sh
#            STAGE=prep);
#   cal:H    P_hat = 0.75, J_i = 1e-3 -> 0.1, strain 2 (the gamma0 fit's range), from
#            $PREPCAL/cal_H<H>.h5 (tools/cal_jobs.sh STAGE=prep).
# The default cases: P_b(0+) against kn at H/a = 25, 100, 400, and gamma0 against kn at H/a = 30,
# 60 (kn 400 .. 1638400) and 120 (1600 .. 1638400), which tells a kn effect from an H effect in
# the fitted gamma0 (docs/physics.md §9).
# The preparation lists must have run first. Printed on stdout (tools/jobs.sh run).
set -eu
OUT=${OUT:-out/figures/kn}
PREP3A=${PREP3A:-out/figures/fig3a_prep}
PREPCAL=${PREPCAL:-out/figures/cal_prep}
BIN=${BIN:-build/shearjam}
CASES=${CASES:-"fig3a:25 fig3a:100 fig3a:400:3 cal:30:7 cal:60:7 cal:120:6"}
RUNGS=${RUNGS:-5}
echo "# contact-stiffness ladder: tools/kn_jobs.sh (OUT=$OUT)"
. "$(dirname "$0")/layer.sh"
for c in $CASES; do
  kind=${c%%:*}; H=${c#*:}; R=$RUNGS
  case $H in *:*) R=${H#*:}; H=${H%%:*} ;; esac
  case $kind in
    fig3a) cfg=configs/paper_fig3.ini; init=$PREP3A/H${H}_s1.h5; se=0.5; snap=0.3; base=$(layer_kn "$H") ;;
    cal) cfg=configs/paper_fig2.ini; init=$PREPCAL/cal_H$H.h5; se=2; snap=0.5; base=$(cal_kn "$H") ;;
    *) echo "kn_jobs.sh: case $c: the kind must be fig3a or cal" >&2; exit 2 ;;
  esac
  k=0
  while [ "$k" -lt "$R" ]; do
    kn=$(awk -v b="$base" -v k="$k" 'BEGIN { printf "%.0f", b * 4 ^ k }'); kt=$(awk -v k="$kn" 'BEGIN { printf "%.0f", k / 4 }')
    name=${kind}_H${H}_kn$kn; ds=$(layer_disp_step "$kn")
    echo "sh tools/run_job.sh $OUT/$name $BIN run $cfg --set init=$init --set init_frame=0 --set H=$H --set kn=$kn --set kt=$kt --set strain_end=$se --set prep_strain_min=0.02 --set prep_strain_max=0.02 --set prep_window=0.01 --set out_dgamma=0.01 --set snap_dgamma=$snap --set progress=0 --set seed=1 ${ds}--set output=$OUT/$name.h5"
    k=$((k + 1))
  done
done
