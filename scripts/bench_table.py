#!/usr/bin/env python3
"""Runs `urplan bench` for RRT and RRT-Connect in exp1-3, joint and point3d
space, and prints the README's markdown table beside the thesis's figures.

    cargo build --release --bin urplan && python3 scripts/bench_table.py [RUNS]
"""
import json
import subprocess
import sys

runs = sys.argv[1] if len(sys.argv) > 1 else "150"
print("| scene | planner | space | solved | iterations mean / median / max | time ms median / p95 / max | path length raw → shortcut (median) | thesis: iterations mean / median, time ms median |")
print("|---|---|---|---|---|---|---|---|")
for scene in ["exp1", "exp2", "exp3"]:
    for algo in ["connect", "rrt"]:
        for space in ["joint", "point3d"]:
            out = subprocess.run(
                ["target/release/urplan", "bench", "--scene", scene, "--algo", algo, "--space", space, "--runs", runs, "--json"],
                check=True, capture_output=True, text=True,
            ).stdout
            d = json.loads(out)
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
