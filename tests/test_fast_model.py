"""The fast conservative model (armswarm.fast) against the exact one (coal on the robot's own geometry).

The claim under test: every clearance the fast model reports is a lower bound on the exact distance, so what
it proves free is free. Checked against things built separately: Pinocchio's own kinematics (a model read
from the URDF here), coal's per-pair distances, points drawn inside each collision body, a second robot
loaded from the same URDF for re-checking planned paths densely, and hand-built segments through a box.

The first call of each numba kernel compiles (tens of seconds) unless numba's cache holds it.
"""

import math
import tarfile
import zlib
from pathlib import Path

import coal
import numpy as np
import pinocchio as pin
import pytest
import yaml

import armswarm as aw
from armswarm.clutter import clutter_scene
from armswarm.errors import ArmswarmError
from armswarm.fast import kernels

MBM = Path("/work/shared/mbm")
MBM_URDF, MBM_SRDF = MBM / "panda" / "panda.urdf", MBM / "panda" / "panda.srdf"
ROBOTS = [name for name in aw.robot_names() if name != "mbm-panda"] + ["mbm-panda"]

# a hand-built arm: continuous joints (about y; about an unaligned axis), a prismatic joint on an unaligned axis,
# an unaligned revolute axis,
# rotated joint origins, and every primitive collision shape (box, cylinder, sphere, capsule) plus a mesh
HAND_URDF = """<?xml version="1.0"?>
<robot name="handmade">
  <link name="base"><collision><origin xyz="0 0 0.045"/><geometry><box size="0.2 0.2 0.09"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit lower="-2.5" upper="2.5" effort="1" velocity="1"/></joint>
  <link name="l1"><collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.05" length="0.2"/></geometry></collision></link>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2" rpy="0.3 0 0.2"/>
    <axis xyz="0 1 0"/></joint>
  <link name="l2"><collision><origin xyz="0.1 0 0"/><geometry><sphere radius="0.06"/></geometry></collision></link>
  <joint name="j3" type="prismatic"><parent link="l2"/><child link="l3"/><origin xyz="0.2 0 0"/>
    <axis xyz="0 0.6 0.8"/><limit lower="-0.1" upper="0.15" effort="1" velocity="1"/></joint>
  <link name="l3"><collision><origin xyz="0.08 0 0" rpy="0.2 0.5 -0.3"/><geometry><box size="0.16 0.05 0.04"/></geometry></collision></link>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.16 0 0.02" rpy="0 0.4 0"/>
    <axis xyz="1 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l4">
    <collision name="l4_capsule"><origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <geometry><cylinder radius="0.03" length="0.2"/></geometry></collision>
    <collision_checking><capsule name="l4_capsule"/></collision_checking>
  </link>
  <joint name="j5" type="continuous"><parent link="l4"/><child link="l5"/><origin xyz="0.2 0 0"/><axis xyz="0.6 0 0.8"/></joint>
  <link name="l5"><collision><origin xyz="0.06 0 0" rpy="0.1 0.2 0.3"/><geometry><mesh filename="wedge.obj"/></geometry></collision></link>
  <joint name="jt" type="fixed"><parent link="l5"/><child link="tip"/><origin xyz="0.12 0 0"/></joint>
  <link name="tip"/>
</robot>
"""
# a wedge (a triangular prism, 6 vertices, 8 triangles): a mesh whose hull is itself
WEDGE_OBJ = """v -0.05 -0.04 -0.03
v 0.06 -0.04 -0.03
v -0.05 0.05 -0.03
v -0.05 -0.04 0.03
v 0.06 -0.04 0.03
v -0.05 0.05 0.03
f 1 3 2
f 4 5 6
f 1 2 5
f 1 5 4
f 2 3 6
f 2 6 5
f 3 1 4
f 3 4 6
"""


_HAND_DIR: list[Path] = []
_ROBOTS: dict[str, aw.Robot] = {}  # each robot built once per module


@pytest.fixture(scope="module", autouse=True)
def _hand_robot_files(tmp_path_factory):
    """The hand-built arm's URDF and mesh, written once for this module."""
    folder = tmp_path_factory.mktemp("handmade")
    (folder / "handmade.urdf").write_text(HAND_URDF, encoding="utf-8")
    (folder / "wedge.obj").write_text(WEDGE_OBJ, encoding="utf-8")
    _HAND_DIR[:] = [folder]
    yield
    _ROBOTS.pop("handmade", None)


def _load(name: str) -> aw.Robot:
    """A freshly built robot of that name (skips when it cannot be loaded here)."""
    if name == "handmade":
        return aw.Robot.from_urdf(_HAND_DIR[0] / "handmade.urdf", tip="tip")
    if name == "mbm-panda":
        try:
            return aw.load_robot("mbm-panda")
        except ArmswarmError:
            if not MBM_URDF.is_file():
                pytest.skip("the MotionBenchMaker Panda is not available here")
            return aw.Robot.from_urdf(MBM_URDF, srdf=MBM_SRDF)
    available = {row["name"]: row["available"] for row in aw.robot_catalogue()}
    if not available.get(name):
        pytest.skip(f"robot {name!r} cannot be loaded here")
    return aw.load_robot(name)


def _robot(name: str) -> aw.Robot:
    if name not in _ROBOTS:
        robot = _load(name)
        assert robot.fast_arm is not None, getattr(robot, "fast_arm_unavailable", "")
        _ROBOTS[name] = robot
    return _ROBOTS[name]


@pytest.fixture(params=["handmade", *ROBOTS])
def arm(request) -> aw.Robot:
    return _robot(request.param)


def _random_rotation(rng) -> np.ndarray:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return pin.Quaternion(q[3], q[0], q[1], q[2]).toRotationMatrix()


def _cluttered_scene(robot: aw.Robot) -> aw.Scene:
    """Boxes, cylinders, spheres and capsules (rotated) across the arm's reach; prisms in the plane of a planar
    arm; for a spatial arm, the shelf family scaled to its reach as well."""
    R = robot.reach
    rng = np.random.default_rng(zlib.crc32(robot.name.encode()))
    obstacles = []
    for i in range(10):
        radius, angle = rng.uniform(0.3, 0.85) * R, rng.uniform(-math.pi, math.pi)
        z = 0.0 if robot.is_planar else rng.uniform(0.05, 0.8) * R
        c = (radius * math.cos(angle), radius * math.sin(angle), z)
        s = rng.uniform(0.03, 0.1) * R
        kind = i % 4
        if kind == 0:
            obstacles.append(aw.Box(tuple(rng.uniform(0.5, 2.0, 3) * s), c, rotation=_random_rotation(rng), name=f"box{i}"))
        elif kind == 1:
            obstacles.append(aw.Cylinder(0.6 * s, 3 * s, c, rotation=_random_rotation(rng), name=f"cylinder{i}"))
        elif kind == 2:
            obstacles.append(aw.Sphere(s, c, name=f"sphere{i}"))
        else:
            obstacles.append(aw.Capsule(0.5 * s, 2.5 * s, c, rotation=_random_rotation(rng), name=f"capsule{i}"))
    if robot.is_planar:
        obstacles.append(aw.Prism([(0.5 * R, 0.1 * R), (0.7 * R, 0.15 * R), (0.55 * R, 0.35 * R)], name="triangle"))
        obstacles.append(aw.Prism([(-0.6 * R + 0.08 * R * math.cos(t), -0.3 * R + 0.08 * R * math.sin(t))
                                   for t in np.arange(6) * math.pi / 3], name="hexagon"))
        obstacles.append(aw.Prism([(0.1 * R, -0.7 * R), (0.4 * R, -0.7 * R), (0.4 * R, -0.6 * R), (0.2 * R, -0.6 * R),
                                   (0.2 * R, -0.4 * R), (0.1 * R, -0.4 * R)], name="ell"))  # non-convex: triangles
    else:
        obstacles.extend(clutter_scene("shelf", robot=robot).obstacles)
    return aw.Scene(tuple(obstacles), name="clutter")


