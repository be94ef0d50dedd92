#!/usr/bin/env python3
"""OMPL's RRTConnect, given far more time, on the suite problems urplan fails.

Are the problems `urplan bench suite` leaves unsolved solvable at all? This
runs OMPL (PyPI `ompl` 2.0.1) RRTConnect on each of them, from the file's
`start_q` to its `goal_q`, with urplan's collision model as the state
validity checker (`Scene.clearance(q) >= 0`: the margin included) and OMPL's
own discrete motion validator, which only samples each edge every
`--resolution` (a fraction of the space's extent) and certifies nothing: a
more generous test than urplan's certificate. The goals are those `urplan
bench suite` plans to (`--goal pose`: `goal_q` and the grasp pose's other
valid IK solutions; `--goal q`: `goal_q` alone). Each problem gets `--seeds`
runs of `--time-limit` seconds. Every path OMPL returns is then re-checked,
outside the timing, with urplan's certified motion check edge by edge and
densely (every 1 mrad of the largest joint step), so a "solved" that only
jumps through an obstacle shows.

    python3 scripts/ompl_suite_failures.py --dir SUITE_DIR [--time-limit 30] [--seeds 2] PROBLEM ...

(PROBLEM: a problem name such as `cage_014`; the names urplan fails are the
`"failures"` of `urplan bench suite --dir SUITE_DIR --json`.) Needs the
`urplan` Python module (`cargo xtask python` builds it into target/pyvenv).
"""

import argparse
import glob
import importlib.metadata
import json
import os
import sys
import time

import numpy as np

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

import urplan

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_ompl import dense_min_clearance, space_for, state  # noqa: E402


def goal_set(scene, goal_q, kind):
    """The goal configurations as `urplan bench suite --goal KIND` plans to
    them: `goal_q` first, then (`pose`) every other collision-free IK solution
    of the file's grasp pose, nearest-equivalent to the start."""
    goals = [list(goal_q)]
    if kind == "pose":
        for q in scene.goal_configurations():
            if max(abs(q[i] - goal_q[i]) for i in range(6)) > 1e-3:
                goals.append([float(x) for x in q])
    return goals


def run(scene, space, start, goals, time_limit, resolution):
    si = ob.SpaceInformation(space)
    clearance = scene.clearance
    si.setStateValidityChecker(lambda s: clearance((s[0], s[1], s[2], s[3], s[4], s[5])) >= 0.0)
    si.setStateValidityCheckingResolution(resolution)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(state(space, start))
    gs = ob.GoalStates(si)
    for g in goals:
        gs.addState(state(space, g))
    pdef.setGoal(gs)
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.perf_counter()
    planner.solve(time_limit)
    t = time.perf_counter() - t0
    if not pdef.hasExactSolution():
        return {"solved": False, "time_s": t}
    p = pdef.getSolutionPath()
    path = [[p.getState(i)[j] for j in range(6)] for i in range(p.getStateCount())]
    certified = all(scene.motion_valid(tuple(a), tuple(b)) for a, b in zip(path[:-1], path[1:]))
    return {
        "solved": True,
        "time_s": t,
        "waypoints": len(path),
        "certified": certified,
        "dense_min_clearance_m": dense_min_clearance(scene, np.array(path)),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dir", required=True, help="the suite directory (`urplan suite generate --out DIR`)")
    ap.add_argument("--time-limit", type=float, default=30.0, help="seconds per OMPL run (default 30)")
    ap.add_argument("--seeds", type=int, default=2, help="OMPL runs per problem (default 2)")
    ap.add_argument("--resolution", type=float, default=0.0005,
                    help="OMPL's motion sampling, fraction of the space's extent (default 0.0005)")
    ap.add_argument("--goal", choices=["pose", "q"], default="pose",
                    help="pose (default, as `urplan bench suite`): goal_q and the other IK solutions; q: goal_q alone")
    ap.add_argument("--json", metavar="FILE", help="also write every run as JSON")
    ap.add_argument("problems", nargs="+")
    a = ap.parse_args(argv)
    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(1)
    rows, dump = [], []
    for name in a.problems:
        files = glob.glob(os.path.join(a.dir, "*", name + ".json")) + glob.glob(os.path.join(a.dir, name + ".json"))
        if len(files) != 1:
            print(f"ompl_suite_failures: {name}: {len(files)} files match in {a.dir}", file=sys.stderr)
            return 2
        with open(files[0]) as f:
            spec = json.load(f)
        scene = urplan.Scene.load(files[0])
        space = space_for(scene)
        goals = goal_set(scene, spec["goal_q"], a.goal)
        runs = [run(scene, space, spec["start_q"], goals, a.time_limit, a.resolution) for _ in range(a.seeds)]
        dump.append({"problem": name, "runs": runs})
        ok = [r for r in runs if r["solved"]]
        cert = sum(r["certified"] for r in ok)
        worst = min((r["dense_min_clearance_m"] for r in ok), default=float("nan"))
        t = min((r["time_s"] for r in ok), default=float("nan"))
        rows.append(f"| {name} | {len(ok)}/{len(runs)} | {t:.2f} | {cert}/{len(ok)} | {worst * 1e3:+.2f} |")
        print(rows[-1], flush=True)
    print()
    print(f"OMPL {importlib.metadata.version('ompl')} RRTConnect, discrete validator (resolution {a.resolution}), "
          f"goal {a.goal}, {a.seeds} runs of {a.time_limit:g} s a problem")
    print("| problem | solved | fastest s | certified by urplan | worst dense clearance mm |")
    print("|---|---|---|---|---|")
    for r in rows:
        print(r)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dump, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
