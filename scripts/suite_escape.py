#!/usr/bin/env python3
"""Which end of a suite problem is trapped: each end planned to a free home.

    python3 scripts/suite_escape.py [--samples N] [--urplan BIN] PROBLEM.json ...

For every problem file (as `urplan suite generate` writes them) this plans,
with `urplan plan` (RRT-Connect, default settings, `--max-iterations N`,
default 10^6, no shortcutting), from each end of the problem to the UR3's
upright home [0, -pi/2, 0, -pi/2, 0, 0], which is free in every suite cell:

- the start: `start_q` -> home;
- the goal: every collision-free IK solution of the grasp pose, each the
  2pi-equivalent nearest to `start_q` (the first stage's goal set of
  `urplan bench suite`, without the turns of its second stage) -> home.

An end that fails with `IterationLimit` while its tree stays small (a few
hundred to a few thousand nodes after 10^6 samples) sits in a pocket that
no sample led out of; `CapacityExhausted` means a tree filled its 4096
nodes first, which says less. If both ends reach home, the problem is solvable: start -> home
-> goal is a certified path. The script prints one line a problem, then a
summary; it runs only the CLI and reads only the files given.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

HOME = [0.0, -1.5707963, 0.0, -1.5707963, 0.0, 0.0]


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r.stdout, r.stderr


def plan(urplan, scene, start, goal, samples):
    """Plans start -> goal on `scene` (a dict); returns (status, iterations, nodes)."""
    s = dict(scene)
    s["start_q"] = start
    s.pop("goal_q", None)
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(s, f)
        path = f.name
    try:
        out, err = run([urplan, "plan", "--scene", path, "--goal-joints", *map(str, goal),
                        "--max-iterations", str(samples), "--no-shortcut", "--json"])
    finally:
        os.unlink(path)
    try:
        j = json.loads(out)
    except json.JSONDecodeError:
        sys.exit(f"urplan plan failed: {err.strip()}")
    return j["status"], j["iterations"], j["nodes"]


def goal_set(urplan, path, scene):
    """The valid IK solutions of the grasp pose, nearest to start_q, as the bench uses."""
    t = scene.get("robot_base", [0.0, 0.0, 0.0])
    R = scene.get("robot_base_rotation", [1, 0, 0, 0, 1, 0, 0, 0, 1])
    R = [R[0:3], R[3:6], R[6:9]]
    p = [scene["goal_position"][k] - t[k] for k in range(3)]
    pb = [sum(R[k][i] * p[k] for k in range(3)) for i in range(3)]  # R^T (p - t)
    G = scene["goal_rotation"]
    Gb = [[sum(R[k][i] * G[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
    out, err = run([urplan, "ik", "--position", *map(str, pb),
                    "--rotation", *[str(x) for row in Gb for x in row],
                    "--near", *map(str, scene["start_q"]), "--json"])
    sols = json.loads(out)["solutions"]
    valid = []
    for q in sols:
        out, err = run([urplan, "clearance", "--scene", path, "--json", *map(str, q)])
        if json.loads(out)["clearance"] >= 1e-4:  # MOTION_EPS, as the planner tests a goal
            valid.append(q)
    return valid


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=1_000_000)
    ap.add_argument("--urplan", default="target/release/urplan")
    ap.add_argument("problems", nargs="+")
    a = ap.parse_args()
    keys = {(True, True): "both ends reach home", (False, True): "only the goal reaches home",
            (True, False): "only the start reaches home", (False, False): "neither reaches home"}
    tally = dict.fromkeys(keys.values(), 0)
    for path in a.problems:
        scene = json.load(open(path))
        name = scene.get("name", os.path.basename(path))
        s = plan(a.urplan, scene, scene["start_q"], HOME, a.samples)
        gs = [plan(a.urplan, scene, q, HOME, a.samples) for q in goal_set(a.urplan, path, scene)]
        start_ok = s[0] == "Solved"
        goal_ok = any(g[0] == "Solved" for g in gs)
        key = keys[(start_ok, goal_ok)]
        tally[key] += 1
        fmt = lambda r: f"{r[0]} after {r[1]} samples, trees {r[2][0]}+{r[2][1]}"
        print(f"{name}: {key}; start: {fmt(s)}; goals ({len(gs)}): "
              + "; ".join(fmt(g) for g in gs), flush=True)
    print(json.dumps(tally))


if __name__ == "__main__":
    main()
