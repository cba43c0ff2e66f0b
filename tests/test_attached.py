"""Attached objects and allowed contacts, each checked against an independent model: the Panda built
here from its URDF with Pinocchio and coal, the carried box a coal.Box placed by the hand's forward
kinematics (no armswarm collision code)."""

from __future__ import annotations

import base64
import json
import pickle
import re

import coal
import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from independent_panda import Independent, coal_obstacles

import armswarm as aw

HAND_TO_TCP = 0.1034  # panda_hand -> panda_hand_tcp along the hand's z axis (the Panda's URDF)
FINGERS = ("panda_leftfinger", "panda_rightfinger")


def _pose(z: float) -> np.ndarray:
    T = np.eye(4)
    T[2, 3] = z
    return T


@pytest.fixture(scope="module")
def panda():
    return aw.load_robot("panda")


# a box held between the (closed) fingers' tips, from 3 cm above the tool point to 20 cm below it
HANGING = dict(size=(0.06, 0.06, 0.23), z=HAND_TO_TCP + 0.085)


@pytest.fixture(scope="module")
def hanging(panda):
    shape = aw.Box(size=HANGING["size"])
    attached = aw.Attached(shape, "panda_hand", pose=_pose(HANGING["z"]), touch_links=FINGERS, name="box")
    independent = Independent(panda, [("box", coal.Box(*HANGING["size"]), "panda_hand", _pose(HANGING["z"]))])
    return attached, independent


def test_the_box_collides_exactly_where_an_independent_model_says(panda, hanging):
    attached, independent = hanging
    carrying = aw.robot_with(panda, [attached])
    assert aw.robot_with(panda, [attached]) is carrying  # built once
    ball = aw.Sphere(radius=0.08, center=(0.3, 0.0, 0.2), name="ball")  # below the hand of the default state
    obstacles = coal_obstacles([ball])
    rng = np.random.default_rng(3)
    near = panda.named_states["default"] + rng.uniform(-0.4, 0.4, size=(200, panda.nq))
    Q = np.vstack([np.clip(near, panda.lower, panda.upper), rng.uniform(panda.lower, panda.upper, size=(200, panda.nq))])
    world = carrying.collision_world([ball], self_collision=False)
    got = world.in_collision(Q)  # batched: the broad phase
    truth = np.array([bool(independent.touching(q, obstacles)) for q in Q])
    box_only = np.array([independent.touching(q, obstacles) == {("box", "ball")} for q in Q])
    assert box_only.sum() >= 20 and (~truth).sum() >= 100  # the box alone decides some of them
    np.testing.assert_array_equal(got, truth)
    np.testing.assert_array_equal([world.in_collision(q) for q in Q[:40]], truth[:40])  # one at a time: coal pairs
    bare = panda.collision_world([ball], self_collision=False).in_collision(Q)
    assert not bare[box_only].any()
    for q in Q[box_only][:5]:
        assert ("box", "obstacle:ball:0") in world.colliding_pairs(q)
    fast = world.fast
    assert fast is not None and not fast.free(Q[truth]).any()  # the fast model carries the box too
    copy = pickle.loads(pickle.dumps(carrying))  # to worker processes and back: still carrying it
    assert copy.attached == (attached,)
    np.testing.assert_array_equal(copy.collision_world([ball], self_collision=False).in_collision(Q), truth)


def test_a_plan_carrying_the_box_avoids_a_low_shelf_the_bare_arm_passes(panda, hanging):
    attached, independent = hanging
    start = panda.named_states["default"]
    goal = start.copy()
    goal[0] += 1.2  # the tool swings round at the same height, 49 cm above the floor
    shelf = aw.Box(size=(0.2, 0.2, 0.06), center=(0.307 * np.cos(0.6), 0.307 * np.sin(0.6), 0.37), name="shelf")
    obstacles = coal_obstacles([shelf])
    bare = aw.plan(panda, aw.JointGoal(goal), [shelf], start=start, seed=1)
    assert bare.success and len(bare.path) == 2  # the bare arm passes above the shelf in a straight line
    line = start + np.linspace(0, 1, 200)[:, None] * (goal - start)
    assert any(("box", "shelf") in independent.touching(q, obstacles) for q in line)
    plan = aw.plan(panda, aw.JointGoal(goal), [shelf], start=start, seed=1, attached=[attached])
    assert plan.success, plan.message
    assert plan.robot.attached == (attached,)
    np.testing.assert_allclose(plan.path[-1], goal, atol=1e-9)
    dense = [plan.path[k] + s * (plan.path[k + 1] - plan.path[k]) for k in range(len(plan.path) - 1)
             for s in np.linspace(0, 1, 60)]
    for q in [*dense, *plan.trajectory.sample(0.01).q]:  # the path and the timed motion as executed
        assert not independent.touching(q, obstacles)
        assert not independent.object_touches(q, "box") - set(FINGERS) - {"panda_hand"}


