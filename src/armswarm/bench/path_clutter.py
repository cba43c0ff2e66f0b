"""Start-to-goal paths in the clutter families, armswarm against Klamp't SBL, interleaved, densely re-checked.

Problems: the Panda from the SRDF's ready pose (``default``) to goal configurations, ``per_scene`` per
scene variant, from the clutter IK benchmark's targets (random collision-free configurations with the
tip in the family's region, :mod:`armswarm.bench.clutter_targets`), in one of two ways (``goals``):

* ``"ik"`` (the use case): the verified goal configuration ``plan(panda, tip, scene, tol=1e-3,
  path=False)`` returns for the target's tip (armswarm's IK, which prefers configurations near the
  start), re-checked on the exact meshes; targets it does not solve are left out;
* ``"sampled"``: the random configuration itself. Many sit where no path reaches them in any budget
  (an arm threaded between poles from the far side): a stress test of how failure is reported.

Problem i is solved by every system before problem i + 1, so machine load hits all alike.

Systems:

* ``armswarm``: :func:`armswarm.path.plan_path` on the search geometry (convex hulls of the meshes)
  with the defaults (straight segment first, RRT-Connect, shortcutting, the collision proof);
* ``armswarm-ompl``: the same checker and proof with OMPL's RRTConnect (``path_planner="ompl:RRTConnect"``,
  :mod:`armswarm.path.ompl_backend`) and OMPL's path simplifier;
* ``klampt-sbl``: Klamp't's SBL (bidirectional, lazy) planner with shortcutting on its own collision
  model (the robot's meshes, the scene's boxes as terrains; the IK peer's set-up,
  :class:`armswarm.bench.peers.KlamptPeer`), edge resolution 0.01 rad, planned in rounds of 50
  iterations until a path or the budget;
* ``pyroboplan``: its ``RRTPlanner`` as RRT-Connect (bidirectional, step 0.05 rad, goal bias 0.15,
  as in its Panda example, without its collision padding), then its ``shortcut_path``, on an
  independent Pinocchio + coal model of the Panda and the scene.

Every returned path is re-checked by an independent model (its own Pinocchio + coal model from the
URDF, exact meshes): every segment sampled at most :data:`DENSE_STEP_RAD` apart on every joint. A path
that fails is a colliding path, not a success. Times are wall times of the planning call alone.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..clutter import FAMILIES, clutter_scene
from ..library import load_robot
from ..path import MotionChecker, path_length, plan_path
from ..problem import search_robot
from ..tables import markdown_table
from .clutter_targets import load_or_sample
from .ik import variant_seeds
from .rows import by_group_and_system
from .rows import write_csv as rows_csv

# The Panda SRDF's "default" (ready) state, panda_joint1..7.
PANDA_READY = np.array([0.0, -0.785398, 0.0, -2.35619, 0.0, 1.5707, 0.785398])
DENSE_STEP_RAD = math.radians(1.0)
SYSTEMS = ("armswarm", "armswarm-ompl", "klampt-sbl", "pyroboplan")


class ArmswarmPaths:
    name = "armswarm"

    def __init__(self, robot, budget_s: float):
        self.robot, self.budget_s = robot, budget_s

    def set_scene(self, scene) -> None:
        self.motion = MotionChecker(search_robot(self.robot, "auto").collision_world(scene))

    def solve(self, start: np.ndarray, goal: np.ndarray, seed: int) -> np.ndarray | None:
        result = plan_path(self.motion, start, goal, np.random.default_rng(seed), max_iter=100_000,
                           time_budget_s=self.budget_s)
        return result.path


class ArmswarmOMPL(ArmswarmPaths):
    name = "armswarm-ompl"

    def solve(self, start: np.ndarray, goal: np.ndarray, seed: int) -> np.ndarray | None:
        from ..path.ompl_backend import plan_path_ompl
        from ..path.rrt import straight_if_free

        if straight_if_free(self.motion, start, goal):
            return np.array([start, goal])
        return plan_path_ompl(self.motion, start, goal, np.random.default_rng(seed), "RRTConnect",
                              time_budget_s=self.budget_s).path


class Pyroboplan:
    name = "pyroboplan"

    def __init__(self, robot, budget_s: float):
        import pyroboplan  # noqa: F401

        self.robot, self.budget_s = robot, budget_s

    def set_scene(self, scene) -> None:
        from .exact_check import independent_model

        self.model, self.geometry = independent_model(self.robot, scene)

    def solve(self, start: np.ndarray, goal: np.ndarray, seed: int) -> np.ndarray | None:
        from pyroboplan.planning.path_shortcutting import shortcut_path
        from pyroboplan.planning.rrt import RRTPlanner, RRTPlannerOptions

        options = RRTPlannerOptions(max_step_size=0.05, max_connection_dist=5.0, rrt_connect=True,
                                    bidirectional_rrt=True, max_planning_time=self.budget_s, rng_seed=seed % 2**32,
                                    fast_return=True, goal_biasing_probability=0.15)
        np.random.seed(seed % 2**32)
        path = RRTPlanner(self.model, self.geometry, options).plan(start.copy(), goal.copy())
        if path is None or len(path) == 0:  # it returns an empty list when it times out
            return None
        return np.array(shortcut_path(self.model, self.geometry, path, max_iters=100, max_step_size=0.05))


class KlamptSBL:
    name = "klampt-sbl"

    def __init__(self, robot, budget_s: float):
        from .peers import KlamptPeer

        self.peer = KlamptPeer(robot, "position", 1e-3)
        self.robot, self.budget_s = robot, budget_s

    def set_scene(self, scene) -> None:
        from klampt.plan import cspace

        self.peer.set_scene(scene)
        peer, robot = self.peer, self.robot

        class Space(cspace.CSpace):
            def __init__(self):
                super().__init__()
                self.bound = list(zip(robot.lower.tolist(), robot.upper.tolist()))
                self.eps = 0.01

            def feasible(self, x):
                if any(v < lo or v > hi for v, (lo, hi) in zip(x, self.bound)):
                    return False
                peer.kr.setConfig(peer.config_of(x))
                return peer.feasible()

        self.space = Space()

    def solve(self, start: np.ndarray, goal: np.ndarray, seed: int) -> np.ndarray | None:
        from klampt import robotsim
        from klampt.plan import cspace

        robotsim.set_random_seed(seed % 2**31)
        cspace.MotionPlan.setOptions(type="sbl", perturbationRadius=0.5, connectionThreshold=2.0,
                                     bidirectional=True, shortcut=True, gridResolution=0.1)
        planner = cspace.MotionPlan(self.space)
        try:
            planner.setEndpoints(start.tolist(), goal.tolist())
        except RuntimeError:
            return None
        deadline = time.perf_counter() + self.budget_s
        path = None
        while time.perf_counter() < deadline:
            planner.planMore(50)
            path = planner.getPath()
            if path:
                break
        planner.close()
        return np.array(path) if path else None


def make_system(name: str, robot, budget_s: float):
    if name == "armswarm":
        return ArmswarmPaths(robot, budget_s)
    if name == "armswarm-ompl":
        from ..path.ompl_backend import ompl_available

        if not ompl_available():
            raise ImportError("ompl is not installed")
        return ArmswarmOMPL(robot, budget_s)
    if name == "klampt-sbl":
        return KlamptSBL(robot, budget_s)
    if name == "pyroboplan":
        return Pyroboplan(robot, budget_s)
    raise ValueError(f"unknown path system {name!r}; choose from {SYSTEMS}")


def durations(robot, path: np.ndarray) -> dict[str, float]:
    """Execution time of a path at the URDF's limits: time-optimal (toppra) and at rest at each waypoint."""
    from ..path import Trajectory, joint_limits_for_timing, toppra_available

    limits = joint_limits_for_timing(robot)
    out = {"duration_stop_s": Trajectory(path, *limits, timing="stop").duration}
    if toppra_available():
        out["duration_toppra_s"] = Trajectory(path, *limits, timing="toppra").duration
    return out


