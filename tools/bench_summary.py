#!/usr/bin/python3
"""The Markdown summary of a benchmark run (tools/run_bench.sh): the result lines of
out/bench/results.jsonl from line FIRST on (the lines of that run), to stdout.

    /usr/bin/python3 tools/bench_summary.py RESULTS.jsonl FIRST MODE ELAPSED_S

run_bench.sh calls it at the end of a run; it can also be run again on a finished run's lines
(FIRST from the run's start) to rebuild its summary.
"""
import json, math, sys

if len(sys.argv) != 5:
    sys.exit("usage: tools/bench_summary.py RESULTS.jsonl FIRST MODE ELAPSED_S")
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

ss = by("solve_ssor")
if ss:
    P("### Preconditioners on frozen states (bench_solve `solve_ssor`)")
    P("")
    P("Warm starts (the previous step's solution), tolerance 1e-10 relative, iterations / "
      "seconds, medians of the repeats. Block-Jacobi: the generic CG on the matrix-free operator "
      "(1 thread) and the fast path's one-region CG (1 / 2 threads); SSOR: Eisenstat's trick on "
      "the stored blocks in the natural order (serial sweeps, 1 thread) and in the multicolour "
      "order (1 / 2 threads; colours, and its build with the colouring).")
    P("")
    P("| case | δ | block-Jacobi it / s | one-region 1 / 2 thr s | SSOR natural it / s | "
      "SSOR colour it / 1 thr s / 2 thr s | colours | build s natural / colour | status |")
    P("|---|---|---|---|---|---|---|---|---|")
    for r in ss:
        v = r["values"]
        P(f"| {r['label'].split(' d=')[0]} | {f(v['delta'])} | {f(v['bj_warm_it'])} / {f(v['bj_warm_s'])} | "
          f"{f(v.get('bjop_warm_s_1t'))} / {f(v.get('bjop_warm_s_2t'))} | "
          f"{f(v['ssor_warm_it'])} / {f(v['ssor_warm_s'])} | "
          f"{f(v.get('mc_warm_it'))} / {f(v.get('mc_warm_s_1t'))} / {f(v.get('mc_warm_s_2t'))} | "
          f"{f(v.get('mc_colours'))} | {f(v['ssor_build_s'])} / {f(v.get('mc_build_s'))} | {r['status']} |")
    P("")

bad = [r for r in rows if r["status"].startswith("INVALID")]
P(f"{len(rows)} result rows, {len(bad)} INVALID, {sum(r['status'] == 'n/a' for r in rows)} n/a. "
  "Raw rows (every run appended): `out/bench/results.jsonl`; program output: "
  f"`out/bench/{mode}.log`.")
print("\n".join(out))
