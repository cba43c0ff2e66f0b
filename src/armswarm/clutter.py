"""Cluttered scenes for collision-free IK benchmarks: five families, each with a target region.

Every family is a table (its top 5 mm below the arm's base, like :func:`armswarm.scenarios.shelf_scene`)
with clutter in front of the arm and a :class:`~armswarm.scene.Region` where target tips must lie:

* ``enclosure``: a closed box on a pedestal, open on the side facing the robot (-x); region inside it.
* ``poles``: a row of tall vertical poles (thin boxes) across the arm's way; region behind the row.
* ``bin``: a bin on the table, open from above; region just above its floor.
* ``slot``: a narrow horizontal slot between two boards (the lower one on a cabinet block); region in it.
* ``shelf``: the existing two-compartment ``shelf`` scene; region across both compartments.

``clutter_scene(family)`` is the canonical instance (what ``load_scene(family)`` returns);
``clutter_scene(family, seed)`` a seeded variant whose positions, sizes and gaps are drawn uniformly
within the ranges in :data:`PARAMETERS`, so that no method can be tuned to one geometry. The same seed
gives the same scene.

Scale: the geometry is designed for a Franka Panda (tip ``panda_hand_tcp``) and scales uniformly about
the base with ``reach``: every length (positions, sizes, gaps, the region) is multiplied by
``reach / PANDA_REACH``, where reach is armswarm's ``Robot.reach`` (an upper bound of the length of the
chain from the first joint to the tip). ``clutter_scene(family, reach=robot.reach)`` or
``clutter_scene(family, robot=robot)`` fits the scene to another arm; the bundled Kinova Gen3
(``reach`` 0.927, shoulder at 0.285 m) gets a 0.85 scale, which also matches its shoulder height
(0.285 / 0.333). The table keeps its 4 cm thickness and its top at z = -5 mm whatever the scale.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np

from .errors import UnknownChoiceError
from .scene import Box, Region, Scene

FAMILIES = ("enclosure", "poles", "bin", "slot", "shelf")

#: ``load_robot("panda").reach`` (tip ``panda_hand_tcp``): the reach the families are drawn for.
PANDA_REACH = 1.0896623327153458

TABLE_TOP = -0.005  # the table's top face, 5 mm below the base (the Panda's base mesh reaches z = -3e-5)

#: Per family, each parameter's (canonical value, low, high) in metres at the Panda's scale (counts: integers).
PARAMETERS: dict[str, dict[str, tuple[float, float, float]]] = {
    "enclosure": {
        "x_front": (0.45, 0.40, 0.52),    # the open face
        "y": (0.0, -0.20, 0.20),          # centre of the opening
        "depth": (0.30, 0.26, 0.34),      # inner, along x
        "width": (0.40, 0.34, 0.46),      # inner, along y
        "floor": (0.20, 0.10, 0.32),      # z of the inner floor
        "height": (0.32, 0.28, 0.38),     # inner
        "wall": (0.02, 0.015, 0.03),
    },
    "poles": {
        "x": (0.42, 0.36, 0.48),          # the row's line
        "y": (0.0, -0.08, 0.08),          # the row's centre
        "count": (5, 4, 6),
        "gap": (0.16, 0.13, 0.20),        # free space between neighbouring poles
        "thickness": (0.04, 0.03, 0.05),  # square section
        "height": (1.0, 0.9, 1.1),
    },
    "bin": {
        "x": (0.50, 0.42, 0.58),
        "y": (0.0, -0.20, 0.20),
        "length": (0.36, 0.30, 0.42),     # inner, along x
        "width": (0.46, 0.38, 0.54),      # inner, along y
        "height": (0.22, 0.16, 0.28),     # walls, above the table
        "wall": (0.02, 0.015, 0.03),
    },
    "slot": {
        "x_front": (0.45, 0.40, 0.52),
        "y": (0.0, -0.10, 0.10),
        "depth": (0.40, 0.35, 0.45),
        "width": (0.90, 0.80, 1.00),
        "z_low": (0.30, 0.22, 0.38),      # top face of the lower board
        "gap": (0.16, 0.14, 0.19),        # between the boards
        "board": (0.025, 0.02, 0.03),
    },
    "shelf": {  # canonical values reproduce scenarios.shelf_scene() exactly
        "x": (0.65, 0.60, 0.72),
        "y": (0.0, -0.12, 0.12),
        "depth": (0.35, 0.30, 0.38),
        "half_width": (0.31, 0.27, 0.35),  # from the centre to the side walls' centres
        "board_z": (0.40, 0.33, 0.47),
        "height": (0.80, 0.75, 0.85),
    },
}


def family_parameters(family: str, seed: int | None = None) -> dict[str, float]:
    """The family's canonical parameters (``seed=None``) or a seeded variant's, at the Panda's scale."""
    spec = _spec(family)
    if seed is None:
        return {k: v[0] for k, v in spec.items()}
    rng = np.random.default_rng([int(seed), zlib.crc32(family.encode())])
    out = {}
    for key, (canon, lo, hi) in spec.items():
        out[key] = int(rng.integers(lo, hi + 1)) if isinstance(canon, int) else float(rng.uniform(lo, hi))
    return out


