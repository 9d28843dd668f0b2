#!/bin/sh
# Steady walls flow-rule sweep in the paper's units (docs/physics.md §2, §7): one steady run per
# (J, P_hat), then tools/steady_table.py prints the frictional fraction, phi, phi_bulk and mu of
# each point and fits A of f = exp(-A / P_hat) at each J.
#   OUT=out/steady_sweep  JS="1e-3 1e-2"  PHATS="0.3 0.75 1.5 3 4.5 10 30 100"
#   N=400  H=30  STRAIN=4  JOBS=2  BIN=build/shearjam
# Contact stiffness follows the pressure so that overlaps stay ~1-3 % of a at every P_hat:
# kn = 40 max(P_hat, 1) (f_rep = 1: the typical contact force is a few P a, P = P_hat / (6 pi)),
# kt = kn / 4. Runs are independent: a job list ($OUT/jobs.txt) that tools/jobs.sh runs with GNU
# parallel, JOBS at a time; re-running skips the finished runs (tools/run_job.sh).
set -eu
BIN=${BIN:-build/shearjam}
OUT=${OUT:-out/steady_sweep}
JS=${JS:-"1e-3 1e-2"}
PHATS=${PHATS:-"0.3 0.75 1.5 3 4.5 10 30 100"}
N=${N:-400}; H=${H:-30}; STRAIN=${STRAIN:-4}; JOBS=${JOBS:-2}
mkdir -p "$OUT"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
list="$OUT/jobs.txt"
: > "$list"
for J in $JS; do
  for P in $PHATS; do
    kn=$(awk -v p="$P" 'BEGIN { printf "%.6g", 40 * (p > 1 ? p : 1) }')
    kt=$(awk -v k="$kn" 'BEGIN { printf "%.6g", k / 4 }')
    name="steady_J${J}_P${P}"
    echo "sh tools/run_job.sh $OUT/$name $BIN run configs/steady_walls.ini --set n_particles=$N --set H=$H --set J=$J --set P_hat=$P --set kn=$kn --set kt=$kt --set strain_end=$STRAIN --set steady_from=0.5 --set progress=0 --set output=$OUT/$name.h5" >> "$list"
  done
done
sh tools/jobs.sh run "$list" "$JOBS"
/usr/bin/python3 tools/steady_table.py "$OUT"/steady_J*_P*.h5 | tee "$OUT/summary.md"
