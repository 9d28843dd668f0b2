#!/bin/sh
# Run the three libFuzzer harnesses (build-fuzz/fuzz_{ini,init,restart}, `make fuzz`) side by
# side for SECONDS each, one process per harness, and print each one's executions, coverage,
# corpus growth and findings.
#   tools/fuzz.sh SECONDS [HARNESS...]     (default: ini init restart)
# New inputs go to build-fuzz/corpus/NAME (the stored seeds in fuzz/corpus/NAME are read, never
# written); a crash, leak, timeout or sanitizer report leaves build-fuzz/artifacts/NAME-*, to be
# fixed and then added to fuzz/corpus/NAME so that `make test` replays it. Logs:
# build-fuzz/NAME.log. Exit 1 if a harness failed to run; the artifacts are the findings.
# Leaks inside libhdf5 (it leaks on some damaged files it fails to open) are suppressed
# (tools/lsan.supp); the harnesses check instead that no HDF5 object the code opened stays open.
# An allocation above 2 GiB fails (returns NULL) instead of ending the run: HDF5 asks for sizes
# read from a damaged file (seen: 377 GB in H5C_protect) and then reports the failure, which
# shearjam turns into an input error.
set -u
SECONDS_EACH=${1:?usage: tools/fuzz.sh SECONDS [HARNESS...]}
shift
NAMES=${*:-ini init restart}
FZ=build-fuzz
mkdir -p "$FZ/artifacts" "$FZ/scratch"
pids=""
for n in $NAMES; do
  mkdir -p "$FZ/corpus/$n"
  LSAN_OPTIONS="suppressions=$(pwd)/tools/lsan.supp:print_suppressions=0" \
  ASAN_OPTIONS="allocator_may_return_null=1:max_allocation_size_mb=2048" \
  SJ_FUZZ_DIR="$FZ/scratch" OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
    "$FZ/fuzz_$n" -fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1 \
      -max_total_time="$SECONDS_EACH" -timeout=20 -rss_limit_mb=2048 \
      -malloc_limit_mb=2048 -artifact_prefix="$FZ/artifacts/$n-" \
      "$FZ/corpus/$n" "fuzz/corpus/$n" > "$FZ/$n.log" 2>&1 &
  pids="$pids $!"
done
status=0
for p in $pids; do wait "$p" || status=1; done
for n in $NAMES; do
  last=$(grep '^#[0-9]*: cov:' "$FZ/$n.log" | tail -n 1)
  execs=$(echo "$last" | sed -n 's/^#\([0-9]*\):.*/\1/p')
  cov=$(echo "$last" | grep -o 'cov: [0-9]*')
  oct=$(echo "$last" | grep -o 'oom/timeout/crash: [0-9/]*')
  found=$(ls "$FZ/artifacts" | grep -c "^$n-" || true)
  echo "fuzz_$n: ${execs:-?} executions in $SECONDS_EACH s, ${cov:-cov ?}, ${oct:-?}, corpus $(ls "$FZ/corpus/$n" | wc -l) new + $(ls "fuzz/corpus/$n" | wc -l) stored inputs, $found artifacts"
done
exit $status
