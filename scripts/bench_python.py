#!/usr/bin/env python3
"""What a Python `urplan.plan()` costs beside the CLI's time per plan.

Runs `urplan bench --scene SCENE --runs N --json` (seeds 0..N-1, the time
the planner measures around goal IK, planning and shortcutting) and the
same N seeded plans from Python, timed with perf_counter around each
`urplan.plan()` call (argument conversion, scene copy, result arrays and
GIL release included). The machine is shared, so it alternates the two
for several rounds and prints every round's medians, the best of each and
the ratios.

    cargo build --release --bin urplan && python3 scripts/bench_python.py [--scene exp1] [--runs 150] [--rounds 5]
"""

import argparse
import json
import pathlib
import statistics
import subprocess
import time

import urplan

ROOT = pathlib.Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="exp1")
    ap.add_argument("--runs", type=int, default=150)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--cli", default=str(ROOT / "target" / "release" / "urplan"))
    a = ap.parse_args()
    scene = urplan.Scene.load(a.scene)
    urplan.plan(scene, seed=0)  # allocates this thread's planner storage once, as the CLI does
    ms = lambda x: f"{x * 1e3:.3f} ms"
    print(f"{a.scene}, {a.runs} seeded plans a round, {a.rounds} rounds (CLI and Python alternating)")
    rows, extra = [], []
    for r in range(a.rounds):
        wall, inner = [], []
        for seed in range(a.runs):
            t0 = time.perf_counter()
            p = urplan.plan(scene, seed=seed)
            wall.append(time.perf_counter() - t0)
            inner.append(p.planning_time_s)
            extra.append(wall[-1] - p.planning_time_s)
        out = subprocess.run(
            [a.cli, "bench", "--scene", a.scene, "--runs", str(a.runs), "--json"],
            check=True, capture_output=True, text=True,
        ).stdout
        cli = json.loads(out)["time_s"]["median"]
        py, py_inner = statistics.median(wall), statistics.median(inner)
        rows.append((cli, py, py_inner))
        print(f"round {r + 1}: median per plan: CLI {ms(cli)}, Python plan() {ms(py)} wall clock "
              f"({ms(py_inner)} of it the planner's own figure); Python / CLI {py / cli:.3f}")
    cli, py, py_inner = (min(x[i] for x in rows) for i in range(3))
    ratios = sorted(x[1] / x[0] for x in rows)
    print(f"best round medians: CLI {ms(cli)}, Python {ms(py)} ({ms(py_inner)} planner); "
          f"Python / CLI {py / cli:.3f}; median of the rounds' ratios {statistics.median(ratios):.3f}")
    print(f"the bindings' own cost per call (wall clock minus the planner's figure): median "
          f"{statistics.median(extra) * 1e6:.1f} us, p95 {sorted(extra)[int(0.95 * len(extra))] * 1e6:.1f} us")

if __name__ == "__main__":
    main()
