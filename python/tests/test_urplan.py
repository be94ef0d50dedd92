"""The bindings against the `urplan` CLI: same clearance, same plans for the
same seed, same one-line errors."""

import json
import threading
import time

import numpy as np
import pytest

import urplan

SCENES = ["exp1", "exp2", "exp3"]


def f32(x):
    return np.asarray(x, dtype=np.float64).astype(np.float32)


def args(q):
    return [repr(float(x)) for x in q]


def configs(scene, n, seed):
    """The scene's start and n uniform configurations within the joint limits."""
    lim = scene.joint_limits
    rng = np.random.default_rng(seed)
    return [scene.start] + [rng.uniform(lim[:, 0], lim[:, 1]) for _ in range(n)]


@pytest.mark.parametrize("name", SCENES)
def test_clearance_and_contact_equal_the_cli(cli, name):
    scene = urplan.Scene.builtin(name)
    for q in configs(scene, 6, seed=SCENES.index(name)):
        c = cli.json("clearance", "--scene", name, *args(q))
        assert f32(scene.clearance(q)) == f32(c["clearance"])
        contact = scene.contact(list(q))
        assert (contact.capsule, contact.obstacle) == (c["capsule"], c["obstacle"])
        assert contact.clearance == scene.clearance(tuple(q))


def assert_same_plan(p, c):
    assert p.status == c["status"]
    assert (p.iterations, list(p.nodes)) == (c["iterations"], c["nodes"])
    assert (p.state_checks, p.clearance_evals) == (c["state_checks"], c["clearance_evals"])
    assert p.path.shape == (len(c["path"]), 6) and p.path_raw.shape == (len(c["path_raw"]), 6)
    np.testing.assert_array_equal(f32(p.path), f32(c["path"]))
    np.testing.assert_array_equal(f32(p.path_raw), f32(c["path_raw"]))
    assert f32(p.path_length) == f32(c["path_length"])


@pytest.mark.parametrize("name", SCENES)
@pytest.mark.parametrize("seed", [0, 7, 42])
def test_plan_equals_the_cli_for_the_same_seed(cli, name, seed):
    p = urplan.plan(urplan.Scene.builtin(name), seed=seed)
    assert p.status == "Solved" and p.error is None
    assert_same_plan(p, cli.json("plan", "--scene", name, "--seed", seed))


def test_defaults_and_settings_are_the_clis(cli):
    scene = urplan.Scene.builtin("exp2")
    assert_same_plan(urplan.plan(scene), cli.json("plan", "--scene", "exp2"))
    p = urplan.plan(scene, algo="rrt", seed=3, shortcut=False, step=0.3, goal_bias=0.2, max_iterations=5000)
    c = cli.json("plan", "--scene", "exp2", "--algo", "rrt", "--seed", 3, "--no-shortcut",
                 "--step", 0.3, "--goal-bias", 0.2, "--max-iterations", 5000)
    assert_same_plan(p, c)
    np.testing.assert_array_equal(p.path, p.path_raw)


def test_goal_q_and_start_and_goal_pose(cli):
    scene = urplan.Scene.builtin("exp1")
    goals = scene.goal_configurations()
    assert 1 <= len(goals) <= 8
    for g in goals:
        assert scene.clearance(g) >= 0.0
    # Every goal configuration reaches the same flange pose (in the base frame).
    for g in goals[1:]:
        np.testing.assert_allclose(urplan.fk(g), urplan.fk(goals[0]), atol=1e-4)
    p = urplan.plan(scene, goal_q=goals[0], seed=5)
    assert_same_plan(p, cli.json("plan", "--scene", "exp1", "--seed", 5, "--goal-joints", *args(goals[0])))
    np.testing.assert_array_equal(f32(p.path[-1]), f32(goals[0]))
    # The scene's own start and goal pose, given explicitly, plan the same path.
    q = urplan.plan(scene, start=scene.start, goal_pose=scene.goal_pose, seed=5)
    np.testing.assert_array_equal(q.path, urplan.plan(scene, seed=5).path)


def test_fk_and_ik_match_the_cli(cli):
    q = [0.61, -0.146, -1.27, 2.99, -1.57, 0.0]
    t = urplan.fk(q)
    c = cli.json("fk", *args(q))
    np.testing.assert_array_equal(f32(t[:3, 3]), f32(c["position"]))
    np.testing.assert_array_equal(f32(t[:3, :3]), f32(c["rotation"]))
    np.testing.assert_array_equal(t[3], [0, 0, 0, 1])
    sols = urplan.ik(t, near=q)
    assert any(np.allclose(s, q, atol=1e-3) for s in sols)
    for s in sols:
        assert np.allclose(urplan.fk(s), t, atol=1e-3)
    far = t.copy()
    far[:3, 3] = [5, 5, 5]
    with pytest.raises(urplan.PlanningError, match=r"^ik: unreachable"):
        urplan.ik(far)


