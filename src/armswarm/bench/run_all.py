"""`make bench`: run every benchmark and write BENCHMARKS.md with the measured numbers.

    python -m armswarm.bench.run_all [--runs 100] [--out bench-out] [--doc BENCHMARKS.md]

Everything is measured in this one run on this machine; ratios (ours vs a peer) are the numbers to
compare across machines, since these machines are noisy.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import os
import platform
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..errors import InvalidInputError
from ..tables import markdown_table
from . import core_bench, fast_bench, hull_agreement, ik, mbm, optim_bench, paper, path_bench, path_clutter, scale_bench


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            cpu = next(line.split(":", 1)[1].strip() for line in fh if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}, "
            f"pin {pin.__version__}, {_dt.date.today().isoformat()}")


def _speed_summary(speed_rows: list[paper.RunRow], cold_ms: float) -> str:
    summary = paper.speed_summary(speed_rows)
    ours = {m: v for m, v in summary.items() if m not in (paper.PEER, paper.PEER_HANDOVER, paper.LOCAL_FIRST)}
    best = min(ours, key=lambda m: ours[m]["median_time_ms"])
    runs = summary[best]["runs"]
    defaults = summary[paper.LOCAL_FIRST]
    return "\n".join([
        paper.speed_markdown(speed_rows), "",
        f"`{paper.LOCAL_FIRST}` is `plan()` with every default: a local solve from the start reaches this goal "
        f"collision-free, so the swarm does not run; median {defaults['median_time_ms']:.2f} ms "
        f"({defaults['speedup_vs_scipy']:.1f}x scipy DE), {defaults['success_rate']:.0%} success. The method rows "
        "are the swarm first (`strategy=\"swarm\"`): "
        f"{runs} seeded runs per row, interleaved run by run in one process. Fastest swarm: **{best}**, median "
        f"{ours[best]['median_time_ms']:.2f} ms per `plan(..., path=False)` (goal configuration, polish and the "
        f"independent re-check; the paper reports 0.247 s for PSO-C on its machine), "
        f"{ours[best]['speedup_vs_scipy']:.1f}x faster than scipy DE run to the same tolerance at "
        f"{ours[best]['success_rate']:.0%} against {summary[paper.PEER]['success_rate']:.0%} success. Most of that "
        "comes from the hand-over: scipy stopped at the same cost and finished by the same polish "
        f"(`{paper.PEER_HANDOVER}`) takes {summary[paper.PEER_HANDOVER]['median_time_ms']:.2f} ms, "
        f"{summary[paper.PEER_HANDOVER]['median_time_ms'] / ours[best]['median_time_ms']:.1f}x ours. These runs reuse "
        "one robot object, as a program planning many goals does; the first plan of a freshly loaded robot "
        f"also builds its collision world and pool: {cold_ms:.2f} ms (median of 5).",
    ])


def time_budget(core_rows: list[dict], speed_rows: list[paper.RunRow], method: str = "pso-c") -> dict[str, float]:
    """Where a two-obstacle solve's time goes, from this run's measurements: the solve's median
    evaluations times the measured per-configuration cost of fk and collision (S = 60), against the
    solve's median wall time. (Profilers misattribute the C++ collision threads' time.)"""
    row = next(r for r in core_rows if r["robot"] == "planar5" and r["S"] == 60)
    sel = [r for r in speed_rows if r.method == method]
    evals = float(np.median([r.evaluations for r in sel]))
    total_ms = float(np.median([r.time_s for r in sel]) * 1e3)
    fk_ms, collide_ms = evals * row["fk_us"] * 1e-3, evals * row["collide_us"] * 1e-3
    return {"evals": evals, "total_ms": total_ms, "fk_ms": fk_ms, "collide_ms": collide_ms,
            "rest_ms": total_ms - fk_ms - collide_ms}


def _ik_section(ik_runs: dict[str, list[dict]], start_rows: list[dict], pose_rows: list[dict],
                failure_rows: list[dict]) -> str:
    parts = []
    for title, rows in ik_runs.items():
        parts.append(ik.markdown(ik.summarise(rows), title))
    parts.append("**Start-aware answers.** Goals 2 cm from the tip of a random collision-free start (free space), "
                 "`plan(robot, goal, start=start, tol=1e-3, path=False)`:\n")
    start_table = markdown_table(
        ("robot", "goals", "success", "answered by the local solve from the start", "median largest joint change (deg)",
         "p95 (deg)"),
        ([r["robot"], r["goals"], f"{r['success_rate']:.0%}", r["from_start"],
          f"{r['median_max_joint_change_deg']:.2f}", f"{r['p95_max_joint_change_deg']:.2f}"] for r in start_rows))
    parts.append(start_table + "\n")
    parts.append("**Pose goals in free space** (1 mm, 0.01 rad; random collision-free configurations; every success "
                 "re-checked by the exact checker):\n")
    parts.append(markdown_table(("robot", "goals", "verified success", "median (ms)", "p95 (ms)"),
                                ([r["robot"], r["goals"], f"{r['verified']}/{r['goals']}", f"{r['median_ms']:.2f}",
                                  f"{r['p95_ms']:.1f}"] for r in pose_rows)) + "\n")
    parts.append("**Fast, honest failure.** Goals 1.5 x the reach from the base (`unreachable`), and goals inside a "
                 "sealed box (free space that no collision-free arm reaches) with `time_budget_s` as given:\n")
    parts.append(markdown_table(
        ("robot", "unreachable goals", "whole batch (s)", "median per goal (ms)", "statuses", "sealed-box goals",
         "time budget (s)", "median time / budget", "largest time / budget", "statuses"),
        ([r["robot"], r["unreachable_goals"], f"{r['unreachable_batch_s']:.3f}", f"{r['unreachable_median_ms']:.2f}",
          ", ".join(r["unreachable_statuses"]), r["sealed_goals"], f"{r['budget_s']:g}",
          f"{r['sealed_median_ratio']:.2f}", f"{r['sealed_max_ratio']:.2f}", ", ".join(r["sealed_statuses"])]
         for r in failure_rows)) + "\n")
    return "\n".join(parts)


def _clutter_path_section(runs: dict[str, list[dict]]) -> str:
    parts = []
    for title, rows in runs.items():
        parts += [f"#### {title}", "", path_clutter.markdown(path_clutter.summarise(rows)), ""]
        if any("duration_toppra_s" in r for r in rows):
            parts += ["Execution time of armswarm's verified paths at the URDF limits: at rest at each waypoint "
                      "(the timing before this change) against toppra's time-optimal motion along a spline through "
                      "the waypoints. A spline must slow down at sharp corners, and a single straight segment's "
                      "trapezoid is already optimal, so toppra is slower on some paths; `plan()`'s default "
                      "`timing=\"auto\"` keeps the quicker of the two for each path (the minimum of the two "
                      "columns, path by path).", "",
                      path_clutter.duration_markdown(rows), ""]
    return "\n".join(parts)


def run_mbm(out: str, per_scenario: int, source: str | None = None) -> tuple[str, bool, list[dict]]:
    """The MotionBenchMaker section's Markdown (``mbm.markdown``; every system installed here), whether
    its plot was written, and its rows; a line saying why when the problems are not found."""
    try:
        problems = mbm.load_problems(source, per_scenario=per_scenario)
    except InvalidInputError as exc:
        print(f"MotionBenchMaker left out: {exc}", flush=True)
        return f"Not run on this machine: {exc}.\n", False, []
    left_out: dict[str, str] = {}
    rows = mbm.run(problems, mbm.SYSTEMS, progress="lines", left_out=left_out)
    paths = mbm.write_outputs(rows, out, left_out)
    return mbm.markdown(rows, left_out), "png" in paths, rows


def targets_table(mbm_rows: list[dict], costs: dict, paper_rows: list[dict], ik_rows: list[dict]) -> str:
    """Issue #21's speed targets against this run's numbers: met or missed, with the measurement."""
    def summary(system: str) -> dict | None:
        return next((s for s in mbm.summarise(mbm_rows) if s["scenario"] == "all" and s["system"] == system), None)

    ours, pose, vamp = summary("armswarm"), summary("armswarm-pose"), summary("vamp")
    lines = ["| target | measured | met |", "|---|---|:-:|"]

    def add(target: str, measured: str, met: bool | None) -> None:
        lines.append(f"| {target} | {measured} | {'yes' if met else 'no' if met is not None else '-'} |")

    if ours is not None:
        add("MBM joint goals: every problem solved, every path exact-collision-free",
            f"{ours['valid']}/{ours['problems']} valid, {ours['colliding']} colliding",
            ours["valid"] == ours["problems"])
        vamp_ms = vamp["median_ms"] if vamp is not None else math.inf
        add("MBM joint goals: median wall time <= VAMP's in the same run and <= 2 ms",
            f"{ours['median_ms']:.2f} ms (VAMP {vamp_ms:.2f} ms)" if vamp else f"{ours['median_ms']:.2f} ms (no VAMP)",
            ours["median_ms"] <= min(2.0, vamp_ms))
        add("MBM joint goals: p95 <= 20 ms", f"{ours['p95_ms']:.1f} ms", ours["p95_ms"] <= 20.0)
    if pose is not None:
        add("MBM pose goals (IK + path): median <= 5 ms", f"{pose['median_ms']:.2f} ms ({pose['valid']}/"
            f"{pose['problems']} valid)", pose["median_ms"] <= 5.0)
    for r in paper_rows:
        add(f"paper scene {r['scene']} with path: median <= 1 ms", f"{r['with_path_ms']:.2f} ms",
            r["with_path_ms"] <= 1.0)
    def median(family: str, system: str) -> float:
        t = [r["time_s"] for r in ik_rows if r["family"] == family and r["system"] == system]
        return 1e3 * float(np.median(t)) if t else math.nan

    for family in dict.fromkeys(r["family"] for r in ik_rows):
        a, k = median(family, "armswarm"), median(family, "klampt")
        if math.isfinite(k):
            add(f"clutter IK ({family}, Panda, position): median <= Klamp't's", f"{a:.2f} ms vs {k:.2f} ms", a <= k)
    add("a fresh process's first plan < 2 s", f"{costs['first_plan_s']:.2f} s", costs["first_plan_s"] < 2.0)
    return "\n".join(lines)


