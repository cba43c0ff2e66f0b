"""``armswarm bench mbm``: MotionBenchMaker problems for the Panda, armswarm against its peers, interleaved.

MotionBenchMaker (Chamzas et al., RA-L 2022) is the field's standard arm motion-planning benchmark, here in
the form VAMP ships it (KavrakiLab/vamp ``resources/panda``, Apache-2.0): per scenario (``table_pick``,
``box``, ``bookshelf_small``, ``cage``) 100 problems, each a MoveIt planning scene (boxes and cylinders)
and a motion-plan request (a start state and a joint-space goal), for the robowflex Panda, bundled as
``load_robot("mbm-panda")``.

Problems (:func:`load_problems`) are read from ``problems.tar.bz2`` (``problems/<scenario>_panda/
scene00NN.yaml`` + ``request00NN.yaml``) or from a folder of ``<scenario>_panda/`` folders; by default from
``$ARMSWARM_MBM``, else ``../shared/mbm`` beside the repository. ``per_scenario=N`` takes problems 1..N of
each scenario.

Systems, problem by problem (problem i with every system before problem i + 1, so that the machine's load
hits all alike); every time is the wall time of the system's whole Python call, building its environment
from the parsed scene YAML included:

* ``armswarm``: ``Scene.from_moveit(scene)`` and ``plan(robot, JointGoal(goal), scene, start=start,
  seed=...)`` with every default (the path, its proof and its timing);
* ``armswarm-pose``: the same with the goal configuration's tip pose (``robot.fk_pose(goal)``, the grasp
  target between the open fingers) as the goal: armswarm's IK picks the goal configuration, then the path;
* ``armswarm-ompl`` (``ompl`` on the command line): ``armswarm`` with ``path_planner="ompl:RRTConnect"``;
* ``roboplan``: its RRT-Connect (``RRTOptions(rrt_connect=True)``, time limit = armswarm's
  ``path_time_budget_s``) and its ``PathShortcutter``, on its own Pinocchio + coal scene of the URDF,
  the SRDF and the scene's boxes and cylinders;
* ``vamp``: VAMP's RRT-Connect and simplification on its sphere model of the same Panda
  (``configure_robot_and_planner_with_kwargs("panda", "rrtc")``), the environment built as VAMP's own
  loader does: boxes as cuboids, cylinders as capsules, except in ``box`` where it over-approximates
  cylinders by boxes (a top-down grasp of the can).

Each system solves the first problem (armswarm: of each scenario) untimed before the run (imports,
compilation; armswarm on a separate robot object, so that no scene cache carries over, after the timed
robot's own set-up on an empty scene). Every returned path of every system is
re-checked by :class:`~armswarm.bench.exact_check.ExactPathChecker`: a Pinocchio + coal model built here
from the URDF (exact meshes), the scene's primitives read from the YAML here (true cylinders), the SRDF's
self-collision exceptions; each segment sampled at most 0.5 degree apart per joint, any contact counted,
the deepest penetration reported; ``path[0]`` must be the start and ``path[-1]`` the goal (for pose goals:
the tip within the plan's tolerances). ``valid`` = a path was returned and passed all of that.

Outputs (:func:`write_outputs`): ``mbm.csv`` (one row per system and problem), ``mbm.md`` (per system and
scenario, with VAMP's published figures beside the measured ones) and ``mbm_times.png`` (wall-time
distributions, log scale; needs matplotlib, extra ``bench``).

The run (:func:`run`) is here; the problems are read in :mod:`.mbm_problems`, the systems are in
:mod:`.mbm_systems`, the exact re-check in :mod:`.mbm_check` and the tables, plot and files in
:mod:`.mbm_report`; every public name of those is importable from here.
"""

from __future__ import annotations

import gc
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from .mbm_check import DENSE_STEP_RAD, ENDS_ATOL, checked_row, exact_checker, path_length
from .mbm_problems import (
    ROBOT,
    SCENARIOS,
    MBMProblem,
    Primitive,
    check_scenarios,
    default_source,
    joint_names,
    load_problems,
    parse_request,
    primitives,
)
from .mbm_report import VAMP_PUBLISHED, markdown, plot, summarise, summary_table, write_outputs
from .mbm_systems import (
    ALIASES,
    SYSTEMS,
    ArmswarmSystem,
    RoboplanSystem,
    VampSystem,
    check_systems,
    make_system,
    unavailable,
)

__all__ = ["ALIASES", "DENSE_STEP_RAD", "ENDS_ATOL", "ROBOT", "SCENARIOS", "SYSTEMS", "VAMP_PUBLISHED",
           "ArmswarmSystem", "MBMProblem", "Primitive", "RoboplanSystem", "VampSystem", "check_scenarios",
           "check_systems", "checked_row", "default_source", "exact_checker", "joint_names", "load_problems",
           "make_system", "markdown", "parse_request", "path_length", "plot", "primitives", "run", "summarise",
           "summary_table", "unavailable", "write_outputs"]


def _task_seed(seed: int, problem: MBMProblem, system: str) -> int:
    return int(np.random.SeedSequence([seed, SCENARIOS.index(problem.scenario), problem.index,
                                       SYSTEMS.index(system)]).generate_state(1)[0])


def _solvers(systems: Sequence[str], left_out: dict[str, str]) -> list:
    """The systems that can run here; the others, with why, in ``left_out`` and on stderr."""
    solvers = []
    for name in check_systems(systems):
        why = unavailable(name)
        if why is None:
            try:
                solvers.append(make_system(name))
            except ImportError as exc:
                why = f"cannot be imported: {exc}"
        if why is not None:
            left_out[name] = why
            print(f"bench mbm: {name} left out: {why}", file=sys.stderr)
    return solvers


def run(problems: Sequence[MBMProblem], systems: Sequence[str] = SYSTEMS, seed: int = 0, progress: Any = False,
        left_out: dict[str, str] | None = None) -> list[dict]:
    """One row per system and problem (module docstring). Systems whose package is missing are left out,
    said on stderr and recorded in ``left_out`` (name -> reason) when given."""
    from ..progress import progress_bar

    solvers = _solvers(systems, {} if left_out is None else left_out)
    if not problems or not solvers:
        return []
    if progress:
        print(f"bench mbm: {len(problems)} problems x {len(solvers)} systems; warming up (untimed) ...",
              file=sys.stderr, flush=True)
    for system in solvers:
        system.warm_up(problems)
    rows = []
    with progress_bar(len(problems) * len(solvers), "bench mbm", "plan", progress) as bar:
        for i, problem in enumerate(problems):
            checker = exact_checker(problem)
            # a seeded shuffle of the order, so that no system always runs right after the same one (the
            # first call after a long OMPL run is several ms slower, whatever it is)
            order = np.random.default_rng([seed, i]).permutation(len(solvers)) if i else range(len(solvers))
            for system in (solvers[k] for k in order):
                gc.collect()  # the previous system's garbage is not collected in this one's time
                out = system.solve(problem, _task_seed(seed, problem, system.name))
                goal = system.goal(problem) if getattr(system, "pose", False) else problem.goal
                rows.append(checked_row(system, problem, out, checker, goal))
                bar.update(1)
    return rows

