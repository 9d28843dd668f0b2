#!/bin/sh
# Run the shearjam benchmarks and write the summary table (README "Measured").
#
#   sh tools/run_bench.sh quick   (make bench-quick: < 2 minutes on the 2-core CI machine)
#   sh tools/run_bench.sh full    (make bench: about half an hour, N up to 10^6)
#
# Builds nothing (make does). Runs build/bench/bench_{kernels,solve,step}, whole runs of the
# Lees-Edwards benchmark configs (tools/config_rate.py) and the PCG tolerance study
# (tools/tol_study.py); each program appends JSON
# lines (harness/report.h: machine, compiler, flags, git hash, date) to out/bench/results.jsonl,
# which keeps every run. The summary (tools/bench_summary.py) uses the lines of this run only and
# goes to
# out/bench/summary.md and out/bench/summary_<mode>.md (Markdown, with date and machine) and
# to stdout; the programs' own
# tables go to out/bench/<mode>.log. bench_step runs one process per (N, threads, solver), so
# each peak RSS belongs to one configuration. Exit status: 0 when every program ran and every
# row is VALID (n/a rows allowed), 1 otherwise.
set -u
mode=${1:-quick}
case $mode in
  quick|full) ;;
  *) echo "usage: sh tools/run_bench.sh quick|full" >&2; exit 2 ;;
esac
B=${SJ_BENCH_BIN:-build/bench}   # the programs (override for testing another build)
for p in bench_kernels bench_solve bench_step; do
  if [ ! -x "$B/$p" ]; then echo "run_bench: $B/$p missing (make bench builds it)" >&2; exit 2; fi
done
PY=/usr/bin/python3
mkdir -p out/bench
J=out/bench/results.jsonl
LOG=out/bench/$mode.log
SUM=out/bench/summary.md
export SJ_BENCH_JSON=$J
touch "$J"
first=$(( $(wc -l < "$J") + 1 ))
t_start=$(date +%s)
: > "$LOG"
status=0

note="shared, noisy 2-core machine: medians of repeats, times +-30-50 % between runs"
echo "run_bench ($mode): $note; tables in $LOG"

# quick: no program may take more than 60 s (a loaded machine stalls the two-thread runs);
# a program stopped by the limit counts as failed
limit=""
[ "$mode" = quick ] && command -v timeout > /dev/null && limit="timeout 60"

# run LABEL THREADS PROGRAM ARGS...: one program, output to the log, a one-line progress note
run() {
  label=$1; thr=$2; shift 2
  t0=$(date +%s)
  OMP_NUM_THREADS=$thr OPENBLAS_NUM_THREADS=$thr $limit "$@" >> "$LOG" 2>&1
  rc=$?
  [ $rc -ne 0 ] && status=1
  echo "  $label: $( [ $rc -eq 0 ] && echo ok || echo "FAILED (exit $rc)" ) ($(( $(date +%s) - t0 )) s)"
}

run "kernels" 1 "$B/bench_kernels" --$mode
run "solve" 1 "$B/bench_solve" --$mode

# step grid: N steps warm prep, per case
if [ "$mode" = quick ]; then
  cases="lees_edwards:frictionless"
  grid="1000:20:5:20 10000:5:2:10"
else
  cases="lees_edwards:frictionless lees_edwards:frictional lees_edwards:lfdem_frictionless lees_edwards:lfdem_frictional"
  grid="1000:200:20:100 10000:40:5:100 20000:20:3:100 100000:8:2:100 1000000:2:1:100"
fi
for c in $cases; do
  for g in $grid; do
    n=${g%%:*}; r=${g#*:}; k=${r%%:*}; r=${r#*:}; w=${r%%:*}; p=${r#*:}
    # 10^6 particles only for the frictionless case (minutes per CHOLMOD step)
    [ "$n" = 1000000 ] && [ "$c" != lees_edwards:frictionless ] && continue
    # the LF_DEM physics: the sizes LF_DEM was compared at
    case "$c" in *lfdem*) [ "$n" -gt 20000 ] && continue ;; esac
    for t in 1 2; do
      for s in cholmod pcg pcg_ssor; do
        run "step $c N=$n T=$t $s" $t "$B/bench_step" --case "$c" --n "$n" --threads "$t" \
            --solver "$s" --steps "$k" --warm "$w" --prep "$p"
      done
    done
  done
done

# whole runs of the benchmark configurations (seconds and steps per unit strain from the run's
# own wall_time series, tools/config_rate.py): quick, le_frictionless to strain 0.2 on one
# thread; full, the four Lees-Edwards configs to their strain_end on 1 and 2 threads
if [ "$mode" = quick ]; then
  cfgs="le_frictionless"; cthreads="1"; cset="--set strain_end=0.2"
else
  cfgs="le_frictionless le_frictional lfdem_n2000_frictionless lfdem_n2000_frictional"
  cthreads="1 2"; cset=""
fi
SJ=${SJ_BIN:-build/shearjam}
for cf in $cfgs; do
  for t in $cthreads; do
    t0=$(date +%s)
    out=out/bench/config_${cf}_T$t.h5
    if OMP_NUM_THREADS=$t OPENBLAS_NUM_THREADS=$t $limit "$SJ" run "configs/$cf.ini" $cset \
         --set threads=$t --set progress=0 --set output="$out" >> "$LOG" 2>&1 &&
       "$PY" tools/config_rate.py "$cf T=$t" "$out" "$t" >> "$J"; then
      echo "  config $cf T=$t: ok ($(( $(date +%s) - t0 )) s)"
    else
      status=1
      echo "  config $cf T=$t: FAILED ($(( $(date +%s) - t0 )) s)"
    fi
  done
done

# the PCG stopping-tolerance study (docs/numerics.md "Stopping test"): quick, 2 tolerances to
# strain 0.1; full, every tolerance to strain 1 (about 10 minutes, two runs at a time)
t0=$(date +%s)
if [ "$mode" = quick ]; then tol_args="--quick"; else tol_args="--strain 1.0"; fi
if "$PY" tools/tol_study.py out/bench/tol_study $tol_args --bin "${SJ_BIN:-build/shearjam}" \
     >> "$LOG" 2>&1; then
  echo "  tolerance study: ok ($(( $(date +%s) - t0 )) s)"
else
  status=1
  echo "  tolerance study: FAILED ($(( $(date +%s) - t0 )) s)"
fi

elapsed=$(( $(date +%s) - t_start ))
"$PY" tools/bench_summary.py "$J" "$first" "$mode" "$elapsed" > "$SUM"
[ $? -ne 0 ] && status=1
if [ -f out/bench/tol_study/tol_study.md ]; then
  { echo; echo "### PCG stopping tolerance (tools/tol_study.py $tol_args)"; echo;
    cat out/bench/tol_study/tol_study.md; } >> "$SUM"
fi
cp "$SUM" "out/bench/summary_$mode.md"   # the latest run of each mode stays available
cat "$SUM"
echo "run_bench ($mode): $(( $(date +%s) - t_start )) s; summary in $SUM"
exit $status