def _fast_section(costs_md: str, targets_md: str) -> str:
    return f"""## The fast model: its costs, and the speed targets

The fast conservative model (`armswarm.fast`, README): numba kernels compiled once per machine into
numba's cache; a fresh process loads them. Paper scenes: `plan(planar5, (22, 22), paper_scene(k), seed=s)` with
every default (goal configuration, proven path, timing) against the same with `path=False`, seed by seed.

{costs_md}

Issue #21's targets against this run (MotionBenchMaker rows from the section below, IK rows from the clutter
IK section):

{targets_md}

"""


def _mbm_section(mbm_md: str, plot: bool, per_scenario: int) -> str:
    text = f"""## Paths on MotionBenchMaker: the field's standard problems

`armswarm bench mbm` (`armswarm.bench.mbm`): the MotionBenchMaker problems for the Panda as VAMP ships them
(`table_pick`, `box`, `bookshelf_small`, `cage`; problems 1-{per_scenario} of each; the robowflex Panda bundled as
`load_robot("mbm-panda")`), joint-space goals from the requests. `armswarm` is `plan(robot, JointGoal(goal),
scene, start=start)` with every default (path, proof and timing included); `armswarm-pose` the same with the
goal configuration's tip pose (the grasp target between the open fingers) as the goal (armswarm's IK chooses the
goal configuration); `armswarm-ompl` with
`path_planner="ompl:RRTConnect"`; `roboplan` its RRT-Connect and shortcutting on its own Pinocchio + coal
scene; `vamp` VAMP's RRT-Connect and simplification on its sphere model (its environment built as its own MBM
loader does). Every time is the whole Python call, the system's environment built from the parsed YAML
included.

{mbm_md}"""
    if plot:
        text += "\n![MotionBenchMaker: wall time per problem and system](docs/mbm_times.png)\n"
    return text + "\n"


