"""The exact re-check of every returned MotionBenchMaker path (``armswarm.bench.mbm``), as one CSV row."""

from __future__ import annotations

import math

import numpy as np

from ..path import path_length
from .mbm_problems import ROBOT, MBMProblem, joint_names, primitives

DENSE_STEP_RAD = math.radians(0.5)
ENDS_ATOL = 1e-5  # rad: VAMP computes in float32


def exact_checker(problem: MBMProblem):
    """The independent exact checker of ``problem``'s scene (:class:`ExactPathChecker`)."""
    import pinocchio as pin

    from ..library import robot_path
    from .exact_check import ExactPathChecker

    urdf = robot_path(ROBOT)
    obstacles = [(p.name, p.coal_shape(), pin.SE3(p.pose)) for p in primitives(problem.scene)]
    return ExactPathChecker(urdf, joint_names(), obstacles, srdf_path=urdf.with_suffix(".srdf"),
                            tip="panda_grasptarget")


def checked_row(system, problem: MBMProblem, out: dict, checker, goal) -> dict:
    """The CSV row of ``system``'s answer ``out`` to ``problem``: its returned path re-checked by ``checker``
    (start, ``goal``, exact collision, limits), then the system's own figures."""
    path = out["path"]
    path = None if path is None or len(path) == 0 else np.asarray(path, dtype=float)
    row = {"system": system.name, "scenario": problem.scenario, "problem": problem.index, "found": path is not None}
    if path is not None:
        v = checker.check_path(path, problem.start, goal, step=DENSE_STEP_RAD, ends_atol=ENDS_ATOL,
                               tol=out.get("tol", 1e-3), rot_tol=out.get("rot_tol", 0.01), frame=out.get("frame"))
        row.update(valid=v.valid, exact_free=v.free, ends_ok=v.ends_ok, within_limits=v.within_limits,
                   colliding_samples=v.colliding_samples, samples=v.samples,
                   max_penetration_mm=v.max_penetration * 1e3, first_collision=v.first_collision,
                   goal_error_mm=v.goal_error * 1e3, goal_rot_error=v.goal_rot_error)
    else:
        row.update(valid=False, exact_free="", ends_ok="", within_limits="", colliding_samples="", samples=0,
                   max_penetration_mm=math.nan, first_collision="", goal_error_mm=math.nan, goal_rot_error=math.nan)
    row.update(time_ms=out["time_s"] * 1e3, planner_time_ms=out["planner_time_s"] * 1e3,
               plan_time_ms=out.get("plan_time_s", math.nan) * 1e3,
               length_rad=path_length(path) if path is not None else math.nan,
               waypoints=0 if path is None else len(path), status=out["status"], method=out["method"],
               iterations=out["iterations"], message=out["message"])
    return row
