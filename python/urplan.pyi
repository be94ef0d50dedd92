"""urplan: whole-arm motion planning for the Universal Robots UR3.

Angles in radians, lengths in metres. Joint configurations are sequences
(lists, tuples, 1-D numpy arrays) of 6 numbers; poses are 4x4 homogeneous matrices. Results are numpy float64
arrays. Bad input raises ValueError (SceneError, TrajectoryError are
ValueErrors too), an unsolvable problem raises PlanningError (GoalError,
StartError or SearchError); every message is the `urplan` CLI's one line.
"""

import os
from typing import Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

ArrayLike = npt.ArrayLike

__version__: str

class PlanningError(Exception):
    """A problem with no solution as posed. The message is the CLI's."""

class GoalError(PlanningError):
    """No valid goal: no IK solution, every goal configuration in collision
    or out of bounds."""

class StartError(PlanningError):
    """The start is in collision, out of the limits, or too close to an
    obstacle for a certified motion to start there."""

class SearchError(PlanningError):
    """No path within the sample budget or the planner's capacity."""

class SceneError(ValueError):
    """A scene that cannot be read, or that the robot refuses."""

class TrajectoryError(ValueError):
    """A path or settings the time parameterisation refuses."""

class Contact:
    """The closest robot capsule and obstacle at a configuration."""

    capsule: str
    """The robot's capsule ("forearm", "wrist3", ...)."""
    obstacle: str
    """A box's name, "floor", or another capsule (self-collision)."""
    clearance: float
    """Distance minus the scene's margin, metres (negative: in collision)."""

class Scene:
    """Boxes, floor, robot base, safety margin, and the scene's start and goal."""

    @staticmethod
    def builtin(name: str) -> "Scene":
        """A built-in scene: "exp1", "exp2" or "exp3" (the thesis's experiments)."""
    @staticmethod
    def load(path: Union[str, "os.PathLike[str]"]) -> "Scene":
        """A scene file (the JSON format of core/data/scenes/), read exactly
        as the CLI's --scene reads it (a built-in name works too)."""
    @property
    def name(self) -> str: ...
    @property
    def margin(self) -> float:
        """Safety margin, metres."""
    @property
    def start(self) -> npt.NDArray[np.float64]:
        """The scene's start configuration, shape (6,)."""
    @property
    def goal_pose(self) -> npt.NDArray[np.float64]:
        """The scene's goal flange pose in the world, 4x4."""
    @property
    def joint_limits(self) -> npt.NDArray[np.float64]:
        """Joint position limits, shape (6, 2): [lower, upper] per joint."""
    def goal_configurations(
        self, goal_pose: Optional[ArrayLike] = None, near: Optional[Sequence[float]] = None
    ) -> list[npt.NDArray[np.float64]]:
        """The collision-free IK solutions of a world flange pose (default:
        the scene's goal), each nearest to `near` (default: the scene's
        start): the first stage of the goal set the planner plans to a pose
        (without a listed goal_q, without the turns). Raises GoalError when
        there are none."""
    def clearance(self, q: Sequence[float]) -> float:
        """Clearance of q, metres: smallest distance from the arm to any box,
        the floor or itself, minus the margin. Equals `urplan clearance`."""
    def contact(self, q: Sequence[float]) -> Contact:
        """The closest capsule and obstacle at q, by name, and the clearance."""
    def motion_valid(self, qa: Sequence[float], qb: Sequence[float]) -> bool:
        """Whether the straight joint motion qa -> qb is certified
        collision-free (the planner's own check: no sampling; every point of
        a valid motion keeps >= 0.05 mm clearance)."""

class Plan:
    """One planning run."""

    status: str
    """"Solved", "InvalidStart", "InvalidGoal", "IterationLimit", "CapacityExhausted", ..."""
    error: Optional[str]
    """Why it did not solve (the CLI's one-line message), or None."""
    path: npt.NDArray[np.float64]
    """The shortcut path, shape (N, 6)."""
    path_raw: npt.NDArray[np.float64]
    """The path as found, before shortcutting, shape (N, 6)."""
    iterations: int
    nodes: Tuple[int, int]
    """Nodes of the start tree and of the goal tree."""
    state_checks: int
    clearance_evals: int
    planning_time_s: float
    """Wall-clock seconds of goal IK, planning and shortcutting (the CLI's figure)."""
    path_length: float
    path_length_raw: float
    goal_set: npt.NDArray[np.float64]
    """The goal set planned to, shape (M, 6): the first stage, then the
    later one (a pose goal's base and shoulder turns)."""
    first_stage: int
    """How many rows of goal_set form the first stage."""

def fk(q: Sequence[float]) -> npt.NDArray[np.float64]:
    """The UR3's flange pose in its base frame at q: a 4x4 matrix."""

def ik(pose: ArrayLike, near: Optional[Sequence[float]] = None) -> list[npt.NDArray[np.float64]]:
    """Every IK solution (at most 8) of a flange pose in the UR3's base frame,
    within the joint limits, each the 2*pi-equivalent nearest to `near`.
    Raises GoalError when the pose has no solution."""

def plan(
    scene: Scene,
    start: Optional[Sequence[float]] = None,
    goal_pose: Optional[ArrayLike] = None,
    goal_q: Optional[Sequence[float]] = None,
    goal: Optional[str] = None,
    goal_turns: str = "staged",
    algo: str = "connect",
    seed: int = 1,
    shortcut: bool = True,
    step: Optional[float] = None,
    max_iterations: Optional[int] = None,
    goal_bias: Optional[float] = None,
    raise_on_failure: bool = True,
) -> Plan:
    """Plans a joint path with the CLI's planner and defaults (the same path
    as `urplan plan --seed SEED --json`).

    start: default the scene's start. goal_pose: flange pose in the world
    (4x4); or goal_q, a goal configuration; or goal, the scene's own: "q"
    (its goal_q) or "pose" (its goal pose, goal_q first); default the
    scene's goal_q if it has one, else its pose (the CLI's --goal).
    goal_turns: "staged" (a pose goal's base and shoulder turns join when
    the nearest solutions fail within 20 000 samples) or "off".
    algo: "connect" (RRT-Connect) or "rrt". step (rad), max_iterations,
    goal_bias (RRT): the CLI's --step, --max-iterations, --goal-bias.
    The GIL is released while planning. An unsolved run raises GoalError,
    StartError or SearchError (all PlanningErrors), or with
    raise_on_failure=False returns a Plan whose status says why."""

def trajectory(
    scene: Scene,
    path: ArrayLike,
    rate: int = 125,
    speed: float = 1.0,
    blend_tolerance: float = 0.05,
    jerk: float = 0.0,
) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Times an (N, 6) joint path into setpoints within the UR3's limits at
    125 Hz (CB3) or 500 Hz (e-Series): (t, q, qd) of shapes (M,), (M, 6),
    (M, 6). The options are `urplan plan --trajectory`'s."""
