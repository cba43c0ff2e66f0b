"""The MotionBenchMaker tables, plot and files (``armswarm.bench.mbm``): per system and scenario, with VAMP's
published figures beside the measured ones."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from ..tables import markdown_table
from .rows import by_group_and_system, columns, write_csv

#: VAMP's own published figures (resources/README.md of KavrakiLab/vamp), quoted in the Markdown.
VAMP_PUBLISHED = ("VAMP's published figures (KavrakiLab/vamp resources/README.md; RRT-Connect with its "
                  "simplification, the same Panda, all seven MBM scenarios, 700 problems, AMD Ryzen 9 7950X): "
                  "699 of 700 problems valid and solved; total time (planning + simplification) median 99 µs, "
                  "mean 144 µs, 95th percentile 442 µs; planning alone median 35 µs; 104 planning iterations "
                  "(median). The VAMP paper (Thomason, Kingston, Kavraki, ICRA 2024) reports this as more than "
                  "500x faster than OMPL's planners in MoveIt on the same problems. Those times are of the C++ "
                  "planning calls; the times here are of the whole Python call, building the environment included.")


def summarise(rows: Sequence[dict]) -> list[dict]:
    """Per scenario (then "all") and system: problems, paths found and valid, wall-time median and p95."""
    out = []
    for scenario, system, sel in by_group_and_system(rows, "scenario"):
        t = np.array([r["time_ms"] for r in sel])
        valid = [r for r in sel if r["valid"]]
        own = [r["planner_time_ms"] for r in sel if math.isfinite(r["planner_time_ms"])]
        out.append({"scenario": scenario, "system": system, "problems": len(sel),
                    "found": sum(bool(r["found"]) for r in sel), "valid": len(valid),
                    "colliding": sum(r["found"] and r["exact_free"] is False for r in sel),
                    "bad_ends": sum(r["found"] and r["ends_ok"] is False for r in sel),
                    "median_ms": float(np.median(t)), "p95_ms": float(np.percentile(t, 95)),
                    "median_own_ms": float(np.median(own)) if own else math.nan,
                    "median_length": float(np.median([r["length_rad"] for r in valid])) if valid else math.nan})
    return out


def time_split(rows: Sequence[dict]) -> list[dict]:
    """Per armswarm system (those that report ``plan_time_ms``): the medians over its problems of its wall
    time and of its parts: reading the scene (the wall time outside ``plan()``), the path stage (search and
    simplification, ``plan.path_info.time_s``) and the rest of ``plan()`` (the start and goal checks, the
    worlds, the timing and its proof, the independent re-check, the report)."""
    out = []
    for system in dict.fromkeys(r["system"] for r in rows):
        sel = [r for r in rows if r["system"] == system and math.isfinite(r.get("plan_time_ms", math.nan))
               and math.isfinite(r["planner_time_ms"])]
        if not sel:
            continue
        wall, whole, path = (np.array([r[k] for r in sel]) for k in ("time_ms", "plan_time_ms", "planner_time_ms"))
        out.append({"system": system, "problems": len(sel), "wall_ms": float(np.median(wall)),
                    "scene_ms": float(np.median(wall - whole)), "path_ms": float(np.median(path)),
                    "rest_ms": float(np.median(whole - path))})
    return out


def _ms(x: float) -> str:
    return "-" if not math.isfinite(x) else f"{x:.3f}" if x < 1 else f"{x:.1f}" if x < 100 else f"{x:.0f}"


def summary_table(summary: Sequence[dict]) -> str:
    """:func:`summarise`'s rows as a Markdown table."""
    header = ("scenario", "system", "problems", "path found", "exact-collision-free (valid)", "colliding paths",
              "median wall (ms)", "p95 wall (ms)", "median own timer (ms)", "median length (rad)")
    return markdown_table(header, ([s["scenario"], s["system"], s["problems"], s["found"],
                                    f"{s['valid']} ({100 * s['valid'] / s['problems']:.0f}%)", s["colliding"],
                                    _ms(s["median_ms"]), _ms(s["p95_ms"]), _ms(s["median_own_ms"]),
                                    "-" if not math.isfinite(s["median_length"]) else f"{s['median_length']:.2f}"]
                                   for s in summary), left=2)


