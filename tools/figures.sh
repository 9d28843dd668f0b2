#!/bin/sh
# make figures: the paper's figures from our own runs (docs/physics.md §10), into out/figures/,
# and out/figures/report.md (tools/report.py: DEM against the model, fits, run times).
#   FIGURES=quick (default): reduced DEM runs (N = 166-800, one seed) and the
#                            continuum model on the committed fits (configs/flowrules_fit.ini,
#                            gamma0 = 0.28 from the tools/cal_jobs.sh transients on the step's
#                            springs, docs/campaign.md 2026-12-21); 132 s on 2 cores (2026-12-21)
#   FIGURES=paper          : the paper's DEM sizes and beyond: Fig 2 / Movie 1 at H/a = 400
#                            (N = 5333, the Fig 3c preparation), the SM Fig 1 grid
#                            (tools/sm1_jobs.sh), the gamma0 transients (tools/cal_jobs.sh),
#                            Fig 3a to H/a = 1600
#                            (tools/fig3a_jobs.sh), Fig 3c at H/a = 25, 100, 400
#                            (tools/fig3c_jobs.sh); the model then runs on what these runs fit
#                            (OUT/flowrules_fit.ini and gamma0 from OUT/cal/gamma0.txt).
#                            Days on 2 cores: meant for a cluster (the Slurm export below)
# The DEM cases are two job lists (one command line per run, tools/run_job.sh): $OUT/jobs_prep.txt
# (the preparations of the transients: Fig 3a, the gamma0 runs, the shared Fig 3c ones) and
# $OUT/jobs.txt (everything else, the steps starting from those preparations). Here they run
# by size tier ($OUT/tiers/: each tier's preparations, then its steps, the steps of one tier
# beside the preparations of the next; below) with GNU parallel, JOBS at a time (default: the
# cores), by tools/jobs.sh; a re-run skips the finished cases (their .done markers; REDO=1
# reruns). A failed run stops the script after its list, before the later tiers and the plots.
# When a tier's steps are done the paper tier writes an interim report (INTERIM=0: not). On a
# cluster: `FIGURES=paper JOBS_ONLY=1 sh tools/figures.sh` writes the lists only; submit the
# stage lists $OUT/tiers/stage1.txt ... in order, each Slurm array (`sh tools/jobs.sh slurm
# LIST`) afterok the one before (README "Sweeps"); `FIGURES=paper sh tools/figures.sh`
# afterwards finds every run done and only fits and plots (SKIP_RUNS=1: from what is there so
# far).
set -eu
BIN=build/shearjam
PY=/usr/bin/python3
OUT=${FIGURES_OUT:-out/figures}  # where everything goes (FIGURES_OUT=DIR: elsewhere)
MODE=${FIGURES:-quick}
case "$MODE" in quick|paper) ;; *) echo "figures: FIGURES=$MODE: must be quick or paper" >&2; exit 2 ;; esac
mkdir -p "$OUT"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} OPENBLAS_NUM_THREADS=1

LIST=$OUT/jobs.txt
PREPS=$OUT/jobs_prep.txt
G0_QUICK=0.28  # the quick tier's gamma0 (header)
echo "# DEM cases of tools/figures.sh (FIGURES=$MODE)" > "$LIST"
echo "# shared preparations of tools/figures.sh (FIGURES=$MODE): run before $LIST" > "$PREPS"
run() { # name, config, overrides...: one job line
  name=$1; cfg=$2; shift 2
  echo "sh tools/run_job.sh $OUT/$name $BIN run $cfg --set output=$OUT/$name.h5 --set progress=0 $*" >> "$LIST"
}
sets() { for kv in "$@"; do printf -- '--set %s ' "$kv"; done; }

