#!/bin/sh
# Soak test of crash safety (README "Crash safety and restart"): kill a run KILLS times at random
# instants, alternating at random between SIGKILL and SIGTERM, restart it after each kill, and
# check that
#   - after every kill, every file it left (OUT.h5, the segments and checkpoint in OUT.h5.d/)
#     opens and reads (tools/soak_check.py readable);
#   - SIGTERM exits with 143, SIGKILL with 137, a finished run with 0;
#   - every run that reaches its end equals the uninterrupted reference bit for bit
#     (tools/soak_check.py same: every dataset but the wall-clock solve_seconds).
# A victim that finishes before its kill counts as a completed life; a new one starts until KILLS
# kills are done and the last life has finished. The case: a walls transient (preparation + main
# phase) at N = 150 on the PCG path, checkpoints every 0.001 strain (about 10 per second).
#   tools/soak.sh KILLS [SEED]        (BIN = build/shearjam, DIR = build/soak; SOLVER = pcg)
# Prints one line per kill and a summary; exit 0 when every check passed.
set -u
KILLS=${1:?usage: tools/soak.sh KILLS [SEED]}
SEED=${2:-1}
BIN=${BIN:-build/shearjam}
DIR=${DIR:-build/soak}
SOLVER=${SOLVER:-pcg}
PY=/usr/bin/python3
CHECK="$PY $(dirname "$0")/soak_check.py"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
rm -rf "$DIR"
mkdir -p "$DIR"
cat > "$DIR/case.ini" <<INI
[system]
geometry = walls
n_particles = 150
H = 16
seed = 5
[physics]
P_hat = 0.75
J_i = 1e-3
J_f = 1e-1
[protocol]
mode = transient
prep_strain_min = 0.006
prep_strain_max = 0.012
prep_window = 0.003
strain_end = 0.02
out_log_start = 1e-4
out_log_per_decade = 4
out_dgamma = 0.001
snap_dgamma = 0.002
checkpoint_dgamma = 0.001
n_bins = 5
[solver]
solver = $SOLVER
[output]
progress = 0
INI
t0=$(date +%s.%N)
"$BIN" run "$DIR/case.ini" --set output="$DIR/ref.h5" > "$DIR/ref.log" 2>&1 || { echo "reference run failed"; exit 1; }
T=$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.3f", b - a }')
echo "reference: $T s"
rnd() { awk -v s="$1" 'BEGIN { srand(s); printf "%.6f", rand() }'; }
fail=0; kills=0; lives=0; n_term=0; n_kill=0; k=0
V="$DIR/victim.h5"
fresh=1
while :; do
  k=$((k + 1))
  if [ "$fresh" = 1 ]; then
    rm -rf "$V" "$V.d"
    "$BIN" run "$DIR/case.ini" --set output="$V" > "$DIR/victim.log" 2>&1 &
  else
    "$BIN" run --restart "$V" > "$DIR/victim.log" 2>&1 &
  fi
  pid=$!
  fresh=0
  if [ "$kills" -ge "$KILLS" ]; then # all kills done: let this life finish
    wait "$pid"; rc=$?
  else
    u=$(rnd $((SEED * 7919 + k)))
    delay=$(awk -v u="$u" -v t="$T" 'BEGIN { printf "%.3f", 0.02 + u * 0.6 * t }')
    sig=KILL
    [ "$(awk -v u="$(rnd $((SEED * 104729 + k)))" 'BEGIN { print (u < 0.5) }')" = 1 ] && sig=TERM
    sleep "$delay"
    kill -s "$sig" "$pid" 2>/dev/null
    wait "$pid"; rc=$?
  fi
  if [ "$rc" -eq 0 ]; then
    lives=$((lives + 1))
    if ! $CHECK same "$DIR/ref.h5" "$V"; then fail=$((fail + 1)); fi
    if [ -d "$V.d" ]; then echo "life $lives: finished but $V.d is left"; fail=$((fail + 1)); fi
    echo "life $lives finished (after $kills kills in all)"
    [ "$kills" -ge "$KILLS" ] && break
    fresh=1
    continue
  fi
  kills=$((kills + 1))
  want=137
  if [ "$sig" = TERM ]; then want=143; n_term=$((n_term + 1)); else n_kill=$((n_kill + 1)); fi
  files=""
  for f in "$V" "$V.d"/*.h5; do [ -f "$f" ] && files="$files $f"; done
  st="ok"
  if [ "$rc" -ne "$want" ]; then st="exit $rc, expected $want"; fail=$((fail + 1)); fi
  if [ -n "$files" ] && ! $CHECK readable $files; then st="unreadable file"; fail=$((fail + 1)); fi
  if [ ! -f "$V.d/checkpoint.h5" ]; then fresh=1; fi # killed before the first checkpoint
  echo "kill $kills: SIG$sig after $delay s: $st$( [ "$fresh" = 1 ] && echo ' (no checkpoint yet: fresh start)')"
done
echo "soak: $kills kills ($n_kill SIGKILL, $n_term SIGTERM), $lives finished lives, $fail failures"
[ "$fail" -eq 0 ]
