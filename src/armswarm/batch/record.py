"""The run record: what a batch's rows answer (robot, scene, seed, settings), kept beside the output as
``<out>.meta.json`` so that ``resume`` can refuse rows solved for another problem."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import OutputError
from ..robot import Robot
from ..scene import Scene
from ..settings import PlanSettings

__all__ = ["RECORD_FORMAT", "record_differences", "record_path", "run_record", "write_record"]

#: The format tag of a batch's record of what its rows answer (``<out>.meta.json``).
RECORD_FORMAT = "armswarm-batch/1"


def record_path(out: str | os.PathLike) -> Path:
    """Where a batch keeps the record of the problem ``out``'s rows answer: ``<out>.meta.json``."""
    out = Path(out)
    return out.with_name(out.name + ".meta.json")


def _sha256(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def run_record(robot: Robot, scene: Scene, settings: PlanSettings, seed: int,
               start: np.ndarray | None = None) -> dict[str, Any]:
    """What every row of a batch depends on besides its goal, as plain JSON values (as read back).

    The robot (name, tip, joints, a digest of its URDF and of its self-collision pairs), the scene (name
    and a digest of its obstacles), the batch seed, the start configuration (only when one was given)
    and every plan setting.
    """
    obstacles = json.dumps([ob.to_dict() for ob in scene.obstacles], sort_keys=True, default=str)
    record = {
        "format": RECORD_FORMAT,
        "robot": {"name": robot.name, "tip": robot.tip, "nq": robot.nq, "urdf_sha256": _sha256(robot.urdf_text),
                  "self_pairs_sha256": _sha256(json.dumps(robot.self_collision_pairs))},
        "scene": {"name": scene.name, "obstacles": len(scene.obstacles), "obstacles_sha256": _sha256(obstacles)},
        "seed": seed,
        "settings": settings.to_dict(),
    }
    if start is not None:  # only when given: the records of batches run before --start existed still match
        record["start"] = [float(v) for v in start]
    return json.loads(json.dumps(record, default=str))


def _describe(part: str, value: Any) -> str:
    if not isinstance(value, dict):
        return repr(value)
    if part == "robot":
        return f"{value.get('name')!r} (tip {value.get('tip')!r}, {value.get('nq')} joints)"
    return f"{value.get('name')!r} ({value.get('obstacles')} obstacles)"


def record_differences(stored: Any, now: dict[str, Any]) -> list[str]:
    """What differs between a stored run record and this run's, one phrase each ("seed: 0 in the file, 3 now")."""
    if not isinstance(stored, dict) or stored.get("format") != RECORD_FORMAT:
        return ["the record's format"]
    out = []
    for part in ("robot", "scene"):
        old, new = stored.get(part), now[part]
        if old != new:
            was, isnow = _describe(part, old), _describe(part, new)
            detail = f"{was} in the file, {isnow} now" if was != isnow else f"{isnow}, but its content changed"
            out.append(f"{part}: {detail}")
    if stored.get("seed") != now["seed"]:
        out.append(f"seed: {stored.get('seed')!r} in the file, {now['seed']!r} now")
    if stored.get("start") != now.get("start"):
        out.append(f"start: {stored.get('start', 'the default')!r} in the file, {now.get('start', 'the default')!r} "
                   "now")
    old_settings = stored.get("settings") if isinstance(stored.get("settings"), dict) else {}
    for name, value in now["settings"].items():
        old = old_settings.get(name, "(not set)")
        if old != value:
            out.append(f"{name}: {old!r} in the file, {value!r} now")
    return out


def write_record(meta: Path, record: dict[str, Any]) -> None:
    """Write the run record (atomically: a reader sees the old one or the new one)."""
    part = meta.with_name(meta.name + ".part")
    try:
        part.write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
        os.replace(part, meta)
    except OSError as exc:
        part.unlink(missing_ok=True)
        raise OutputError(f"cannot write the batch record {meta} ({exc.strerror or exc})") from None