def _hull_section(rows: list[dict]) -> str:
    return f"""## Convex hulls against meshes: how often the search geometry disagrees

Mesh robots search on their links' convex hulls, which contain the meshes: a configuration the hulls call
free is free, but the hulls can call colliding what the meshes leave free (`armswarm.bench.hull_agreement`,
{rows[0]["samples"] if rows else 0} uniform configurations per row, no obstacles). A plan whose start or joint goal
collides in the hulls only searches on the exact geometry instead, and its message says so.

{hull_agreement.markdown(rows)}

"""


def _title() -> str:
    """The heading and the machine line."""
    return f"""# Benchmarks

Regenerated by `make bench` (`python -m armswarm.bench.run_all`). Machine: {machine_line()}.
Timings are medians; ours and the peer are measured alternately in the same run.

"""


def _core_section(core_rows: list[dict]) -> str:
    """Core queries: ours against the raw Pinocchio calls."""
    return f"""## Core queries: cost per configuration (µs)

`Robot.fk`, `Robot.in_collision` and `Robot.clearance` against the same queries written directly on
Pinocchio (`forwardKinematics` + `updateFramePlacement`; `computeCollisionsInParallel` on a
`GeometryPool`, and the plain `computeCollisions` loop; `computeDistances`). planar5 in the paper's
two-obstacle scene; the Panda (example-robot-data, exact STL collision meshes, fingers locked, SRDF
self-collision pairs) against three boxes. Target: ours at most 1.5x raw.

{core_bench.markdown(core_rows)}

For a single configuration (S = 1) the fixed cost of validating the input (shape, finiteness) is
about 2 µs, which doubles the cost of a 2 µs forward-kinematics call; from S = 60 on, the wrapper is
within a few percent of the raw calls. Batched collision is one `computeCollisionsInParallel` call
per population, on one thread by default (`ARMSWARM_COLLISION_THREADS` opts into more: about 30%
faster on an idle 2-core machine, but 20x slower when the other core is busy). Where every geometry
has a volume, that call runs on coal's dynamic AABB tree (Pinocchio's `BroadPhaseManagerPool`, which
also inflates the boxes by the pairs' security margins), so only pairs whose boxes overlap reach the
narrow phase: for the Panda about 6x quicker than the every-pair pool with exact meshes and 4x with
convex hulls, with the same answers (tests compare the two, with and without a margin). The paper's
arm has segment links (no volume; Pinocchio leaves such geometry out of the tree), so it checks
every pair, which for its 16 pairs is already quick.

"""