def clutter_scene(family: str, seed: int | None = None, *, reach: float | None = None, robot=None) -> Scene:
    """A family's canonical scene (``seed=None``) or its seeded variant, scaled to ``reach`` (or ``robot.reach``)."""
    if reach is None:
        reach = PANDA_REACH if robot is None else float(robot.reach)
    scale = float(reach) / PANDA_REACH
    p = family_parameters(family, seed)
    boxes, region = _BUILDERS[family](p)
    name = family + ("" if seed is None else f"-v{int(seed)}") + ("" if abs(scale - 1) < 1e-9 else f"-x{scale:.3f}")
    return Scene((_table(scale), *(_scaled(b, scale) for b in boxes)), name=name,
                 region=Region(_tidy(scale * np.array(region[0])), _tidy(scale * np.array(region[1]))))


def _spec(family: str) -> dict[str, tuple[float, float, float]]:
    if family not in PARAMETERS:
        raise UnknownChoiceError("clutter family", family, FAMILIES)
    return PARAMETERS[family]


def _tidy(values) -> tuple[float, ...]:
    """Rounded to 1e-12 m, so that scene files read 0.04, not 0.040000000000000036."""
    return tuple(float(v) for v in np.round(np.asarray(values, dtype=float), 12))


def _table(scale: float) -> Box:
    return Box(_tidy((1.2 * scale, 1.6 * scale, 0.04)), _tidy((0.5 * scale, 0.0, TABLE_TOP - 0.02)), name="table")


def _scaled(box: Box, scale: float) -> Box:
    return Box(_tidy(scale * np.array(box.size)), _tidy(scale * np.array(box.center)), name=box.name)


def _region_from_bounds(lo, hi) -> tuple[tuple[float, ...], tuple[float, ...]]:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return tuple(0.5 * (lo + hi)), tuple(hi - lo)


