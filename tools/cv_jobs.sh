#!/bin/sh
# Job list of Fig 3c's constant-volume limit tested in the DEM (docs/physics.md §9 "The
# constant-volume limit in the DEM"; report section of the same name), printed on stdout (run it
# with tools/jobs.sh run). One Lees–Edwards steady run (configs/cv_fig3c.ini) per (phi, J_f, seed):
# the box held at phi and sheared at the rate of a Fig 3c step to J_f from P_ext = P_HAT P_rep,
# rate = P_HAT J_f f_rep (f_rep = 1; docs/physics.md §2). The model's steady state at that phi and
# rate is its P_constant_volume; past J_max(phi) it has none.
#   PHIS   the area fractions: the flow rule's phi at J_i = 1e-3 (0.8152) and the phi_bulk of the
#          Fig 3c H/a = 400 preparations (0.8176 seed 1, 0.8190 a second seed's)
#   JFS    the step rates (the model's J_max from those phi: 0.0014-0.0023 on the fitted rules)
#   SEEDS  packing seeds; STRAIN the strain of each run (averages over strains >= STRAIN / 2)
#   SIZES  N:phi:J_f... runs of another particle number (finite size), seed 1
#   RISE   phi:J_f... short runs (RISE_STRAIN, outputs every 0.002) at the rates of the Fig 3c
#          layers' onset (0.0063-0.0085 at H/a = 400): the strain a box needs to jam there
# Environment: OUT (default out/figures/cv), BIN (default build/shearjam), P_HAT (0.75).
set -eu
OUT=${OUT:-out/figures/cv}
BIN=${BIN:-build/shearjam}
PHIS=${PHIS:-"0.8152 0.8176 0.819"}
JFS=${JFS:-"0.001 0.0015 0.002 0.0025 0.003 0.005"}
SEEDS=${SEEDS:-"1 2"}
STRAIN=${STRAIN:-1.5}
SIZES=${SIZES-"4000:0.8176:0.002:0.0025"}
RISE=${RISE-"0.8176:0.0077:0.01:0.02 0.819:0.0063:0.0077:0.01"}
RISE_STRAIN=${RISE_STRAIN:-0.3}
P_HAT=${P_HAT:-0.75}
line() { # name phi J_f seed [extra --set pairs] (its variables are global: l_*)
  l_rate=$(awk -v p="$P_HAT" -v j="$3" 'BEGIN { printf "%.6g", p * j }')
  l_name=$1 l_phi=$2 l_seed=$4; shift 4
  echo "sh tools/run_job.sh $OUT/$l_name $BIN run configs/cv_fig3c.ini --set phi=$l_phi --set rate=$l_rate --set seed=$l_seed $* --set progress=0 --set output=$OUT/$l_name.h5"
}
echo "# Fig 3c's constant-volume limit in the DEM: tools/cv_jobs.sh (OUT=$OUT STRAIN=$STRAIN P_HAT=$P_HAT)"
for phi in $PHIS; do
  for J in $JFS; do
    for s in $SEEDS; do line "phi${phi}_J${J}_s$s" "$phi" "$J" "$s" --set strain_end="$STRAIN"; done
  done
done
for spec in $SIZES; do
  n=${spec%%:*}; rest=${spec#*:}; phi=${rest%%:*}; js=${rest#*:}
  for J in $(echo "$js" | tr ':' ' '); do
    line "N${n}_phi${phi}_J${J}_s1" "$phi" "$J" 1 --set n_particles="$n" --set strain_end="$STRAIN"
  done
done
for spec in $RISE; do
  phi=${spec%%:*}
  for J in $(echo "${spec#*:}" | tr ':' ' '); do
    for s in $SEEDS; do
      line "phi${phi}_J${J}_s$s" "$phi" "$J" "$s" --set strain_end="$RISE_STRAIN" --set out_dgamma=0.002
    done
  done
done
