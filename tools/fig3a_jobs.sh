#!/bin/sh
# Job lists of the Fig 3a DEM points (docs/physics.md §8): walls, P_hat = 0.2, J_i = 1e-3 -> J_f = 0.1,
# strain 0.6 after the step up to H = 400 a (the P_b(0+) estimator of tools/pb_early.py looks up to
# 0.5) and 0.04 above it (layer_step_end: the peak is at strain 0.013-0.018 from H = 200 a; the
# mu_p = 0 steps 0.6, and above H = 800 a none: layer_mu0_step), H/a in
# $HS with N = 400 H / 30 (l_x ~ 20 a), seeds $SEEDS, the packing filled at layer_phi H 0.2
# (tools/layer.sh: 0.80 below H = 30 a, 0.81 below 300 a, above it the steady phi_bulk 0.818 of
# this preparation; docs/campaign.md "Fig 3a with steady preparations") or at $PHI when set.
# MU0=1 adds the frictionless comparison (mu_p = 0) at the same H, seed 1. EXTRA_SEEDS="H:seed
# ..." adds a seed at one H (tools/figures.sh: where a seed's preparation stops unsteady at its
# cap, so that the report's mean still has three steady seeds there). JI=J sets the
# preparation's J_i (default the paper's 1e-3, the config's) in both stages and names the runs
# H<H>_Ji<J>_<seed>: a denser preparation, beyond the paper (report "A denser preparation");
# STEP_END=S sets the steps' strain_end instead of layer_step_end, PREP_END=S the preparation
# runs' (default layer_prep_end: 0.6, their step on the soft springs, STAGE=prep below; 1e-3 for
# the frictional ones above H = 800 a). STACK="H:H0 ..." prepares the layer of thickness H from
# the prepared layer of H0 of the same name (seed, mu0, J_i) instead of a random packing: its
# first frame of the step phase restacked to the wall gap H (system.init_height, docs/physics.md
# §8 "A thick layer from a thinner one"), from $STACK_PREP (default $OUT_PREP, where H0's line
# must come before this one). Two stages, as in tools/fig3c_jobs.sh:
#   STAGE=prep  one transient per (H, seed) in $OUT_PREP: the preparation at J_i with the
#               criterion of docs/physics.md §8 (prep_strain_min 0.5, at most 3) on the
#               preparation's springs, kn = layer_kn_prep H NAME (layer_kn H, soft for the
#               frictional seeds above H = 800 a), kt = kn / 4, and the step to J_f on those
#               same springs: the soft reference of the stiffness check (report "Contact
#               stiffness"). Its first particle frame of the step phase is the prepared packing.
#   STAGE=main  the Fig 3a point: from that frame (system.init, init_frame = 0) a re-preparation
#               at J_i of layer_reprep H strain (0.2 up to H = 400 a, 0.02 above: the springs'
#               change raises the pressure, and 0.02 left it in P_b(0+) at H = 50-100 a; the
#               file holds no contact history, and at P_hat = 0.2 the packing has no frictional
#               contact, so none is lost; above H = 800 a without friction, layer_step_prep_mu)
#               and the step to J_f on the step's springs, kn = layer_kn_step H, kt = kn / 4,
#               disp_max = layer_disp_step kn (the P_b peak needs it as the dilation does:
#               docs/physics.md §8), in $OUT.
# STARTS="L ...": in place of each frictional seed's Fig 3a point, its steps after re-preparations
# of L strain each, named H<H>_s<seed>_r<L> (mu0 and STAGE=prep print none: the packings are
# those of $OUT_PREP): one packing stepped from several instants of one re-preparation, the
# report's "The seeds' spread" (docs/physics.md §8 "Where the seeds' spread comes from").
# Run the prep list first (tools/figures.sh does; on Slurm: --dependency=afterok). Printed on
# stdout (tools/jobs.sh run).
set -eu
OUT=${OUT:-out/figures/fig3a}
OUT_PREP=${OUT_PREP:-${OUT}_prep}
BIN=${BIN:-build/shearjam}
HS=${HS:-"12.5 25 50 100"}
SEEDS=${SEEDS:-"1 2 3"}
MU0=${MU0:-1}
STAGE=${STAGE:-main}
echo "# Fig 3a DEM points, stage $STAGE: tools/fig3a_jobs.sh (OUT=$OUT, OUT_PREP=$OUT_PREP)"
. "$(dirname "$0")/layer.sh"
# the preparation's settings at the current H; $1: the strain_end of its step on its own (soft)
# springs
prep_common() { echo "--set phi=$phi --set H=$H --set n_particles=$N --set kn=$kn --set kt=$kt --set strain_end=$1 --set prep_strain_min=0.5 --set prep_strain_max=3 --set prep_window=0.25 --set out_dgamma=0.01 --set snap_dgamma=0.3 --set progress=0"; }
# the step's settings at the current H after a re-preparation of $1 strain
step() { echo "--set init_frame=0 --set H=$H --set kn=$ks --set kt=$kts --set strain_end=$se --set prep_strain_min=$1 --set prep_strain_max=$1 --set prep_window=0.01 --set out_dgamma=0.01 --set snap_dgamma=0.3 --set progress=0"; }
# STARTS lists steps only
if [ -n "${STARTS:-}" ] && [ "$STAGE" = prep ]; then exit 0; fi
for H in $HS; do
  N=$(layer_n "$H"); phi=${PHI:-$(layer_phi "$H" 0.2)}
  ks=$(layer_kn_step "$H"); kts=$(layer_kt "$ks"); ds=$(layer_disp_step "$ks")
  rp=$(layer_reprep "$H")
  names=""
  for s in $SEEDS; do names="$names s$s"; done
  for hs in ${EXTRA_SEEDS:-}; do
    [ "${hs%%:*}" = "$H" ] && names="$names s${hs#*:}"
  done
  [ "$MU0" = 1 ] && [ -z "${STARTS:-}" ] && names="$names mu0"
  for c in $names; do
    # mu_p = 0 has no early peak: its P_b wanders over the whole 0.6 (13-25 P_rep at H = 400 a;
    # on 0.04 at H = 800 a it fell from 13 to 8), so its step runs to 0.6 at every H up to 800 a
    case $c in mu0) seed=1; mu="--set mu_p=0 "; se=0.6 ;; *) seed=${c#s}; mu=""; se=$(layer_step_end "$H") ;; esac
    # above H = 800 a the frictionless point is the preparation run's own step (layer_mu0_step)
    if [ "$STAGE" != prep ] && [ "$c" = mu0 ] && [ "$(layer_mu0_step "$H")" = 0 ]; then continue; fi
    se=${STEP_END:-$se}
    kn=$(layer_kn_prep "$H" "$c"); kt=$(layer_kt "$kn")
    common=$(prep_common "${PREP_END:-$(layer_prep_end "$H" "$c")}")
    name=H${H}_$c; ji=""
    if [ -n "${JI:-}" ]; then name=H${H}_Ji${JI}_$c; ji="--set J_i=$JI "; fi
    from=""
    for hh in ${STACK:-}; do
      [ "${hh%%:*}" = "$H" ] && from=${hh#*:}
    done
    if [ "$STAGE" = prep ] && [ -n "$from" ]; then
      src=${STACK_PREP:-$OUT_PREP}/$(echo "$name" | sed "s/^H$H/H$from/").h5
      # the restacked layer's own count and fill: no phi, no n_particles
      stacked=$(echo "$common" | sed 's/--set phi=[^ ]* //; s/--set n_particles=[^ ]* //')
      echo "sh tools/run_job.sh $OUT_PREP/$name $BIN run configs/paper_fig3.ini --set init=$src --set init_frame=0 --set init_height=$H $stacked --set seed=$seed $mu$ji--set output=$OUT_PREP/$name.h5"
    elif [ "$STAGE" = prep ]; then
      echo "sh tools/run_job.sh $OUT_PREP/$name $BIN run configs/paper_fig3.ini $common --set seed=$seed $mu$ji--set output=$OUT_PREP/$name.h5"
    else
      for L in ${STARTS:-$rp}; do
        o=$name; [ -n "${STARTS:-}" ] && o=${name}_r$L
        echo "sh tools/run_job.sh $OUT/$o $BIN run configs/paper_fig3.ini --set init=$OUT_PREP/$name.h5 $(step "$L") --set seed=$seed $mu$(layer_step_prep_mu "$H")${ds}$ji--set output=$OUT/$o.h5"
      done
    fi
  done
done