def _optimiser_section(optim_rows: dict[str, list[dict]]) -> str:
    """The optimisers' overhead, and against scipy's DE."""
    return f"""## Optimisers

Overhead per iteration with a near-free objective (S = 60, N = 7; the objective's own time is
subtracted, restarts and the blocks of random numbers are included; median and minimum of 9 runs
of 1000 iterations, the methods taking turns). The target is 30 us or less. At these sizes a numpy
call costs 0.25-0.5 us whatever its size, so the overhead is a count of calls: a qPSO generation
makes about 50, 16 of them for the QA step (preallocated, contiguous operands of one shape, and a
guard that needs no division and so no `np.errstate`). The swarm methods draw their coefficients
with 32-bit resolution, two per 64-bit output of the generator, which halves the cost of the
random numbers.

{optim_bench.markdown_table(optim_rows["overhead"])}

Evaluations and time to the same target on 7-D functions, against
`scipy.optimize.differential_evolution(vectorized=True, updating="deferred")`:

{optim_bench.markdown_table(optim_rows["versus_scipy"])}

"""


def _paper_section(paper_rows: list[paper.RunRow], speed_rows: list[paper.RunRow], cold_ms: float,
                   budget: dict[str, float]) -> str:
    """The seed paper's Tables 3-5, then plan()'s speed in the two-obstacle scene and where its time goes."""
    return f"""## The seed paper's Tables 3-5

{paper.report(paper_rows)}

![Median best cost per iteration, per method and scene](docs/paper_convergence.png)

### Speed in the two-obstacle scene: plan() as shipped

The tables above hold the swarm to the paper's task (it alone must reach error 0.1). `plan()` by
default first tries local solves (from the start, then from seeds) and runs the swarm only when they
find nothing collision-free. With `strategy="swarm"` (the method rows) the swarm goes first and hands
over to the damped-least-squares polish as soon as its best collision-free cost is below reach / 10
(5 for this arm; `swarm_tol="auto"`), going on with the swarm when the polish cannot finish.

{_speed_summary(speed_rows, cold_ms)}

![Time per solve in the two-obstacle scene, plan() defaults against scipy DE](docs/paper_speed.png)

Where the time goes in a median swarm-first PSO-C solve ({budget["total_ms"]:.2f} ms, {budget["evals"]:.0f}
evaluations), from the per-configuration costs measured above at S = 60: forward kinematics
{budget["fk_ms"]:.2f} ms, collision checks {budget["collide_ms"]:.2f} ms, and {budget["rest_ms"]:.2f} ms for
everything else (the optimiser's own numpy work, whose cost per iteration is in the optimiser table
above, the singularity repair, input validation, the polish and the final re-check and clearance).
Forward kinematics is one `forwardKinematics` call per configuration from Python and collision one
`computeCollisionsInParallel` call per population; both are within a few percent of the raw calls
(table above). The polish computes the tip pose and Jacobian in one pass and checks collision with
unvalidated single-configuration calls (about 10 µs per step here).

"""


