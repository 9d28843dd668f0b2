#!/bin/sh
# make figures: the paper's figures from our own runs (docs/physics.md §10), into out/figures/.
#   FIGURES=quick (default): continuum model curves (Fig 2d, 3a-c) + reduced DEM runs
#                            (N = 400-800, preparation <= 1 strain; 4-6 minutes on 2 cores)
#   FIGURES=paper          : the paper's DEM sizes (Fig 2 at H/a = 400, N = 2000), the SM Fig 1
#                            grid (tools/sm1_jobs.sh) and Fig 3a to H/a = 1600 (tools/fig3a_jobs.sh);
#                            many hours on 2 cores, or a cluster via the Slurm export
# The DEM cases are a job list, $OUT/jobs.txt (one command line per run, tools/run_job.sh), run
# with GNU parallel JOBS at a time (default: the cores) by tools/jobs.sh; a re-run skips the
# finished cases (their .done markers; REDO=1 reruns). A failed run stops the script before the
# plots. On a cluster: `FIGURES=paper JOBS_ONLY=1 sh tools/figures.sh` writes the list only,
# `sh tools/jobs.sh slurm out/figures/jobs.txt --time=24:00:00 > figures.sbatch; sbatch
# figures.sbatch` runs it as a Slurm job array, and `sh tools/figures.sh` afterwards only plots.
set -eu
BIN=build/shearjam
PY=/usr/bin/python3
OUT=out/figures
MODE=${FIGURES:-quick}
mkdir -p "$OUT"
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1} OPENBLAS_NUM_THREADS=1

LIST=$OUT/jobs.txt
echo "# DEM cases of tools/figures.sh (FIGURES=$MODE)" > "$LIST"
run() { # name, config, overrides...: one job line
  name=$1; cfg=$2; shift 2
  echo "sh tools/run_job.sh $OUT/$name $BIN run $cfg --set output=$OUT/$name.h5 --set progress=0 $*" >> "$LIST"
}
sets() { for kv in "$@"; do printf -- '--set %s ' "$kv"; done; }

# ---- continuum model: Fig 2d (transient), Fig 3a/b (H sweep), Fig 3c (J_f sweep)
# with the calibrated model: gamma0 from tools/calibrate_gamma0.py and the flow rules fitted to
# our steady DEM runs (README "Measured"); MODEL_SETS="" runs the paper's constants, gamma0 = 0.1
MODEL_SETS=${MODEL_SETS-"--set gamma0=0.53 --set flowrules=configs/flowrules_fit.ini"}
# shellcheck disable=SC2086
$BIN model configs/model_fig2.ini $MODEL_SETS --set output=$OUT/model_fig2.h5
# shellcheck disable=SC2086
$BIN model configs/model_fig3.ini $MODEL_SETS --sweep H --set output=$OUT/model_fig3.h5
# shellcheck disable=SC2086
$BIN model configs/model_fig3c.ini $MODEL_SETS --sweep Jf --set output=$OUT/model_fig3c.h5

# ---- DEM
if [ "$MODE" = paper ]; then
  N=2000; HS=""; FIG2="$(sets H=400)"; STEADY_N=2000; PREP=""
else
  # reduced: smaller systems and a preparation of at most one strain unit
  N=400; HS="15 30 60"; STEADY_N=400
  # (thin layers do not always pack at the paper configs' phi = 0.81: fill at 0.80)
  PREP="$(sets phi=0.80 prep_strain_min=0.3 prep_strain_max=1 prep_window=0.15)"
  FIG2="$(sets H=60 n_particles=800 strain_end=1 kn=400 kt=100) $PREP"
fi
# Fig 2 / Movie 1 (P_hat = 0.75, J_i = 1e-3 -> J_f = 1e-1)
# shellcheck disable=SC2086
run fig2_dem configs/paper_fig2.ini $FIG2
# Fig 3a/b points (P_hat = 0.2): P_b(0+) versus H; the paper tier uses tools/fig3a_jobs.sh below
# (3 seeds, mu_p = 0 comparison, l_x ~ 20 a at every H, strain 0.6 for the estimator)
for H in $HS; do
  # shellcheck disable=SC2046
  run fig3_H$H configs/paper_fig3.ini $(sets H=$H n_particles=$N strain_end=0.1 kn=400 kt=100) $PREP
done
# Fig 3c points (P_hat = 0.75, J_i = 1e-3): P_b(0+) versus J_f at one H
for JF in 0.01 0.03 0.1 0.3; do
  # shellcheck disable=SC2046
  run fig3c_J$JF configs/paper_fig3.ini $(sets H=30 n_particles=$N P_hat=0.75 J_f=$JF strain_end=0.1 kn=400 kt=100) $PREP
done
# SM Fig 1: steady flow rules on the frictionless (P_hat = 0.1) and frictional (P_hat = 20) branches
for PH in 0.1 20; do
  for J in 0.001 0.01 0.1; do
    # shellcheck disable=SC2046
    # springs follow the pressure (README "Time step"): kn = 40 max(P_hat, 1), kt = kn / 4
    run steady_P${PH}_J$J configs/steady_walls.ini $(sets n_particles=$STEADY_N P_hat=$PH J=$J kn=$( [ "$PH" = 20 ] && echo 800 || echo 40 ) kt=$( [ "$PH" = 20 ] && echo 200 || echo 10 ) strain_end=$( [ "$MODE" = paper ] && echo 6 || echo 2 ))
  done
done

if [ "$MODE" = paper ]; then # SM Fig 1 at full resolution (both branches, 3 seeds), Fig 3a to H = 1600
  OUT=$OUT/sm1 BIN=$BIN sh tools/sm1_jobs.sh | grep -v '^#' >> "$LIST"
  OUT=$OUT/fig3a BIN=$BIN HS="12.5 25 50 100 200 400 800 1600" sh tools/fig3a_jobs.sh | grep -v '^#' >> "$LIST"
  mkdir -p "$OUT/sm1" "$OUT/fig3a"
fi
echo "figures: $(sh tools/jobs.sh count "$LIST") DEM runs in $LIST"
[ "${JOBS_ONLY:-0}" = 1 ] && exit 0
sh tools/jobs.sh run "$LIST" "${JOBS:-$(nproc)}"

# ---- plots
$PY tools/plot_model.py $OUT/model_fig2.h5 $OUT/fig2d --dem $OUT/fig2_dem.h5
$PY tools/plot_run.py $OUT/fig2_dem.h5 $OUT/fig2_dem --log
$PY tools/fig3.py --sweep-H $OUT/model_fig3.h5 --sweep-Jf $OUT/model_fig3c.h5 \
    --dem $( [ "$MODE" = paper ] && echo "$OUT/fig3a/*.h5" || echo "$OUT/fig3_H*.h5" ) $OUT/fig3c_J*.h5 \
    --out $OUT/fig3
if [ "$MODE" = paper ]; then # the fitted flow rules, as a model parameter file (model.flowrules)
  # the *_stiff runs are the stiffness check, not fit points; fit ranges as in README "Measured"
  # shellcheck disable=SC2046
  $PY tools/plot_steady.py $(ls $OUT/sm1/*.h5 | grep -v _stiff) $OUT/sm1_steady \
      --write-ini $OUT/flowrules_fit.ini --frictionless-max 0.25 --frictional-min 100 \
      --fit-J-max frictionless=0.03 --fit-J-max frictional=0.01
else
  $PY tools/plot_steady.py $OUT/steady_P*.h5 $OUT/sm1_steady
fi
$PY tools/movie.py $OUT/fig2_dem.h5 $OUT/movie1
echo "figures: done, see $OUT/"
