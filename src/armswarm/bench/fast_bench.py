"""The fast model's own costs, for BENCHMARKS.md: compiling its kernels, a fresh process's first plan, and
``plan()`` with its path on the seed paper's scenes.

* :func:`compile_and_first_plan`: in fresh Python processes, the numba kernels compiled into an empty cache
  (what a new machine pays once), then loaded from that cache (what every later process pays), and the
  first ``plan()`` of a process on the MotionBenchMaker Panda;
* :func:`paper_paths`: ``plan(planar5, (22, 22), paper_scene(k), seed=s)`` with every default (goal
  configuration, proven path, timing) against the same with ``path=False``, interleaved seed by seed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

_FIRST_PLAN = r"""
import json, time
t0 = time.perf_counter()
import numpy as np
import armswarm as aw
t1 = time.perf_counter()
robot = aw.load_robot("mbm-panda")
scene = aw.Scene([aw.Box((0.6, 0.8, 0.04), (0.6, 0.0, 0.3), name="table"),
                  aw.Cylinder(0.04, 0.3, (0.5, 0.2, 0.47), name="can")])
t2 = time.perf_counter()
p = aw.plan(robot, aw.JointGoal("extended"), scene, start="ready", seed=0)
t3 = time.perf_counter()
q = aw.plan(robot, aw.JointGoal("ready"), scene, start="extended", seed=1)
t4 = time.perf_counter()
print(json.dumps({"import_s": t1 - t0, "robot_s": t2 - t1, "first_plan_s": t3 - t2, "second_plan_s": t4 - t3,
                  "success": bool(p.success and q.success)}))
"""


def _fresh_process(code: str, cache_dir: str | None = None) -> dict:
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def compile_and_first_plan() -> dict:
    """Fresh processes: the kernels compiled into an empty numba cache (``compile_s``: every kernel
    :func:`armswarm.fast.warm_up` needs), then loaded from it (``load_s``), then a first plan with a warm
    cache (``first_plan_s``, the robot already loaded; import and load times apart)."""
    warm = "import json, time\nt = time.perf_counter()\nfrom armswarm.fast import warm_up\nwarm_up()\n" \
           "print(json.dumps({'s': time.perf_counter() - t}))"
    with tempfile.TemporaryDirectory() as cache:
        compile_s = _fresh_process(warm, cache)["s"]
        load_s = _fresh_process(warm, cache)["s"]
    _fresh_process(warm)  # the default cache, for the first plan below
    first = _fresh_process(_FIRST_PLAN)
    return {"compile_s": compile_s, "load_s": load_s, **first}


def paper_paths(seeds: int = 30) -> list[dict]:
    """Per seed paper scene: median wall time of ``plan()`` with its path and without, and how the paths were made."""
    import armswarm as aw

    robot = aw.load_robot("planar5")
    rows = []
    for k in range(3):
        scene = aw.paper_scene(k)
        aw.plan(robot, (22, 22), scene, seed=0)  # the world and its caches, once per scene
        with_path, without, methods, success = [], [], [], 0
        for seed in range(seeds):
            t = time.perf_counter()
            p = aw.plan(robot, (22, 22), scene, seed=seed)
            with_path.append(time.perf_counter() - t)
            t = time.perf_counter()
            aw.plan(robot, (22, 22), scene, seed=seed, path=False)
            without.append(time.perf_counter() - t)
            success += p.success
            methods.append(p.path_info.method if p.path_info is not None else "none")
        rows.append({"scene": k, "seeds": seeds, "success": success, "with_path_ms": 1e3 * float(np.median(with_path)),
                     "p95_ms": 1e3 * float(np.percentile(with_path, 95)),
                     "goal_only_ms": 1e3 * float(np.median(without)),
                     "rrt_share": methods.count("rrt-connect") / seeds})
    return rows


def markdown(costs: dict, paper_rows: list[dict]) -> str:
    """The section's tables."""
    lines = [
        "| cost | seconds |", "|---|---:|",
        f"| numba kernels compiled into an empty cache (once per machine) | {costs['compile_s']:.1f} |",
        f"| the same kernels loaded from the cache (every fresh process) | {costs['load_s']:.2f} |",
        f"| `import armswarm` | {costs['import_s']:.2f} |",
        f"| `load_robot(\"mbm-panda\")` and a scene | {costs['robot_s']:.2f} |",
        "| a fresh process's first `plan()` (MBM Panda, joint goal: builds the fast model, loads the kernels) "
        f"| {costs['first_plan_s']:.2f} |",
        f"| its second `plan()` | {costs['second_plan_s']:.3f} |",
        "",
        "| paper scene | seeds | success | plan() with path, median (ms) | p95 (ms) | goal only, median (ms) "
        "| paths by RRT-Connect |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in paper_rows:
        lines.append(f"| {r['scene']} | {r['seeds']} | {r['success']}/{r['seeds']} | {r['with_path_ms']:.2f} | "
                     f"{r['p95_ms']:.2f} | {r['goal_only_ms']:.2f} | {r['rrt_share']:.0%} |")
    return "\n".join(lines)