def densely_free(checker, path: np.ndarray, step: float = DENSE_STEP_RAD) -> bool:
    """Every segment of ``path`` sampled at most ``step`` apart per joint, each sample collision-free
    on the independent exact model."""
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, math.ceil(float(np.abs(b - a).max()) / step))
        for s in np.linspace(0.0, 1.0, n + 1):
            if checker.collides(a + s * (b - a)):
                return False
    return True


class _IndependentCollision:
    def __init__(self, robot, scene):
        import pinocchio as pin

        from .exact_check import independent_model

        self.model, self.geometry = independent_model(robot, scene)
        self.data, self.gdata = self.model.createData(), pin.GeometryData(self.geometry)
        for request in self.gdata.collisionRequests:
            request.enable_contact = True
        self._pin = pin

    def collides(self, q: np.ndarray) -> bool:
        return bool(self._pin.computeCollisions(self.model, self.data, self.geometry, self.gdata, q, True))


def goal_configurations(robot, scene, targets, goals: str, seed: int) -> list[np.ndarray]:
    """The problems' goal configurations (module docstring)."""
    if goals == "sampled":
        return list(targets.Q)
    if goals != "ik":
        raise ValueError(f"goals is 'ik' or 'sampled', not {goals!r}")
    from ..planner import plan
    from .exact_check import ExactPoseChecker

    checker = ExactPoseChecker(robot, scene)
    out = []
    for i, tip in enumerate(targets.tips):
        p = plan(robot, tip, scene, tol=1e-3, start=PANDA_READY, seed=seed + i, path=False)
        if p.success and checker.check(p.q, tip, 1e-3).ok:
            out.append(p.q)
    return out


