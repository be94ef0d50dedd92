#!/usr/bin/env python3
"""OMPL's RRTConnect on urplan's collision model, beside urplan's RRT-Connect.

OMPL (PyPI `ompl` 2.0.1, its own Python bindings) plans in the UR3's joint
space with `urplan.Scene.clearance` as its state validity checker and
`urplan.Scene.motion_valid` (urplan's certified motion check) as its motion
validator: a Python subclass of `ompl.base.MotionValidator`. So OMPL plans
with exactly urplan's model and certificate; it pays a Python callback per
check, which C++ OMPL would not: that cost is measured with no-op callbacks
and shown subtracted too.

Every run, of either planner, includes the goal IK (the same
`Scene.goal_configurations`, which urplan's planner uses internally) and a
shortcut pass (urplan: its own; OMPL: `PathSimplifier.reduceVertices`, which
checks with the same certified validator). Times are Python wall clock around
each call.

Every returned path is then re-checked densely (every 1 mrad of the largest
joint step, outside the timing): the worst clearance found is the last column.

The second table plans with OMPL's default discrete motion validator
(states sampled at the space's resolution, no certificate) and re-checks
every raw path segment by segment with the certified check and densely
(every 1 mrad of the largest joint step), to show how often such paths
break the safety margin.

    python3 scripts/compare_ompl.py [--runs 50] [--scenes exp1,exp2,exp3,FILE.json]
"""

import argparse
import importlib.metadata
import json
import math
import os
import sys
import time

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

import urplan

DENSE_STEP = 1e-3  # rad, largest joint step between dense re-check samples


def percentile(xs, p):
    if not xs:
        return float("nan")
    return float(np.percentile(np.asarray(xs), p))


class CertifiedMotion(ob.MotionValidator):
    """urplan's certified straight-motion check as an OMPL MotionValidator."""

    def __init__(self, si, scene, counts):
        super().__init__(si)
        self.motion_valid = scene.motion_valid
        self.counts = counts

    def checkMotion(self, s1, s2, *last_valid):
        self.counts[1] += 1
        return self.motion_valid(
            (s1[0], s1[1], s1[2], s1[3], s1[4], s1[5]),
            (s2[0], s2[1], s2[2], s2[3], s2[4], s2[5]),
        )


class NoOpMotion(ob.MotionValidator):
    """Reads both states like CertifiedMotion, checks nothing, says invalid."""

    def __init__(self, si, counts):
        super().__init__(si)
        self.counts = counts

    def checkMotion(self, s1, s2, *last_valid):
        self.counts[1] += 1
        (s1[0], s1[1], s1[2], s1[3], s1[4], s1[5])
        (s2[0], s2[1], s2[2], s2[3], s2[4], s2[5])
        return False


def space_for(scene):
    space = ob.RealVectorStateSpace(6)
    bounds = ob.RealVectorBounds(6)
    for i, (lo, hi) in enumerate(scene.joint_limits):
        bounds.setLow(i, float(lo))
        bounds.setHigh(i, float(hi))
    space.setBounds(bounds)
    return space


def state(space, q):
    s = space.allocState()
    for i in range(6):
        s[i] = float(q[i])
    return s


def ompl_run(scene, space, motion, rng_range, time_limit):
    """One OMPL RRTConnect run; motion: 'certified' or 'discrete'."""
    counts = [0, 0]
    si = ob.SpaceInformation(space)
    clearance = scene.clearance

    def valid(s):
        counts[0] += 1
        return clearance((s[0], s[1], s[2], s[3], s[4], s[5])) >= 0.0

    si.setStateValidityChecker(valid)
    mv = CertifiedMotion(si, scene, counts) if motion == "certified" else None
    if mv is not None:
        si.setMotionValidator(mv)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    pdef.addStartState(state(space, scene.start))
    planner = og.RRTConnect(si)
    if rng_range is not None:
        planner.setRange(rng_range)

    t0 = time.perf_counter()
    goals = scene.goal_configurations()
    t_ik = time.perf_counter() - t0
    gs = ob.GoalStates(si)
    goal_states = [state(space, g) for g in goals]
    for g in goal_states:
        gs.addState(g)
    pdef.setGoal(gs)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t1 = time.perf_counter()
    planner.solve(time_limit)
    solved = pdef.hasExactSolution()
    raw, final, length_raw, length = None, None, float("nan"), float("nan")
    if solved:
        path = pdef.getSolutionPath()
        raw = np.array([[path.getState(i)[j] for j in range(6)] for i in range(path.getStateCount())])
        length_raw = path.length()
        if motion == "certified":
            og.PathSimplifier(si).reduceVertices(path)
        length = path.length()
        final = np.array([[path.getState(i)[j] for j in range(6)] for i in range(path.getStateCount())])
    t = t_ik + time.perf_counter() - t1
    return {
        "solved": solved,
        "time_s": t,
        "state_calls": counts[0],
        "motion_calls": counts[1],
        "path_raw": raw,
        "path": final,
        "length_raw": length_raw,
        "length": length,
    }