def _paths_section(path_rows: list[dict], clutter_path_runs: dict[str, list[dict]]) -> str:
    """Paths in the paper's scenes, then in clutter against the peers."""
    return f"""## From start to goal: paths

`plan()` with its default `path=True` (PSO-C, 20 seeds per row): the straight joint-space segment
when it is free (to the nearest of the swarm's distinct goal configurations), else RRT-Connect and
shortcutting; every path is then proven collision-free (the margin-ladder proof of
`armswarm.path.motion`) before `success`, and timed. Lengths are joint-space (rad); duration is the
trajectory's at the URDF's 1 rad/s and 2 rad/s² per joint (time-optimal with toppra when it is
installed). The whole plan includes the goal-configuration search and the timing.

{path_bench.markdown(path_rows)}

### Paths in clutter: the Panda against Klamp't SBL, pyroboplan and OMPL

`python -m armswarm.bench.path_clutter` (`armswarm.bench.path_clutter`): the Panda from the SRDF's
`default` (ready) state to goal configurations in the five clutter families (2 seeded variants each),
every planner on the same problems, interleaved problem by problem; every returned path re-checked by
an independent Pinocchio + coal model on the exact meshes, each segment sampled at most 1 degree
apart on every joint (a path that fails is counted as colliding, not found). Budget 5 s per problem.
`armswarm` is `armswarm.path.plan_path` as `plan()` runs it (straight segment, RRT-Connect,
shortcutting, the proof); `armswarm-ompl` the same checks and proof with OMPL's RRTConnect and its
path simplifier; `klampt-sbl` Klamp't's SBL with shortcutting on its own collision model;
`pyroboplan` its RRT-Connect (its Panda example's settings) and `shortcut_path`.

{_clutter_path_section(clutter_path_runs)}
"""


def _clutter_ik_section(ik_runs: dict[str, list[dict]], start_rows: list[dict], pose_rows: list[dict],
                        failure_rows: list[dict]) -> str:
    """Collision-free IK in clutter against the peers, start-aware answers, pose goals and failures."""
    return f"""## Collision-free IK in clutter

`armswarm bench ik` (`armswarm.bench.ik`): five families of cluttered scenes (`armswarm.clutter`:
an enclosure open on one side, a row of poles, a bin open from above, a narrow slot between two
boards, the shelf), 5 seeded variants each (placements and sizes drawn from ranges, scaled to the
arm's reach), targets the tips (position mode) or full poses (pose mode) of random configurations
that are collision-free on the exact geometry with the tip in the family's target region. Every
system solves the same targets, interleaved target by target; every claimed success is re-checked
by an independent Pinocchio + coal model built from the URDF (`armswarm.bench.exact_check`). Systems:
`armswarm` = `plan(robot, goal, scene, tol=1e-3, [rot_tol=0.01,] seed=..., path=False)` with every
default (local solves first, the swarm on the goal's self-motion manifold when they fail);
`armswarm-swarm` = the same with `strategy="swarm"` (the swarm first: the default before this
change); Klamp't `ik.solve_global` (100 random restarts, its own collision checks); pyroboplan
`DifferentialIk` (10 retries, its own collision checks; no position-only mode, see docs/clutter.md);
`dls-restarts` (50 random restarts of DLS, collision checked after convergence; position only).
Peers not installed here are left out (`pip install klampt plyfile` and `pip install --no-deps
pyroboplan`). The first plan in each scene variant also draws the world's free samples (1024
collision checks), which is in its time.

{_ik_section(ik_runs, start_rows, pose_rows, failure_rows)}
![IK in clutter: verified success against median time, Panda position goals](docs/ik_panda_position_summary.png)

"""