def markdown(rows: Sequence[dict], left_out: Mapping[str, str] | None = None, title: str = "") -> str:
    """The Markdown summary: the table, the paths the exact checker refused, what was left out, VAMP's
    published figures."""
    parts = [f"### {title}" if title else "", ""] if title else []
    problems = len({(r["scenario"], r["problem"]) for r in rows})
    parts += [f"{problems} MotionBenchMaker problems (robowflex Panda, `mbm-panda`); wall time of each system's "
              "whole Python call (its environment built from the parsed scene included, after one untimed "
              "warm-up); every returned path re-checked on the exact meshes (independent Pinocchio + coal model, "
              "true cylinders, SRDF self-collision exceptions, at most 0.5 degree per joint between samples, any "
              "contact counts), start and goal checked. Own timer: what the system itself reports (armswarm: its "
              "path stage, `plan.path_info.time_s`; VAMP: planning + simplification, its nanoseconds, as in its "
              "published figures). Path length: joint-space, rad, over valid paths. The order of the systems "
              "is shuffled (seeded) from problem to problem.", ""]
    parts.append(summary_table(summarise(rows)) if rows else "(no rows)")
    split = time_split(rows)
    if split:
        parts += ["", "Where armswarm's wall time goes (medians over the problems, so the parts need not add up "
                  "to the whole): reading the scene message (`Scene.from_moveit`), the path stage (the compiled "
                  "RRT-Connect and simplification, every segment proven as it goes) and the rest of `plan()` (its "
                  "collision worlds, the start and goal checks, the timing and its proof, the independent re-check "
                  "of the goal, the report).", ""]
        parts.append(markdown_table(
            ("system", "problems", "median wall (ms)", "reading the scene (ms)", "path stage (ms)",
             "rest of plan() (ms)"),
            ([s["system"], s["problems"], _ms(s["wall_ms"]), _ms(s["scene_ms"]), _ms(s["path_ms"]),
              _ms(s["rest_ms"])] for s in split), left=1))
    bad = [r for r in rows if r["found"] and not r["valid"]]
    if bad:
        parts += ["", "Returned paths the exact checker refused:", ""]
        parts.append(markdown_table(
            ("system", "problem", "collision-free", "ends ok", "within limits", "colliding samples",
             "deepest penetration (mm)", "first contact"),
            ([r["system"], f"{r['scenario']}/{r['problem']:04d}", r["exact_free"], r["ends_ok"], r["within_limits"],
              f"{r['colliding_samples']}/{r['samples']}",
              "-" if not math.isfinite(r["max_penetration_mm"]) else f"{r['max_penetration_mm']:.2f}",
              r["first_collision"] or "-"] for r in bad), left=2))
    failed = [r for r in rows if not r["found"]]
    if failed:
        parts += ["", "No path returned: " + "; ".join(
            f"{r['system']} {r['scenario']}/{r['problem']:04d} ({r['status']}"
            + (f": {_first_clause(r['message'])}" if r["message"] else "") + ")" for r in failed[:20])
            + (f"; and {len(failed) - 20} more" if len(failed) > 20 else "") + "."]
    if left_out:
        parts += ["", "Left out here: " + "; ".join(f"{k} ({v})" for k, v in left_out.items()) + "."]
    parts += ["", VAMP_PUBLISHED, ""]
    return "\n".join(parts)


def _first_clause(message: str, limit: int = 160) -> str:
    """The start of a failure message, up to its first ';' (and at most ``limit`` characters)."""
    text = message.split("; ")[0].strip().rstrip(".")
    return text if len(text) <= limit else text[:limit - 1].rstrip() + "…"


def plot(rows: Sequence[dict], path: str | Path, title: str = "") -> bool:
    """Wall-time distributions per system (log scale), one colour per scenario; False without matplotlib."""
    try:
        import matplotlib
    except ImportError:
        return False
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    systems = list(dict.fromkeys(r["system"] for r in rows))
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    colours = dict(zip(scenarios, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(systems) + 2), 5))
    data = [[r["time_ms"] for r in rows if r["system"] == s] for s in systems]
    ax.boxplot(data, whis=(5, 95), showfliers=False)
    ax.set_xticks(range(1, len(systems) + 1), systems)
    jitter = np.random.default_rng(0)
    for k, system in enumerate(systems, 1):
        sel = [r for r in rows if r["system"] == system]
        x = k + jitter.uniform(-0.2, 0.2, len(sel))
        ax.scatter(x, [r["time_ms"] for r in sel], s=14, alpha=0.8, c=[colours[r["scenario"]] for r in sel])
        bad = [j for j, r in enumerate(sel) if not r["valid"]]
        ax.scatter(x[bad], [sel[j]["time_ms"] for j in bad], s=50, marker="x", color="black", linewidths=1.2)
    for scenario in scenarios:
        ax.scatter([], [], s=14, color=colours[scenario], label=scenario)
    if any(not r["valid"] for r in rows):
        ax.scatter([], [], s=50, marker="x", color="black", label="no valid path (none, or refused by the exact check)")
    ax.set_yscale("log")
    ax.set_ylabel("wall time per problem (ms, log scale)")
    ax.grid(True, which="both", axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title or "MotionBenchMaker, Panda: wall time per problem (box: 5-95%)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


def write_outputs(rows: Sequence[dict], out_dir: str | Path, left_out: Mapping[str, str] | None = None,
                  stem: str = "mbm", title: str = "") -> dict[str, Path]:
    """``<stem>.csv``, ``<stem>.md`` and (with matplotlib) ``<stem>_times.png`` in ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"csv": out / f"{stem}.csv", "md": out / f"{stem}.md"}
    write_csv(rows, paths["csv"], columns(rows) or ["system", "scenario", "problem"])
    paths["md"].write_text(markdown(rows, left_out, title))
    if rows and plot(rows, out / f"{stem}_times.png"):
        paths["png"] = out / f"{stem}_times.png"
    return paths
