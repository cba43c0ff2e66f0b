"""Named robots: URDFs bundled in ``robots/`` and arms from the optional ``example-robot-data`` package.

``load_robot(name_or_path)`` accepts every name in :func:`robot_names` and any ``.urdf`` file, the
one resolution the API and every CLI command share; :func:`robot_catalogue` says for each name
whether it can be loaded here and, when not, why (``pip install armswarm[robots]``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from .errors import RobotModelError, UnknownChoiceError
from .robot import Robot


@dataclass(frozen=True)
class RobotEntry:
    """How to load one named robot: its URDF (and SRDF), tip frame and joints to lock."""

    urdf: str  # bundled: path in armswarm.robots; external: path under example-robot-data/robots
    tip: str | None
    srdf: str | None = None  # in the same place as the URDF
    locked: dict[str, float] = field(default_factory=dict)
    external: bool = False  # True: from example-robot-data (extra "robots")
    note: str = ""


CATALOGUE: dict[str, RobotEntry] = {
    "planar5": RobotEntry("planar5.urdf", "tip", note="the seed paper's 5-DOF planar arm (documented assumptions)"),
    "panda-lite": RobotEntry("panda_lite.urdf", "flange",
                             note="7-DOF Panda kinematics from Franka's published DH table, capsule collision"),
    "kinova": RobotEntry("kinova_gen3.urdf", "flange",
                         note="7-DOF Kinova Gen3 kinematics from Kinova's published DH table, capsule collision "
                              "(example-robot-data has no Gen3)"),
    "mbm-panda": RobotEntry("mbm_panda/panda.urdf", "panda_grasptarget", "mbm_panda/panda.srdf",
                            note="the robowflex Panda of MotionBenchMaker (as VAMP ships it), 7-DOF, OBJ mesh "
                                 "collision, fingers fixed open; SRDF with named state 'ready'"),
    "panda": RobotEntry("panda_description/urdf/panda.urdf", "panda_hand_tcp", "panda_description/srdf/panda.srdf",
                        {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}, True,
                        "Franka Emika Panda, 7-DOF, mesh collision, fingers locked"),
    "ur5": RobotEntry("ur_description/urdf/ur5_robot.urdf", "tool0", "ur_description/srdf/ur5.srdf", {}, True,
                      "Universal Robots UR5, 6-DOF, mesh collision"),
    "xarm7": RobotEntry("xarm_description/urdf/xarm7.urdf", "link_eef", "xarm_description/srdf/xarm7.srdf", {}, True,
                        "UFactory xArm7, 7-DOF, mesh collision"),
    "jaco2": RobotEntry("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector",
                        "kinova_description/srdf/kinova.srdf", {}, True,
                        "Kinova Jaco 2 (j2s6s200), 6-DOF, mesh collision: the Kinova arm example-robot-data ships"),
    "so100": RobotEntry("so_arm_description/urdf/so100.urdf", "gripper", None, {}, True,
                        "SO-100 hobby arm, 5 arm joints + the jaw (left free: Pinocchio cannot lock a joint "
                        "named like a link), mesh collision"),
}


def robot_names() -> list[str]:
    """Every name :func:`load_robot` knows (some need the ``robots`` extra)."""
    return list(CATALOGUE)


def bundled_robots() -> list[str]:
    """Names that ship inside armswarm itself (no extra needed)."""
    return [name for name, entry in CATALOGUE.items() if not entry.external]


def example_robot_data_dir() -> Path | None:
    """The ``example-robot-data`` share folder (holds ``robots/``), or None when the extra is missing.

    Its URDFs name meshes ``package://example-robot-data/robots/...``: pass the folder's parent
    as a ``package_dirs`` entry.
    """
    from importlib import metadata

    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        return None
    path = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data")))
    return path if path.is_dir() else None


def robot_path(name: str) -> Path:
    """Path of a named robot's URDF file (works from a wheel or a source checkout)."""
    entry = _entry(name)
    if not entry.external:
        return _bundled(entry.urdf)
    share = example_robot_data_dir()
    if share is None:
        raise RobotModelError(f"robot {name!r} comes from example-robot-data, which is not installed: "
                              "pip install 'armswarm[robots]'")
    return share / "robots" / entry.urdf


def load_robot(name: str | os.PathLike, **kwargs) -> Robot:
    """Load a named robot, e.g. ``load_robot("planar5")`` (the seed paper's arm) or ``load_robot("panda")``,
    or a URDF file: ``load_robot("arm.urdf", tip=..., package_dirs=[...])``.

    Keyword arguments (``tip``, ``package_dirs``, ``srdf``, ``locked_joints``) override the
    catalogue's choices; a None value is left out (the catalogue's, or the default, stays).

    Raises:
        UnknownChoiceError: neither a known name nor a path ending in ``.urdf`` (the names are listed).
        RobotFileNotFoundError: a ``.urdf`` path that does not exist.
    """
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    key = os.fspath(name)
    if key not in CATALOGUE and Path(key).suffix.lower() == ".urdf":
        return Robot.from_urdf(key, **kwargs)
    entry = _entry(key)
    path = robot_path(name)
    options = {"tip": entry.tip, "locked_joints": entry.locked or None}
    if entry.external:
        share = example_robot_data_dir()
        options["package_dirs"] = [share.parent]
        if entry.srdf and (share / "robots" / entry.srdf).is_file():
            options["srdf"] = share / "robots" / entry.srdf
    elif entry.srdf:
        options["srdf"] = _bundled(entry.srdf)
    if kwargs.get("package_dirs"):
        kwargs["package_dirs"] = [*options.get("package_dirs", []), *kwargs["package_dirs"]]
    options.update(kwargs)
    return Robot.from_urdf(path, **options)


def robot_catalogue() -> list[dict[str, str | bool]]:
    """Each named robot with whether it is available here, and why not."""
    share = example_robot_data_dir()
    rows = []
    for name, entry in CATALOGUE.items():
        if not entry.external:
            available, why = True, "bundled"
        elif share is None:
            available, why = False, "needs example-robot-data: pip install 'armswarm[robots]'"
        elif not (share / "robots" / entry.urdf).is_file():
            available, why = False, f"example-robot-data has no {entry.urdf} (version mismatch?)"
        else:
            available, why = True, "example-robot-data"
        rows.append({"name": name, "available": available, "source": why, "note": entry.note})
    return rows


def _bundled(relative: str) -> Path:
    """A file shipped in ``armswarm.robots`` (a wheel or a source checkout)."""
    return Path(str(resources.files("armswarm.robots").joinpath(relative)))


def _entry(name: str) -> RobotEntry:
    if name not in CATALOGUE:
        raise UnknownChoiceError("robot", name, [*robot_names(), "<file>.urdf"])
    return CATALOGUE[name]
