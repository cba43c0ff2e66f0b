"""Scene files: TOML or JSON text to the plain table a :class:`~armswarm.scene.Scene` is read from, and back.

A file holds a ``name``, an optional ``[region]`` table and the required list of ``obstacles`` tables
(format: :mod:`armswarm.scene`); :meth:`Scene.from_file <armswarm.scene.Scene.from_file>` and
:meth:`Scene.to_file <armswarm.scene.Scene.to_file>` read and write them through this module.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from . import checks
from .errors import SceneError

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def read_scene_table(path: Path) -> tuple[dict[str, Any], str]:
    """(the file's table, its text): refused when the suffix is neither ``.toml`` nor ``.json``, the text
    does not parse, or it holds something other than a table (an empty file reads as an empty table)."""
    suffix = path.suffix.lower()
    if path.is_file() and suffix not in (".toml", ".json"):
        raise SceneError(f"scene file {path} must end in .toml or .json, not {suffix or '(none)'}")
    text = checks.scene_file_text(path)
    try:  # an empty JSON file reads as an empty TOML one does: a table without obstacles, refused below
        data = tomllib.loads(text) if suffix == ".toml" else json.loads(text) if text.strip() else {}
    except (tomllib.TOMLDecodeError, json.JSONDecodeError) as exc:
        raise SceneError(f"cannot parse scene file {path}: {exc}") from None
    except RecursionError:
        raise SceneError(f"cannot parse scene file {path}: it is nested too deeply") from None
    if not isinstance(data, dict):
        raise SceneError(f"scene file {path} must hold a table with an 'obstacles' list")
    return data, text


def require_obstacles(data: dict[str, Any], text: str, path: Path) -> None:
    """Refuse a file without an ``obstacles`` list: a truncated or misspelt file must not read as free space."""
    if "obstacles" not in data:
        why = "is empty" if not text.strip() else "has no 'obstacles' list"
        raise SceneError(f"scene file {path} {why}; a scene without obstacles says so: obstacles = [] in TOML, "
                         "\"obstacles\": [] in JSON")


def write_scene_file(data: dict[str, Any], path: Path) -> Path:
    """Write a scene's table (``Scene.to_dict``) as ``.toml`` or ``.json``, by the suffix of ``path``."""
    suffix = path.suffix.lower()
    if suffix == ".json":
        path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    elif suffix == ".toml":
        path.write_text(_to_toml(data), encoding="utf-8")
    else:
        raise SceneError(f"scene file {path} must end in .toml or .json, not {suffix or '(none)'}")
    return path


def _toml_value(value: Any) -> str:
    if isinstance(value, str):
        # a JSON string is a TOML basic string, but for its \\uD83D surrogate escapes (TOML wants the
        # characters themselves) and DEL (TOML wants it escaped)
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return repr(float(value)) if isinstance(value, float) else str(value)


def _to_toml(data: dict[str, Any]) -> str:
    lines = [f"name = {_toml_value(data['name'])}", *([] if data["obstacles"] else ["obstacles = []"]), ""]
    if data.get("region") is not None:
        lines.append("[region]")
        lines += [f"{key} = {_toml_value(val)}" for key, val in data["region"].items()]
        lines.append("")
    for ob in data["obstacles"]:
        lines.append("[[obstacles]]")
        lines += [f"{key} = {_toml_value(val)}" for key, val in ob.items()]
        lines.append("")
    return "\n".join(lines)
