#!/bin/sh
# `make check-slurm`: the job-array path of tools/jobs.sh checked on a real Slurm.
#
# Starts a single-node Slurm on this machine from Debian's slurm-wlm and munge (a private
# configuration under $DIR: slurm.conf with this host as controller and compute node, state
# and spool in $DIR, no cgroups; munged with its own key), writes the figure sweeps' job list
# (tools/figures.sh, FIGURES=quick, JOBS_ONLY=1), keeps the first two runs of its preparation
# list (runs that start from no other run's file) shortened by appended overrides, turns that
# into a job array with `tools/jobs.sh slurm`, submits it with sbatch,
# waits for both tasks, and checks: both tasks finished (sacct is not configured: the .done
# markers of tools/run_job.sh), both run files finished and valid (tools/check_h5.py), the job
# array's output files present. Stops the daemons on exit.
#   tools/check_slurm.sh [DIR]       (default /tmp/shearjam-slurm; root: the daemons run as it)
# Exit status 0 when every check passes. GNU parallel (tools/jobs.sh run) stays the local
# default; this only shows that the same list runs on Slurm.
set -u
DIR=${1:-/tmp/shearjam-slurm}
BIN=${BIN:-build/shearjam}
PY=/usr/bin/python3
for c in slurmctld slurmd sbatch squeue munged; do
  command -v "$c" > /dev/null 2>&1 || { echo "check_slurm: $c missing (tools/deps.sh slurm)" >&2; exit 2; }
done
[ -x "$BIN" ] || { echo "check_slurm: $BIN missing (make)" >&2; exit 2; }
rm -rf "$DIR"
mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/munge" "$DIR/run"
host=$(hostname -s)
cpus=$(nproc)
user=$(id -un)
# munge: a key of its own and a socket under $DIR
dd if=/dev/urandom bs=1 count=1024 of="$DIR/munge/munge.key" 2> /dev/null
chmod 600 "$DIR/munge/munge.key"
chmod 700 "$DIR/munge"
SOCK="$DIR/munge/munge.socket"
munged --key-file="$DIR/munge/munge.key" --socket="$SOCK" --pid-file="$DIR/munge/munged.pid" \
  --log-file="$DIR/munge/munged.log" --seed-file="$DIR/munge/seed" --force || {
  echo "check_slurm: munged did not start ($DIR/munge/munged.log)" >&2; exit 1; }
cat > "$DIR/slurm.conf" <<EOF
ClusterName=shearjam
SlurmctldHost=$host
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
AuthInfo=socket=$SOCK
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$DIR/slurm.conf"
cleanup() {
  [ -f "$DIR/run/slurmd.pid" ] && kill "$(cat "$DIR/run/slurmd.pid")" 2> /dev/null
  [ -f "$DIR/run/slurmctld.pid" ] && kill "$(cat "$DIR/run/slurmctld.pid")" 2> /dev/null
  [ -f "$DIR/munge/munged.pid" ] && kill "$(cat "$DIR/munge/munged.pid")" 2> /dev/null
}
trap cleanup EXIT INT TERM
slurmctld -f "$SLURM_CONF" || { echo "check_slurm: slurmctld did not start" >&2; exit 1; }
slurmd -f "$SLURM_CONF" || { echo "check_slurm: slurmd did not start" >&2; exit 1; }
# the node comes up within a few seconds
up=0
for i in $(seq 1 30); do
  if sinfo -h -o "%T" 2> /dev/null | grep -q "idle"; then up=1; break; fi
  sleep 1
done
[ $up = 1 ] || { echo "check_slurm: the node did not come up ($DIR/log)" >&2; sinfo >&2; exit 1; }
# the figure sweeps' own job lists (tools/figures.sh, FIGURES=quick, lists only), the first two
# runs of the preparation list (the smallest Fig 3a layers' preparations), shortened by
# overrides appended to their lines (a later --set wins) so that they finish in seconds
FIG="$DIR/fig"
FIGURES=quick JOBS_ONLY=1 FIGURES_OUT="$FIG" sh tools/figures.sh > "$DIR/figures.log" 2>&1 ||
  { echo "check_slurm: tools/figures.sh JOBS_ONLY=1 failed ($DIR/figures.log)" >&2; exit 1; }
LIST="$DIR/jobs.txt"
SHORT="--set strain_end=0.05 --set prep_strain_min=0.02 --set prep_strain_max=0.05 --set prep_window=0.01"
{
  echo "# check_slurm: the first two runs of $FIG/jobs_prep.txt, shortened"
  grep '^sh tools/run_job.sh' "$FIG/jobs_prep.txt" | head -n 2 | sed "s|\$| $SHORT|"
} > "$LIST"
names=$(grep '^sh tools/run_job.sh' "$LIST" | awk '{print $3}')
[ "$(echo "$names" | wc -w)" = 2 ] || { echo "check_slurm: fewer than two runs in $FIG/jobs_prep.txt" >&2; exit 1; }
sh tools/jobs.sh slurm "$LIST" "--output=$DIR/slurm-%A_%a.out" > "$DIR/array.sh"
jid=$(sbatch --parsable "$DIR/array.sh") || { echo "check_slurm: sbatch failed" >&2; exit 1; }
echo "check_slurm: submitted job array $jid ($(sh tools/jobs.sh count "$LIST") tasks)"
for i in $(seq 1 300); do
  [ -z "$(squeue -h -j "$jid" 2> /dev/null)" ] && break
  sleep 1
done
fail=0
check() { if eval "$1"; then echo "ok   $2"; else echo "FAIL $2"; fail=1; fi; }
check "[ -z \"\$(squeue -h -j $jid 2> /dev/null)\" ]" "job array $jid left the queue"
for n in $names; do
  check "[ -f $n.done ]" "task $(basename "$n") finished (tools/run_job.sh marker)"
  check "$PY tools/check_h5.py $n.h5 > /dev/null 2>&1" "run file $(basename "$n").h5 valid (tools/check_h5.py)"
done
check "[ \$(ls $DIR/slurm-${jid}_*.out 2> /dev/null | wc -l) -eq 2 ]" "two task logs slurm-${jid}_N.out"
[ $fail = 0 ] && echo "check_slurm: all ok" || echo "check_slurm: failures (logs in $DIR/log)"
exit $fail
