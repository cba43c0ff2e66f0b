"""``armswarm bench ik``: collision-free IK in the clutter families, armswarm against its peers, interleaved.

``run("panda", FAMILIES, 50, "position")`` draws, per family, ``variants`` seeded scene variants
(variant seeds derived from ``seed``; ``variants=0`` uses the canonical scene only), splits the
family's ``n_targets`` targets evenly over them (:mod:`armswarm.bench.clutter_targets`: random
collision-free configurations on the exact meshes with the tip in the scene's region, cached as npz),
and solves target by target: target i with system A, B, C..., then target i + 1, so that a change
in the machine's load hits every system alike. Each system is set up once per scene, outside the
timing; ``time_s`` is the wall time of the solve call alone.

Systems: ``armswarm`` is ``plan(robot, goal, scene, tol=tol, rot_tol=rot_tol (pose), seed=...,
path=False)`` with the defaults (method ``pso-c``); ``armswarm-swarm`` the same with
``strategy="swarm"`` (the swarm first, then the polish: the default before the local-first search);
the peers are in :mod:`armswarm.bench.peers`.
Every claimed success is re-checked by :class:`~armswarm.bench.exact_check.ExactPoseChecker` (its own
Pinocchio + coal model from the URDF): position error <= tol, rotation error <= rot_tol for poses,
no collision on the exact meshes, within the joint limits. ``verified`` is that verdict on a claimed
success; a claimed success it refuses is a false success.

Outputs (:func:`write_outputs`): ``clutter_<robot>_<mode>.csv`` (one row per system and target),
``..._summary.md`` (success %, verified %, median and p95 ms, false successes, per system and
family) and ``..._summary.png`` (verified success against median time, log x).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..clutter import FAMILIES, PANDA_REACH, clutter_scene
from ..library import load_robot
from ..planner import plan
from ..progress import progress_bar
from ..scene import Box, Scene
from ..tables import markdown_table
from .clutter_targets import load_or_sample
from .exact_check import ExactPoseChecker
from .rows import by_group_and_system, write_csv

SYSTEMS = ("armswarm", "klampt", "pyroboplan", "dls-restarts")
ALL_SYSTEMS = (*SYSTEMS, "scipy-de", "armswarm-swarm")


class ArmswarmSystem:
    name = "armswarm"
    supports = ("position", "pose")

    def __init__(self, robot, mode: str, tol: float, rot_tol: float = 0.01, name: str = "armswarm",
                 **plan_options):
        self.robot, self.mode, self.tol, self.rot_tol, self.options = robot, mode, tol, rot_tol, plan_options
        self.name = name

    def set_scene(self, scene) -> None:
        self.scene = scene

    def solve(self, goal, seed: int):
        goal = np.asarray(goal, dtype=float)
        kw = {"rot_tol": self.rot_tol} if goal.shape == (4, 4) else {}
        p = plan(self.robot, goal, self.scene, tol=self.tol, seed=seed, path=False, **kw, **self.options)
        return p.q, bool(p.success), p.evaluations


def make_system(name: str, robot, mode: str, tol: float, rot_tol: float, armswarm_options: dict | None = None):
    if name == "armswarm":
        return ArmswarmSystem(robot, mode, tol, rot_tol, **(armswarm_options or {}))
    if name == "armswarm-swarm":
        return ArmswarmSystem(robot, mode, tol, rot_tol, name=name, **{**(armswarm_options or {}), "strategy": "swarm"})
    from .peers import PEERS

    if name not in PEERS:
        raise ValueError(f"unknown system {name!r}; choose from {ALL_SYSTEMS}")
    return PEERS[name](robot, mode, tol, rot_tol)


def variant_seeds(seed: int, family: str, variants: int) -> list[int | None]:
    if variants <= 0:
        return [None]
    ss = np.random.SeedSequence([int(seed), FAMILIES.index(family), 7001])
    return [int(x) % 1_000_000 for x in ss.generate_state(variants)]


def run(robot_name: str = "panda", families: Sequence[str] = FAMILIES, n_targets: int = 50,
        mode: str = "position", tol: float = 1e-3, rot_tol: float = 0.01, systems: Sequence[str] = SYSTEMS,
        seed: int = 0, *, variants: int = 5, cache_dir: str | Path = "out/clutter/targets",
        armswarm_options: dict | None = None, progress: bool | str = True) -> list[dict]:
    """One row per (system, target). See the module docstring."""
    if mode not in ("position", "pose"):
        raise ValueError(f"mode is 'position' or 'pose', not {mode!r}")
    robot = load_robot(robot_name)
    solvers = []
    for name in systems:
        system = make_system(name, robot, mode, tol, rot_tol, armswarm_options)
        if mode not in system.supports:
            print(f"clutter-ik: {name} has no {mode} mode; left out")
            continue
        solvers.append(system)
    rows: list[dict] = []
    bar = progress_bar(len(families) * n_targets * len(solvers), f"clutter {mode}", "solve", progress)
    for family in families:
        seeds = variant_seeds(seed, family, variants)
        counts = [n_targets // len(seeds) + (k < n_targets % len(seeds)) for k in range(len(seeds))]
        index = 0
        for vseed, count in zip(seeds, counts):
            if count == 0:
                continue
            scene = clutter_scene(family, vseed, robot=robot)
            targets = load_or_sample(robot, scene, count, seed, cache_dir, robot_name=robot_name)
            checker = ExactPoseChecker(robot, scene)
            for system in solvers:
                system.set_scene(scene)
            for i in range(count):
                goal = targets.goal(i, mode)
                for system in solvers:
                    task_seed = int(np.random.SeedSequence([seed, FAMILIES.index(family), index,
                                                            ALL_SYSTEMS.index(system.name)]).generate_state(1)[0])
                    start = time.perf_counter()
                    q, claimed, evals = system.solve(goal, task_seed)
                    elapsed = time.perf_counter() - start
                    verdict = checker.check(q, goal, tol, rot_tol if mode == "pose" else None)
                    rows.append({
                        "system": system.name, "family": family, "scene": scene.name,
                        "variant_seed": "" if vseed is None else vseed, "target": index, "mode": mode,
                        "claimed": bool(claimed), "verified": bool(claimed and verdict.ok),
                        "false_success": bool(claimed and not verdict.ok), "time_s": elapsed,
                        "error": verdict.error, "rot_error": verdict.rot_error,
                        "exact_collision": verdict.collision, "within_limits": verdict.within_limits,
                        "evaluations": "" if evals is None else int(evals),
                        "q": "" if q is None else " ".join(f"{x:.17g}" for x in np.asarray(q, dtype=float))})
                    bar.update(1)
                index += 1
    bar.close()
    return rows


def summarise(rows: Sequence[dict]) -> list[dict]:
    out = []
    for family, system, sel in by_group_and_system(rows, "family"):
        t = np.array([float(r["time_s"]) for r in sel])
        out.append({"system": system, "family": family, "targets": len(sel),
                    "claimed_pct": 100 * np.mean([_bool(r["claimed"]) for r in sel]),
                    "verified_pct": 100 * np.mean([_bool(r["verified"]) for r in sel]),
                    "median_ms": float(np.median(t) * 1e3), "p95_ms": float(np.percentile(t, 95) * 1e3),
                    "false_successes": int(sum(_bool(r["false_success"]) for r in sel))})
    return out


def _bool(x) -> bool:
    return x if isinstance(x, bool) else str(x) == "True"


def markdown(summary: Sequence[dict], title: str = "") -> str:
    header = ("family", "system", "targets", "claimed success", "verified success", "median (ms)", "p95 (ms)",
              "false successes")
    table = markdown_table(header, ([s["family"], s["system"], s["targets"], f"{s['claimed_pct']:.1f}%",
                                     f"{s['verified_pct']:.1f}%", f"{s['median_ms']:.1f}", f"{s['p95_ms']:.0f}",
                                     s["false_successes"]] for s in summary), left=2)
    return (f"### {title}\n\n" if title else "") + table + "\n"


def write_outputs(rows: Sequence[dict], out_dir: str | Path, stem: str, title: str = "") -> dict[str, Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / f"{stem}.csv", "md": out / f"{stem}_summary.md", "png": out / f"{stem}_summary.png"}
    write_csv(rows, paths["csv"], list(rows[0]))
    summary = summarise(rows)
    paths["md"].write_text(markdown(summary, title))
    plot(summary, paths["png"], title)
    return paths


def plot(summary: Sequence[dict], path: str | Path, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    systems = list(dict.fromkeys(s["system"] for s in summary))
    families = list(dict.fromkeys(s["family"] for s in summary))
    markers = dict(zip(families, "os^vDP*X"))
    colors = dict(zip(systems, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    fig, ax = plt.subplots(figsize=(8, 5))
    for s in summary:
        big = s["family"] == "all"
        ax.scatter(s["median_ms"], s["verified_pct"], marker=markers[s["family"]], color=colors[s["system"]],
                   s=140 if big else 50, edgecolors="black" if big else "none", alpha=0.9)
    from matplotlib.patches import Patch

    handles = [Patch(color=colors[system], label=system) for system in systems]
    for family in families:
        handles.append(ax.scatter([], [], color="grey", marker=markers[family],
                                  label=family + (" (black edge)" if family == "all" else "")))
    ax.set_xscale("log")
    ax.set_xlabel("median time per target (ms, log scale)")
    ax.set_ylabel("verified success (%)")
    ax.set_ylim(-3, 103)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(handles=handles, fontsize=8, ncol=2, loc="best")
    ax.set_title(title or "collision-free IK in clutter")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------------- start and failure
def start_awareness(robot_name: str = "panda", n: int = 50, seed: int = 0, offset: float = 0.02) -> dict:
    """Goals ``offset`` from the tip of random collision-free starts (free space): how far the answer
    moves the joints. Returns success rate, the median and p95 largest joint change (deg) and how many
    answers came from the local solve at the start."""
    robot = load_robot(robot_name)
    rng = np.random.default_rng(seed)
    moves, ok, from_start = [], 0, 0
    for start in _free_configurations(robot, rng, n):
        direction = rng.normal(size=3)
        goal = robot.fk(start) + offset * direction / np.linalg.norm(direction)
        p = plan(robot, goal, start=start, tol=1e-3, seed=len(moves), path=False)
        ok += p.success
        from_start += p.found_by == "start"
        moves.append(float(np.degrees(np.abs(p.q - start).max())))
    return {"robot": robot_name, "goals": n, "success_rate": ok / n, "from_start": from_start,
            "median_max_joint_change_deg": float(np.median(moves)),
            "p95_max_joint_change_deg": float(np.percentile(moves, 95))}


def _free_configurations(robot, rng: np.random.Generator, n: int):
    """``n`` uniform configurations free of self-collision, one at a time (for goals in free space)."""
    found = 0
    while found < n:
        q = rng.uniform(robot.lower, robot.upper)
        if not robot.in_collision(q):
            found += 1
            yield q


def free_space_poses(robot_name: str = "panda", n: int = 1000, seed: int = 0) -> dict:
    """Pose goals (1 mm, 0.01 rad) of random collision-free configurations, no obstacles: success
    (re-checked by the independent exact checker), median and p95 time."""
    from ..scene import Scene

    robot = load_robot(robot_name)
    checker = ExactPoseChecker(robot, Scene())
    times, verified, claimed = [], 0, 0
    for q in _free_configurations(robot, np.random.default_rng(seed), n):
        pose = robot.fk_pose(q)
        started = time.perf_counter()
        p = plan(robot, pose, tol=1e-3, rot_tol=0.01, seed=len(times), path=False)
        times.append(time.perf_counter() - started)
        claimed += p.success
        verified += p.success and checker.check(p.q, pose, 1e-3, 0.01).ok
    return {"robot": robot_name, "goals": n, "claimed": claimed, "verified": verified,
            "median_ms": float(np.median(times) * 1e3), "p95_ms": float(np.percentile(times, 95) * 1e3)}


def failure_speed(robot_name: str = "panda", n: int = 200, seed: int = 0, budget_s: float = 0.2) -> dict:
    """How fast ``plan()`` says no: ``n`` goals beyond the reach (wall time of the whole batch and the
    median per goal), and goals inside a sealed box (no collision-free answer exists) with a time
    budget ``budget_s`` (median and largest time over budget)."""
    robot = load_robot(robot_name)
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(n, 3))
    far = robot.base_position + (1.5 * robot.reach) * direction / np.linalg.norm(direction, axis=1)[:, None]
    started = time.perf_counter()
    times, statuses = [], set()
    for i, goal in enumerate(far):
        p = plan(robot, goal, seed=i, path=False)
        times.append(p.time_s)
        statuses.add(p.status)
    batch_s = time.perf_counter() - started
    ratios, sealed_statuses = [], set()
    scale = robot.reach / PANDA_REACH
    for i in range(5):
        centre = robot.base_position + np.array([0.5, 0.1 * (i - 2), 0.4]) * scale
        p = plan(robot, centre, sealed_box(centre, 0.08 * scale), seed=i, path=False, time_budget_s=budget_s)
        ratios.append(p.time_s / budget_s)
        sealed_statuses.add(p.status)
    return {"robot": robot_name, "unreachable_goals": n, "unreachable_batch_s": batch_s,
            "unreachable_median_ms": float(np.median(times) * 1e3), "unreachable_statuses": sorted(statuses),
            "sealed_goals": 5, "budget_s": budget_s, "sealed_median_ratio": float(np.median(ratios)),
            "sealed_max_ratio": float(np.max(ratios)), "sealed_statuses": sorted(sealed_statuses)}


def sealed_box(centre: np.ndarray, half: float, wall: float = 0.01) -> Scene:
    """Six walls around ``centre``: a goal there is free space that no collision-free arm reaches."""
    c = np.asarray(centre, dtype=float)
    faces = [((2 * half, 2 * half, wall), (0, 0, half)), ((2 * half, 2 * half, wall), (0, 0, -half)),
             ((wall, 2 * half, 2 * half), (half, 0, 0)), ((wall, 2 * half, 2 * half), (-half, 0, 0)),
             ((2 * half, wall, 2 * half), (0, half, 0)), ((2 * half, wall, 2 * half), (0, -half, 0))]
    return Scene(tuple(Box(size, c + np.array(offset), name=f"wall{k}") for k, (size, offset) in enumerate(faces)),
                 name="sealed box")


def available_systems(systems: Sequence[str]) -> list[str]:
    """``systems`` without the peers whose package is not installed here (said on stderr)."""
    import importlib.util
    import sys

    needs = {"klampt": "klampt", "pyroboplan": "pyroboplan", "scipy-de": "scipy"}
    out = []
    for name in systems:
        module = needs.get(name)
        if module is not None and importlib.util.find_spec(module) is None:
            print(f"bench ik: {name} left out: {module} is not installed (extra 'bench-peers', docs/clutter.md)",
                  file=sys.stderr)
            continue
        out.append(name)
    return out
