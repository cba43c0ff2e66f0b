"""Collision-free IK benchmark on a real arm: `armswarm bench ik --robot panda --targets 1000 --scene shelf`.

Targets are the tips of random collision-free configurations (exact meshes), so every target is
reachable and feasible. Each method solves each target with ``plan(..., path=False)`` (position
goal, tolerance ``tol``, coarse-to-fine ``swarm_tol``); the peers on the same targets are

* ``dls-restarts``: random-restart damped-least-squares IK on Pinocchio, joint limits by clipping,
  collision checked only after convergence (what most Python toolkits do), restarting on a
  collision, at most ``restarts`` restarts;
* ``scipy-de``: ``scipy.optimize.differential_evolution(vectorized=True)`` on the same objective
  (convex-hull search geometry, the same population and tolerance).

Every reported success is re-checked on the exact meshes by a separate Pinocchio + coal model built
here from the URDF (not the planner's); ``rejected`` counts successes that check refused.
"""

from __future__ import annotations

import csv
import json
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..executor import task_seed
from ..goal import Goal
from ..library import load_robot
from ..objective import GoalObjective
from ..optim import METHODS
from ..planner import plan
from ..problem import search_robot
from ..robot import Robot
from ..scenarios import load_scene
from ..scene import Scene
from ..tables import markdown_table

OURS = (*METHODS, "de-best")
PEERS = ("dls-restarts", "scipy-de")


def make_targets(robot: Robot, scene: Scene, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """(n, nq) random collision-free configurations (exact geometry) and their (n, 3) tips."""
    rng = np.random.default_rng(seed)
    found: list[np.ndarray] = []
    while len(found) < n:
        Q = rng.uniform(robot.lower, robot.upper, size=(4 * n, robot.nq))
        found.extend(Q[~robot.in_collision(Q, scene)])
    Q = np.array(found[:n])
    return Q, robot.fk(Q)


class ExactChecker:
    """An independent exact-mesh check: its own Pinocchio model and GeometryModel from the URDF."""

    def __init__(self, robot: Robot, scene: Scene):
        self.model = pin.buildModelFromUrdf(str(robot.urdf_path))
        geometry = pin.buildGeomFromUrdf(self.model, str(robot.urdf_path), pin.COLLISION,
                                         package_dirs=list(robot.package_dirs))
        # lock the same joints the robot locked, at the same values
        locked = [j for j in self.model.names[1:] if j not in robot.joint_names]
        if locked:
            q_ref = pin.neutral(self.model)
            ids = [self.model.getJointId(j) for j in locked]
            self.model, (geometry,) = pin.buildReducedModel(self.model, [geometry], ids, q_ref)
        n_robot = geometry.ngeoms
        for name, obstacle in zip(scene.obstacle_names(), scene.obstacles):
            for k, (shape, placement) in enumerate(obstacle.pieces()):
                gid = geometry.addGeometryObject(pin.GeometryObject(f"{name}:{k}", 0, 0, placement, shape))
                for i in range(n_robot):
                    geometry.addCollisionPair(pin.CollisionPair(i, gid))
        for a, b in robot.self_collision_pairs:
            geometry.addCollisionPair(pin.CollisionPair(geometry.getGeometryId(a), geometry.getGeometryId(b)))
        self.geometry = geometry
        self.data, self.gdata = self.model.createData(), pin.GeometryData(geometry)
        self.frame = self.model.getFrameId(robot.tip)

    def error_and_collision(self, q: np.ndarray, goal: np.ndarray) -> tuple[float, bool]:
        pin.framesForwardKinematics(self.model, self.data, q)
        error = float(np.linalg.norm(self.data.oMf[self.frame].translation - goal))
        return error, bool(pin.computeCollisions(self.model, self.data, self.geometry, self.gdata, q, True))


def dls_restarts(robot: Robot, scene: Scene, goal: np.ndarray, tol: float, rng: np.random.Generator,
                 restarts: int = 50, steps: int = 100) -> tuple[np.ndarray, bool]:
    """Random-restart DLS IK, collision checked after convergence. Returns (q, success)."""
    best = None
    for _ in range(restarts):
        q = rng.uniform(robot.lower, robot.upper)
        for _ in range(steps):
            e = goal - robot.fk(q)
            if np.linalg.norm(e) <= tol:
                break
            J = robot.tip_jacobian(q)[:3]
            q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(3), e), robot.lower, robot.upper)
        if np.linalg.norm(goal - robot.fk(q)) <= tol:
            best = q
            if not robot.in_collision(q, scene):
                return q, True
    return (best if best is not None else q), False