# ---- DEM job lists
if [ "$MODE" = paper ]; then
  # Fig 2 / Movie 1: the step J_f = 0.1 from the Fig 3c preparation at H/a = 400 (P_hat = 0.75,
  # J_i = 1e-3: the same set-up; OUT/fig3c/prep_H400_s1.h5 of tools/fig3c_jobs.sh, in the prep
  # list), on the step's springs and time step (tools/layer.sh) after a 0.02 strain
  # re-preparation, as the Fig 3c point J_f = 0.1 does; this run goes on to strain S2
  . tools/layer.sh
  H2=400; S2=5; K2=$(layer_kn_step_jf $H2 0.1)
  FIG2="$(sets H=$H2 init=$OUT/fig3c/prep_H${H2}_s1.h5 kn=$K2 kt=$(layer_kt "$K2") \
      prep_strain_min=0.02 prep_strain_max=0.02 prep_window=0.01 strain_end=$S2) $(layer_disp_step "$K2")"
  OUT=$OUT/sm1 BIN=$BIN sh tools/sm1_jobs.sh | grep -v '^#' >> "$LIST"
  # the transition on the steps' fixed springs (report "The transition on the steps' springs"):
  # "H400" in their names puts them with tier 2 (the H/a = 400 Fig 3c step's springs)
  OUT=$OUT/sm1_kn BIN=$BIN SPRINGS=step sh tools/sm1_jobs.sh | grep -v '^#' >> "$LIST"
  # gamma0 transients and Fig 3a: preparations (with a step on their own springs, the soft
  # reference) in the prep list, the steps on the step springs in the main list
  for st in prep main; do
    [ $st = prep ] && L=$PREPS || L=$LIST
    OUT=$OUT/cal BIN=$BIN STAGE=$st sh tools/cal_jobs.sh | grep -v '^#' >> "$L"
    # gamma0 against the pressure at one H (docs/physics.md §9), from the same preparation
    [ $st = main ] && OUT_PREP=$OUT/cal_prep OUT=$OUT/cal_jf BIN=$BIN HS=60 JFS="0.03 0.3" \
        sh tools/cal_jobs.sh | grep -v '^#' >> "$L"
    # seed 1 at H/a = 800 stops its preparation unsteady at the 3-strain cap (still dilating:
    # phi_bulk 0.8187 -> 0.8161, P_b/P_ext 0.63), which the report leaves out: seed 4 is the third
    OUT=$OUT/fig3a BIN=$BIN STAGE=$st HS="12.5 25 50 100 200 400 800 1600" EXTRA_SEEDS="800:4" \
        sh tools/fig3a_jobs.sh | grep -v '^#' >> "$L"
    # restacked preparations checked against fresh ones (report "Restacked preparations against
    # fresh ones"; docs/physics.md §8 "A thick layer from a thinner one"): H/a = 400 from the
    # fresh 200, steps to the peak only. They start below the steady phi_bulk of H/a = 400,
    # compact as slowly as a fresh fill drains, and gave P_b(0+) 835 +- 95 against the fresh
    # layers' 1008 +- 47 (3 seeds each): the figure series stay fresh
    STACK_PREP=$OUT/fig3a_prep OUT=$OUT/fig3a_stack BIN=$BIN STAGE=$st HS=400 MU0=0 \
        STACK="400:200" STEP_END=0.04 PREP_END=0.001 sh tools/fig3a_jobs.sh | grep -v '^#' >> "$L"
    # the seeds' spread (report "The seeds' spread"; docs/physics.md §8 "Where the seeds' spread
    # comes from"): each frictional packing of H/a = 50 and 100 stepped from six more instants
    # of its re-preparation (0.1-0.4 strain), steps only (the packings are fig3a_prep's)
    [ $st = main ] && OUT_PREP=$OUT/fig3a_prep OUT=$OUT/fig3a_starts BIN=$BIN STAGE=main \
        HS="50 100" MU0=0 STARTS="0.1 0.15 0.25 0.3 0.35 0.4" sh tools/fig3a_jobs.sh \
        | grep -v '^#' >> "$L"
    # beyond the paper: the same step from a denser preparation, J_i = 1e-4 (phi_i - phi1 0.023
    # instead of 0.008 at H/a = 200; report "A denser preparation"), steps to the peak only
    OUT=$OUT/fig3a_ji BIN=$BIN STAGE=$st HS="200 400" SEEDS="1 2" MU0=0 JI=1e-4 STEP_END=0.1 \
        sh tools/fig3a_jobs.sh | grep -v '^#' >> "$L"
  done
  # the contact-stiffness ladder (report "Contact stiffness") from those preparations
  PREP3A=$OUT/fig3a_prep PREPCAL=$OUT/cal_prep OUT=$OUT/kn BIN=$BIN sh tools/kn_jobs.sh \
      | grep -v '^#' >> "$LIST"
  # Fig 3c's constant-volume limit in the DEM (report section of that name): Lees-Edwards boxes
  # at the Fig 3c layers' phi, sheared at the steps' rates (50 runs, N = 1000 and 4000); then
  # boxes on stiff springs pre-sheared at J_i (4 runs, with tier 1) and stepped to J_f (20 runs:
  # "H400" in their names puts them with tier 2, after the boxes they start from)
  OUT=$OUT/cv BIN=$BIN sh tools/cv_jobs.sh | grep -v '^#' >> "$LIST"
  OUT=$OUT/cv_step BIN=$BIN STAGE=step sh tools/cv_jobs.sh | grep -v '^#' >> "$LIST"
  C3="HS=\"25 100 400\""
  mkdir -p "$OUT/sm1" "$OUT/sm1_kn" "$OUT/cal" "$OUT/cal_prep" "$OUT/fig3a" "$OUT/fig3a_prep" "$OUT/fig3a_ji" \
      "$OUT/fig3a_ji_prep" "$OUT/fig3a_starts" "$OUT/fig3a_stack" "$OUT/fig3a_stack_prep" \
      "$OUT/fig3c" "$OUT/kn" "$OUT/cv" "$OUT/cv_step/pre"