def _scale_section(scale_rows: list) -> str:
    """Sweeps on local processes and Dask."""
    return f"""## Scaling out: sweeps on local processes and Dask

`armswarm sweep` throughput (`armswarm.bench.scale_bench`): "paper" is PSO-C in the two-obstacle
scene with the paper's settings, "tiny" PSO-C in free space capped at 3 iterations. Dispatch per task
= wall time x workers / runs minus the plan's own time. Every row's results equal the baseline's.
On 2 cores the Dask scheduler and client compete with the workers, so tasks of a few ms pay several
ms each to dispatch unless they are sent in chunks.

{scale_bench.markdown(scale_rows)}
"""


def write(doc: Path, core_rows, optim_rows, paper_rows, speed_rows, cold_ms: float, budget: dict[str, float],
          path_rows, ik_runs: dict[str, list[dict]], start_rows: list[dict], pose_rows: list[dict],
          failure_rows: list[dict], scale_rows, clutter_path_runs: dict[str, list[dict]],
          mbm_section: str = "") -> None:
    """BENCHMARKS.md: its sections in order, ``mbm_section`` (the fast model, MotionBenchMaker and hull
    sections, written by :func:`main`) after the paths."""
    doc.write_text("".join([
        _title(), _core_section(core_rows), _optimiser_section(optim_rows),
        _paper_section(paper_rows, speed_rows, cold_ms, budget), _paths_section(path_rows, clutter_path_runs),
        mbm_section, _clutter_ik_section(ik_runs, start_rows, pose_rows, failure_rows), _scale_section(scale_rows),
    ]))


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=100, help="seeded runs per (scene, method) for the paper tables")
    parser.add_argument("--out", default="bench-out", help="folder for CSV, JSON and PNG outputs")
    parser.add_argument("--doc", default="BENCHMARKS.md", help="Markdown file to write")
    parser.add_argument("--ik-targets", type=int, default=50, help="targets per clutter family (Panda position; "
                                                                  "half as many for the other IK runs)")
    parser.add_argument("--path-problems", type=int, default=4, help="path problems per clutter scene variant")
    parser.add_argument("--mbm-per-scenario", type=int, default=10,
                        help="MotionBenchMaker problems per scenario (every system installed here)")
    parser.add_argument("--mbm-problems", default=None,
                        help="MotionBenchMaker problems.tar.bz2 or folder (default: $ARMSWARM_MBM, else ../shared/mbm)")
    return parser


def run_paper(runs: int, out: str) -> tuple[list[paper.RunRow], list[paper.RunRow], float]:
    """The paper tables' runs and plan()'s speed runs (both written to ``out``), and the cold-start time."""
    print(f"paper tables ({runs} runs per cell) ...", flush=True)
    paper_rows = paper.run(runs=runs, progress=True)
    paper.write_outputs(paper_rows, out)
    print(f"plan() speed ({runs} runs per method) ...", flush=True)
    speed_rows = paper.speed(runs=runs, progress=True)
    paper.write_speed(speed_rows, out)
    return paper_rows, speed_rows, paper.cold_start_ms()


def run_clutter_paths(out: str, per_scene: int) -> dict[str, list[dict]]:
    """The clutter path runs (title -> rows), to IK goal configurations and to sampled ones; CSVs in ``out``."""
    runs = {}
    for goals, title in (("ik", "Goal configurations from armswarm's IK (the use case)"),
                         ("sampled", "Goal configurations sampled at random (many unreachable)")):
        rows = path_clutter.run(variants=2, per_scene=per_scene, budget_s=5.0, goals=goals,
                                cache_dir=str(Path(out) / "targets"), progress=False)
        path_clutter.write_csv(rows, Path(out) / f"paths_clutter_{goals}.csv")
        runs[title] = rows
    return runs


