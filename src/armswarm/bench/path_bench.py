"""Path planning on the paper's scenes: how often, how fast and how long (before/after shortcutting).

Each run is ``plan(planar5, (22, 22), scene, start=..., seed=...)``; the measures come from
``plan.path_info`` (RRT-Connect, shortcutting and the collision proof, joint-space lengths in rad);
the duration is the trajectory's (time-optimal with toppra when installed, else at rest at each
waypoint) and the whole plan includes the goal-configuration search and the timing.
"""

from __future__ import annotations

import numpy as np

from ..library import load_robot
from ..planner import plan
from ..scenarios import PAPER_GOAL, paper_scene
from ..tables import markdown_table

# Starts: the paper's (all zeros) and one whose straight line to the goal crosses obstacle 1.
STARTS = {"zeros": np.zeros(5), "behind-obstacle-1": np.radians([-67.1, 86.1, 85.7, 74.3, 51.4])}


def run(runs: int = 20, method: str = "pso-c") -> list[dict]:
    robot = load_robot("planar5")
    rows = []
    for scene_n in (0, 1, 2):
        scene = paper_scene(scene_n)
        for start_name, start in STARTS.items():
            if robot.in_collision(start, scene):
                continue
            results = [plan(robot, PAPER_GOAL, scene, method=method, start=start, seed=seed) for seed in range(runs)]
            infos = [p.path_info for p in results if p.path_info is not None and p.path is not None]
            rrt = [i for i in infos if i.method == "rrt-connect"]
            rows.append({
                "scene": f"paper-{scene_n}", "start": start_name, "runs": runs,
                "success": float(np.mean([p.success for p in results])),
                "straight": sum(i.method == "straight" for i in infos), "rrt": len(rrt),
                "median_path_ms": float(np.median([i.time_s for i in infos]) * 1e3) if infos else float("nan"),
                "median_rrt_iters": float(np.median([i.iterations for i in rrt])) if rrt else float("nan"),
                "median_raw_len": float(np.median([i.raw_length for i in infos])) if infos else float("nan"),
                "median_len": float(np.median([i.length for i in infos])) if infos else float("nan"),
                "median_duration_s": float(np.median([p.trajectory.duration for p in results if p.trajectory]))
                if infos else float("nan"),
                "median_plan_ms": float(np.median([p.time_s for p in results]) * 1e3),
            })
    return rows


def markdown(rows: list[dict]) -> str:
    header = ("scene", "start", "success", "straight / RRT", "median path time (ms)", "median RRT iterations",
              "length before -> after shortcut (rad)", "median duration (s)", "median whole plan (ms)")
    return markdown_table(header, ([
        r["scene"], r["start"], f"{r['success']:.0%}", f"{r['straight']} / {r['rrt']}", f"{r['median_path_ms']:.1f}",
        f"{r['median_rrt_iters']:.0f}", f"{r['median_raw_len']:.2f} -> {r['median_len']:.2f}",
        f"{r['median_duration_s']:.2f}", f"{r['median_plan_ms']:.1f}",
    ] for r in rows), left=2)


if __name__ == "__main__":
    print(markdown(run()))