else
  # reduced: smaller systems and a preparation of at most one strain unit
  # (thin layers do not always pack at the paper configs' phi = 0.81: fill at 0.80)
  PREP="$(sets phi=0.80 prep_strain_min=0.3 prep_strain_max=1 prep_window=0.15)"
  H2=60; S2=1; FIG2="$(sets H=$H2 n_particles=800 strain_end=$S2 kn=400 kt=100) $PREP"
  # Fig 3a/b points (P_hat = 0.2, J_i = 1e-3 -> 0.1): P_b(0+) versus H, one seed, at H of the
  # model sweep (configs/model_fig3.ini)
  OUT=$OUT/fig3a BIN=$BIN HS="12.5 25 50" SEEDS=1 MU0=0 STAGE=prep sh tools/fig3a_jobs.sh \
      | grep -v '^#' >> "$PREPS"
  OUT=$OUT/fig3a BIN=$BIN HS="12.5 25 50" SEEDS=1 MU0=0 STAGE=main sh tools/fig3a_jobs.sh \
      | grep -v '^#' >> "$LIST"
  # SM Fig 1 (reduced): the frictionless (P_hat = 0.1) and frictional (P_hat = 20) branches;
  # springs follow the pressure (README "Time step"): kn = 40 max(P_hat, 1), kt = kn / 4
  for PH in 0.1 20; do
    for J in 0.001 0.01 0.1; do
      # shellcheck disable=SC2046
      run steady_P${PH}_J$J configs/steady_walls.ini $(sets n_particles=400 P_hat=$PH J=$J kn=$( [ "$PH" = 20 ] && echo 800 || echo 40 ) kt=$( [ "$PH" = 20 ] && echo 200 || echo 10 ) strain_end=2)
    done
  done
  C3="HS=25 JFS=\"0.01 0.03 0.1 0.3\""
  mkdir -p "$OUT/fig3a" "$OUT/fig3a_prep" "$OUT/fig3c"
fi
# Fig 2 / Movie 1 (P_hat = 0.75, J_i = 1e-3 -> J_f = 1e-1)
# shellcheck disable=SC2086
run fig2_dem configs/paper_fig2.ini $FIG2
# Fig 3c (P_hat = 0.75, J_i = 1e-3): P_b(0+) versus J_f from one preparation per H
eval "OUT=$OUT/fig3c BIN=$BIN STAGE=prep $C3 sh tools/fig3c_jobs.sh" | grep -v '^#' >> "$PREPS"
eval "OUT=$OUT/fig3c BIN=$BIN STAGE=main $C3 sh tools/fig3c_jobs.sh" | grep -v '^#' >> "$LIST"
echo "figures: $(sh tools/jobs.sh count "$PREPS") preparations in $PREPS, $(sh tools/jobs.sh count "$LIST") DEM runs in $LIST"