def run_clutter_ik(out: str, targets: int) -> dict[str, list[dict]]:
    """The clutter IK runs (title -> rows): Panda and Kinova, position and pose goals; outputs in ``out``."""
    systems = ik.available_systems([*ik.SYSTEMS, "armswarm-swarm"])
    runs: dict[str, list[dict]] = {}
    for robot_name, mode, n in (("panda", "position", targets), ("panda", "pose", targets // 2),
                                ("kinova", "position", targets // 2), ("kinova", "pose", targets // 2)):
        title = f"{robot_name}, {mode} goals, {n} targets per family, tol 1 mm" + (
            ", rot_tol 0.01 rad" if mode == "pose" else "")
        rows = ik.run(robot_name, ik.FAMILIES, n, mode, systems=systems, cache_dir=Path(out) / "targets",
                      progress=True)
        ik.write_outputs(rows, out, f"ik_{robot_name}_{mode}", title)
        runs[title] = rows
    return runs


def _copy_figures(doc: str, out: str, mbm_plot: bool) -> None:
    """The figures BENCHMARKS.md shows, from ``out`` into the docs folder beside it."""
    docs = Path(doc).resolve().parent / "docs"
    docs.mkdir(exist_ok=True)
    for name in ("paper_convergence.png", "paper_speed.png", "ik_panda_position_summary.png"):
        shutil.copyfile(Path(out) / name, docs / name)
    if mbm_plot:
        shutil.copyfile(Path(out) / "mbm_times.png", docs / "mbm_times.png")


def main(argv=None) -> None:
    """Run every benchmark (in the order of the progress lines) and write BENCHMARKS.md and ``--out``."""
    args = _parser().parse_args(argv)
    print("core queries ...", flush=True)
    core_rows = core_bench.run()
    print("optimisers ...", flush=True)
    optim_rows = {"overhead": optim_bench.overhead(), "versus_scipy": optim_bench.versus_scipy()}
    paper_rows, speed_rows, cold_ms = run_paper(args.runs, args.out)
    budget = time_budget(core_rows, speed_rows)
    print("paths ...", flush=True)
    path_rows = path_bench.run()
    clutter_path_runs = run_clutter_paths(args.out, args.path_problems)
    print("fast model: compile, first plan, paper scenes with path ...", flush=True)
    fast_costs, fast_paper = fast_bench.compile_and_first_plan(), fast_bench.paper_paths()
    print(f"MotionBenchMaker ({args.mbm_per_scenario} problems per scenario) ...", flush=True)
    mbm_md, mbm_plot, mbm_rows = run_mbm(args.out, args.mbm_per_scenario, args.mbm_problems)
    print("IK in clutter ...", flush=True)
    ik_runs = run_clutter_ik(args.out, args.ik_targets)
    start_rows = [ik.start_awareness(name) for name in ("panda", "kinova")]
    pose_rows = [ik.free_space_poses(name) for name in ("panda", "panda-lite", "kinova")]
    failure_rows = [ik.failure_speed(name) for name in ("panda", "kinova")]
    print("convex hulls against meshes ...", flush=True)
    hull_rows = hull_agreement.run()
    print("scaling ...", flush=True)
    scale_rows = scale_bench.run()
    panda_position = next(iter(ik_runs.values()))
    fast_section = _fast_section(fast_bench.markdown(fast_costs, fast_paper),
                                 targets_table(mbm_rows, fast_costs, fast_paper, panda_position))
    write(Path(args.doc), core_rows, optim_rows, paper_rows, speed_rows, cold_ms, budget, path_rows, ik_runs,
          start_rows, pose_rows, failure_rows, scale_rows, clutter_path_runs,
          fast_section + _mbm_section(mbm_md, mbm_plot, args.mbm_per_scenario) + _hull_section(hull_rows))
    _copy_figures(args.doc, args.out, mbm_plot)
    print(f"wrote {args.doc} and {args.out}/")


if __name__ == "__main__":
    main()