def _component_columns(robot: aw.Robot, world) -> list[tuple[int, int, int]]:
    """(column, robot geometry, other geometry) of every collision pair of the exact world: a moving body's
    pairs with the obstacle pieces go to its column, each self pair to its own (in the order of
    fast_arm.pairs); pairs of bodies fixed to the world are no component (column -1)."""
    arm = robot.fast_arm
    body_column = {int(g): i for i, g in enumerate(arm.moving)}
    pair_column = {(int(a), int(b)): len(arm.moving) + k for k, (a, b) in enumerate(arm.pairs)}
    out = []
    for pair in world.geometry.collisionPairs:
        a, b = pair.first, pair.second
        if b >= world.n_robot_geoms:
            out.append((body_column.get(a, -1), a, b))
        else:
            out.append((pair_column.get((a, b), pair_column.get((b, a))), a, b))
    columns = {c for c, _, _ in out}
    # one-to-one with the fast world's components (the bodies alone without self-collision)
    assert None not in columns and columns - {-1} == set(range(world.fast.n_components))
    return out


def _coal_components(robot: aw.Robot, world, Q: np.ndarray, C: np.ndarray) -> np.ndarray:
    """(S, components) coal's exact distance per component (the minimum over its pairs, padding not subtracted),
    computed pair by pair with coal where it can matter: pairs whose geometries' bounding balls and boxes are
    farther apart than the fast value ``C`` (plus the padding) cannot hold a distance below it and are left
    out (+inf), as are components whose fast value is <= 0 (nothing to check)."""
    geometry = world.geometry
    objects = geometry.geometryObjects
    n_robot = world.n_robot_geoms
    balls = []
    for obj in objects[:n_robot]:
        obj.geometry.computeLocalAABB()
        balls.append((np.asarray(obj.geometry.aabb_center, dtype=float), float(obj.geometry.aabb_radius)))
    boxes = world.piece_boxes  # piece p is geometry n_robot + p
    pairs = _component_columns(robot, world)
    data, gdata = robot.model.createData(), pin.GeometryData(geometry)
    request = coal.DistanceRequest()
    out = np.full(C.shape, np.inf)
    n_moving = len(robot.fast_arm.moving)
    for s, q in enumerate(robot.to_pinocchio(Q)):
        pin.updateGeometryPlacements(robot.model, data, geometry, gdata, q)
        placements = gdata.oMg
        centres = [placements[g].act(c) for g, (c, _) in enumerate(balls)]
        for column, a, b in pairs:
            if column < 0 or not C[s, column] > 0:
                continue
            limit = C[s, column] + (world.padding if column < n_moving else 0.0) + 1e-9
            if b >= n_robot:
                lo, hi = boxes[b - n_robot]
                apart = np.linalg.norm(np.maximum(np.maximum(lo - centres[a], centres[a] - hi), 0.0)) - balls[a][1]
            else:
                apart = np.linalg.norm(centres[a] - centres[b]) - balls[a][1] - balls[b][1]
            if apart >= limit:
                continue
            ta, tb = placements[a], placements[b]
            d = coal.distance(objects[a].geometry, coal.Transform3s(ta.rotation, ta.translation), objects[b].geometry,
                              coal.Transform3s(tb.rotation, tb.translation), request, coal.DistanceResult())
            out[s, column] = min(out[s, column], d)
    return out


def _near_contact(robot: aw.Robot, world, rng, pairs: int, steps: int = 10) -> np.ndarray:
    """Configurations on both sides of contact: bisection between free and colliding random ones."""
    Q = rng.uniform(robot.lower, robot.upper, size=(6 * pairs, robot.nq))
    hit = world.in_collision(Q)
    m = min(pairs, int(hit.sum()), int((~hit).sum()))
    a, b = Q[~hit][:m].copy(), Q[hit][:m].copy()
    for _ in range(steps):
        mid = 0.5 * (a + b)
        h = world.in_collision(mid)
        b[h], a[~h] = mid[h], mid[~h]
    return np.concatenate([a, b])


# ----------------------------------------------------------------------------- a. kinematics
def _independent_model(robot: aw.Robot) -> pin.Model:
    """Pinocchio's model read from the URDF here, the robot's locked joints fixed at their values."""
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    locked = [j for j in model.names[1:] if j not in robot.joint_names]
    if locked:
        model = pin.buildReducedModel(model, [model.getJointId(j) for j in locked], pin.neutral(model))
    return model


def _pinocchio_q(model: pin.Model, names: list[str], q: np.ndarray) -> np.ndarray:
    """Joint coordinates (one per joint) -> Pinocchio's configuration: (cos, sin) for a continuous joint."""
    out = np.empty(model.nq)
    for name, value in zip(names, q):
        joint = model.joints[model.getJointId(name)]
        if joint.nq == 2:
            out[joint.idx_q], out[joint.idx_q + 1] = math.cos(value), math.sin(value)
        else:
            out[joint.idx_q] = value
    return out


def test_fast_kinematics_equal_pinocchio(arm):
    model = _independent_model(arm)
    data = model.createData()
    rng = np.random.default_rng(0)
    lo, hi = np.maximum(arm.lower, -2 * math.pi), np.minimum(arm.upper, 2 * math.pi)
    Q = rng.uniform(lo, hi, size=(60, arm.nq))
    T = kernels.joint_placements(Q, arm.fast_arm.arm)
    names = [arm.model.names[j] for j in range(1, arm.model.njoints)]
    assert T.shape == (len(Q), len(names), 3, 4)
    for s, q in enumerate(Q):
        pin.forwardKinematics(model, data, _pinocchio_q(model, arm.joint_names, q))
        for j, name in enumerate(names):
            np.testing.assert_allclose(T[s, j], data.oMi[model.getJointId(name)].homogeneous[:3], atol=1e-12,
                                       err_msg=f"{arm.name} joint {name}")