# ---- the local order: smallest layers first, so that a campaign cut short (a workstation, a
# lost machine) has finished the figures of the small cases instead of half of every case.
# Tier k holds the runs whose name carries H/a <= 240, <= 400, <= 800 and beyond (a run without
# an H, the SM1 grid, is tier 1); Fig 2 of the paper tier (5 strains at N = 5333, about an
# H/a = 800 seed's cost) goes with tier 3: OUT/tiers/K.prep.txt (its preparations) and
# OUT/tiers/K.txt (its steps), the same lines as the two lists above.
# They run as stages, each one list, each after the one before: stage 1 the preparations of
# tier 1; stage k the steps of tier k - 1 beside the preparations of tier k (which start from
# nothing of tier k - 1); the last stage the steps of the last tier (OUT/tiers/stageS.txt).
# A list runs to its last line before the next starts, so a tier alone would leave cores idle
# while its longest run ends (its preparations: 5 of H/a = 800 on 2 cores; its steps: Fig 2's
# 5 strains beside H/a = 800 steps of 0.04): the next tier's preparations fill them.
TIERS=$OUT/tiers
rm -f "$TIERS"/[0-9].prep.txt "$TIERS"/[0-9].txt "$TIERS"/stage[0-9].txt
mkdir -p "$TIERS"
[ "$MODE" = paper ] && FIG2_TIER=3 || FIG2_TIER=1
split_tiers() { # LIST SUFFIX
  awk -v dir="$TIERS" -v suf="$2" -v fig2="$FIG2_TIER" '
    /^[[:space:]]*#/ || NF == 0 { next }
    { name = $3; sub(/.*\//, "", name); t = 1
      if (name == "fig2_dem") t = fig2
      else if (match(name, /H[0-9]+(\.[0-9]+)?/)) {
        h = substr(name, RSTART + 1, RLENGTH - 1) + 0
        t = (h <= 240) ? 1 : (h <= 400) ? 2 : (h <= 800) ? 3 : 4
      }
      print > (dir "/" t suf) }' "$1"
}
split_tiers "$PREPS" .prep.txt
split_tiers "$LIST" .txt
# Fig 2 first among its tier's steps: the tier's longest run (the H/a = 800 steps stop at 0.04)
F2=$TIERS/$FIG2_TIER.txt
if [ -f "$F2" ] && grep -q ' [^ ]*/fig2_dem ' "$F2"; then
  { grep ' [^ ]*/fig2_dem ' "$F2"; grep -v ' [^ ]*/fig2_dem ' "$F2" || true; } > "$F2.tmp"
  mv "$F2.tmp" "$F2"
fi
# the stages in run order (stage s ends the steps of tier s - 1), and the last one
ORDER=""; NSTAGE=0
for s in 1 2 3 4 5; do
  F=$TIERS/stage$s.txt; : > "$F"
  [ -f "$TIERS/$((s - 1)).txt" ] && cat "$TIERS/$((s - 1)).txt" >> "$F"
  [ -f "$TIERS/$s.prep.txt" ] && cat "$TIERS/$s.prep.txt" >> "$F"
  if [ -s "$F" ]; then ORDER="$ORDER $F"; NSTAGE=$s; else rm -f "$F"; fi
done
# every input a run starts from is written by a line of an earlier stage
# shellcheck disable=SC2086
sh tools/jobs.sh order $ORDER
[ "${JOBS_ONLY:-0}" = 1 ] && exit 0
# SKIP_RUNS=1: fit, plot and report from the runs already there (a campaign still going; the
# report names what is missing, the plots skip unfinished runs)
# The paper tier writes an interim report when a tier's steps are done but the last's (the same
# script with SKIP_RUNS=1: fits, model, plots and report.md from the runs so far), so that a
# campaign of days shows its figures as they come; INTERIM=0 leaves them out.
if [ "${SKIP_RUNS:-0}" != 1 ]; then
  for s in 1 2 3 4 5; do
    [ -f "$TIERS/stage$s.txt" ] || continue
    # JOBS at a time, else every core (tools/jobs.sh)
    sh tools/jobs.sh run "$TIERS/stage$s.txt" ${JOBS:+"$JOBS"}
    if [ "$MODE" = paper ] && [ "${INTERIM:-1}" = 1 ] && [ -f "$TIERS/$((s - 1)).txt" ] \
        && [ "$s" -lt "$NSTAGE" ]; then
      echo "figures: tier $((s - 1)) done: the interim report" >&2
      SKIP_RUNS=1 sh tools/figures.sh
    fi
  done
fi

# ---- fits: the flow rules and gamma0 the model runs on
if [ "$MODE" = paper ]; then
  # the *_stiff runs are the stiffness check, not fit points; fit ranges as in README "Measured";
  # A adjusted to phi_bulk across the transition at J <= 1e-3, where the layers cross it
  # (docs/physics.md §7 "A adjusted to the steady rheology")
  # shellcheck disable=SC2046
  $PY tools/plot_steady.py $(ls $OUT/sm1/*.h5 | grep -v _stiff) $OUT/sm1_steady \
      --write-ini $OUT/flowrules_fit.ini --frictionless-max 0.25 --frictional-min 100 \
      --fit-J-max frictionless=0.03 --fit-J-max frictional=0.01 --A-from phi --A-fit-J-max 1e-3
  FLOW=$OUT/flowrules_fit.ini
  # the model needs both branches' phi and mu laws fitted; plot_steady leaves an unfitted law
  # out of the file (the model would run on its defaults there), e.g. from a partial OUT/sm1
  why=""
  for k in phi0 k0 beta0 mu_J0 mu_k0 mu_alpha0 phi1 k1 beta1 mu_J1 mu_k1 mu_alpha1; do
    grep -q "^$k = " "$FLOW" || why="${why:-$FLOW lacks} $k"
  done
  # and a grid still running (SKIP_RUNS=1) fits what it has: a branch from three J, A from the
  # branches alone (README "Measured": A = 0.61); the model waits for the whole grid
  n_sm1=$(grep -c " $OUT/sm1/" "$LIST" || true)
  n_done=$(find "$OUT/sm1" -name '*.done' | wc -l)
  if [ -z "$why" ] && [ "$n_done" -lt "$n_sm1" ]; then
    why="$n_done of the $n_sm1 SM1 runs are finished"
  fi
  if [ -n "$why" ]; then
    if [ "${SKIP_RUNS:-0}" = 1 ]; then
      echo "figures: $why: the model runs on configs/flowrules_fit.ini" >&2
      FLOW=configs/flowrules_fit.ini
    else
      echo "figures: $why: see $OUT/sm1_steady_fit.txt" >&2
      exit 2
    fi
  fi
  # the same fit with A adjusted instead to the transition on the steps' fixed springs (their
  # finished runs below P_hat = 100 at the steps' time step, not the time-step check's _dm runs;
  # docs/physics.md §9 "The transition on the steps' springs, and their time step"): a report
  # input, the model's figures run on FLOW
  fs=$(for f in "$OUT"/sm1_kn/*.h5; do
    case $f in *_P100_*|*_dm*) ;; *) if [ -f "${f%.h5}.done" ]; then echo "$f"; fi ;; esac
  done)
  if [ -n "$fs" ] && [ "$FLOW" = "$OUT/flowrules_fit.ini" ]; then
    # shellcheck disable=SC2010,SC2046,SC2086
    $PY tools/plot_steady.py $(ls $OUT/sm1/fl_*.h5 $OUT/sm1/fr_*.h5 | grep -v _stiff) $fs \
        $OUT/sm1_kn_steady --write-ini $OUT/flowrules_kn.ini --frictionless-max 0.25 \
        --frictional-min 100 --fit-J-max frictionless=0.03 --fit-J-max frictional=0.01 \
        --A-from phi > /dev/null
  fi
  # gamma0 from the finished calibration runs (cal), and for the stiffness check (report
  # "Contact stiffness") on the preparations' springs (cal_prep) and per rung of the ladder (kn)
  # the finished runs (tools/run_job.sh's .done marker) among the run files given
  finished() { for f in "$@"; do if [ -f "${f%.h5}.done" ]; then echo "$f"; fi; done; }
  for g in "$OUT/cal gamma0 cal_H" "$OUT/cal_prep gamma0 cal_H" "$OUT/kn gamma0_cal cal_H"; do
    # shellcheck disable=SC2086
    set -- $g
    fs=$(finished "$1"/"$3"*.h5)
    # shellcheck disable=SC2086
    if [ -n "$fs" ]; then $PY tools/calibrate_gamma0.py $fs "$1/$2" --flowrules "$FLOW" > /dev/null; fi
  done
  # gamma0 against the pressure at H/a = 60: the other J_f (cal_jf) beside J_f = 0.1 (cal)
  fs=$(finished $OUT/cal_jf/cal_H60_*.h5 $OUT/cal/cal_H60.h5)
  # shellcheck disable=SC2086
  if [ -n "$fs" ]; then $PY tools/calibrate_gamma0.py $fs $OUT/cal_jf/gamma0 --flowrules "$FLOW" > /dev/null; fi
  G0=$(awk '$1 == "gamma0_joint" { print $3 }' "$OUT/cal/gamma0.txt" 2>/dev/null || true)
  if [ -z "$G0" ]; then
    # no finished gamma0 run yet (SKIP_RUNS=1 early in a campaign): the quick tier's committed
    # value, and say so; a full run has them all
    [ "${SKIP_RUNS:-0}" = 1 ] || { echo "figures: no gamma0 in $OUT/cal/gamma0.txt" >&2; exit 2; }
    G0=$G0_QUICK
    echo "figures: no finished gamma0 run in $OUT/cal: the model runs on gamma0 = $G0 (the quick tier's)" >&2
  fi
  # gamma0 and the drag inside the layers, from the finished transients' profiles
  # (tools/gamma0_local.py; report "γ0 and the drag inside the DEM layers"); a report input only,
  # the model below runs on G0
  fs=$(finished $OUT/fig3a/*.h5 $OUT/fig3c/H*.h5 $OUT/cal/cal_H*.h5 $OUT/fig2_dem.h5)
  # shellcheck disable=SC2086
  if [ -n "$fs" ]; then $PY tools/gamma0_local.py $fs $OUT/g0local --flowrules "$FLOW" \
      --write-law $OUT/g0local_law.ini > /dev/null; fi
else
  $PY tools/plot_steady.py $OUT/steady_P*.h5 $OUT/sm1_steady
  FLOW=configs/flowrules_fit.ini; G0=$G0_QUICK
fi
# MODEL_SETS overrides (e.g. MODEL_SETS="" runs the paper's constants with gamma0 = 0.1)
MODEL_SETS=${MODEL_SETS-"--set gamma0=$G0 --set flowrules=$FLOW"}
echo "figures: model with $MODEL_SETS"

# ---- continuum model: Fig 2d (the DEM's H and strain), Fig 3a/b (H sweep), Fig 3c (J_f sweep)
# shellcheck disable=SC2086
$BIN model configs/model_fig2.ini $MODEL_SETS --set H=$H2 --set strain_end=$S2 --set output=$OUT/model_fig2.h5
# shellcheck disable=SC2086
$BIN model configs/model_fig3.ini $MODEL_SETS --sweep H --set output=$OUT/model_fig3.h5
# shellcheck disable=SC2086
$BIN model configs/model_fig3c.ini $MODEL_SETS --sweep Jf --set output=$OUT/model_fig3c.h5

# ---- plots and the report
FIG3A="$OUT/fig3a/*.h5"
# Fig 2 / Movie 1 from the DEM run: finished, or (SKIP_RUNS=1, a campaign still going) the
# strain it has reached, read through its closed segments; without it the model alone
if [ -f "$OUT/fig2_dem.done" ]; then
  FIG2_DEM=$OUT/fig2_dem.h5
elif [ "${SKIP_RUNS:-0}" = 1 ] && [ -f "$OUT/fig2_dem.h5" ]; then
  echo "figures: fig2_dem is not finished: Fig 2 and Movie 1 show the strain it has reached" >&2
  FIG2_DEM=$OUT/fig2_dem.h5
else
  echo "figures: no finished fig2_dem: Fig 2d without the DEM, no Movie 1" >&2
  FIG2_DEM=
fi
if [ -n "$FIG2_DEM" ]; then
  $PY tools/plot_model.py $OUT/model_fig2.h5 $OUT/fig2d --dem "$FIG2_DEM"
  $PY tools/plot_run.py "$FIG2_DEM" $OUT/fig2_dem --log
else
  $PY tools/plot_model.py $OUT/model_fig2.h5 $OUT/fig2d
fi
# shellcheck disable=SC2086
$PY tools/pb_early.py $FIG3A $OUT/pb_early > /dev/null
# Fig 3a: fig3a/*.h5 and, above H/a = 800, the frictionless preparations (fig3.py --dem-dir)
# shellcheck disable=SC2086
$PY tools/fig3.py --sweep-H $OUT/model_fig3.h5 --sweep-Jf $OUT/model_fig3c.h5 \
    --dem $OUT/fig3c/H*.h5 --dem-dir $OUT --out $OUT/fig3
[ -z "$FIG2_DEM" ] || $PY tools/movie.py "$FIG2_DEM" $OUT/movie1
$PY tools/report.py $OUT --flowrules "$FLOW"
echo "figures: done, see $OUT/ and $OUT/report.md"
