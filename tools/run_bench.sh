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
# which keeps every run. The summary uses the lines of this run only and goes to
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
"$PY" - "$J" "$first" "$mode" "$elapsed" > "$SUM" <<'EOF'
import json, math, sys
path, first, mode, elapsed = sys.argv[1], int(sys.argv[2]), sys.argv[3], int(sys.argv[4])
with open(path) as fh:
    lines = fh.readlines()[first - 1:]
rows = [json.loads(l) for l in lines if l.strip()]
if not rows:
    print("no benchmark results"); sys.exit(0)

def ok(v):
    return v is not None and not (isinstance(v, float) and not math.isfinite(v))

def f(v, p=3):
    if not ok(v):
        return "n/a"
    if float(v).is_integer() and abs(v) < 1e7:
        return str(int(v))
    a = abs(v)
    if a != 0 and (a < 1e-3 or a >= 1e6):
        return f"{v:.{p-1}e}"
    return f"{v:.{p}g}"

def by(b):
    return [r for r in rows if r["bench"] == b]

m = rows[0]
out = []
P = out.append
P(f"## Benchmarks ({mode}), {m['date'][:10]}")
P("")
P(f"Machine: {m['cpu']}, {m['ncpu']} CPUs (host {m['host']}); {m['compiler']} `{m['flags']}`; "
  f"git {m['git']}; run {m['date']}, {elapsed} s (`sh tools/run_bench.sh {mode}`). The machine "
  "is shared and noisy: every time is a median of repeats and varies by ±30–50 % between runs "
  "(two-thread times most: the second core is often busy); iteration counts, byte models and "
  "VALID/INVALID do not. `n/a`: the path is not in this build (never a substitute number).")
P("")

# ---- per (case, N, delta): best CHOLMOD, sim PCG, bench-driven PCG
ch, pcs, ops = by("solve_cholmod"), {r["label"]: r for r in by("solve_pcg")}, {r["label"]: r for r in by("solve_op")}
groups = {}
for r in ch:
    tag, rest = r["label"].rsplit(" d=", 1)
    d, md = rest.split(" ")
    groups.setdefault((tag, d), []).append((md, r))
solve = []
for (tag, d), lst in groups.items():
    md, best = min(lst, key=lambda x: (x[1]["values"]["factor_s"] or 1e300) + (x[1]["values"]["solve_s"] or 0))
    v = best["values"]
    e = {"tag": tag, "case": tag.split(" N=")[0], "N": v["N"], "d": d, "mode": md,
         "analyze": v["analyze_s"], "fs": (v["factor_s"] or math.nan) + (v["solve_s"] or 0),
         "nnzL": v["nnzL_M"], "ch_status": {x[1]["status"] for x in lst}}
    e["cold"], e["warm"] = pcs.get(f"{tag} d={d} cold"), pcs.get(f"{tag} d={d} warm")
    e["op"] = ops.get(f"{tag} d={d}")
    solve.append(e)

def pcg_pair(e, w):
    """(iters, seconds, source) of the PCG solve: sj_sim_solve's when measured, else the
    bench-driven one of solve_op (source 'op'), else None."""
    p = e[w]
    if p and p["status"].startswith("VALID"):
        return p["values"]["iters"], p["values"]["solve_s"], "sim"
    o = e["op"]
    if o and o["status"] == "VALID":
        k = "warm" if w == "warm" else "cold"
        return o["values"][k + "_iters"], o["values"][k + "_s"], "op"
    return None

sp = by("step")
if solve or sp:
    P("### README table")
    P("")
if solve:
    dagger = any((pcg_pair(e, w) or (0, 0, ""))[2] == "op" for e in solve for w in ("cold", "warm"))
    P("Resistance solve at δ = 1e-3, one thread, frozen sheared states (φ = 0.78). CHOLMOD: the "
      "faster of simplicial / supernodal, factorize + solve (the analysis is needed only after a "
      "pair-list rebuild). PCG (`solver = pcg`): 3×3 block-Jacobi on the matrix-free operator, "
      "tolerance 1e-10, cold (x = 0) / warm (previous step's solution); speed-up = CHOLMOD "
      "factor+solve / warm PCG." + (" † = driven by bench_solve on the library's operator and "
      "PCG (sj_sim_solve's PCG path not in this build)." if dagger else ""))
    P("")
    P("| case | N | CHOLMOD analyze s | CHOLMOD factor+solve s | PCG cold it / s | PCG warm it / s | warm PCG speed-up |")
    P("|---|---|---|---|---|---|---|")
    for e in solve:
        if e["d"] != "1e-03":
            continue
        c, w = pcg_pair(e, "cold"), pcg_pair(e, "warm")
        mark = lambda x: "†" if x and x[2] == "op" else ""
        cs = f"{f(c[0])} / {f(c[1])}{mark(c)}" if c else "n/a"
        ws = f"{f(w[0])} / {f(w[1])}{mark(w)}" if w else "n/a"
        su = f"{e['fs'] / w[1]:.2g}×" if w and ok(e["fs"]) and w[1] else "n/a"
        P(f"| {e['case']} | {f(e['N'])} | {f(e['analyze'])} | {f(e['fs'])} | {cs} | {ws} | {su} |")
    P("")