def test_the_handmade_arm_has_what_it_is_meant_to_test():
    robot = _robot("handmade")
    kinds = {type(o.geometry).__name__ for o in robot.collision_model.geometryObjects}
    assert {"Box", "Cylinder", "Sphere", "Capsule"} <= kinds and any(k.startswith("BVH") for k in kinds)
    assert robot.model.nq == robot.nq + 2  # two continuous joints, (cos, sin) each
    shortnames = {robot.model.joints[j].shortname() for j in range(1, robot.model.njoints)}
    assert any("Prismatic" in n and "Unaligned" in n for n in shortnames)
    assert any("Unaligned" in n and "Revolute" in n and "Unbounded" not in n for n in shortnames)
    assert any("Unaligned" in n and "Unbounded" in n for n in shortnames)  # a continuous joint on an unaligned axis


# ----------------------------------------------------------------------------- b. never free where coal collides
def _check_lower_bounds(robot: aw.Robot, world, Q: np.ndarray, C: np.ndarray | None = None) -> dict:
    """Every fast clearance (``C``, default ``world.fast.clearances(Q)``) <= coal's distance of its component
    (less the padding for body-obstacle ones) where coal's is positive, never positive where coal's is not; and
    coal's collisions are never proven free."""
    arm = robot.fast_arm
    C = world.fast.clearances(Q) if C is None else C
    exact = _coal_components(robot, world, Q, C)
    padded = exact.copy()
    padded[:, : len(arm.moving)] -= world.padding
    positive = exact > 0
    over = positive & (C > padded + 1e-9)
    if over.any():
        s, k = np.argwhere(over)[0]
        pytest.fail(f"{robot.name}: the fast clearance of {arm.component_names[k]} is {C[s, k]!r} but coal's is "
                    f"{padded[s, k]!r} at q = {Q[s].tolist()!r} (padding {world.padding})")
    # where coal finds the component touching (distance <= 0) the fast model must not call it clear
    assert not np.any(~positive & (C > 1e-9)), robot.name
    # coal's collision test declares contact up to its GJK tolerance (1e-6) apart, where its distance (same
    # tolerance) may read 0 although the shapes are apart: the fast model keeps that tolerance too, so what coal
    # calls colliding it never proves free
    hit = world.in_collision(Q)
    free = world.fast.free(Q)
    if np.any(hit & free):
        s = int(np.flatnonzero(hit & free)[0])
        pytest.fail(f"{robot.name}: coal finds {world.colliding_pairs(Q[s])} in contact at q = {Q[s].tolist()!r} but the "
                    f"fast model proves it free (clearances down to {C[s].min()!r}, padding {world.padding})")
    return {"hit": int(hit.sum()), "free": int(free.sum()), "n": len(Q),
            "near": int(np.sum(positive & (C > 0) & (padded < 0.05 * robot.reach)))}


def test_fast_clearances_are_lower_bounds_on_coal(arm):
    scene = _cluttered_scene(arm)
    rng = np.random.default_rng(1)
    world = arm.collision_world(scene)
    assert not world.fast.blocked
    Q = np.concatenate([rng.uniform(arm.lower, arm.upper, size=(150, arm.nq)), _near_contact(arm, world, rng, 60)])
    stats = _check_lower_bounds(arm, world, Q)
    # the sample is meaningful: configurations both colliding and proven free, many close to contact
    assert stats["hit"] >= 30 and stats["free"] >= 50 and stats["near"] >= 20, stats
    padded = arm.collision_world(scene, padding=0.02 * arm.reach)
    Q = np.concatenate([rng.uniform(arm.lower, arm.upper, size=(60, arm.nq)), _near_contact(arm, padded, rng, 30)])
    stats = _check_lower_bounds(arm, padded, Q)
    assert stats["hit"] >= 15 and stats["free"] >= 15, stats


def test_clearances_computed_as_far_as_asked_are_bounded_by_coal(arm):
    """clearances_at computes each component only as far as its need; it may report more than the need where
    that came free (two balls farther apart than it: their distance), never more than coal's distance, and never
    less than the full computation, the need or the GJK threshold (what it was asked, at its cheapest)."""
    world = arm.collision_world(_cluttered_scene(arm))
    fast = world.fast
    rng = np.random.default_rng(7)
    Q = np.ascontiguousarray(np.concatenate([rng.uniform(arm.lower, arm.upper, size=(100, arm.nq)),
                                             _near_contact(arm, world, rng, 40)]))
    full = kernels.clearances(Q, fast.arm, fast.obs, np.inf, fast.padding, np.inf)
    ctx = kernels.context(fast.arm, fast.obs)
    C = np.empty_like(full)
    need = rng.choice([1e-4, 0.01, 0.05, 0.3], size=full.shape) * arm.reach * rng.uniform(0.5, 1.0, size=full.shape)
    for s, q in enumerate(Q):
        kernels.fk(q, fast.arm[0], ctx[0])
        kernels.clearances_at(ctx, fast.arm, fast.obs, need[s], fast.padding, fast.fine, C[s], False)
    apart = full > 0
    floor = np.minimum(np.minimum(full, need), fast.fine)
    assert np.all(C[apart] >= floor[apart] - 1e-6 * arm.reach)
    assert np.all(C[~apart] <= 0)
    assert np.mean(C > 1.5 * need) > 0.1  # the free values beyond the need are there
    stats = _check_lower_bounds(arm, world, Q, C)
    assert stats["hit"] >= 20 and stats["free"] >= 40, stats


def test_without_self_collision_the_bodies_alone_are_bounded():
    for name in ("planar5", "handmade", "panda"):
        robot = _robot(name)
        world = robot.collision_world(_cluttered_scene(robot), self_collision=False)
        assert world.fast.n_components == len(robot.fast_arm.moving) < robot.fast_arm.n_components
        rng = np.random.default_rng(12)
        Q = np.concatenate([rng.uniform(robot.lower, robot.upper, size=(80, robot.nq)),
                            _near_contact(robot, world, rng, 30)])
        stats = _check_lower_bounds(robot, world, Q)
        assert stats["hit"] >= 20 and stats["free"] >= 20, (name, stats)


def test_a_base_in_an_obstacle_blocks_every_configuration():
    """Bodies fixed to the world are no component: the fast world checks them once, exactly."""
    robot = _robot("kinova")
    fixed = robot.fast_arm.fixed
    assert len(fixed) == 1
    base = robot.collision_model.geometryObjects[int(fixed[0])]
    base.geometry.computeLocalAABB()
    centre = base.placement.act(np.asarray(base.geometry.aabb_center))
    scene = aw.Scene((aw.Box((0.02, 0.02, 0.02), tuple(centre), name="in-the-base"),))
    world = robot.collision_world(scene)
    Q = np.random.default_rng(13).uniform(robot.lower, robot.upper, size=(20, robot.nq))
    assert world.in_collision(Q).all()
    assert world.fast.blocked and not world.fast.free(Q).any()
    assert not world.fast.prove(Q[:-1], Q[1:])[0].any()
    assert not world.fast.plan(Q[0], Q[1:2], seed=1).found
    moved = aw.Scene((aw.Box((0.02, 0.02, 0.02), tuple(centre + [0, 0, 2 * robot.reach]), name="far"),))
    assert not robot.collision_world(moved).fast.blocked


