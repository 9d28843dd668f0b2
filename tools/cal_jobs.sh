#!/bin/sh
# Job list of the gamma0 calibration transients (docs/physics.md §9, tools/calibrate_gamma0.py):
# walls, P_hat = 0.75, J_i = 1e-3 -> J_f = 0.1 (the Fig 2 conditions), strain 2 after the step, at
# several H with N = 400 H / 30 (l_x ~ 20 a), the packing filled at layer_phi H 0.75
# (tools/layer.sh: 0.81 at these H, the config's 0.816 is Fig 2's at H = 400 a) and the springs
# stiffened with the expected pressure, kn = 400 (H / 60)^2 (at least 400), kt = kn / 4.
# Printed on stdout; run with tools/jobs.sh run. Environment: OUT (out/figures/cal), BIN, HS.
set -eu
OUT=${OUT:-out/figures/cal}
BIN=${BIN:-build/shearjam}
HS=${HS:-"30 60 120 240"}
echo "# gamma0 calibration transients: tools/cal_jobs.sh (OUT=$OUT)"
. "$(dirname "$0")/layer.sh"
for H in $HS; do
  phi=$(layer_phi "$H" 0.75)
  N=$(awk -v h="$H" 'BEGIN { printf "%d", 400 * h / 30 }')
  kn=$(awk -v h="$H" 'BEGIN { k = 400 * (h / 60) ^ 2; if (k < 400) k = 400; printf "%.6g", k }')
  kt=$(awk -v k="$kn" 'BEGIN { printf "%.6g", k / 4 }')
  echo "sh tools/run_job.sh $OUT/cal_H$H $BIN run configs/paper_fig2.ini --set phi=$phi --set H=$H --set n_particles=$N --set kn=$kn --set kt=$kt --set strain_end=2 --set prep_strain_min=0.5 --set prep_strain_max=3 --set prep_window=0.25 --set out_dgamma=0.01 --set snap_dgamma=0.5 --set progress=0 --set output=$OUT/cal_H$H.h5"
done
