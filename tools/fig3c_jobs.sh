#!/bin/sh
# Job lists of the Fig 3c DEM points (docs/physics.md §8, §9): walls, P_hat = 0.75, J_i = 1e-3 ->
# J_f in $JFS, strain layer_step_end_jf H J_f after the step (0.6 up to H = 100 a: the P_b(0+)
# estimator looks up to 0.5; above it the peak only, tools/layer.sh), at H/a in $HS
# with N = 400 H / 30 (l_x ~ 20 a), seeds $SEEDS, the packing filled at layer_phi H 0.75
# (tools/layer.sh: 0.80 below H = 30 a, 0.81 below 300 a, above it 0.816, near the steady
# phi_bulk of this preparation, 0.8171 at H = 100 a; filled at 0.81 the H = 400 a layer still
# compacts after 3 strains, docs/campaign.md "Fig 3a with steady preparations") or at $PHI when
# set.
# The preparation is shared by the J_f values of one (H, seed):
#   STAGE=prep  one transient per (H, seed) that prepares at J_i with the preparation criterion
#               (prep_strain_min 0.5, at most 3) and stops right after the step (strain 1e-3);
#               its last particle frame is the prepared packing, OUT/prep_H<H>_s<seed>.h5;
#   STAGE=main  one run per (H, seed, J_f) from that frame (system.init): a 0.02 strain
#               re-preparation at J_i (the file holds no contact history; the packing is
#               frictionless at P_hat = 0.75, so none is lost), then the step to J_f; H is
#               given again only so that /parameters carries the nominal H the plots group by.
# Run the prep list before the main list (tools/figures.sh does; on Slurm submit the main array
# with --dependency=afterok:<prep job id>). Springs follow the expected pressure (P_b(0+) grows
# ~ H^2 and ~ J_f, and at P_hat = 0.75 it is ~ 4 times Fig 3a's): the steps use
# kn = layer_kn_step H (4 J_f / 0.1) (tools/layer.sh), kt = kn / 4, disp_max = layer_disp_step
# kn J_f (docs/physics.md §8; below J_f = 0.01 its transition rule, §9); the prep runs use
# kn = layer_kn H = 400 max(1, (H/100)^2) (their pressure is P_ext). Printed on stdout.
set -eu
OUT=${OUT:-out/figures/fig3c}
BIN=${BIN:-build/shearjam}
HS=${HS:-"25 100 400"}
JFS=${JFS:-"0.002 0.005 0.01 0.03 0.1 0.3 1"}
SEEDS=${SEEDS:-"1"}
STAGE=${STAGE:-main}
echo "# Fig 3c DEM points, stage $STAGE: tools/fig3c_jobs.sh (OUT=$OUT)"
. "$(dirname "$0")/layer.sh"
for H in $HS; do
  for s in $SEEDS; do
    prep=$OUT/prep_H${H}_s$s
    if [ "$STAGE" = prep ]; then
      N=$(layer_n "$H"); phi=${PHI:-$(layer_phi "$H" 0.75)}; kn=$(layer_kn "$H"); kt=$(layer_kt "$kn")
      echo "sh tools/run_job.sh $prep $BIN run configs/paper_fig3.ini --set P_hat=0.75 --set phi=$phi --set H=$H --set n_particles=$N --set kn=$kn --set kt=$kt --set J_f=1e-3 --set strain_end=1e-3 --set prep_strain_min=0.5 --set prep_strain_max=3 --set prep_window=0.25 --set progress=0 --set seed=$s --set output=$prep.h5"
      continue
    fi
    for JF in $JFS; do
      kn=$(layer_kn_step_jf "$H" "$JF"); kt=$(layer_kt "$kn"); ds=$(layer_disp_step "$kn" "$JF"); se=$(layer_step_end_jf "$H" "$JF")
      echo "sh tools/run_job.sh $OUT/H${H}_J${JF}_s$s $BIN run configs/paper_fig3.ini --set init=$prep.h5 --set H=$H --set P_hat=0.75 --set J_f=$JF --set kn=$kn --set kt=$kt --set strain_end=$se --set prep_strain_min=0.02 --set prep_strain_max=0.02 --set prep_window=0.01 --set out_dgamma=0.01 --set snap_dgamma=0.3 --set progress=0 --set seed=$s ${ds}--set output=$OUT/H${H}_J${JF}_s$s.h5"
    done
  done
done
