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
# STAGE=step prints instead boxes on stiff springs stepped as the layers are (report "Fig 3c's
# constant-volume limit in the DEM"): per (phi, seed) a box sheared at J_f = JI (1e-3, the layers'
# J_i) for PRE_STRAIN (1) strain (OUT/pre/phiPHI_sSEED; a generated packing starts jammed on such
# springs, this unjams it), then from its last frame one box per J_f stepped to J_f, STEP_STRAIN
# (0.3) long with outputs every 0.002, all on KN (default the H/a = 400 layer's step to J_f =
# 0.01, tools/layer.sh layer_kn_step_jf: 163 840; kt = KN / 4). disp_max: layer_disp_step KN J_f
# for each step, the layers' (below J_f = 0.01 its transition rule, 3.125e-4 on 163 840), and
# the high-pressure rule (1.25e-3) for the pre-shear, whose P stays near 1 P_rep. On k_n = 4000
# boxes at phi = 0.819 jam at J_f = 0.0063 within 0.04 strain; pre-sheared and stepped on
# k_n = 103 219 they flow at 5 P_rep, as the H/a = 400 layer's bulk does (2026-12-24, by hand).
# On KN both seeds flow up to J_f = 0.0063 (phi = 0.819) and 0.0077 (0.8176) and jam from 0.0077
# and 0.0085: the brackets of the two H/a = 400 layers' onset (2026-12-24, 24 runs, 5971 s).
# That is the time step's (disp_max 1.25e-3 on KN, as the layers' steps then): stepped on
# 3.125e-4 the box at phi = 0.819 jams at J_f = 0.005 and 0.0063 at once and still flows at
# 0.0025 (docs/physics.md §9 "The transition on the steps' springs, and their time step", "A
# time step for the transition"): the steps below J_f = 0.01 now take that disp_max.
# A box pre-sheared on k_n = 4000 and stepped on 103 219 carries its soft overlaps into the stiff
# springs (contact forces x 26 at the step) and jammed at once in one seed of two.
#   STEPS  phi:J_f... per phi the J_f of the steps, every seed of SEEDS
# Environment: OUT (default out/figures/cv; out/figures/cv_step with STAGE=step), BIN (default
# build/shearjam), P_HAT (0.75).
set -eu
STAGE=${STAGE:-main}
case $STAGE in
  main) OUT=${OUT:-out/figures/cv} ;;
  step) OUT=${OUT:-out/figures/cv_step} ;;
  *) echo "cv_jobs.sh: STAGE must be main or step, not '$STAGE'" >&2; exit 2 ;;
esac
BIN=${BIN:-build/shearjam}
PHIS=${PHIS:-"0.8152 0.8176 0.819"}
JFS=${JFS:-"0.001 0.0015 0.002 0.0025 0.003 0.005"}
SEEDS=${SEEDS:-"1 2"}
STRAIN=${STRAIN:-1.5}
SIZES=${SIZES-"4000:0.8176:0.002:0.0025"}
RISE=${RISE-"0.8176:0.0077:0.01:0.02 0.819:0.0063:0.0077:0.01"}
RISE_STRAIN=${RISE_STRAIN:-0.3}
P_HAT=${P_HAT:-0.75}
JI=${JI:-0.001}
STEPS=${STEPS-"0.819:0.0063:0.0077:0.005:0.01:0.0025 0.8176:0.0077:0.0085:0.005:0.01:0.0025"}
STEP_STRAIN=${STEP_STRAIN:-0.3}
PRE_STRAIN=${PRE_STRAIN:-1}
line() { # name phi J_f seed [extra --set pairs] (its variables are global: l_*)
  l_rate=$(awk -v p="$P_HAT" -v j="$3" 'BEGIN { printf "%.6g", p * j }')
  l_name=$1 l_phi=$2 l_seed=$4; shift 4
  echo "sh tools/run_job.sh $OUT/$l_name $BIN run configs/cv_fig3c.ini --set phi=$l_phi --set rate=$l_rate --set seed=$l_seed $* --set progress=0 --set output=$OUT/$l_name.h5"
}
if [ "$STAGE" = step ]; then
  . "$(dirname "$0")/layer.sh"
  KN=${KN:-$(layer_kn_step_jf 400 0.01)}
  springs="--set kn=$KN --set kt=$(layer_kt "$KN") "
  # the pre-shear at J_i takes the high-pressure rule's disp_max, each step its J_f's
  pre_dm=$(layer_disp_step "$KN")
  echo "# Fig 3c's constant-volume limit, boxes stepped: STAGE=step tools/cv_jobs.sh (OUT=$OUT KN=$KN)"
  for spec in $STEPS; do
    phi=${spec%%:*}
    for s in $SEEDS; do
      # shellcheck disable=SC2086
      line "pre/phi${phi}_s$s" "$phi" "$JI" "$s" $springs$pre_dm--set strain_end="$PRE_STRAIN" \
        --set snap_dgamma=0.5
    done
  done
  for spec in $STEPS; do
    phi=${spec%%:*}
    for J in $(echo "${spec#*:}" | tr ':' ' '); do
      dm=$(layer_disp_step "$KN" "$J")
      for s in $SEEDS; do
        # shellcheck disable=SC2086
        line "H400_phi${phi}_J${J}_s$s" "$phi" "$J" "$s" --set init="$OUT/pre/phi${phi}_s$s.h5" \
          $springs$dm--set strain_end="$STEP_STRAIN" --set out_dgamma=0.002
      done
    done
  done
  exit 0
fi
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
