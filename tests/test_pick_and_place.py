"""The pick-and-place example, every phase re-checked by an independent Pinocchio + coal model, the box included."""

from __future__ import annotations

import base64
import importlib.util
import json
import re
import sys
from pathlib import Path

import coal
import numpy as np
import pytest
import umsgpack
from independent_panda import Independent, coal_obstacles

import armswarm as aw

EXAMPLE = Path(__file__).parents[1] / "examples" / "pick_and_place.py"
DT_S = 2e-3  # the timed motion re-checked at this step (a Panda joint moves < 5 mrad in it)


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("pick_and_place", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def task(example):
    return example.pick_and_place(seed=0)


def _samples(motion) -> np.ndarray:
    """The timed motion every DT_S, and every waypoint of the path."""
    t = np.arange(0.0, motion.trajectory.duration + DT_S, DT_S).clip(max=motion.trajectory.duration)
    return np.vstack([motion.trajectory.evaluate(t)[0], motion.path])


def test_the_task_succeeds_and_each_phase_starts_where_the_last_ended(task):
    assert task.success and [p.name for p in task.phases] == ["approach", "straight approach", "straight lift",
                                                              "carry", "place", "retreat"]
    for before, after in zip(task.phases, task.phases[1:]):
        np.testing.assert_allclose(after.motion.path[0], before.motion.path[-1], atol=1e-9)
        np.testing.assert_allclose(after.motion.trajectory.evaluate(np.zeros(1))[0][0], before.motion.q, atol=1e-9)


def test_every_phase_is_free_on_an_independent_model_with_the_box_where_it_is(task, example):
    free_hand = Independent(task.robot, fingers=0.04)
    held = task.phases[2].holding
    carrying = Independent(task.robot, [("box", coal.Box(*held.shape.size), held.link, np.array(held.pose))],
                           fingers=0.04)
    fixed = coal_obstacles(task.fixed)
    allowed = {"straight lift": {("box", "table")}, "place": {("box", "shelf_board")}}
    checked = 0
    for phase in task.phases:
        holding = phase.holding is not None
        model = carrying if holding else free_hand
        box_now = task.box_start if phase.name in ("approach", "straight approach") else task.box_end
        obstacles = fixed if holding else {**fixed, **coal_obstacles([box_now])}
        for q in _samples(phase.motion):
            contacts = model.touching(q, obstacles) - allowed.get(phase.name, set())
            assert not contacts, (phase.name, contacts)
            if holding:
                assert model.object_touches(q, "box") <= {"panda_hand", *example.FINGERS}, phase.name
            checked += 1
    assert checked > 1000
    # the allowed contacts were needed: the box stands on the table when lifted and on the board when let go
    assert ("box", "table") in carrying.touching(task.phases[2].motion.path[0], fixed)
    assert ("box", "shelf_board") in carrying.touching(task.phases[4].motion.path[-1], fixed)


def test_the_box_ends_upright_on_the_shelf_board_where_the_hand_put_it(task, example):
    board = example.SHELF[0]
    end = task.box_end
    assert end.center[2] - end.size[2] / 2 == pytest.approx(board.center[2] + board.size[2] / 2, abs=1e-6)
    np.testing.assert_allclose(end.center[:2], example.PLACE_AT, atol=1e-3)
    np.testing.assert_allclose(np.asarray(end.rotation) @ [0, 0, 1], [0, 0, 1], atol=1e-6)


def test_the_straight_phases_keep_the_tool_on_their_lines(task):
    for phase in task.phases:
        if isinstance(phase.motion, aw.CartesianPlan):
            motion = phase.motion
            assert motion.fraction == 1.0 and motion.deviation <= motion.max_deviation
            tips = task.robot.fk(_samples(motion))
            a, b = task.robot.fk(motion.path[0]), task.robot.fk(motion.path[-1])
            if phase.name != "retreat":  # one segment: every tip on the line from a to b
                d = (b - a) / np.linalg.norm(b - a)
                off = (tips - a) - ((tips - a) @ d)[:, None] * d
                assert np.linalg.norm(off, axis=1).max() <= motion.max_deviation + 1e-9, phase.name


def test_one_page_animates_the_whole_task_with_the_box(task, tmp_path):
    import pinocchio as pin

    from armswarm.viz import save_task_html

    page = save_task_html(tmp_path / "task.html", task.robot, task.fixed, task.phases, [task.box_start])
    text = page.read_text()
    assert "straight lift (holding box)" in text
    match = re.search(r'<script type="application/json" id="armswarm-commands">(.*?)</script>', text, re.S)
    commands = [umsgpack.unpackb(base64.b64decode(b)) for b in json.loads(match.group(1))]
    (animation,) = [a for c in commands if c["type"] == "set_animation" for a in c["animations"]
                    if a["path"].endswith("/object_box")]
    tracks = {track["name"]: track["keys"] for track in animation["clip"]["tracks"]}
    first, last = tracks[".position"][0]["value"], tracks[".position"][-1]["value"]
    x, y, z, w = tracks[".quaternion"][-1]["value"]
    R = pin.Quaternion(w, x, y, z).toRotationMatrix()
    assert first == [0.0, 0.0, 0.0]  # drawn where it stands until the hand takes it
    # the page's box ends where the task put it: its drawing moved from the start to the end pose
    np.testing.assert_allclose(R @ np.asarray(task.box_start.center) + last, task.box_end.center, atol=1e-6)
    with pytest.raises(aw.InvalidInputError, match="none of the task's objects"):
        save_task_html(tmp_path / "bad.html", task.robot, task.fixed, task.phases, [])


def test_a_lift_without_its_allowed_contact_is_refused_naming_the_pair(task, example):
    lift = task.phases[2]
    with pytest.raises(aw.InvalidInputError, match="box with obstacle:table"):
        aw.plan_cartesian(task.robot, [lift.motion.poses[-1]], task.fixed, start=lift.motion.path[0],
                          attached=[lift.holding])


def test_executing_a_phase_leaves_its_allowed_contact_out_and_says_the_box_has_no_mass(task):
    lift = task.phases[2].motion
    with pytest.warns(aw.ArmswarmWarning, match="no mass"):
        executed = lift.simulate(clearance_every=25)
    assert executed.completed and not executed.touched and executed.max_tip_error < 1e-3
    with pytest.warns(aw.ArmswarmWarning):
        blind = aw.simulate(lift.robot, lift.trajectory, lift.scene, clearance_every=25)
    assert blind.touched and blind.first_contact_s == 0.0  # the box stands on the table at the start


def test_the_allowed_contacts_touch_but_never_press_in(task):
    held = task.phases[2].holding
    model = Independent(task.robot, [("box", coal.Box(*held.shape.size), held.link, np.array(held.pose))],
                        fingers=0.04)
    fixed = coal_obstacles(task.fixed)
    for k, obstacle in ((2, "table"), (4, "shelf_board")):
        gaps = []
        for q in _samples(task.phases[k].motion):
            _, shape, M = next(p for p in model.placed(q) if p[0] == "box")
            other, N = fixed[obstacle]
            gaps.append(coal.distance(shape, M, other, N, coal.DistanceRequest(), coal.DistanceResult()))
        assert min(gaps) >= -1e-6 and min(gaps) <= 1e-6, (obstacle, min(gaps))  # touching, not pressed in
