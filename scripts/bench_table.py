#!/usr/bin/env python3
"""Runs `urplan bench` for RRT and RRT-Connect in exp1-3, joint and point3d
space, and prints the README's markdown table beside the thesis's figures.
With ROUNDS > 1 every bench runs ROUNDS times, the rounds interleaved, and
each time column is the median over the rounds (the counts and lengths are
deterministic): on a shared machine one round's times jump by half.

    cargo build --release --bin urplan && python3 scripts/bench_table.py [RUNS [ROUNDS]]
"""
import json
import subprocess
import sys

import statistics

runs = sys.argv[1] if len(sys.argv) > 1 else "150"
rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 1
configs = [(sc, al, sp) for sc in ["exp1", "exp2", "exp3"] for al in ["connect", "rrt"] for sp in ["joint", "point3d"]]
results = {}
for _ in range(rounds):
    for c in configs:
        out = subprocess.run(
            ["target/release/urplan", "bench", "--scene", c[0], "--algo", c[1], "--space", c[2], "--runs", runs, "--json"],
            check=True, capture_output=True, text=True,
        ).stdout
        results.setdefault(c, []).append(json.loads(out))
print("| scene | planner | space | solved | iterations mean / median / max | time ms median / p95 / max | path length raw → shortcut (median) | thesis: iterations mean / median, time ms median |")
print("|---|---|---|---|---|---|---|---|")
for scene in ["exp1", "exp2", "exp3"]:
    for algo in ["connect", "rrt"]:
        for space in ["joint", "point3d"]:
            ds = results[(scene, algo, space)]
            d = ds[0]
            d["time_s"] = {k: statistics.median(x["time_s"][k] for x in ds) for k in ("median", "p95", "max")}
            it, t, pl, th = d["iterations"], d["time_s"], d["path_length"], d["thesis"]
            unit = "rad" if space == "joint" else "m"
            name = "RRT-Connect" if algo == "connect" else "RRT"
            print(
                f"| {scene} | {name} | {space} | {d['solved']}/{d['runs']} "
                f"| {it['mean']:.1f} / {it['median']:.0f} / {it['max']:.0f} "
                f"| {t['median']*1e3:.3f} / {t['p95']*1e3:.3f} / {t['max']*1e3:.3f} "
                f"| {pl['raw_median']:.3f} → {pl['shortcut_median']:.3f} {unit} "
                f"| {th['iterations']['mean']:.1f} / {th['iterations']['median']:.0f}, {th['time_s']['median']*1e3:.2f} |"
            )
