#!/bin/sh
# Job list of the Fig 3a DEM points (docs/physics.md §8): walls, P_hat = 0.2, J_i = 1e-3 -> J_f = 0.1,
# strain 0.6 after the step (the P_b(0+) estimator of tools/pb_early.py looks up to 0.5), H/a in
# $HS with N = 400 H / 30 (l_x ~ 20 a), seeds $SEEDS, the packing filled at layer_phi H 0.2
# (tools/layer.sh: 0.80 below H = 30 a, 0.81 below 300 a, above it the steady phi_bulk 0.818 of
# this preparation; README "Fig 3a with steady preparations") or at $PHI when set, springs
# kn = 400 max(1, (H / 100)^2), kt = kn / 4. MU0=1 adds the frictionless comparison (mu_p = 0) at
# the same H, seed 1. Printed on stdout (tools/jobs.sh run).
set -eu
OUT=${OUT:-out/figures/fig3a}
BIN=${BIN:-build/shearjam}
HS=${HS:-"12.5 25 50 100"}
SEEDS=${SEEDS:-"1 2 3"}
MU0=${MU0:-1}
echo "# Fig 3a DEM points: tools/fig3a_jobs.sh (OUT=$OUT)"
. "$(dirname "$0")/layer.sh"
for H in $HS; do
  N=$(layer_n "$H"); phi=${PHI:-$(layer_phi "$H" 0.2)}; kn=$(layer_kn "$H"); kt=$(layer_kt "$kn")
  common="--set phi=$phi --set H=$H --set n_particles=$N --set kn=$kn --set kt=$kt --set strain_end=0.6 --set prep_strain_min=0.5 --set prep_strain_max=3 --set prep_window=0.25 --set out_dgamma=0.01 --set snap_dgamma=0.3 --set progress=0"
  for s in $SEEDS; do
    echo "sh tools/run_job.sh $OUT/H${H}_s$s $BIN run configs/paper_fig3.ini $common --set seed=$s --set output=$OUT/H${H}_s$s.h5"
  done
  if [ "$MU0" = 1 ]; then
    echo "sh tools/run_job.sh $OUT/H${H}_mu0 $BIN run configs/paper_fig3.ini $common --set seed=1 --set mu_p=0 --set output=$OUT/H${H}_mu0.h5"
  fi
done