def test_the_base_clearance_is_a_lower_bound_on_coal(arm):
    """The bodies fixed to the world (a base) are checked once per world, on their hulls: the distance found
    is at most coal's, and a base that coal finds in contact blocks the world."""
    fixed = [int(g) for g in arm.fast_arm.fixed]
    if not fixed:
        pytest.skip(f"{arm.name} has no geometry fixed to the world")
    objects = arm.collision_model.geometryObjects
    rng = np.random.default_rng(14)
    blocked = apart = 0
    for trial in range(16):
        obj = objects[fixed[trial % len(fixed)]]
        obj.geometry.computeLocalAABB()
        centre = obj.placement.act(np.asarray(obj.geometry.aabb_center))
        radius = float(obj.geometry.aabb_radius)
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        s = rng.uniform(0.1, 0.4) * radius
        where = tuple(centre + u * rng.uniform(0.3, 1.3) * (radius + s))
        ob = [aw.Box((2 * s, s, 1.5 * s), where, rotation=_random_rotation(rng), name="o"), aw.Sphere(s, where, name="o"),
              aw.Cylinder(0.5 * s, 2 * s, where, rotation=_random_rotation(rng), name="o"),
              aw.Capsule(0.5 * s, 2 * s, where, rotation=_random_rotation(rng), name="o")][trial % 4]
        world = arm.collision_world(aw.Scene((ob,)))
        (_, _, piece, placement), = world.pieces
        there = coal.Transform3s(placement.rotation, placement.translation)
        exact, touching = np.inf, False
        for g in fixed:
            here = coal.Transform3s(objects[g].placement.rotation, objects[g].placement.translation)
            exact = min(exact, coal.distance(objects[g].geometry, here, piece, there, coal.DistanceRequest(),
                                             coal.DistanceResult()))
            touching |= coal.collide(objects[g].geometry, here, piece, there, coal.CollisionRequest(),
                                     coal.CollisionResult())
        fast = world.fast
        if exact > 0:
            assert fast.fixed_clearance <= exact + 1e-9, (arm.name, trial, fast.fixed_clearance, exact)
        if touching:
            assert fast.blocked, (arm.name, trial)
            blocked += 1
        elif exact > 1e-6:
            apart += 1
    assert blocked >= 2 and apart >= 2, (blocked, apart)


def test_hull_clearance_is_a_tight_lower_bound_for_capsule_arms():
    """Capsule arms' hulls are their geometry, so GJK run to convergence gives coal's own clearance (up to
    GJK's tolerance) among exact primitive obstacles; never more."""
    for name in ("planar5", "panda-lite", "kinova", "handmade"):
        robot = _robot(name)
        scene = _cluttered_scene(robot)
        world = robot.collision_world(scene)
        Q = np.random.default_rng(2).uniform(robot.lower, robot.upper, size=(150, robot.nq))
        fast, exact = world.fast.hull_clearance(Q), world.clearance(Q)
        positive = exact > 0
        assert positive.sum() >= 30, name
        assert np.all(fast[positive] <= exact[positive] + 1e-9), name
        assert np.all(fast[~positive] <= 1e-9), name
        if name != "handmade":  # (its cylinder link is a 16-sided prism around it: lower, not equal)
            np.testing.assert_allclose(fast[positive], exact[positive], atol=1e-5 * robot.reach, err_msg=name)


def test_the_minimum_clearance_skips_only_components_that_cannot_set_it(arm):
    """min_clearances (branch and bound over the components) is the minimum of every component computed in
    full (GJK to convergence on each), on random configurations and near contact, with and without padding.
    In contact both are negative (GJK measures no depth: its bound there depends on where it started)."""
    rng = np.random.default_rng(5)
    for padding in (0.0, 0.02 * arm.reach):
        world = arm.collision_world(_cluttered_scene(arm), padding=padding)
        fast = world.fast
        Q = np.concatenate([rng.uniform(arm.lower, arm.upper, size=(100, arm.nq)), _near_contact(arm, world, rng, 30)])
        Q = np.ascontiguousarray(Q)
        every = kernels.clearances(Q, fast.arm, fast.obs, np.inf, fast.padding, np.inf).min(axis=1)
        found = fast.moving_clearance(Q)
        apart = every > 0
        # the same within GJK's convergence (24 iterations at most, each from where the last query left it)
        np.testing.assert_allclose(found[apart], every[apart], atol=1e-6 * arm.reach, rtol=1e-3)
        assert np.all(found[~apart] <= 0)
        assert apart.sum() >= 10 and (~apart).sum() >= 10  # both kinds of configuration


def test_gjk_closest_point_of_a_triangle_with_a_repeated_vertex():
    """A triangle with a repeated vertex (GJK can add a point twice below its tolerance) is its segment;
    the edge branches once divided by the zero |ab|^2 before the degenerate case was reached."""
    S = np.zeros((12, 3))
    S[0], S[1], S[2] = (1.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.5, 1.0, 0.0)  # a segment given as a triangle
    kernels._closest_on_triangle(S, 0, 1, 2, 4, 5)
    # the nearest point of the segment (1, 0, 0) - (0.5, 1, 0) to the origin: t = 0.5 / 1.25 = 0.4 along it
    np.testing.assert_allclose(S[4], (0.8, 0.4, 0.0), atol=1e-15)


# ----------------------------------------------------------------------------- c. sphere covers
def _geometry_points(obj, rng) -> np.ndarray:
    """Points of a collision geometry (its surface, extreme points) in its joint's frame: mesh vertices, box
    corners, points on a cylinder's rims, a sphere's and a capsule's surface."""
    shape = obj.geometry
    if isinstance(shape, coal.BVHModelBase):
        local = np.asarray(shape.vertices(), dtype=float).reshape(-1, 3)
    elif isinstance(shape, coal.Box):
        h = np.asarray(shape.halfSide, dtype=float)
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * h
    else:
        u = rng.normal(size=(400, 3))
        u /= np.linalg.norm(u, axis=1)[:, None]
        r = float(shape.radius)
        if isinstance(shape, coal.Cylinder):
            angle = rng.uniform(0, 2 * math.pi, 400)
            z = np.where(np.arange(400) % 2, 1.0, -1.0) * float(shape.halfLength)
            local = np.column_stack([r * np.cos(angle), r * np.sin(angle), z])
        elif isinstance(shape, coal.Capsule):
            local = u * r + np.where(u[:, 2:] > 0, 1.0, -1.0) * [0, 0, float(shape.halfLength)]
        else:
            local = u * r
    return local @ obj.placement.rotation.T + obj.placement.translation