def run(families: Sequence[str] = FAMILIES, variants: int = 3, per_scene: int = 5, systems: Sequence[str] = SYSTEMS,
        seed: int = 0, budget_s: float = 10.0, cache_dir: str = "out/clutter/targets", goals: str = "ik",
        progress: bool = True) -> list[dict]:
    robot = load_robot("panda")
    solvers = []
    for name in systems:
        try:
            solvers.append(make_system(name, robot, budget_s))
        except ImportError as exc:  # an optional peer that is not installed
            print(f"path bench: {name} left out ({exc})")
    rows = []
    for family in families:
        for vseed in variant_seeds(seed, family, variants):
            scene = clutter_scene(family, vseed, robot=robot)
            if robot.in_collision(PANDA_READY, scene):
                print(f"path bench: the ready pose collides in {scene.name}; scene left out")
                continue
            targets = load_or_sample(robot, scene, per_scene, seed, cache_dir, robot_name="panda")
            checker = _IndependentCollision(robot, scene)
            for system in solvers:
                system.set_scene(scene)
            for i, goal in enumerate(goal_configurations(robot, scene, targets, goals, seed)):
                for k, system in enumerate(solvers):
                    task_seed = int(np.random.SeedSequence([seed, FAMILIES.index(family), i, k]).generate_state(1)[0])
                    t0 = time.perf_counter()
                    path = system.solve(PANDA_READY, goal, task_seed)
                    elapsed = time.perf_counter() - t0
                    path = None if path is None or len(path) == 0 else np.asarray(path, dtype=float)
                    ends_ok = path is not None and np.allclose(path[0], PANDA_READY, atol=1e-6) and \
                        np.allclose(path[-1], goal, atol=1e-6)
                    free = bool(ends_ok and densely_free(checker, path))
                    rows.append({"system": system.name, "family": family, "scene": scene.name, "problem": i,
                                 "goals": goals, "found": path is not None,
                                 "colliding": bool(path is not None and not free),
                                 "time_s": elapsed, "length": path_length(path) if path is not None else math.nan,
                                 "waypoints": 0 if path is None else len(path),
                                 **(durations(robot, path) if free and system.name == "armswarm" else {})})
                    if progress:
                        print(f"{system.name:11s} {scene.name:28s} {i} found={path is not None} free={free} "
                              f"{elapsed * 1e3:8.1f} ms", flush=True)
    return rows


def write_csv(rows: Sequence[dict], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    return rows_csv(rows, path)


def summarise(rows: Sequence[dict]) -> list[dict]:
    out = []
    for family, system, sel in by_group_and_system(rows, "family"):
        t = np.array([r["time_s"] for r in sel])
        ok = [r for r in sel if r["found"] and not r["colliding"]]
        out.append({"family": family, "system": system, "problems": len(sel),
                    "found_pct": 100 * len(ok) / len(sel), "colliding": sum(r["colliding"] for r in sel),
                    "median_ms": float(np.median(t) * 1e3), "p95_ms": float(np.percentile(t, 95) * 1e3),
                    "median_length": float(np.median([r["length"] for r in ok])) if ok else math.nan})
    return out


def duration_markdown(rows: Sequence[dict]) -> str:
    """Execution time of armswarm's paths: time-optimal against stop-at-each-waypoint, per family."""
    lines = []
    for family in [*dict.fromkeys(r["family"] for r in rows), "all"]:
        sel = [r for r in rows if "duration_toppra_s" in r and (family == "all" or r["family"] == family)]
        if sel:
            stop = np.array([r["duration_stop_s"] for r in sel])
            fast = np.array([r["duration_toppra_s"] for r in sel])
            lines.append([family, len(sel), f"{np.median(stop):.2f}", f"{np.median(fast):.2f}",
                          f"{np.median(fast / stop):.2f}"])
    return markdown_table(("family", "paths", "median at rest at each waypoint (s)", "median toppra (s)",
                           "median ratio"), lines, left=1)


def markdown(summary: Sequence[dict]) -> str:
    header = ("family", "planner", "problems", "path found (verified)", "colliding paths", "median (ms)", "p95 (ms)",
              "median length (rad)")
    return markdown_table(header, ([s["family"], s["system"], s["problems"], f"{s['found_pct']:.1f}%", s["colliding"],
                                    f"{s['median_ms']:.1f}", f"{s['p95_ms']:.0f}", f"{s['median_length']:.2f}"]
                                   for s in summary), left=3)


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-scene", type=int, default=5)
    parser.add_argument("--variants", type=int, default=3)
    parser.add_argument("--budget", type=float, default=10.0)
    parser.add_argument("--systems", nargs="+", default=list(SYSTEMS))
    parser.add_argument("--cache", default="out/clutter/targets")
    parser.add_argument("--goals", choices=("ik", "sampled"), default="ik")
    args = parser.parse_args()
    result = run(variants=args.variants, per_scene=args.per_scene, systems=args.systems, budget_s=args.budget,
                 cache_dir=args.cache, goals=args.goals)
    print(markdown(summarise(result)))
    print(duration_markdown(result))