if sp:
    P("Full time steps (Lees–Edwards φ = 0.78, δ = 1e-3; N > 10⁴: periodic tilings of a sheared "
      "state), seconds per unit strain and particle-steps per second:")
    P("")
    P("| case | N | threads | solver | s/step | s per unit strain | particle-steps/s | peak RSS MB | status |")
    P("|---|---|---|---|---|---|---|---|---|")
    ref = {}
    for r in sp:
        g, reg, solver, n, t = r["label"].split(" ")
        ref[(g, reg, n, t, solver)] = r
    for r in sp:
        v = r["values"]; g, reg, solver, n, t = r["label"].split(" ")
        stat = r["status"]
        c = ref.get((g, reg, n, t, "cholmod"))
        if solver.startswith("pcg") and stat.startswith("VALID") and c and ok(c["values"].get("tau_end")) and ok(v.get("tau_end")):
            dt = abs(v["tau_end"] - c["values"]["tau_end"]) / abs(c["values"]["tau_end"])
            stat += f" (τ_end vs CHOLMOD {dt:.1e})" if dt > 0 else " (τ_end = CHOLMOD's to 1e-9)"
        P(f"| {g} {reg} | {f(v['N'])} | {f(v['threads'])} | {solver} | {f(v['step_s_mean'])} | "
          f"{f(v['s_per_strain'])} | {f(v['pstep_per_s'])} | {f(v['RSS_MB'])} | {stat} |")
    P("")

cf = by("config")
if cf:
    P("### Whole runs of the benchmark configurations (`shearjam run configs/CASE.ini`)")
    P("")
    P("From each run's `/observables/wall_time` over the strain window shown (the start-up "
      "left out): seconds and steps per unit strain, output included.")
    P("")
    P("| config | threads | strain window | s per unit strain | steps per unit strain | ms/step | status |")
    P("|---|---|---|---|---|---|---|")
    for r in cf:
        v = r["values"]
        P(f"| {r['label'].split(' T=')[0]} | {f(v['threads'])} | {f(v['strain_from'])}–{f(v.get('strain_to'))} | "
          f"{f(v.get('s_per_strain'))} | {f(v.get('steps_per_strain'))} | {f(v.get('ms_per_step'))} | {r['status']} |")
    P("")

k = by("kernels")
if k:
    P("### Pair kernels (one thread; byte models in bench/bench_kernels.c)")
    P("")
    P("| kernel | N | pairs | ns/pair | B/pair | GB/s | triad GB/s (same size) | of triad | status |")
    P("|---|---|---|---|---|---|---|---|---|")
    for r in k:
        v = r["values"]; name = r["label"].split(" N=")[0]
        P(f"| {name} | {f(v['N'])} | {f(v['pairs'])} | {f(v['ns_pair'])} | {f(v['B_pair'])} | "
          f"{f(v['GB_s'])} | {f(v['triad_GB_s'])} | {f(v['bw_frac'], 2)} | {r['status']} |")
    P("")

if solve:
    P("### Resistance solve, all cases (one thread)")
    P("")
    P("N > 2000: exact periodic tilings of the N = 2000 state (walls: strips of height H ≈ 87, "
      "where CHOLMOD fills less than in a square box). Differences are relative to CHOLMOD "
      "(velocity: max norm; τ = tau_layer, P = P_mean; sj_sim_solve's PCG rows only). Operator "
      "apply: median of 31; two-thread medians near 8 ms are scheduler stalls (the second core "
      "busy with another job), so the two-thread minimum is shown too.")
    P("")
    P("| case | N | δ | CHOLMOD analyze s | factor+solve s | mode | nnz(L) M | PCG cold it / s | PCG warm it / s | MB/apply | apply µs 1 thr / 2 thr (2 thr min) | vel diff | τ diff | P diff | status |")
    P("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for e in solve:
        c, w = pcg_pair(e, "cold"), pcg_pair(e, "warm")
        mark = lambda x: "†" if x and x[2] == "op" else ""
        cs = f"{f(c[0])} / {f(c[1])}{mark(c)}" if c else "n/a"
        ws = f"{f(w[0])} / {f(w[1])}{mark(w)}" if w else "n/a"
        o = (e["op"] or {}).get("values", {})
        pv = (e["cold"] or {}).get("values", {})
        vd = pv.get("vel_diff") if ok(pv.get("vel_diff")) else o.get("vel_diff")
        st = set(e["ch_status"])
        for x in (e["cold"], e["warm"], e["op"]):
            if x: st.add(x["status"])
        stat = "INVALID" if any(x.startswith("INVALID") for x in st) else "VALID"
        if e["cold"] and e["cold"]["status"] == "n/a":
            stat += " (sim PCG n/a)"
        P(f"| {e['case']} | {f(e['N'])} | {e['d']} | {f(e['analyze'])} | {f(e['fs'])} | {e['mode']} | "
          f"{f(e['nnzL'])} | {cs} | {ws} | {f(o.get('MB_apply'))} | "
          f"{f(o.get('apply_us_1t'))} / {f(o.get('apply_us_2t'))} ({f(o.get('apply_us_2t_min'))}) | {f(vd, 2)} | "
          f"{f(pv.get('tau_diff'), 2)} | {f(pv.get('P_diff'), 2)} | {stat} |")
    P("")

bad = [r for r in rows if r["status"].startswith("INVALID")]
P(f"{len(rows)} result rows, {len(bad)} INVALID, {sum(r['status'] == 'n/a' for r in rows)} n/a. "
  "Raw rows (every run appended): `out/bench/results.jsonl`; program output: "
  f"`out/bench/{mode}.log`.")
print("\n".join(out))
EOF
[ $? -ne 0 ] && status=1
if [ -f out/bench/tol_study/tol_study.md ]; then
  { echo; echo "### PCG stopping tolerance (tools/tol_study.py $tol_args)"; echo;
    cat out/bench/tol_study/tol_study.md; } >> "$SUM"
fi
cp "$SUM" "out/bench/summary_$mode.md"   # the latest run of each mode stays available
cat "$SUM"
echo "run_bench ($mode): $(( $(date +%s) - t_start )) s; summary in $SUM"
exit $status