def test_sphere_covers_and_hulls_contain_the_bodies(arm):
    rng = np.random.default_rng(4)
    bodies = arm.fast_arm.bodies
    assert len(bodies) == arm.collision_model.ngeoms
    for g, (body, obj) in enumerate(zip(bodies, arm.collision_model.geometryObjects)):
        V = body.vertices
        scale = max(1.0, float(np.abs(V).max()))
        # points of the rounded hull: its vertices, points on its edges and inside it, pushed out by the rounding
        picks = rng.integers(0, len(V), size=(600, 4))
        weights = rng.dirichlet(np.ones(4), size=600)
        weights[:200, 2:] = 0.0  # segments between two vertices
        weights[:200] /= weights[:200].sum(axis=1)[:, None]
        inside = [V, np.einsum("sk,skd->sd", weights, V[picks])]
        if len(body.normals):  # points on the hull's faces (where a cover is tightest): combinations of a face's vertices
            on = np.abs(V @ body.normals.T - body.offsets) <= 1e-9 * scale
            for f in rng.choice(len(body.normals), size=min(200, len(body.normals)), replace=False):
                corners = V[on[:, f]]
                if len(corners) >= 3:
                    pick = corners[rng.choice(len(corners), size=3, replace=False)]
                    inside.append(rng.dirichlet(np.ones(3), size=3) @ pick)
        inside = np.concatenate(inside)
        if body.rounding > 0:
            u = rng.normal(size=inside.shape)
            u /= np.linalg.norm(u, axis=1)[:, None]
            inside = inside + body.rounding * (1 - 1e-12) * u
        gap = np.linalg.norm(inside[:, None] - body.spheres[None, :, :3], axis=2) - body.spheres[None, :, 3]
        worst = gap.min(axis=1).max()
        assert worst <= 1e-12 * scale, f"{arm.name} {obj.name}: a point of the body is {worst:.3g} outside its spheres"
        ball = arm.fast_arm.arm[1][g]
        center, radius = ball[kernels.BODY_BALL:kernels.BODY_BALL + 3], ball[kernels.BODY_BALL + 3]
        assert np.linalg.norm(inside - center, axis=1).max() <= radius * (1 + 1e-12), obj.name
        # and the body holds the collision geometry itself (in the joint frame, as the body)
        points = _geometry_points(obj, rng)
        gap = np.linalg.norm(points[:, None] - body.spheres[None, :, :3], axis=2) - body.spheres[None, :, 3]
        assert gap.min(axis=1).max() <= 1e-9 * scale, f"{arm.name} {obj.name}: geometry outside the sphere cover"
        if len(body.normals):  # inside the polytope grown by the rounding
            excess = (points @ body.normals.T - body.offsets).max(axis=1) - body.rounding
            assert excess.max() <= 1e-9 * scale, f"{arm.name} {obj.name}: geometry outside the hull by {excess.max():.3g}"
        else:  # a point or a segment, grown by the rounding
            a, b = V[0], V[-1]
            d = b - a
            t = np.clip((points - a) @ d / max(float(d @ d), 1e-300), 0, 1) if len(V) > 1 else np.zeros(len(points))
            dist = np.linalg.norm(points - (a + t[:, None] * d), axis=1)
            assert dist.max() <= body.rounding * (1 + 1e-9) + 1e-12, obj.name


def test_hill_climbing_finds_each_hulls_support(arm):
    """GJK's bound is only valid with the true support point: on a large hull the kernels hill-climb over its
    edges from the last vertex found for that pair; from any start vertex it must reach the maximum over all the vertices."""
    J, B, _, HV, ADJS, ADJ = arm.fast_arm.arm[:6]
    rng = np.random.default_rng(10)
    T = np.zeros((len(J) + 1, 3, 4))
    kernels.fk(rng.uniform(np.maximum(arm.lower, -3), np.minimum(arm.upper, 3)), J, T)
    warm = np.zeros((1, 2), dtype=np.int64)  # one pair's starts: (this body's, its partner's)
    climbed = 0
    for g in range(len(B)):
        h0, h1 = int(B[g, kernels.BODY_H0]), int(B[g, kernels.BODY_H1])
        j = int(B[g, kernels.BODY_JOINT])
        R, p = (np.eye(3), np.zeros(3)) if j < 0 else (T[j, :, :3], T[j, :, 3])
        world_vertices = HV[h0:h1] @ R.T + p
        climbed += h1 - h0 > 16
        for d in rng.normal(size=(60, 3)):
            side = int(rng.integers(2))
            warm[0, side] = rng.integers(h0, h1)
            x = np.array(kernels._body_support(T, B, g, HV, ADJS, ADJ, warm, 0, side, d[0], d[1], d[2]))
            best = (world_vertices @ d).max() + B[g, kernels.BODY_ROUNDING] * np.linalg.norm(d)
            assert x @ d >= best - 1e-12 * max(1.0, abs(best)), (arm.name, g)
    if arm.has_meshes:
        assert climbed  # the climbing branch was used


def test_obstacle_supports_are_the_obstacles_extreme_points(tmp_path):
    """The support point GJK takes from each obstacle kind lies on the obstacle and maximises d . x there,
    against support functions written from the obstacles' own fields (and coal: the point is on the shape)."""
    scene = _obstacle_kinds_scene(tmp_path)
    world = _robot("planar5").collision_world(scene)
    O, PV, PVI, PN, PNI = world.fast.obs
    rng = np.random.default_rng(11)
    probe, request = coal.Sphere(1e-9), coal.DistanceRequest()
    for o, (index, _, shape, placement) in enumerate(world.pieces):
        ob = scene[index]
        c = np.array(ob.center)
        R = np.array(ob.rotation)
        for d in rng.normal(size=(40, 3)):
            local = R.T @ d
            if isinstance(ob, aw.Box):
                h = c @ d + 0.5 * np.abs(local) @ np.array(ob.size)
            elif isinstance(ob, aw.Sphere):
                h = c @ d + ob.radius * np.linalg.norm(d)
            elif isinstance(ob, aw.Cylinder):
                h = c @ d + 0.5 * ob.length * abs(local[2]) + ob.radius * np.hypot(local[0], local[1])
            elif isinstance(ob, aw.Capsule):
                h = c @ d + 0.5 * ob.length * abs(local[2]) + ob.radius * np.linalg.norm(d)
            elif isinstance(ob, aw.Prism):
                corners = [(x, y, z) for x, y in ob.vertices_xy for z in (ob.z_min, ob.z_max)]
                h = (np.array(corners) @ d).max()
            else:  # the octahedron mesh: the vertices coal read (float32 from the file), turned and moved
                vertices = np.asarray(shape.vertices(), dtype=float)
                assert len(vertices) == 6
                h = (vertices @ placement.rotation.T @ d + placement.translation @ d).max()
            x = np.array(kernels._obstacle_support(O, o, PV, PVI, d[0], d[1], d[2]))
            assert x @ d == pytest.approx(h, abs=1e-9), (ob.name, d.tolist())
            on = coal.distance(probe, coal.Transform3s(np.eye(3), x), shape,
                               coal.Transform3s(placement.rotation, placement.translation), request, coal.DistanceResult())
            assert abs(on) <= 1e-6, (ob.name, on)