def test_motion_valid_is_the_certified_check():
    scene = urplan.Scene.builtin("exp1")
    p = urplan.plan(scene, seed=0)
    for a, b in zip(p.path[:-1], p.path[1:]):
        assert scene.motion_valid(a, b)
        # Dense samples of a certified motion keep the clearance.
        for t in np.linspace(0, 1, 200):
            assert scene.clearance(a + t * (b - a)) >= 0.0
    # The straight motion from start to goal crosses the obstacles.
    assert not scene.motion_valid(p.path[0], p.path[-1])
    assert min(scene.clearance(p.path[0] + t * (p.path[-1] - p.path[0])) for t in np.linspace(0, 1, 200)) < 0


def test_trajectory():
    scene = urplan.Scene.builtin("exp3")
    p = urplan.plan(scene)
    for rate, period in [(125, 0.008), (500, 0.002)]:
        t, q, qd = urplan.trajectory(scene, p.path, rate=rate)
        assert t.shape[0] == q.shape[0] == qd.shape[0] and q.shape[1] == qd.shape[1] == 6
        np.testing.assert_allclose(np.diff(t), period, rtol=1e-4)
        np.testing.assert_array_equal(f32(q[0]), f32(p.path[0]))
        np.testing.assert_array_equal(f32(q[-1]), f32(p.path[-1]))
        np.testing.assert_array_equal(qd[-1], np.zeros(6))
    with pytest.raises(ValueError, match=r"^rate: 250 Hz: the rate must be 125 \(CB3\) or 500 \(e-Series\)$"):
        urplan.trajectory(scene, p.path, rate=250)
    with pytest.raises(urplan.TrajectoryError, match=r"^trajectory: speed fraction 0 is not in \(0, 1\]$"):
        urplan.trajectory(scene, p.path, speed=0.0)
    with pytest.raises(ValueError, match=r"path must be N×6"):
        urplan.trajectory(scene, p.path[:, :5])


def test_bad_input_raises_the_clis_message(cli, tmp_path):
    scene = urplan.Scene.builtin("exp1")
    q = [0.0, 0.0, float("nan"), 0.0, 0.0, 0.0]
    with pytest.raises(ValueError) as e:
        scene.clearance(q)
    assert str(e.value) == cli.error("clearance", "--scene", "exp1", *args(q)) == \
        "clearance: joint 3 is not a finite number (NaN)"
    with pytest.raises(ValueError, match=r"^clearance: expected 6 joint angles, got 5$"):
        scene.clearance([0.0] * 5)
    with pytest.raises(ValueError, match=r"^motion_valid: qb: joint 1 is not a finite number \(inf\)$"):
        scene.motion_valid([0.0] * 6, [float("inf")] + [0.0] * 5)
    with pytest.raises(ValueError, match=r"^start: joint 2 is not a finite number \(NaN\)$"):
        urplan.plan(scene, start=[0.0, float("nan"), 0, 0, 0, 0])
    with pytest.raises(ValueError, match="goal_pose: expected a 4x4"):
        urplan.plan(scene, goal_pose=np.eye(3))
    with pytest.raises(ValueError, match="algo: expected 'connect' or 'rrt', got 'prm'"):
        urplan.plan(scene, algo="prm")
    with pytest.raises(ValueError, match=r"^unknown built-in scene 'exp9'"):
        urplan.Scene.builtin("exp9")

    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"name": 3}))
    with pytest.raises(ValueError) as e:
        urplan.Scene.load(bad)
    assert str(e.value) == cli.error("plan", "--scene", bad) == f"{bad}: name: invalid type: integer `3`, expected a string at line 1 column 10"
    with pytest.raises(ValueError) as e:
        urplan.Scene.load(tmp_path / "missing.json")
    assert str(e.value) == cli.error("plan", "--scene", tmp_path / "missing.json")


def test_unsolvable_raises_planning_error_with_the_clis_message(cli):
    scene = urplan.Scene.builtin("exp1")
    far = scene.goal_pose.copy()
    far[:3, 3] = [5, 5, 5]
    with pytest.raises(urplan.GoalError) as e:
        urplan.plan(scene, goal_pose=far)
    assert str(e.value) == cli.error("plan", "--scene", "exp1", "--goal-position", 5, 5, 5)
    p = urplan.plan(scene, goal_pose=far, raise_on_failure=False)
    assert p.status == "InvalidGoal" and p.error == str(e.value) and p.path.shape == (0, 6)
    # Out of iterations: the same status and message as the CLI's.
    p = urplan.plan(scene, max_iterations=1, seed=3, raise_on_failure=False)
    assert p.status == "IterationLimit", p.status
    assert p.error == cli.error("plan", "--scene", "exp1", "--seed", 3, "--max-iterations", 1)


