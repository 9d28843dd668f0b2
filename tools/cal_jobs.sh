#!/bin/sh
# Job lists of the gamma0 calibration transients (docs/physics.md §9, tools/calibrate_gamma0.py):
# walls, P_hat = 0.75, J_i = 1e-3 -> J_f = 0.1 (the Fig 2 conditions), strain 2 after the step, at
# several H with N = 400 H / 30 (l_x ~ 20 a), the packing filled at layer_phi H 0.75
# (tools/layer.sh: 0.81 at these H, the config's 0.816 is Fig 2's at H = 400 a). Two stages, as in
# tools/fig3a_jobs.sh:
#   STAGE=prep  the preparation and a step on the preparation's springs, kn = cal_kn H =
#               400 max(1, (H / 60)^2), kt = kn / 4, in $OUT_PREP (the soft reference of the stiffness check;
#               its first frame of the step phase is the prepared packing);
#   STAGE=main  from that frame (init_frame = 0) a 0.02 strain re-preparation and the step on
#               kn = layer_kn_step H 4 (the P_hat = 0.75 pressure after the step is ~ 4 times the
#               P_hat = 0.2 one of Fig 3a at the same H), kt = kn / 4, disp_max = layer_disp_step
#               kn, in $OUT: the runs gamma0 is fitted to.
# JFS: the J_f of the main stage (default 0.1, the config's), each on kn = layer_kn_step H
# (4 J_f / 0.1); a J_f other than 0.1 names its run cal_H<H>_J<J_f> (the gamma0-against-pressure
# check of docs/physics.md §9, in out/figures/cal_jf). Printed on stdout; run with tools/jobs.sh
# run (the prep list first). Environment: OUT (out/figures/cal), OUT_PREP (OUT_prep), BIN, HS,
# JFS, STAGE (main).
set -eu
OUT=${OUT:-out/figures/cal}
OUT_PREP=${OUT_PREP:-${OUT}_prep}
BIN=${BIN:-build/shearjam}
HS=${HS:-"30 60 120 240"}
JFS=${JFS:-0.1}
STAGE=${STAGE:-main}
echo "# gamma0 calibration transients, stage $STAGE: tools/cal_jobs.sh (OUT=$OUT, OUT_PREP=$OUT_PREP)"
. "$(dirname "$0")/layer.sh"
for H in $HS; do
  if [ "$STAGE" = prep ]; then
    phi=$(layer_phi "$H" 0.75)
    N=$(awk -v h="$H" 'BEGIN { printf "%d", 400 * h / 30 }')
    kn=$(cal_kn "$H"); kt=$(layer_kt "$kn")
    echo "sh tools/run_job.sh $OUT_PREP/cal_H$H $BIN run configs/paper_fig2.ini --set phi=$phi --set H=$H --set n_particles=$N --set kn=$kn --set kt=$kt --set strain_end=2 --set prep_strain_min=0.5 --set prep_strain_max=3 --set prep_window=0.25 --set out_dgamma=0.01 --set snap_dgamma=0.5 --set progress=0 --set output=$OUT_PREP/cal_H$H.h5"
  else
    for JF in $JFS; do
      # the config's J_f = 0.1: cal_H<H>; another J_f: cal_H<H>_J<JF>, with J_f set
      if [ "$JF" = 0.1 ]; then name=cal_H$H; jf=""; else name=cal_H${H}_J$JF; jf="--set J_f=$JF "; fi
      kn=$(layer_kn_step_jf "$H" "$JF"); kt=$(layer_kt "$kn")
      ds=$(layer_disp_step "$kn" "$JF")
      echo "sh tools/run_job.sh $OUT/$name $BIN run configs/paper_fig2.ini --set init=$OUT_PREP/cal_H$H.h5 --set init_frame=0 --set H=$H ${jf}--set kn=$kn --set kt=$kt --set strain_end=2 --set prep_strain_min=0.02 --set prep_strain_max=0.02 --set prep_window=0.01 --set out_dgamma=0.01 --set snap_dgamma=0.5 --set progress=0 ${ds}--set output=$OUT/$name.h5"
    done
  fi
done