def _slab(name: str, lo, hi) -> Box:
    """A box from its lower and upper corners."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return Box(tuple(hi - lo), tuple(0.5 * (lo + hi)), name=name)


Built = tuple[list[Box], tuple[tuple[float, ...], tuple[float, ...]]]


def _enclosure(p: dict[str, float]) -> Built:
    x0, y, d, w, f, h, t = (p[k] for k in ("x_front", "y", "depth", "width", "floor", "height", "wall"))
    x1 = x0 + d  # inner back face
    ylo, yhi = y - w / 2, y + w / 2
    boxes = [
        _slab("enclosure-floor", (x0, ylo - t, f - t), (x1 + t, yhi + t, f)),
        _slab("enclosure-top", (x0, ylo - t, f + h), (x1 + t, yhi + t, f + h + t)),
        _slab("enclosure-left", (x0, yhi, f), (x1 + t, yhi + t, f + h)),
        _slab("enclosure-right", (x0, ylo - t, f), (x1 + t, ylo, f + h)),
        _slab("enclosure-back", (x1, ylo, f), (x1 + t, yhi, f + h)),
        _slab("enclosure-pedestal", (x0 + 0.2 * d, ylo + 0.2 * w, TABLE_TOP), (x1 - 0.2 * d, yhi - 0.2 * w, f - t)),
    ]
    region = _region_from_bounds((x0 + 0.06, ylo + 0.08, f + 0.07), (x1 - 0.06, yhi - 0.08, f + h - 0.07))
    return boxes, region


def _poles(p: dict[str, float]) -> Built:
    x, y, n, gap, t, h = (p[k] for k in ("x", "y", "count", "gap", "thickness", "height"))
    pitch = gap + t
    boxes = [_slab(f"pole{k}", (x - t / 2, y + (k - (n - 1) / 2) * pitch - t / 2, TABLE_TOP),
                   (x + t / 2, y + (k - (n - 1) / 2) * pitch + t / 2, TABLE_TOP + h)) for k in range(int(n))]
    region = _region_from_bounds((x + t / 2 + 0.08, y - 0.25, 0.10), (x + t / 2 + 0.28, y + 0.25, 0.55))
    return boxes, region


def _bin(p: dict[str, float]) -> Built:
    x, y, ln, w, h, t = (p[k] for k in ("x", "y", "length", "width", "height", "wall"))
    xlo, xhi, ylo, yhi = x - ln / 2, x + ln / 2, y - w / 2, y + w / 2
    floor = TABLE_TOP + t
    boxes = [
        _slab("bin-floor", (xlo - t, ylo - t, TABLE_TOP), (xhi + t, yhi + t, floor)),
        _slab("bin-near", (xlo - t, ylo - t, floor), (xlo, yhi + t, TABLE_TOP + h)),
        _slab("bin-far", (xhi, ylo - t, floor), (xhi + t, yhi + t, TABLE_TOP + h)),
        _slab("bin-left", (xlo, yhi, floor), (xhi, yhi + t, TABLE_TOP + h)),
        _slab("bin-right", (xlo, ylo - t, floor), (xhi, ylo, TABLE_TOP + h)),
    ]
    region = _region_from_bounds((xlo + 0.07, ylo + 0.07, floor + 0.03), (xhi - 0.07, yhi - 0.07, floor + 0.12))
    return boxes, region


def _slot(p: dict[str, float]) -> Built:
    x0, y, d, w, z0, gap, t = (p[k] for k in ("x_front", "y", "depth", "width", "z_low", "gap", "board"))
    ylo, yhi = y - w / 2, y + w / 2
    boxes = [
        _slab("slot-cabinet", (x0, ylo, TABLE_TOP), (x0 + d, yhi, z0 - t)),
        _slab("slot-lower", (x0, ylo, z0 - t), (x0 + d, yhi, z0)),
        _slab("slot-upper", (x0, ylo, z0 + gap), (x0 + d, yhi, z0 + gap + t)),
    ]
    region = _region_from_bounds((x0 + 0.06, y - 0.25, z0 + 0.045), (x0 + 0.24, y + 0.25, z0 + gap - 0.045))
    return boxes, region


def _shelf(p: dict[str, float]) -> Built:
    x, y, d, hw, zb, h = (p[k] for k in ("x", "y", "depth", "half_width", "board_z", "height"))
    boxes = [
        Box((d, 0.02, h), (x, y + hw, h / 2 + TABLE_TOP), name="shelf-left"),
        Box((d, 0.02, h), (x, y - hw, h / 2 + TABLE_TOP), name="shelf-right"),
        Box((d, 2 * hw + 0.02, 0.02), (x, y, zb), name="shelf-board"),
        Box((d, 2 * hw + 0.02, 0.02), (x, y, h - TABLE_TOP), name="shelf-top"),
        Box((0.02, 2 * hw + 0.02, h), (x + d / 2 + 0.01, y, h / 2 + TABLE_TOP), name="shelf-back"),
    ]
    region = _region_from_bounds((x - d / 2 + 0.05, y - hw + 0.08, 0.06), (x + d / 2 - 0.06, y + hw - 0.08, h - 0.08))
    return boxes, region


_BUILDERS: dict[str, Callable[[dict[str, float]], Built]] = {
    "enclosure": _enclosure, "poles": _poles, "bin": _bin, "slot": _slot, "shelf": _shelf}


def write_canonical_scenes(folder, families=FAMILIES) -> list:
    """Write each family's canonical scene to ``folder/<family>.toml`` (the files in ``examples/scenes``).

    A leading comment block already in a file (``shelf.toml`` documents the format) is kept.
    """
    from pathlib import Path

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for family in families:
        path = folder / f"{family}.toml"
        header = []
        if path.is_file():
            for line in path.read_text().splitlines():
                if not line.startswith("#"):
                    break
                header.append(line)
        if not header:
            header = [f"# The clutter family {family!r}: armswarm.clutter.clutter_scene({family!r}), the canonical",
                      f"# instance load_scene({family!r}) returns. [region] is where target tips lie (metres).",
                      "# Written by armswarm.clutter.write_canonical_scenes; scene file format: see shelf.toml."]
        scene = clutter_scene(family)
        scene.to_file(path)
        path.write_text("\n".join(header) + "\n" + path.read_text())
        written.append(path)
    return written