# ----------------------------------------------------------------------------- d. proven paths are free
def _fresh_copy(robot: aw.Robot) -> aw.Robot:
    """The same robot built again from its URDF and SRDF (its own models, its own collision worlds)."""
    model = pin.buildModelFromUrdf(str(robot.urdf_path))
    locked = {j: 0.0 for j in model.names[1:] if j not in robot.joint_names} or None  # (the Panda's fingers)
    other = aw.Robot.from_urdf(robot.urdf_path, tip=robot.tip, package_dirs=robot.package_dirs,
                               srdf=robot.srdf_path, locked_joints=locked)
    assert other is not robot and other.joint_names == robot.joint_names
    return other


def _dense(path: np.ndarray, step: float = math.radians(0.5)) -> np.ndarray:
    """The path sampled at most ``step`` apart in every joint, its waypoints included."""
    out = [path[:1]]
    for a, b in zip(path[:-1], path[1:]):
        n = max(1, math.ceil(np.abs(b - a).max() / step))
        out.append(a + np.linspace(0, 1, n + 1)[1:, None] * (b - a))
    return np.concatenate(out)


def _free_configurations(robot: aw.Robot, scene: aw.Scene, count: int, seed: int) -> np.ndarray:
    Q = np.random.default_rng(seed).uniform(robot.lower, robot.upper, size=(40 * count, robot.nq))
    Q = Q[~robot.in_collision(Q, scene)]
    assert len(Q) >= count
    return Q[:count]


@pytest.mark.parametrize("name", ["planar5", "panda"])
def test_planned_paths_are_free_on_a_separately_built_exact_model(name):
    robot = _robot(name)
    scene = _cluttered_scene(robot)
    check = _fresh_copy(robot)
    Q = _free_configurations(check, scene, 8, seed=5)
    plans = [aw.plan(robot, aw.JointGoal(Q[2 * i + 1]), scene, start=Q[2 * i], seed=i) for i in range(3)]
    if name == "planar5":  # and a tip goal
        plans.append(aw.plan(robot, robot.fk(Q[7]), scene, start=Q[6], seed=3))
    fast = 0
    for p in plans:
        assert p.success, p.message
        dense = _dense(p.path)
        assert not check.in_collision(dense, scene).any(), f"{name}: a planned path collides ({p.path_info.method})"
        fast += bool(p.path_info.fast)
        if p.path_info.fast:
            assert robot.collision_world(scene).fast.certify(p.path)
    assert fast >= 1


def _free_near_contact(name: str, seed: int) -> tuple:
    """(robot, its cluttered scene, the world, a separately built copy of the robot, the generator, free
    configurations near contact) for the proof tests below."""
    robot = _robot(name)
    scene = _cluttered_scene(robot)
    world = robot.collision_world(scene)
    rng = np.random.default_rng(seed)
    near = _near_contact(robot, world, rng, 60)
    return robot, scene, world, _fresh_copy(robot), rng, near[~robot.in_collision(near, scene)]


@pytest.mark.parametrize("name", ["planar5", "panda", "ur5", "handmade"])
def test_proven_segments_near_obstacles_are_free_on_a_separately_built_model(name):
    """Segments the fast model proves, between free configurations near contact (short ones and long ones),
    sampled densely on a separately built exact model: never a collision."""
    robot, scene, world, check, rng, near = _free_near_contact(name, 12)
    A = near[rng.integers(len(near), size=120)]
    B = np.clip(A + rng.normal(size=A.shape) * rng.choice([0.05, 0.3, 1.0], size=(len(A), 1)),
                robot.lower, robot.upper)
    proven, _ = world.fast.prove(A, B)
    assert proven.sum() >= 20, (name, int(proven.sum()))
    dense = np.concatenate([_dense(np.array([a, b])) for a, b in zip(A[proven], B[proven])])
    assert not check.in_collision(dense, scene).any(), name


@pytest.mark.parametrize("name", ["planar5", "panda", "ur5", "handmade"])
def test_proven_arcs_near_obstacles_are_free_on_a_separately_built_model(name):
    """Constant-acceleration arcs the fast model proves (each piece bounded by the joint speeds at its own ends),
    from free configurations near contact, with joints that turn back on the way: sampled densely on a separately
    built exact model, never a collision."""
    robot, scene, world, check, rng, near = _free_near_contact(name, 13)
    Q0 = near[rng.integers(len(near), size=150)]
    V = rng.normal(size=Q0.shape) * rng.choice([0.05, 0.3, 1.0], size=(len(Q0), 1))
    ACC = -2.0 * V * rng.uniform(0.5, 1.5, size=Q0.shape)  # most joints stop and turn back within the arc
    t = np.linspace(0.0, 1.0, 201)[:, None]
    inside = [np.all((q := q0 + v * t + 0.5 * a * t**2) >= robot.lower) and np.all(q <= robot.upper)
              for q0, v, a in zip(Q0, V, ACC)]
    arcs = np.stack([Q0, V, ACC], axis=1)[inside]
    proven, _ = world.fast.prove_arcs(arcs)
    assert proven.sum() >= 15, (name, int(proven.sum()))
    speed = np.maximum(np.abs(arcs[proven, 1]), np.abs(arcs[proven, 1] + arcs[proven, 2])).max()  # per unit of t
    steps = max(2, int(np.ceil(speed / np.radians(0.25))))  # at most 0.25 degree per joint between samples
    t = np.linspace(0.0, 1.0, steps + 1)[:, None]
    dense = np.concatenate([q0 + v * t + 0.5 * a * t**2 for q0, v, a in arcs[proven]])
    assert not check.in_collision(dense, scene).any(), name


def _segment_arm():
    """planar5 and a box that the straight arm sweeps through when its first joint turns from -1 to 1 rad."""
    robot = _robot("planar5")
    box = aw.Box((4.0, 4.0, 4.0), (30.0, 0.0, 0.0), name="block")
    return robot, aw.Scene((box,)), robot.collision_world(aw.Scene((box,)))


def test_a_segment_through_a_box_is_not_proven_and_a_short_free_one_is():
    robot, scene, world = _segment_arm()
    a, b = np.array([-1.0, 0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0])
    assert not robot.in_collision(np.array([a, b]), scene).any()
    assert robot.in_collision(np.zeros(5), scene)  # the middle of the segment hits the box
    proven, evaluated = world.fast.prove(a, b)
    assert not proven[0] and evaluated >= 2
    near = np.array([-0.95, 0, 0, 0, 0])
    proven, _ = world.fast.prove(a, near)
    assert proven[0]
    assert not robot.in_collision(_dense(np.array([a, near])), scene).any()
    # a batch: the same answers one by one, and a pair of a free and a colliding end is never proven
    proven, _ = world.fast.prove(np.array([a, a, np.zeros(5)]), np.array([b, near, near]))
    assert proven.tolist() == [False, True, False]
    assert world.fast.certify(np.array([a, near])) and not world.fast.certify(np.array([a, b]))