def test_load_a_scene_file(root, cli):
    path = root / "core" / "data" / "scenes" / "exp2.json"
    s = urplan.Scene.load(path)
    b = urplan.Scene.builtin("exp2")
    assert s.name == b.name and s.margin == b.margin
    np.testing.assert_array_equal(s.start, b.start)
    q = configs(b, 3, seed=9)
    assert [s.clearance(x) for x in q] == [b.clearance(x) for x in q]
    np.testing.assert_array_equal(urplan.plan(s, seed=2).path, urplan.plan(b, seed=2).path)


def test_gil_is_released_while_planning():
    scene = urplan.Scene.builtin("exp1")
    # A long single call: RRT with tiny steps and no goal bias, until its
    # 4096-node tree is full (0.035-0.13 s on the 2-core CI machine). At
    # 20 ms the main thread's 1 ms ticks still tell: held, the GIL would
    # let through 1-2 of them (at the call's ends), the assertion needs 3.
    kw = dict(algo="rrt", step=0.002, goal_bias=0.0, max_iterations=20000, raise_on_failure=False)
    t0 = time.perf_counter()
    urplan.plan(scene, **kw)
    alone = time.perf_counter() - t0
    assert alone > 0.02, f"the probe plan is too short ({alone:.3f} s) to tell"
    ticks = 0
    done = threading.Event()
    t = threading.Thread(target=lambda: (urplan.plan(scene, **kw), done.set()))
    t.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    # With the GIL held for the whole call, this loop could not run during it.
    print(f"plan alone {alone:.3f} s, {ticks} ticks of the main thread meanwhile")
    assert ticks >= 0.3 * alone / 0.002, (ticks, alone)


def test_one_suite_problem_plans_the_same_through_every_front_end(root, cli, tmp_path):
    """A suite problem's pose goal through `urplan plan`, `urplan run`,
    `urplan bench suite` and the bindings: the same goal set and the same
    path for the same seed. The path ends at a turned goal (the later
    stage), so both stages are compared."""
    src = root / "host-sim" / "data" / "suite" / "cage" / "cage_000.json"
    plan = cli.json("plan", "--scene", src, "--goal", "pose", "--seed", 0)
    run = cli.json("run", "--scene", src, "--goal", "pose", "--seed", 0)
    (tmp_path / "cage").mkdir()
    (tmp_path / "cage" / "cage_000.json").write_text(src.read_text())
    bench = cli.json("bench", "suite", "--dir", tmp_path, "--start", "member", "--paths")
    suite = bench["paths"][0]
    p = urplan.plan(urplan.Scene.load(src), goal="pose", seed=0)
    assert p.status == plan["status"] == "Solved"
    goals, path = plan["goal_set"], plan["path"]
    for other in (run["plan"], suite):
        assert other["goal_set"] == goals and other["path"] == path
    assert p.first_stage == goals["first_stage"] < len(goals["goals"])
    np.testing.assert_array_equal(f32(p.goal_set), f32(goals["goals"]))
    np.testing.assert_array_equal(f32(p.path), f32(path))
    assert p.iterations == plan["iterations"] == suite["iterations"] > 20000
    last = [i for i, g in enumerate(goals["goals"]) if g == path[-1]]
    assert last and last[0] >= goals["first_stage"]
    # The turns off: the first stage alone, in Python as on the command line.
    q = urplan.plan(urplan.Scene.load(src), goal="pose", goal_turns="off", seed=0, raise_on_failure=False)
    np.testing.assert_array_equal(f32(q.goal_set), f32(goals["goals"][: goals["first_stage"]]))


def test_each_failure_has_its_exception_class():
    scene = urplan.Scene.builtin("exp1")
    assert issubclass(urplan.GoalError, urplan.PlanningError)
    assert issubclass(urplan.StartError, urplan.PlanningError)
    assert issubclass(urplan.SearchError, urplan.PlanningError)
    assert issubclass(urplan.SceneError, ValueError)
    assert issubclass(urplan.TrajectoryError, ValueError)
    with pytest.raises(urplan.StartError, match=r"^plan: InvalidStart: start configuration: "):
        urplan.plan(scene, start=[0.0, 0.9, 1.2, 0.0, 0.0, 0.0])
    with pytest.raises(urplan.SearchError, match=r"^plan: IterationLimit: no path within 1 samples"):
        urplan.plan(scene, max_iterations=1, seed=3)
    with pytest.raises(urplan.SceneError, match=r"^unknown scene"):
        urplan.Scene.load("no-such-scene.json")
    with pytest.raises(ValueError, match=r"^invalid setting step"):
        urplan.plan(scene, step=-1.0)