def callback_cost(scene, space, duration):
    """Seconds per Python callback: RRTConnect with a validity checker that
    reads the state and says valid and a motion validator that reads both
    states and says invalid, so the trees never grow and nearly all of the
    time is spent in the callbacks. Includes OMPL's own per-iteration work
    (a sample, a one-node nearest neighbour): an upper bound."""
    counts = [0, 0]
    si = ob.SpaceInformation(space)

    def valid(s):
        counts[0] += 1
        (s[0], s[1], s[2], s[3], s[4], s[5])
        return True

    si.setStateValidityChecker(valid)
    mv = NoOpMotion(si, counts)
    si.setMotionValidator(mv)
    si.setup()
    pdef = ob.ProblemDefinition(si)
    pdef.setStartAndGoalStates(state(space, scene.start), state(space, scene.goal_configurations()[0]))
    planner = og.RRTConnect(si)
    planner.setProblemDefinition(pdef)
    planner.setup()
    t0 = time.perf_counter()
    planner.solve(duration)
    t = time.perf_counter() - t0
    return t / max(1, counts[0] + counts[1]), counts[0] + counts[1]


def dense_min_clearance(scene, path):
    worst = math.inf
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, int(math.ceil(np.max(np.abs(b - a)) / DENSE_STEP)))
        for k in range(n + 1):
            worst = min(worst, scene.clearance(tuple(a + (b - a) * (k / n))))
    return worst


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=50, help="seeded runs per planner and scene (default 50)")
    ap.add_argument("--scenes", default="exp1,exp2,exp3", help="comma-separated built-in names or scene files")
    ap.add_argument("--time-limit", type=float, default=5.0, help="OMPL's time limit per run, s (default 5)")
    ap.add_argument("--seed", type=int, default=1, help="OMPL's RNG seed, >= 1 (set once: OMPL seeds its generators once per process)")
    ap.add_argument("--json", metavar="FILE", help="also write every run's figures as JSON")
    a = ap.parse_args(argv)
    if a.runs < 1:
        ap.error("--runs must be at least 1")
    if a.seed < 1:
        ap.error("--seed must be at least 1 (OMPL replaces 0 by 1)")

    ou.setLogLevel(ou.LOG_WARN)
    ou.RNG.setSeed(a.seed)
    scenes = []
    for name in a.scenes.split(","):
        try:
            scenes.append(urplan.Scene.load(name))
        except ValueError as e:
            print(f"compare_ompl: {e}", file=sys.stderr)
            return 2

    cost, calls = callback_cost(scenes[0], space_for(scenes[0]), 0.5)
    planners = [
        ("urplan RRT-Connect", None),
        ("OMPL RRTConnect, default range", None),
        ("OMPL RRTConnect, range 0.2", 0.2),
    ]
    rows, recheck, dump = [], [], {"callback_cost_s": cost, "callback_cost_calls": calls, "runs": []}
    for scene in scenes:
        space = space_for(scene)
        results = {}
        for label, rng_range in planners:
            runs = []
            for seed in range(a.runs):
                if label.startswith("urplan"):
                    t0 = time.perf_counter()
                    p = urplan.plan(scene, seed=seed, raise_on_failure=False)
                    t = time.perf_counter() - t0
                    runs.append({
                        "solved": p.status == "Solved", "time_s": t, "state_calls": p.state_checks,
                        "motion_calls": None, "length_raw": p.path_length_raw, "length": p.path_length,
                        "path": p.path,
                    })
                else:
                    r = ompl_run(scene, space, "certified", rng_range, a.time_limit)
                    r.pop("path_raw")
                    runs.append(r)
            # Every returned path, re-checked densely (after the timing).
            for r in runs:
                path = r.pop("path")
                r["dense_min_clearance_m"] = dense_min_clearance(scene, path) if r["solved"] else None
            results[label] = runs
            dump["runs"].append({"scene": scene.name, "planner": label, "runs": runs})
        u_med = percentile([r["time_s"] for r in results[planners[0][0]] if r["solved"]], 50)
        for label, _ in planners:
            runs = results[label]
            ok = [r for r in runs if r["solved"]]
            t = [r["time_s"] for r in ok]
            is_ompl = not label.startswith("urplan")
            net = [r["time_s"] - cost * (r["state_calls"] + r["motion_calls"]) for r in ok] if is_ompl else t
            ms = lambda xs: f"{percentile(xs, 50)*1e3:.2f} / {percentile(xs, 95)*1e3:.2f} / {max(xs)*1e3 if xs else float('nan'):.2f}"
            calls_med = percentile([r["state_calls"] for r in ok], 50)
            mcalls = f"{percentile([r['motion_calls'] for r in ok], 50):.0f}" if is_ompl else "-"
            ratio = (
                f"{u_med / percentile(t, 50):.3f} / {u_med / percentile(net, 50):.3f}" if is_ompl and ok else "-"
            )
            worst = min((r["dense_min_clearance_m"] for r in ok), default=float("nan"))
            rows.append(
                f"| {scene.name} | {label} | {len(ok)}/{len(runs)} | {ms(t)} | {ms(net) if is_ompl else '-'} "
                f"| {percentile([r['length_raw'] for r in ok], 50):.3f} → {percentile([r['length'] for r in ok], 50):.3f} "
                f"| {calls_med:.0f} / {mcalls} | {ratio} | {worst * 1e3:+.2f} |"
            )
        # OMPL with its default (discrete, uncertified) motion validator, re-checked.
        runs, n_cert_fail, n_margin, worst = [], 0, 0, math.inf
        for seed in range(a.runs):
            r = ompl_run(scene, space, "discrete", None, a.time_limit)
            runs.append(r)
            if not r["solved"]:
                continue
            path = r["path_raw"]
            if not all(scene.motion_valid(tuple(p), tuple(q)) for p, q in zip(path[:-1], path[1:])):
                n_cert_fail += 1
            c = dense_min_clearance(scene, path)
            worst = min(worst, c)
            if c < 0.0:
                n_margin += 1
        ok = [r for r in runs if r["solved"]]
        recheck.append(
            f"| {scene.name} | {len(ok)}/{len(runs)} | {percentile([r['time_s'] for r in ok], 50)*1e3:.2f} "
            f"| {n_cert_fail}/{len(ok)} | {n_margin}/{len(ok)} | {worst*1e3:+.2f} |"
        )
        dump["runs"].append({
            "scene": scene.name, "planner": "OMPL RRTConnect, discrete validator",
            "runs": [{k: v for k, v in r.items() if k not in ("path_raw", "path")} for r in runs],
            "certified_failures": n_cert_fail, "margin_breaks": n_margin, "worst_dense_clearance_m": worst,
        })

    print(f"OMPL {importlib.metadata.version('ompl')} RRTConnect vs urplan {urplan.__version__} "
          f"RRT-Connect, {a.runs} seeded runs each; Python callback cost {cost*1e6:.2f} us "
          f"(no-op checker, {calls} calls)")
    print()
    print("| scene | planner | solved | time ms median / p95 / max | OMPL time without callback overhead ms median / p95 / max "
          "| path length rad raw → shortcut (median) | state / motion checks (median) | urplan ÷ OMPL median time (with / without overhead) "
          "| worst dense clearance of the paths, mm |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(r)
    print()
    print("OMPL RRTConnect with its default discrete motion validator (resolution "
          f"{ob.SpaceInformation(space_for(scenes[0])).getStateValidityCheckingResolution():.3g} of the space's extent), "
          f"every raw path re-checked:")
    print()
    print("| scene | solved | time ms median | paths failing the certified check | paths breaking the margin (dense, 1 mrad) | worst dense clearance mm |")
    print("|---|---|---|---|---|---|")
    for r in recheck:
        print(r)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(dump, f, indent=1)
    return 0


if __name__ == "__main__":
    rc = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # ompl 2.0.1's nanobind bindings report leaked types at interpreter
    # shutdown (even for OMPL's own two-line examples); skip that teardown.
    os._exit(rc)
