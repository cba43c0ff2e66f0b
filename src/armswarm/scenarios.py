"""Named scenes: the seed paper's three environments, and the names the CLI accepts."""

from __future__ import annotations

from pathlib import Path

from .errors import InvalidInputError, UnknownChoiceError
from .scene import Box, Prism, Scene

# The seed paper, sect. 7: obstacle vertices in the arm's plane (units of the paper's arm).
PAPER_OBSTACLE_1 = ((-10.0, 8.0), (-10.0, 16.0), (11.0, 16.0), (11.0, 8.0))
PAPER_OBSTACLE_2 = ((28.0, 15.0), (28.0, 35.0), (38.0, 35.0), (38.0, 15.0))
PAPER_GOAL = (22.0, 22.0)


def paper_scene(n_obstacles: int) -> Scene:
    """The seed paper's scene with 0 (free space), 1 or 2 rectangular obstacles."""
    if n_obstacles not in (0, 1, 2):
        raise InvalidInputError(f"the paper has scenes with 0, 1 or 2 obstacles, not {n_obstacles!r}")
    obstacles = [Prism(PAPER_OBSTACLE_1, name="obstacle1"), Prism(PAPER_OBSTACLE_2, name="obstacle2")]
    return Scene(tuple(obstacles[:n_obstacles]), name=f"paper-{n_obstacles}")


def shelf_scene() -> Scene:
    """A table with a two-compartment shelf in front of a Panda-sized arm (metres, base at the origin).

    The table top is 5 mm below the base, so the arm's base link (whose mesh reaches z = -3e-5)
    stands clear of it; the shelf's side walls, middle board and top are 2 cm thick.
    """
    return Scene((
        Box((1.2, 1.6, 0.04), (0.5, 0.0, -0.025), name="table"),
        Box((0.35, 0.02, 0.8), (0.65, 0.31, 0.395), name="shelf-left"),
        Box((0.35, 0.02, 0.8), (0.65, -0.31, 0.395), name="shelf-right"),
        Box((0.35, 0.64, 0.02), (0.65, 0.0, 0.4), name="shelf-board"),
        Box((0.35, 0.64, 0.02), (0.65, 0.0, 0.805), name="shelf-top"),
        Box((0.02, 0.64, 0.8), (0.835, 0.0, 0.395), name="shelf-back"),
    ), name="shelf")


def _clutter(family: str) -> Scene:
    """A clutter family's canonical scene, with its target region (armswarm.clutter; imported lazily)."""
    from .clutter import clutter_scene

    return clutter_scene(family)


NAMED_SCENES = {"paper-0": lambda: paper_scene(0), "paper-1": lambda: paper_scene(1),
                "paper-2": lambda: paper_scene(2), "free": lambda: Scene(name="free"),
                # shelf_scene() plus the clutter benchmark's target region (the same obstacles)
                "shelf": lambda: _clutter("shelf"),
                "enclosure": lambda: _clutter("enclosure"), "poles": lambda: _clutter("poles"),
                "bin": lambda: _clutter("bin"), "slot": lambda: _clutter("slot")}


def scene_names() -> list[str]:
    return sorted(NAMED_SCENES)


def load_scene(name_or_path: str | Path) -> Scene:
    """A named scene (``paper-0``, ``paper-1``, ``paper-2``, ``free``, ``shelf``, the clutter families
    ``enclosure``, ``poles``, ``bin``, ``slot``) or a TOML/JSON scene file."""
    key = str(name_or_path)
    if key in NAMED_SCENES:
        return NAMED_SCENES[key]()
    path = Path(key)
    if path.suffix.lower() in (".toml", ".json"):
        return Scene.from_file(path)
    raise UnknownChoiceError("scene", key, [*scene_names(), "<file>.toml", "<file>.json"])