def _joined_trees(start_side: np.ndarray, goal_side: np.ndarray, start_proven: list[bool], fast,
                  goal_proven: list[bool] | None = None) -> tuple:
    """Two hand-built chains that join: the start tree's root ... its newest node, and the goal tree's root ...
    a node at that same configuration; (nodes, parents, clearances, proven, dead, sizes) as rrt_connect keeps them."""
    goal_proven = [True] * len(goal_side) if goal_proven is None else goal_proven
    trees = []
    for side, proven in ((start_side, start_proven), (goal_side, goal_proven)):
        n, room = len(side), 8  # room beyond the nodes, as in rrt_connect (proven there: a wrong index reads True)
        nodes, clear = np.zeros((room, side.shape[1])), np.zeros((room, fast.n_components))
        nodes[:n], clear[:n] = side, fast.clearances(side)
        parents = np.full(room, -1)
        parents[:n] = np.arange(-1, n - 1)
        flags = np.ones(room, dtype=bool)
        flags[:n] = proven
        trees.append((nodes, parents, clear, flags, np.zeros(room, dtype=bool)))
    return (*(tuple(t[k] for t in trees) for k in range(5)), np.array([len(start_side), len(goal_side)]))


def test_a_joined_path_proves_a_tree_edge_only_where_it_keeps_it_and_a_failing_edge_kills_its_subtree():
    """RRT-Connect keeps edges its short proof could not finish (``proven`` False); when the trees join, the
    farthest-visible pass proves such an edge only where no shortcut passes it by: an edge through the box dies
    with everything grown from it; one a shortcut passes by stays unproven and alive."""
    from armswarm.fast import planning

    robot, scene, world = _segment_arm()
    fast = world.fast
    a, b, c = np.array([-1.0, 0, 0, 0, 0]), np.array([1.0, 0, 0, 0, 0]), np.array([1.05, 0, 0, 0, 0])
    assert not robot.in_collision(np.array([a, b, c]), scene).any() and robot.in_collision(np.zeros(5), scene)
    work = kernels.proof_work(fast.arm, fast.obs, fast.max_evals)
    stats = np.zeros(1, dtype=np.int64)
    args = (fast.arm, fast.obs, fast.cap, fast.padding, fast.fine, fast.min_bound, fast.max_evals, work, stats)
    # the start tree a -> b (through the box, unproven), the goal tree c -> b: the path a, b, c needs a -> b
    nodes, parents, clears, proven, dead, sizes = _joined_trees(np.array([a, b]), np.array([c, b]), [True, False],
                                                                fast)
    ok, _, _, length = planning._joined_shortcut(nodes, parents, clears, proven, dead, sizes, 0, 1, 1, *args)
    assert not ok and length == pytest.approx(2.05)
    assert dead[0][:2].tolist() == [False, True] and not dead[1].any() and stats[0] > 0
    assert planning._nearest(nodes[0], dead[0], 2, np.array([1.02, 0, 0, 0, 0])) == 0  # the dead are never extended
    # the same on the goal side, the two trees numbering the joined node differently: the start tree a -> e -> f -> d
    # (near a), the goal tree c -> d (through the box, unproven): the path a, e, f, d, c needs d -> c, the goal
    # tree's edge of its node 1 (node 3 of the start tree)
    e, f, d = np.array([-0.97, 0, 0, 0, 0]), np.array([-0.94, 0, 0, 0, 0]), np.array([-0.9, 0, 0, 0, 0])
    nodes, parents, clears, proven, dead, sizes = _joined_trees(np.array([a, e, f, d]), np.array([c, d]),
                                                                [True] * 4, fast, [True, False])
    ok, _, _, _ = planning._joined_shortcut(nodes, parents, clears, proven, dead, sizes, 1, 1, 3, *args)
    assert not ok and dead[1][:2].tolist() == [False, True] and not dead[0].any()
    # the start tree a -> b (unproven) -> d, d near a: the shortcut a -> d passes b by, so a -> b is never proven
    nodes, parents, clears, proven, dead, sizes = _joined_trees(np.array([a, b, d]), np.array([d, d]),
                                                                [True, False, True], fast)
    ok, path, clearances, _ = planning._joined_shortcut(nodes, parents, clears, proven, dead, sizes, 0, 2, 1, *args)
    assert ok and not dead[0].any() and proven[0][:3].tolist() == [True, False, True]
    np.testing.assert_array_equal(path, [a, d])
    np.testing.assert_array_equal(clearances, fast.clearances(path))  # the nodes' own
    dense = a + np.linspace(0.0, 1.0, 201)[:, None] * (d - a)  # the path kept, checked on the exact geometry
    assert not robot.in_collision(dense, scene).any()


def test_proven_arcs_are_free():
    robot, scene, world = _segment_arm()
    # q(t) = q0 + v t + acc t^2 / 2: from -1 rad, out to -0.3 and back (v = 1.4, acc = -2.8): clear of the box;
    # with v = 2 it passes 0 (the box) and ends at 1
    arcs = np.array([[[-1.0, 0, 0, 0, 0], [1.4, 0, 0, 0, 0], [-2.8, 0, 0, 0, 0]],
                     [[-1.0, 0, 0, 0, 0], [2.0, 0, 0, 0, 0], [0.0, 0, 0, 0, 0]]])
    proven, _ = world.fast.prove_arcs(arcs)
    assert proven.tolist() == [True, False]
    t = np.linspace(0, 1, 400)[:, None]
    samples = arcs[0, 0] + arcs[0, 1] * t + 0.5 * arcs[0, 2] * t**2
    assert not robot.in_collision(samples, scene).any()


# ----------------------------------------------------------------------------- e. determinism
def test_the_same_seed_gives_the_same_fast_path():
    robot = _robot("planar5")
    scene = _cluttered_scene(robot)
    world = robot.collision_world(scene)
    Q = _free_configurations(robot, scene, 40, seed=6)
    # a start and goal the straight segment cannot join: the trees must grow
    for a, b in zip(Q[::2], Q[1::2]):
        if not world.fast.prove(a, b)[0][0] and robot.in_collision(_dense(np.array([a, b])), scene).any():
            break
    else:
        pytest.fail("no pair of free configurations whose straight segment collides")
    first = world.fast.plan(a, b[None], seed=11)
    second = world.fast.plan(a, b[None], seed=11)
    assert first.found and first.iterations > 0
    assert np.array_equal(first.path, second.path) and first.iterations == second.iterations
    np.testing.assert_array_equal(first.path[0], a)
    np.testing.assert_array_equal(first.path[-1], b)
    assert world.fast.certify(first.path)
    assert not _fresh_copy(robot).in_collision(_dense(first.path), scene).any()