def scipy_de(robot: Robot, scene: Scene, goal: np.ndarray, tol: float, seed: int) -> tuple[np.ndarray, bool, int]:
    from scipy.optimize import differential_evolution

    objective = GoalObjective(robot.collision_world(scene), Goal.parse(goal, reach=robot.reach, tol=tol))

    def stop(intermediate_result) -> bool:  # scipy passes an OptimizeResult to a parameter of this name
        return intermediate_result.fun <= tol

    res = differential_evolution(lambda X: objective(np.ascontiguousarray(X.T)),
                                 np.column_stack([robot.lower, robot.upper]), popsize=max(1, 60 // robot.nq),
                                 maxiter=500, tol=0, atol=0, polish=False, vectorized=True, updating="deferred",
                                 seed=np.random.default_rng(seed), callback=stop)
    q = np.asarray(res.x)
    ok = float(np.linalg.norm(robot.fk(q) - goal)) <= tol and not robot.in_collision(q, scene)
    return q, ok, objective.n_evals


def run(robot_name: str = "panda", scene_name: str = "shelf", n_targets: int = 1000, *, tol: float = 1e-3,
        swarm_tol: float | str = "auto", seed: int = 0, methods: Sequence[str] = (*OURS, *PEERS),
        progress: bool = True) -> list[dict]:
    """One row per (method, target): success, time, error, clearance, exact-mesh verdict."""
    from tqdm import tqdm

    robot = load_robot(robot_name)
    scene = load_scene(scene_name)
    searcher = search_robot(robot, "auto")
    checker = ExactChecker(robot, scene)
    _, goals = make_targets(robot, scene, n_targets, seed)
    rows = []
    bar = tqdm(total=len(methods) * len(goals), disable=not progress, desc="bench ik", unit="solve", leave=False)
    for method in methods:
        for i, goal in enumerate(goals):
            s = task_seed(seed, i, (*OURS, *PEERS).index(method))
            start = time.perf_counter()
            if method in OURS:
                kw = {"method": "de", "params": {"base": "best"}} if method == "de-best" else {"method": method}
                p = plan(robot, goal, scene, tol=tol, swarm_tol=swarm_tol, seed=s, path=False, **kw)
                q, ok, evals = p.q, p.success, p.evaluations
            elif method == "dls-restarts":
                q, ok = dls_restarts(searcher, scene, goal, tol, np.random.default_rng(s))
                evals = 0
            else:
                q, ok, evals = scipy_de(searcher, scene, goal, tol, s)
            elapsed = time.perf_counter() - start
            error, collides = checker.error_and_collision(q, goal)
            rows.append({"method": method, "target": i, "success": bool(ok), "time_s": elapsed, "error": error,
                         "evaluations": evals, "exact_collision": collides,
                         "rejected": bool(ok and (collides or error > tol)),
                         "clearance": float(searcher.clearance(q, scene)) if ok else float("nan")})
            bar.update(1)
    bar.close()
    return rows


def summarise(rows: Sequence[dict]) -> list[dict]:
    out = []
    for method in dict.fromkeys(r["method"] for r in rows):
        sel = [r for r in rows if r["method"] == method]
        ok = [r for r in sel if r["success"]]
        times = np.array([r["time_s"] for r in sel])
        out.append({"method": method, "targets": len(sel), "success_rate": len(ok) / len(sel),
                    "median_ms": float(np.median(times) * 1e3), "p95_ms": float(np.percentile(times, 95) * 1e3),
                    "mean_error_mm": float(np.mean([r["error"] for r in ok]) * 1e3) if ok else float("nan"),
                    "min_clearance_mm": float(np.min([r["clearance"] for r in ok]) * 1e3) if ok else float("nan"),
                    "rejected_by_exact_check": sum(r["rejected"] for r in sel)})
    return out


def markdown(summary: Sequence[dict]) -> str:
    header = ("method", "success", "median (ms)", "p95 (ms)", "mean error of successes (mm)", "min clearance (mm)",
              "successes the exact-mesh check rejects")
    return markdown_table(header, ([s["method"], f"{s['success_rate']:.1%}", f"{s['median_ms']:.2f}",
                                    f"{s['p95_ms']:.1f}", f"{s['mean_error_mm']:.4f}", f"{s['min_clearance_mm']:.1f}",
                                    s["rejected_by_exact_check"]] for s in summary))


def write_outputs(rows: Sequence[dict], out_dir: str | Path) -> dict[str, Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / "ik_runs.csv", "json": out / "ik_summary.json", "png": out / "ik_summary.png"}
    with paths["csv"].open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    summary = summarise(rows)
    paths["json"].write_text(json.dumps(summary, indent=2) + "\n")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    names = [s["method"] for s in summary]
    a.bar(names, [100 * s["success_rate"] for s in summary], color="tab:blue")
    a.set_ylabel("success (%)")
    a.set_ylim(0, 105)
    b.bar(names, [s["median_ms"] for s in summary], color="tab:orange")
    b.set_ylabel("median time per target (ms)")
    b.set_yscale("log")
    for ax in (a, b):
        ax.tick_params(axis="x", rotation=30)
    fig.suptitle(f"collision-free IK, {summary[0]['targets']} targets")
    fig.tight_layout()
    fig.savefig(paths["png"], dpi=110)
    plt.close(fig)
    return paths
