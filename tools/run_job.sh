#!/bin/sh
# One job of a job list (tools/jobs.sh): run CMD with its output in PREFIX.log, and mark success
# with PREFIX.done, which records the command line. A job whose PREFIX.done exists is skipped
# (re-running a list resumes it) unless its command line has changed since (the program's path
# aside: a copy of the binary elsewhere runs the same case), or an input it names
# (`--set init=FILE`, e.g. a shared preparation) is newer than the marker: then it runs again, as
# with REDO=1. A marker written before markers held the command (one line) counts as this
# command's. A DEM run (CMD = BIN run ... --set output=OUT.h5) that was interrupted
# (killed, or stopped by SIGTERM / SIGINT, e.g. by a Slurm time limit or GNU parallel) and left
# its checkpoint OUT.h5.d/checkpoint.h5 is continued with `BIN run --restart OUT.h5` instead
# of starting again (README "Crash safety and restart"); the log then holds both attempts.
# PREFIX.done's first line is the job's seconds of run: this attempt's wall clock, plus for a
# continued run the run time its checkpoint had reached (what tools/report.py "Run times" sums).
# One runner of a case at a time: the wrapper holds an exclusive lock on PREFIX.lock (flock(1),
# util-linux) while it decides and runs, and the run inherits it. A second runner of the same
# PREFIX (a side list beside a campaign, a campaign started twice on one directory) says
# "wait NAME" and blocks until the first ends; it then decides afresh: skip (done), resume from
# the checkpoint, or run. On a shared file system the lock is as good as its flock support;
# without flock(1) on PATH there is no lock.
# DRY=1: only say what a run would do (skip / rerun / resume / run, or running while another
# runner holds the lock) and exit 0; it holds no lock, but probes it with a shared one, which two
# status passes can take at once (an exclusive probe made each see the other as running). For
# resume and running it adds where the run's checkpoint stands (strain, run time:
# tools/h5schema.py checkpoint) when it can read it.
# Exit status: CMD's.
#   tools/run_job.sh PREFIX CMD [ARG...]
set -u
if [ $# -lt 2 ]; then echo "usage: tools/run_job.sh PREFIX CMD [ARG...]" >&2; exit 2; fi
prefix=$1; shift
cmdline=$*
args=${cmdline#* } # the line without the program's path: what names the case
# why a finished job must run again ("" when it need not)
stale() {
  old=$(sed -n 's/^cmd: //p' "$prefix.done")
  if [ -n "$old" ] && [ "${old#* }" != "$args" ]; then
    echo "its command line changed"; return
  fi
  for a in "$@"; do
    case "$a" in
      init=*|system.init=*)
        f=${a#*=}  # POSIX: find -newer (test -nt is not)
        if [ -n "$(find "$f" -prune -newer "$prefix.done" 2>/dev/null)" ]; then
          echo "its input $f is newer"; return
        fi ;;
    esac
  done
}
fresh=${REDO:-0}
dry=${DRY:-0}
# the run's output file, when CMD is a shearjam run
out=""
if [ "${2:-}" = run ]; then
  for a in "$@"; do
    case "$a" in output=*|output.output=*) out=${a#*=} ;; esac
  done
fi
# SEP and where the run's checkpoint stands ("strain 4.36 of 5, 40206 s of run"), or nothing
progress() {
  [ -n "$out" ] && [ -f "$out.d/checkpoint.h5" ] || return 0
  where=$(HDF5_USE_FILE_LOCKING=FALSE /usr/bin/python3 "$(dirname "$0")/h5schema.py" checkpoint \
      "$out.d/checkpoint.h5" 2>/dev/null) && printf '%s%s' "$1" "$where"
  return 0
}
if ! command -v flock > /dev/null 2>&1; then
  : # no lock
elif [ "$dry" = 1 ]; then
  # a shared probe: a runner's exclusive lock fails it, another status probe does not
  if [ -f "$prefix.lock" ] && ! flock -n -s "$prefix.lock" true 2>/dev/null; then
    echo "running $(basename "$prefix") (another runner holds $prefix.lock$(progress "; "))"; exit 0
  fi
else
  mkdir -p "$(dirname "$prefix")"
  exec 9>> "$prefix.lock"
  if ! flock -n 9; then
    echo "wait $(basename "$prefix"): another runner holds $prefix.lock"
    flock 9
  fi
fi
if [ -f "$prefix.done" ] && [ "$fresh" = 0 ]; then
  why=$(stale "$@")
  if [ -z "$why" ]; then echo "skip $(basename "$prefix") (done)"; exit 0; fi
  echo "rerun $(basename "$prefix"): $why since it ran"; fresh=1
  [ "$dry" = 1 ] && exit 0
fi
# a checkpoint is continued only by the command that wrote it (PREFIX.cmd; none: an older run)
if [ -f "$prefix.cmd" ]; then
  old=$(cat "$prefix.cmd")
  [ "${old#* }" = "$args" ] || fresh=1
fi
resume=0
if [ -n "$out" ] && [ -f "$out.d/checkpoint.h5" ] && [ "$fresh" = 0 ]; then resume=1; fi
if [ "$dry" = 1 ]; then
  if [ "$resume" = 1 ]; then echo "resume $(basename "$prefix") from $out.d/checkpoint.h5$(progress ": ")"
  else echo "run $(basename "$prefix")"; fi
  exit 0
fi
mkdir -p "$(dirname "$prefix")"
rm -f "$prefix.done"
printf '%s\n' "$cmdline" > "$prefix.cmd"
start=$(date +%s)
# a continued run's seconds before this attempt, from its checkpoint ("..., 17926 s of run")
prior=0
if [ "$resume" = 1 ]; then
  prior=$(progress "" | sed -n 's/.*, \([0-9][0-9]*\) s of run$/\1/p')
  [ -n "$prior" ] || prior=0
fi
# The job runs in the background and this wrapper waits for it: SIGTERM / SIGINT sent to the
# wrapper alone are passed on, and the wrapper outlives the run's last checkpoint either way.
if [ "$resume" = 1 ]; then
  echo "resume $(basename "$prefix") from $out.d/checkpoint.h5"
  echo "# resumed from the checkpoint: $1 run --restart $out" >> "$prefix.log"
  "$1" run --restart "$out" >> "$prefix.log" 2>&1 &
else
  "$@" > "$prefix.log" 2>&1 &
fi
child=$!
trap 'kill -TERM "$child" 2>/dev/null' TERM
trap 'kill -INT "$child" 2>/dev/null' INT
while :; do
  wait "$child"; rc=$?
  kill -0 "$child" 2>/dev/null || break # wait returned for a signal: the child still runs
done
trap - TERM INT
if [ $rc -eq 0 ]; then
  now=$(( $(date +%s) - start ))
  printf '%s s\ncmd: %s\n' "$(( now + prior ))" "$cmdline" > "$prefix.done"
  if [ "$resume" = 1 ]; then
    echo "done $(basename "$prefix") ($(( now + prior )) s of run, $now s in this attempt)"
  else
    echo "done $(basename "$prefix") ($now s)"
  fi
else
  echo "FAILED $(basename "$prefix") (exit $rc, see $prefix.log)" >&2
fi
exit $rc
