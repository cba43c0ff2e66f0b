"""The clutter IK benchmark: every system on the same targets in the clutter families, interleaved.

``run("panda", FAMILIES, 50, "position")`` draws, per family, ``variants`` seeded scene variants
(variant seeds derived from ``seed``; ``variants=0`` uses the canonical scene only), splits the
family's ``n_targets`` targets evenly over them (:mod:`armswarm.bench.clutter_targets`: random
collision-free configurations on the exact meshes with the tip in the scene's region, cached as npz),
and solves target by target: target i with system A, B, C..., then target i + 1, so that a change
in the machine's load hits every system alike. Each system is set up once per scene, outside the
timing; ``time_s`` is the wall time of the solve call alone.

Systems: ``armswarm`` is ``plan(robot, goal, scene, tol=tol, rot_tol=rot_tol (pose), seed=...,
path=False)`` with the defaults (method ``pso-c``); the peers are in :mod:`armswarm.bench.peers`.
Every claimed success is re-checked by :class:`~armswarm.bench.exact_check.ExactPoseChecker` (its own
Pinocchio + coal model from the URDF): position error <= tol, rotation error <= rot_tol for poses,
no collision on the exact meshes, within the joint limits. ``verified`` is that verdict on a claimed
success; a claimed success it refuses is a false success.

Outputs (:func:`write_outputs`): ``clutter_<robot>_<mode>.csv`` (one row per system and target),
``..._summary.md`` (success %, verified %, median and p95 ms, false successes, per system and
family) and ``..._summary.png`` (verified success against median time, log x).
"""

from __future__ import annotations

import csv
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..clutter import FAMILIES, clutter_scene
from ..library import load_robot
from ..planner import plan
from .clutter_targets import load_or_sample
from .exact_check import ExactPoseChecker

SYSTEMS = ("armswarm", "klampt", "pyroboplan", "dls-restarts")
ALL_SYSTEMS = (*SYSTEMS, "scipy-de")


class ArmswarmSystem:
    name = "armswarm"
    supports = ("position", "pose")

    def __init__(self, robot, mode: str, tol: float, rot_tol: float = 0.01, **plan_options):
        self.robot, self.mode, self.tol, self.rot_tol, self.options = robot, mode, tol, rot_tol, plan_options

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
        armswarm_options: dict | None = None, progress: bool = True) -> list[dict]:
    """One row per (system, target). See the module docstring."""
    from tqdm import tqdm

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
    bar = tqdm(total=len(families) * n_targets * len(solvers), disable=not progress, desc=f"clutter {mode}",
               unit="solve", leave=False)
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
    systems = list(dict.fromkeys(r["system"] for r in rows))
    families = list(dict.fromkeys(r["family"] for r in rows))
    for family in [*families, "all"]:
        for system in systems:
            sel = [r for r in rows if r["system"] == system and (family == "all" or r["family"] == family)]
            if not sel:
                continue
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
    lines = [f"### {title}", ""] if title else []
    lines += ["| family | system | targets | claimed success | verified success | median (ms) | p95 (ms) "
              "| false successes |", "|---|---|---:|---:|---:|---:|---:|---:|"]
    for s in summary:
        lines.append(f"| {s['family']} | {s['system']} | {s['targets']} | {s['claimed_pct']:.0f}% "
                     f"| {s['verified_pct']:.0f}% | {s['median_ms']:.1f} | {s['p95_ms']:.0f} "
                     f"| {s['false_successes']} |")
    return "\n".join(lines) + "\n"


def write_outputs(rows: Sequence[dict], out_dir: str | Path, stem: str, title: str = "") -> dict[str, Path]:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / f"{stem}.csv", "md": out / f"{stem}_summary.md", "png": out / f"{stem}_summary.png"}
    with paths["csv"].open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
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


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description="clutter IK benchmark (armswarm vs peers)")
    ap.add_argument("--robot", default="panda")
    ap.add_argument("--families", nargs="+", default=list(FAMILIES))
    ap.add_argument("--targets", type=int, default=50, help="per family")
    ap.add_argument("--mode", choices=("position", "pose"), default="position")
    ap.add_argument("--tol", type=float, default=1e-3)
    ap.add_argument("--rot-tol", type=float, default=0.01)
    ap.add_argument("--systems", nargs="+", default=list(SYSTEMS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--variants", type=int, default=5)
    ap.add_argument("--max-iter", type=int, default=None, help="cap each armswarm solve (swarm iterations)")
    ap.add_argument("--out", default="out/clutter")
    args = ap.parse_args(argv)
    options = {} if args.max_iter is None else {"max_iter": args.max_iter}
    t0 = time.perf_counter()
    rows = run(args.robot, args.families, args.targets, args.mode, args.tol, args.rot_tol, args.systems, args.seed,
               variants=args.variants, cache_dir=Path(args.out) / "targets", armswarm_options=options)
    wall = time.perf_counter() - t0
    stem = f"clutter_{args.robot}_{args.mode}"
    title = (f"{args.robot}, {args.mode} goals, {args.targets} targets per family, tol {args.tol:g}"
             + (f", rot_tol {args.rot_tol:g}" if args.mode == "pose" else ""))
    paths = write_outputs(rows, args.out, stem, title)
    print(paths["md"].read_text())
    print(f"wall time {wall:.0f} s; wrote {', '.join(str(p) for p in paths.values())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
