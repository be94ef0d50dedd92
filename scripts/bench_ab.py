#!/usr/bin/env python3
"""A/B timing on a shared, noisy machine: alternates two `urplan` binaries,
per scene ROUNDS rounds of (before, after) or (after, before), each
`urplan bench --scene S --runs 150 --json`, and prints a markdown table of the
median over rounds of the median and p95 times, with the clearance
evaluations and path lengths (deterministic: the same every round).

    cp target/release/urplan /tmp/urplan-before   # build the change, then
    python3 scripts/bench_ab.py /tmp/urplan-before target/release/urplan 15
"""
import json, subprocess, sys, statistics as st
bins = {"before": sys.argv[1], "after": sys.argv[2]}
rounds = int(sys.argv[3]) if len(sys.argv) > 3 else 3
res = {}
for scene in ["exp1", "exp2", "exp3"]:
    for r in range(rounds):
        order = ["before", "after"] if r % 2 == 0 else ["after", "before"]
        for k in order:
            out = subprocess.run([bins[k], "bench", "--scene", scene, "--runs", "150", "--json"],
                                 capture_output=True, text=True, check=True).stdout
            d = json.loads(out)
            res.setdefault((scene, k), []).append(d)
print("| scene | binary | solved | time ms median / p95 (median of %d runs of 150) | clearance evals mean / median | path length median raw → shortcut |" % rounds)
print("|---|---|---|---|---|---|")
for scene in ["exp1", "exp2", "exp3"]:
    for k in ["before", "after"]:
        ds = res[(scene, k)]
        med = st.median(d["time_s"]["median"] for d in ds) * 1e3
        p95 = st.median(d["time_s"]["p95"] for d in ds) * 1e3
        ev = ds[0].get("clearance_evals")
        evs = "%.0f / %.0f" % (ev["mean"], ev["median"]) if ev else "–"
        pl = ds[0]["path_length"]
        print(f"| {scene} | {k} | {ds[0]['solved']}/150 | {med:.3f} / {p95:.3f} | {evs} | {pl['raw_median']:.4f} → {pl['shortcut_median']:.4f} |")
    sys.stdout.flush()