def _mbm_problem(scenario: str, index: int):
    if not (MBM / "problems.tar.bz2").is_file():
        pytest.skip("the MotionBenchMaker problems are not available here")
    with tarfile.open(MBM / "problems.tar.bz2") as archive:
        folder = f"problems/{scenario}_panda"
        scene_text = archive.extractfile(f"{folder}/scene{index:04d}.yaml").read().decode()
        request = yaml.safe_load(archive.extractfile(f"{folder}/request{index:04d}.yaml"))
    return yaml.safe_load(scene_text), request


@pytest.mark.parametrize("scenario", ["cage", "bookshelf_small"])
def test_a_motionbenchmaker_problem_is_solved_on_the_fast_model_and_the_path_is_free(scenario):
    robot = _robot("mbm-panda")
    message, request = _mbm_problem(scenario, 1)
    scene = aw.Scene.from_moveit(message)
    state = request["start_state"]["joint_state"]
    start = np.array([dict(zip(state["name"], state["position"]))[j] for j in robot.joint_names])
    goal = dict((c["joint_name"], c["position"]) for c in request["goal_constraints"][0]["joint_constraints"])
    goal = np.array([goal[j] for j in robot.joint_names])
    world = robot.collision_world(scene)
    found = world.fast.plan(start, goal[None], seed=1)
    assert found.found, found.status
    check = aw.Robot.from_urdf(robot.urdf_path, srdf=robot.srdf_path)
    assert not check.in_collision(_dense(found.path), scene).any()


# ----------------------------------------------------------------------------- f. obstacle distances
def _obstacle_kinds_scene(tmp_path, where: float = 1.0, size: float = 1.0) -> aw.Scene:
    """One obstacle of each kind the kernels know (rotated): a box, a cylinder, a sphere, a capsule, a convex
    prism that is no rectangle (a coal Convex: a polytope) and a mesh (its hull: a polytope), about ``where``
    from the origin, their sizes times ``size``."""
    rng = np.random.default_rng(7)
    octahedron = tmp_path / "octahedron.obj"
    octahedron.write_text("v 0.3 0 0\nv -0.3 0 0\nv 0 0.2 0\nv 0 -0.2 0\nv 0 0 0.4\nv 0 0 -0.4\n"
                          "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n", encoding="utf-8")
    w, k = where, size
    quad = np.array([(-0.15, -0.25), (0.25, -0.15), (-0.05, 0.25), (-0.25, 0.05)]) * k + [0.7 * w, 0.7 * w]
    return aw.Scene((
        aw.Box((0.4 * k, 0.2 * k, 0.1 * k), (w, 0.0, 0.2 * w), rotation=_random_rotation(rng), name="box"),
        aw.Cylinder(0.1 * k, 0.5 * k, (0.0, w, 0.3 * w), rotation=_random_rotation(rng), name="cylinder"),
        aw.Sphere(0.15 * k, (-w, 0.0, 0.4 * w), name="sphere"),
        aw.Capsule(0.08 * k, 0.4 * k, (0.0, -w, 0.2 * w), rotation=_random_rotation(rng), name="capsule"),
        aw.Prism(quad.tolist(), z_min=0.1 * w - 0.2 * k, z_max=0.1 * w + 0.3 * k, name="prism"),
        aw.Mesh(str(octahedron), scale=k, center=(-0.7 * w, -0.7 * w, 0.3 * w), rotation=_random_rotation(rng),
                name="octahedron"),
    ))


def test_point_distances_to_obstacles_are_lower_bounds_on_coal(tmp_path):
    scene = _obstacle_kinds_scene(tmp_path)
    world = _robot("planar5").collision_world(scene)  # an arm of reach 50: every piece is kept
    O, PV, PVI, PN, PNI = world.fast.obs
    assert len(O) == len(world.pieces) == 6
    kinds = [int(k) for k in O[:, kernels.OBS_KIND]]
    assert kinds == [kernels.BOX, kernels.CYLINDER, kernels.SPHERE, kernels.CAPSULE, kernels.POLYTOPE,
                     kernels.POLYTOPE]
    rng = np.random.default_rng(8)
    probe = 1e-7
    sphere = coal.Sphere(probe)
    request = coal.DistanceRequest()
    request.gjk_tolerance = 1e-10
    for o, (index, _, shape, placement) in enumerate(world.pieces):
        obstacle, name = scene[index], scene.obstacle_names()[index]
        lo, hi = obstacle.bounds()
        middle, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        centre = placement.translation if kinds[o] != kernels.POLYTOPE else PV[PVI[o]:PVI[o + 1]].mean(axis=0)
        points = np.concatenate([middle + rng.uniform(-1.6, 1.6, size=(250, 3)) * half,
                                 centre + rng.uniform(-0.3, 0.3, size=(30, 3)) * half])
        there = coal.Transform3s(placement.rotation, placement.translation)
        inside = outside = 0
        for p in points:
            ours = kernels.point_distance(p[0], p[1], p[2], O, o, PN, PNI)
            exact = coal.distance(sphere, coal.Transform3s(np.eye(3), p), shape, there, request,
                                  coal.DistanceResult()) + probe
            if isinstance(obstacle, aw.Mesh):  # coal has no inside for a mesh: the octahedron's own inequality
                local = (p - np.array(obstacle.center)) @ np.array(obstacle.rotation)
                within = float(np.abs(local) @ [1 / 0.3, 1 / 0.2, 1 / 0.4]) < 1 - 1e-9
            else:
                within = bool(scene.obstacles_containing(p)) or exact < -1e-6
            if within:
                inside += 1
                assert ours < 0, (name, p.tolist(), ours)
            elif exact > 1e-6:
                outside += 1
                assert ours <= exact + 1e-9, (name, p.tolist(), ours, exact)
                if kinds[o] != kernels.POLYTOPE:  # the primitives' distances are exact
                    assert ours == pytest.approx(exact, abs=1e-6), (name, p.tolist())
        assert inside >= 10 and outside >= 100, (name, inside, outside)


def test_arms_among_every_obstacle_kind_are_bounded_by_coal(tmp_path):
    """The kernels' sphere and GJK levels against each obstacle kind, for an arm with primitive and mesh links
    and a capsule arm, the obstacles within their reach."""
    for name in ("handmade", "panda-lite"):
        robot = _robot(name)
        scene = _obstacle_kinds_scene(tmp_path, where=0.45 * robot.reach, size=0.6 * robot.reach)
        world = robot.collision_world(scene)
        assert len(world.pieces) == 6 and not world.fast.blocked
        rng = np.random.default_rng(9)
        Q = np.concatenate([rng.uniform(robot.lower, robot.upper, size=(150, robot.nq)),
                            _near_contact(robot, world, rng, 60)])
        stats = _check_lower_bounds(robot, world, Q)
        assert stats["hit"] >= 30 and stats["free"] >= 30 and stats["near"] >= 20, (name, stats)