def test_the_object_may_touch_its_touch_links_and_no_other_link(panda, hanging):
    attached, independent = hanging
    q0 = np.clip(np.zeros(panda.nq), panda.lower, panda.upper)  # the box swings into the forearm here
    touches = independent.object_touches(q0, "box")
    others = touches - {*FINGERS, "panda_hand"}
    assert set(FINGERS) <= touches and others
    carrying = aw.robot_with(panda, [attached])
    pairs = {(a, b) for a, b in carrying.colliding_pairs(q0) if "box" in (a, b)}
    assert pairs == {(f"{link}_0", "box") for link in others}  # not the fingers: its touch links
    assert carrying.in_collision(q0) and not panda.in_collision(q0)
    more = aw.Attached(aw.Box(size=HANGING["size"]), "panda_hand", pose=_pose(HANGING["z"]),
                       touch_links=(*FINGERS, *others), name="box")
    assert not aw.robot_with(panda, [more]).in_collision(q0)
    default = panda.named_states["default"]
    assert set(FINGERS) <= independent.object_touches(default, "box") <= {*FINGERS, "panda_hand"}
    assert not carrying.in_collision(default)
    # the fingers are fixed to the hand: touching them without listing them can never be free
    with pytest.raises(aw.InvalidInputError, match="panda_leftfinger.*touch_links"):
        aw.robot_with(panda, [aw.Attached(aw.Box(size=HANGING["size"]), "panda_hand", pose=_pose(HANGING["z"]))])


@pytest.fixture(scope="module")
def finger_scene(panda):
    """At the default state: 'target' touches the left finger only, 'other' the left finger too."""
    independent = Independent(panda)
    q = panda.named_states["default"]
    pin.forwardKinematics(independent.model, independent.data, q)
    pin.updateFramePlacements(independent.model, independent.data)
    left = independent.data.oMf[independent.model.getFrameId("panda_leftfinger")]
    point = left.act(np.array([0.0, 0.02, 0.045]))  # on the left finger's outer face, near its tip
    target = aw.Sphere(radius=0.01, center=point, name="target")
    other = aw.Sphere(radius=0.01, center=point + np.array([0.0, 0.0, 0.015]), name="other")
    return q, independent, target, other


def test_allowed_contacts_let_a_finger_touch_a_named_obstacle_and_nothing_else(panda, finger_scene):
    q, independent, target, other = finger_scene
    assert independent.touching(q, coal_obstacles([target])) == {("panda_leftfinger", "target")}
    assert ("panda_leftfinger", "other") in independent.touching(q, coal_obstacles([other]))
    Q = np.repeat(q[None], 8, axis=0)  # a batch: the broad phase must leave the pair out too
    allowed = [("panda_leftfinger", "target")]
    assert panda.in_collision(q, [target])
    world = panda.collision_world([target], allowed_contacts=allowed)
    assert world.fast is None and not world.in_collision(q) and not world.in_collision(Q).any()
    assert world.colliding_pairs(q) == [] and world.clearance(q) > 0 and world.with_margin(1e-4).fast is None
    # the same obstacle against another link, and another obstacle against the same finger, still collide
    assert panda.collision_world([target], allowed_contacts=[("panda_rightfinger", "target")]).in_collision(q)
    both = panda.collision_world([target, other], allowed_contacts=allowed)
    assert both.in_collision(Q).all()
    assert {b for _, b in both.colliding_pairs(q)} == {"obstacle:other:0"}


def test_a_plan_with_allowed_contacts_runs_on_coal_and_says_so(panda, finger_scene):
    q, independent, target, other = finger_scene
    goal = q.copy()
    goal[6] -= 0.3  # turn the hand about its axis: the finger slides along the target
    plan = aw.plan(panda, aw.JointGoal(goal), [target], start=q, seed=0,
                   allowed_contacts=[("panda_leftfinger", "target")])
    assert plan.success, plan.message
    assert "allowed contacts panda_leftfinger with target" in plan.message and "fast model" in plan.message
    assert not plan.path_info.fast
    obstacles = coal_obstacles([target])
    for k in range(len(plan.path) - 1):
        for s in np.linspace(0, 1, 50):
            assert independent.touching(plan.path[k] + s * (plan.path[k + 1] - plan.path[k]), obstacles) \
                <= {("panda_leftfinger", "target")}


