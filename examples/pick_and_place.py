"""Pick and place: the Panda takes a box from a table into a shelf, every motion certified, one HTML page.

The phases, each planned from where the last one ended:

1. approach: ``plan()`` to a pose 12 cm above the box, the tool pointing down;
2. straight approach: ``plan_cartesian()`` down until the open fingers are around the box;
3. attach: the box becomes an :class:`armswarm.Attached` of the hand (it may touch the fingers) and
   leaves the scene;
4. straight lift: 12 cm up, the box allowed to touch the table it stands on (and nothing else);
5. carry: ``plan()`` with the box in the hand to a pose above the shelf's board;
6. place: straight down until the box stands on the board (allowed to touch it);
7. detach: the box is an obstacle again, where it was put down;
8. retreat: straight up, then straight out of the shelf.

Every phase's path is proven collision-free with the box where it is (in the hand or in the scene);
``tests/test_pick_and_place.py`` re-checks each with an independent Pinocchio + coal model. The
fingers are locked open (4 cm each): armswarm plans the arm, not the gripper's closing.

Run: ``python examples/pick_and_place.py [--out out/pick_and_place.html]``.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

import armswarm as aw
from armswarm.viz import TaskPhase, save_task_html

FINGERS = ("panda_leftfinger", "panda_rightfinger")
OPEN = {"panda_finger_joint1": 0.04, "panda_finger_joint2": 0.04}
DOWN = np.diag([1.0, -1.0, -1.0])  # the tool pointing down, as in the Panda's default state
TABLE = aw.Box(size=(0.5, 0.8, 0.04), center=(0.5, 0.0, 0.10), name="table")  # its top at z = 0.12 m
BOX = aw.Box(size=(0.04, 0.04, 0.08), center=(0.5, -0.2, 0.16), name="box")  # standing on the table
SHELF = [aw.Box(size=(0.3, 0.4, 0.02), center=(0.1, 0.55, 0.30), name="shelf_board"),  # its top at 0.31 m
         aw.Box(size=(0.3, 0.4, 0.02), center=(0.1, 0.55, 1.00), name="shelf_top"),
         aw.Box(size=(0.3, 0.02, 0.70), center=(0.1, 0.76, 0.65), name="shelf_back")]
GRASP_ABOVE_CENTRE = 0.015  # the tool point this far above the box's centre: the fingers hold its upper half
CLEARANCE_ABOVE = 0.12  # approach from, and lift to, this far above the grasp
PLACE_ABOVE = 0.08  # the carry ends this far above the place pose
PLACE_AT = np.array([0.1, 0.55])  # x, y of the box on the board


@dataclass(frozen=True)
class Task:
    """The task's phases (in order), the robot, the fixed obstacles, the box where it started and ended."""

    robot: aw.Robot
    fixed: aw.Scene
    phases: list[TaskPhase]
    box_start: aw.Box
    box_end: aw.Box

    @property
    def success(self) -> bool:
        return all(phase.motion.success for phase in self.phases)


def _pose(position: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = DOWN, position
    return T


def _raised(T: np.ndarray, dz: float = 0.0, dy: float = 0.0) -> np.ndarray:
    out = T.copy()
    out[2, 3] += dz
    out[1, 3] += dy
    return out


def _link_pose(robot: aw.Robot, q: np.ndarray, link: str) -> np.ndarray:
    """(4, 4) the world pose of ``link`` at ``q``."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, robot.to_pinocchio(q[None])[0])
    return data.oMf[robot.model.getFrameId(link)].homogeneous


def _checked(name: str, motion):
    if not motion.success:
        raise RuntimeError(f"{name}: {motion.message}")
    return motion


def pick_and_place(seed: int = 0) -> Task:
    """Plan the whole task (module docstring); a phase that fails raises with its plan's message."""
    robot = aw.load_robot("panda", locked_joints=OPEN)
    fixed = aw.Scene([TABLE, *SHELF])
    with_box = aw.Scene([TABLE, BOX, *SHELF])
    start = robot.named_states["default"]
    grasp = _pose(np.asarray(BOX.center) + [0, 0, GRASP_ABOVE_CENTRE])
    approach = _checked("approach", aw.plan(robot, _raised(grasp, CLEARANCE_ABOVE), with_box, start=start, seed=seed))
    down = _checked("straight approach", aw.plan_cartesian(robot, [grasp], with_box, start=approach.q))
    box_in_hand = np.linalg.inv(_link_pose(robot, down.q, "panda_hand")) @ _first_placement(BOX)
    held = aw.Attached(aw.Box(size=BOX.size, name="box"), "panda_hand", pose=box_in_hand, touch_links=FINGERS,
                       name="box")
    carrying = {"attached": [held]}
    lift = _checked("straight lift", aw.plan_cartesian(robot, [_raised(grasp, CLEARANCE_ABOVE)], fixed, start=down.q,
                                                       allowed_contacts=[("box", "table")], **carrying))
    place = _pose(np.array([*PLACE_AT, SHELF[0].center[2] + SHELF[0].size[2] / 2 + BOX.size[2] / 2
                            + GRASP_ABOVE_CENTRE]))
    carry = _checked("carry", aw.plan(robot, _raised(place, PLACE_ABOVE), fixed, start=lift.q, seed=seed, **carrying))
    put = _checked("place", aw.plan_cartesian(robot, [place], fixed, start=carry.q,
                                              allowed_contacts=[("box", "shelf_board")], **carrying))
    placed = _link_pose(robot, put.q, "panda_hand") @ held.pose
    box_end = aw.Box(size=BOX.size, center=placed[:3, 3], rotation=placed[:3, :3], name="box")
    up = _raised(place, 0.06)
    retreat = _checked("retreat", aw.plan_cartesian(robot, [up, _raised(up, dy=-0.3)], aw.Scene([*fixed, box_end]),
                                                    start=put.q))
    phases = [TaskPhase("approach", approach), TaskPhase("straight approach", down),
              TaskPhase("straight lift", lift, held), TaskPhase("carry", carry, held), TaskPhase("place", put, held),
              TaskPhase("retreat", retreat)]
    return Task(robot, fixed, phases, BOX, box_end)


def _first_placement(box: aw.Box) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = np.asarray(box.rotation, dtype=float), box.center
    return T


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/pick_and_place.html", help="the HTML page to write")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    task = pick_and_place(args.seed)
    for phase in task.phases:
        print(f"{phase.name:18s} {phase.motion.message}")
    page = save_task_html(Path(args.out), task.robot, task.fixed, task.phases, [task.box_start],
                          title="Panda: a box from the table into the shelf")
    print(f"wrote {page}")


if __name__ == "__main__":
    main()
