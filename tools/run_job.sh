#!/bin/sh
# One job of a job list (tools/jobs.sh): run CMD with its output in PREFIX.log, and mark success
# with PREFIX.done. A job whose PREFIX.done exists is skipped (re-running a list resumes it);
# REDO=1 runs it again. Exit status: CMD's.
#   tools/run_job.sh PREFIX CMD [ARG...]
set -u
if [ $# -lt 2 ]; then echo "usage: tools/run_job.sh PREFIX CMD [ARG...]" >&2; exit 2; fi
prefix=$1; shift
if [ -f "$prefix.done" ] && [ "${REDO:-0}" = 0 ]; then
  echo "skip $(basename "$prefix") (done)"; exit 0
fi
mkdir -p "$(dirname "$prefix")"
rm -f "$prefix.done"
start=$(date +%s)
"$@" > "$prefix.log" 2>&1
rc=$?
if [ $rc -eq 0 ]; then
  echo "$(( $(date +%s) - start )) s" > "$prefix.done"
  echo "done $(basename "$prefix") ($(( $(date +%s) - start )) s)"
else
  echo "FAILED $(basename "$prefix") (exit $rc, see $prefix.log)" >&2
fi
exit $rc