def test_bad_names_are_refused(panda, hanging):
    attached, _ = hanging
    box = aw.Box(size=(0.05, 0.05, 0.05), name="box")
    with pytest.raises(aw.InvalidInputError, match="'panda_palm' is not a link of 'panda'.*panda_hand"):
        aw.robot_with(panda, [aw.Attached(box, "panda_palm")])
    with pytest.raises(aw.InvalidInputError, match="touch link 'finger' is not a link"):
        aw.robot_with(panda, [aw.Attached(box, "panda_hand", touch_links=["finger"])])
    with pytest.raises(aw.InvalidInputError, match="already taken"):
        aw.robot_with(panda, [aw.Attached(box, "panda_hand", name="panda_link3")])
    with pytest.raises(aw.InvalidInputError, match="obstacle shape"):
        aw.Attached("box", "panda_hand")
    with pytest.raises(aw.InvalidInputError, match="rigid transform"):
        aw.Attached(box, "panda_hand", pose=2 * np.eye(4))
    with pytest.raises(aw.InvalidInputError, match="attached must be"):
        aw.plan(panda, (0.4, 0.0, 0.4), [], attached="box")
    scene = [aw.Sphere(radius=0.05, center=(0.5, 0.5, 0.5), name="ball")]
    with pytest.raises(aw.InvalidInputError, match="'palm' is not a link with collision geometry.*panda_leftfinger"):
        panda.collision_world(scene, allowed_contacts=[("palm", "ball")])
    with pytest.raises(aw.InvalidInputError, match="'table' is not an obstacle of the scene; its obstacles: ball"):
        panda.collision_world(scene, allowed_contacts=[("panda_leftfinger", "table")])
    with pytest.raises(aw.InvalidInputError, match="allowed_contacts must be pairs"):
        panda.collision_world(scene, allowed_contacts=["panda_leftfinger"])
    with pytest.raises(aw.InvalidInputError, match="'box' is not a link"):  # not carried: no such object
        aw.plan(panda, (0.4, 0.0, 0.4), scene, allowed_contacts=[("box", "ball")])
    carrying = aw.robot_with(panda, [attached])
    assert carrying.collision_world(scene, allowed_contacts=[("box", "ball")]).allowed[-1].all()


def test_the_page_draws_the_attached_object_on_its_link(panda, hanging, tmp_path):
    attached, _ = hanging
    start = panda.named_states["default"]
    goal = start.copy()
    goal[0] += 0.3
    plan = aw.plan(panda, aw.JointGoal(goal), [], start=start, seed=0, attached=[attached], path=False)
    plan.save_html(tmp_path / "plan.html")
    page = (tmp_path / "plan.html").read_text()
    match = re.search(r'<script type="application/json" id="armswarm-commands">(.*?)</script>', page, re.S)
    commands = [umsgpack.unpackb(base64.b64decode(b)) for b in json.loads(match.group(1))]
    hand_joint = panda.model.frames[panda.model.getFrameId("panda_hand")].parentJoint
    node = f"j{hand_joint:02d}_{panda.model.names[hand_joint]}/attached_box"
    objects = [c for c in commands if c["type"] == "set_object" and c["path"].endswith(node)]
    assert len(objects) == 1
    placed = [c for c in commands if c["type"] == "set_transform" and c["path"].endswith(node)]
    expected = panda.model.frames[panda.model.getFrameId("panda_hand")].placement.homogeneous @ _pose(HANGING["z"])
    np.testing.assert_allclose(np.array(placed[0]["matrix"]).reshape(4, 4).T, expected, atol=1e-9)


def test_a_robot_keeps_its_last_few_carrying_variants_only():
    from armswarm.attached import CARRYING_CACHE

    panda = aw.load_robot("panda-lite")
    sizes = [0.01 + 0.001 * k for k in range(CARRYING_CACHE + 3)]
    def ball(r):
        return aw.Attached(aw.Sphere(r, name="ball"), "flange", touch_links=["link7"])

    variants = [aw.robot_with(panda, [ball(r)]) for r in sizes]
    assert len(panda.__dict__["_carrying"]) == CARRYING_CACHE
    again = aw.robot_with(panda, [ball(sizes[-1])])
    assert again is variants[-1] and again.attached[0].shape.radius == sizes[-1]


def test_carrying_needs_self_collision_and_contacts_must_be_pairs():
    panda = aw.load_robot("panda-lite")
    ball = aw.Attached(aw.Sphere(0.02, name="ball"), "flange", touch_links=["link7"])
    start = panda.clip(np.zeros(panda.nq))
    with pytest.raises(aw.InvalidInputError, match="self_collision=False with attached objects"):
        aw.plan(panda, aw.JointGoal(start), [], start=start, attached=[ball], self_collision=False)
    wall = aw.Box(size=(0.1, 0.1, 0.1), center=(2, 0, 0), name="wall")
    with pytest.raises(aw.InvalidInputError, match="allowed_contacts must be pairs"):
        aw.plan(panda, aw.JointGoal(start), [wall], start=start, attached=[ball],
                allowed_contacts=frozenset({("ball", "wall", "x")}))


def test_an_attached_pose_is_read_as_a_goal_rotation_is():
    from armswarm.goal import rotation_angle

    R = pin.Quaternion(0.7071, 0.0, 0.7071, 0.0).toRotationMatrix()  # copied with four digits: not exactly unit
    T = np.eye(4)
    T[:3, :3] = R
    pose = np.array(aw.Attached(aw.Sphere(0.02), "flange", pose=T).pose)
    np.testing.assert_allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-12)  # made exactly orthonormal
    assert rotation_angle(R, pose[:3, :3]) < 1e-4
    with pytest.raises(aw.InvalidInputError, match="not a rotation matrix"):
        aw.Attached(aw.Sphere(0.02), "flange", pose=np.diag([1.0, 1.0, -1.0, 1.0]))
