"""Obstacles and scenes: validation, decomposition, closed-form distances, file round trips."""

import math

import numpy as np
import pytest
from geometry2d import arm_hits_polygons, arm_signed_separation, planar_chain_points, point_in_polygon

import armswarm as aw

L_SHAPE = [(0.0, 5.0), (30.0, 5.0), (30.0, 25.0), (20.0, 25.0), (20.0, 12.0), (0.0, 12.0)]


def test_paper_scenes_hold_exactly_the_seed_obstacles():
    assert len(aw.paper_scene(0)) == 0
    one, two = aw.paper_scene(1), aw.paper_scene(2)
    assert one[0].vertices_xy == ((-10.0, 8.0), (-10.0, 16.0), (11.0, 16.0), (11.0, 8.0))
    assert two[1].vertices_xy == ((28.0, 15.0), (28.0, 35.0), (38.0, 35.0), (38.0, 15.0))
    with pytest.raises(ValueError, match="0, 1 or 2"):
        aw.paper_scene(3)


def test_a_closed_ring_as_the_paper_writes_it_equals_the_open_polygon():
    ring = [(-10, 8), (-10, 16), (11, 16), (11, 8), (-10, 8)]
    assert aw.Prism(ring).vertices_xy == aw.paper_scene(1)[0].vertices_xy


@pytest.mark.parametrize("vertices", [[(0, 0), (1, 1)], [(0, 0), (1, 1), (2, 2)], [(0, 0), (0, 0), (1, 0)],
                                      [(0, 0), (1, float("nan")), (1, 1)]])
def test_degenerate_polygons_are_refused(vertices):
    with pytest.raises(aw.SceneError, match="Prism"):
        aw.Prism(vertices)


def test_self_intersecting_polygon_is_refused():
    with pytest.raises(aw.SceneError, match="self-intersecting"):
        aw.Prism([(0, 0), (10, 10), (10, 0), (0, 5)])


def test_a_non_convex_polygon_is_split_and_collides_exactly_like_the_2d_polygon(rng):
    robot = aw.Robot.planar([10.0] * 5, limits=math.pi / 2)
    prism = aw.Prism(L_SHAPE)
    assert not prism.is_convex and len(prism.convex_parts()) == 4
    Q = rng.uniform(robot.lower, robot.upper, size=(1500, 5))
    ours = robot.in_collision(Q, [prism], self_collision=False)
    parts = prism.convex_parts()
    checked = 0
    for q, hit in zip(Q, ours):
        points = planar_chain_points(q, np.full(5, 10.0))
        if abs(arm_signed_separation(points, parts)) <= 1e-3:
            continue
        assert hit == arm_hits_polygons(points, [L_SHAPE]), q
        checked += 1
    assert checked > 1400 and 0.1 < ours.mean() < 0.9


def test_the_triangles_of_a_split_polygon_cover_it_without_gaps(rng):
    parts = aw.Prism(L_SHAPE).convex_parts()
    points = rng.uniform([0, 5], [30, 25], size=(3000, 2))
    for p in points:
        assert point_in_polygon(p, L_SHAPE) == any(point_in_polygon(p, tri) for tri in parts) or \
            min(abs(p[1] - 12), abs(p[0] - 20)) < 1e-9


def test_sphere_clearance_is_centre_distance_minus_radius():
    robot = aw.Robot.planar([10.0, 10.0], limits=math.pi / 2)
    sphere = aw.Sphere(radius=2.0, center=(15.0, 6.0, 0.0))
    # Straight arm along x: the nearest point of the arm to the centre is (15, 0).
    assert robot.clearance(np.zeros(2), [sphere]) == pytest.approx(6.0 - 2.0, abs=1e-9)
    inside = aw.Sphere(radius=2.0, center=(15.0, 0.5, 0.0))
    assert robot.in_collision(np.zeros(2), [inside])
    assert robot.clearance(np.zeros(2), [inside]) == pytest.approx(0.5 - 2.0, abs=1e-6)


def test_rotated_box_and_capsule_distances_match_hand_computation():
    robot = aw.Robot.planar([10.0, 10.0], limits=math.pi / 2)
    # A cube of edge 2 turned 45 deg about z, centred 5 above the arm: its lowest corner is at 5 - sqrt(2).
    box = aw.Box(size=(2, 2, 2), center=(10.0, 5.0, 0.0), rotation=(0.0, 0.0, math.pi / 4))
    assert robot.clearance(np.zeros(2), [box]) == pytest.approx(5.0 - math.sqrt(2), abs=1e-6)
    # A vertical capsule (axis along z) of radius 1 at (25, 0): 5 beyond the arm's tip, minus the radius.
    capsule = aw.Capsule(radius=1.0, length=4.0, center=(25.0, 0.0, 0.0))
    assert robot.clearance(np.zeros(2), [capsule]) == pytest.approx(4.0, abs=1e-6)


def test_bad_obstacle_fields_are_refused_with_the_field_named():
    with pytest.raises(aw.SceneError, match="Box size"):
        aw.Box(size=(1, -1, 1))
    with pytest.raises(aw.SceneError, match="Sphere radius"):
        aw.Sphere(radius=0)
    with pytest.raises(aw.SceneError, match="rotation"):
        aw.Box(size=(1, 1, 1), rotation=[[1, 0, 0], [0, 2, 0], [0, 0, 1]])
    with pytest.raises(FileNotFoundError, match="nothing.stl"):
        aw.Mesh("nothing.stl")
    with pytest.raises(aw.SceneError, match="a Scene holds obstacles"):
        aw.Scene([(1, 2)])


def _write_cube_stl(path, half):
    corners = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)])
    faces = [(0, 1, 3), (0, 3, 2), (4, 6, 7), (4, 7, 5), (0, 4, 5), (0, 5, 1),
             (2, 3, 7), (2, 7, 6), (0, 2, 6), (0, 6, 4), (1, 5, 7), (1, 7, 3)]
    lines = ["solid cube"]
    for f in faces:
        a, b, c = corners[list(f)]
        n = np.cross(b - a, c - a)
        lines += [f"facet normal {n[0]} {n[1]} {n[2]}", "outer loop"]
        lines += [f"vertex {v[0]} {v[1]} {v[2]}" for v in (a, b, c)]
        lines += ["endloop", "endfacet"]
    lines.append("endsolid cube")
    path.write_text("\n".join(lines) + "\n")


def test_a_mesh_obstacle_collides_like_the_box_it_describes(tmp_path, rng):
    stl = tmp_path / "cube.stl"
    _write_cube_stl(stl, 3.0)
    robot = aw.Robot.planar([10.0] * 3, limits=math.pi / 2)
    mesh = aw.Mesh(str(stl), center=(18.0, 8.0, 0.0))
    box = aw.Box(size=(6, 6, 6), center=(18.0, 8.0, 0.0))
    Q = rng.uniform(robot.lower, robot.upper, size=(800, 3))
    hit_mesh = robot.in_collision(Q, [mesh])
    hit_box = robot.in_collision(Q, [box])
    dist = robot.clearance(Q, [box])
    away = np.abs(dist) > 1e-3
    # A link wholly inside the mesh touches no triangle: the mesh reports it free, the box does not.
    assert np.array_equal(hit_mesh[away & (hit_mesh | (dist > 0))], hit_box[away & (hit_mesh | (dist > 0))])
    assert hit_mesh.mean() > 0.05
    free = ~hit_box
    np.testing.assert_allclose(robot.clearance(Q[free][:50], [mesh]), dist[free][:50], atol=1e-6)


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_scene_files_round_trip(tmp_path, suffix):
    stl = tmp_path / "cube.stl"
    _write_cube_stl(stl, 1.0)
    scene = aw.Scene([
        aw.Prism([(-10, 8), (-10, 16), (11, 16), (11, 8)], name="table"),
        aw.Box(size=(0.2, 0.6, 0.6), center=(0.5, 0.0, 0.3), rotation=(0.1, 0.2, 0.3)),
        aw.Sphere(radius=0.1, center=(0.3, 0.3, 0.5)),
        aw.Capsule(radius=0.05, length=0.4, center=(0, 1, 0)),
        aw.Mesh(str(stl), scale=0.5, center=(1, 1, 1)),
    ], name="mixed")
    path = scene.to_file(tmp_path / f"scene{suffix}")
    loaded = aw.Scene.from_file(path)
    assert loaded.name == "mixed"
    assert len(loaded) == len(scene)
    for a, b in zip(loaded, scene):
        assert type(a) is type(b)
        assert a.to_dict().keys() == b.to_dict().keys()
        for key, value in a.to_dict().items():
            np.testing.assert_allclose(np.asarray(value, dtype=float) if key not in ("type", "name", "path")
                                       else 0, np.asarray(b.to_dict()[key], dtype=float)
                                       if key not in ("type", "name", "path") else 0, atol=1e-12)
        assert a.to_dict().get("path") == b.to_dict().get("path")


def test_the_documented_example_scene_file_loads():
    from pathlib import Path

    scene = aw.Scene.from_file(Path(__file__).parents[1] / "examples" / "scenes" / "shelf.toml")
    assert scene == aw.load_scene("shelf") and scene.name == "shelf"


def test_scene_file_errors_name_the_problem(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.toml"):
        aw.Scene.from_file(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text('[[obstacles]]\ntype = "cone"\n')
    with pytest.raises(aw.UnknownChoiceError, match="cone.*box"):
        aw.Scene.from_file(bad)
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    with pytest.raises(aw.SceneError, match="cannot parse"):
        aw.Scene.from_file(broken)
    wrong = tmp_path / "scene.yaml"
    wrong.write_text("x")
    with pytest.raises(aw.SceneError, match=".toml or .json"):
        aw.Scene.from_file(wrong)


@pytest.mark.parametrize("suffix, text, words", [
    (".toml", "", "is empty"), (".json", "", "is empty"), (".toml", "  \n\n", "is empty"), (".json", " \n", "is empty"),
    (".json", "{}", "has no 'obstacles' list"), (".toml", "# nothing\n", "has no 'obstacles' list"),
    (".toml", 'name = "x"\n', "has no 'obstacles' list"), (".json", '{"name": "x"}', "has no 'obstacles' list"),
])
def test_a_scene_file_without_an_obstacles_list_is_refused_in_both_formats(tmp_path, suffix, text, words):
    """#24: one rule for TOML and JSON (an empty file was free space in TOML and a parse error in JSON)."""
    path = tmp_path / f"s{suffix}"
    path.write_text(text)
    with pytest.raises(aw.SceneError, match=words) as info:
        aw.Scene.from_file(path)
    assert "obstacles = []" in str(info.value)


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_a_scene_without_obstacles_says_so_and_round_trips(tmp_path, suffix):
    path = tmp_path / f"free{suffix}"
    path.write_text('obstacles = []\n' if suffix == ".toml" else '{"obstacles": []}')
    assert aw.Scene.from_file(path) == aw.Scene()
    back = aw.Scene.from_file(aw.Scene(name="free").to_file(tmp_path / f"back{suffix}"))
    assert back == aw.Scene() and back.name == "free"


def test_scenes_are_hashable_values_so_collision_worlds_are_reused(planar5):
    assert aw.paper_scene(2) == aw.paper_scene(2) and hash(aw.paper_scene(2)) == hash(aw.paper_scene(2))
    w1 = planar5.collision_world(aw.paper_scene(2))
    w2 = planar5.collision_world(list(aw.paper_scene(2)))
    assert w1 is not None and w1.scene == w2.scene


def test_a_rotated_rectangle_becomes_a_box_that_collides_like_the_2d_rectangle(rng):
    c, s = math.cos(0.5), math.sin(0.5)
    corners = [(12.0, 3.0), (12.0 + 10 * c, 3.0 + 10 * s), (12.0 + 10 * c - 4 * s, 3.0 + 10 * s + 4 * c),
               (12.0 - 4 * s, 3.0 + 4 * c)]
    prism = aw.Prism(corners)
    assert [type(g).__name__ for g, _ in prism.pieces()] == ["Box"]
    robot = aw.Robot.planar([10.0] * 3, limits=math.pi / 2)
    Q = rng.uniform(robot.lower, robot.upper, size=(1500, 3))
    ours = robot.in_collision(Q, [prism], self_collision=False)
    checked = 0
    for q, hit in zip(Q, ours):
        points = planar_chain_points(q, np.full(3, 10.0))
        if abs(arm_signed_separation(points, [corners])) <= 1e-3:
            continue
        assert hit == arm_hits_polygons(points, [corners]), q
        checked += 1
    assert checked > 1400 and 0.05 < ours.mean() < 0.95


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_scene_files_round_trip_any_text(tmp_path, suffix):
    name = "shelf \U0001f600 \u00e4 \"quoted\" back\\slash tab\t del\x7f"
    scene = aw.Scene((aw.Box((1, 1, 1), (30, 0, 0), name="box \U0001f4e6"),), name=name)
    back = aw.Scene.from_file(scene.to_file(tmp_path / f"s{suffix}"))
    assert back.name == name and back.obstacles[0].name == "box \U0001f4e6" and back == scene


def test_far_boxes_do_not_collide_and_absurd_coordinates_are_refused():
    robot = aw.load_robot("planar5")
    far = aw.Scene((aw.Box((1, 1, 1), (aw.scene.MAX_COORDINATE - 1, 0, 0)),))
    assert not robot.in_collision(np.zeros(5), far)
    with pytest.raises(aw.SceneError, match=r"within \+-1e\+06"):
        aw.Box((1, 1, 1), (1e300, 0, 0))


def test_a_world_at_the_obstacle_limit_is_exact_and_one_more_is_refused():
    from armswarm.collision import MAX_OBSTACLE_PIECES, CollisionWorld

    robot = aw.load_robot("planar5")  # links along +x at q = 0, reach 50
    # a grid of small boxes within reach, below the x axis (clear of the arm along +x and along +y)
    grid = [aw.Box((0.2, 0.2, 0.2), (-20.0 + 0.8 * (i % 50), -40.0 + 0.8 * (i // 50), 0.0))
            for i in range(MAX_OBSTACLE_PIECES - 1)]
    near = aw.Box((1.0, 1.0, 1.0), (45.0, 0.0, 0.0))  # on the last link at q = 0
    world = CollisionWorld(robot, aw.Scene((*grid, near)))
    assert world.n_left_out == 0
    up = np.array([1.5, 0.0, 0.0, 0.0, 0.0])  # the arm along +y, away from both
    assert world.in_collision(np.zeros(5)) and not world.in_collision(up)
    assert world.colliding_pairs(np.zeros(5)) == [("link5_0", f"obstacle:box{MAX_OBSTACLE_PIECES - 1}:0")]
    with pytest.raises(aw.SceneError, match=f"a collision world holds at most {MAX_OBSTACLE_PIECES:,}") as info:
        CollisionWorld(robot, aw.Scene((*grid, near, aw.Sphere(0.1, (-35.0, -20.0, 0.0)))))
    # #24: the radius it prints is the one it names
    radius = robot.workspace_radius
    assert f"within {2 * radius:.4g} of the world origin (twice the arm's workspace radius {radius:.4g}" in str(info.value)


def test_obstacles_beyond_the_arms_reach_are_left_out_and_the_rest_is_exact():
    from armswarm.collision import CollisionWorld

    robot = aw.load_robot("planar5")  # reach 50: no point of the arm is ever farther from the origin
    rng = np.random.default_rng(0)
    far = [aw.Box((1.0, 1.0, 1.0), tuple(rng.uniform(110.0, 900.0, 3) * rng.choice([-1, 1], 3)))
           for _ in range(5000)]  # thousands of boxes beyond twice the reach: the world builds in linear time
    edge = aw.Box((2.0, 2.0, 2.0), (50.5, 0.0, 0.0))  # its near face at 49.5: the stretched arm's tip touches it
    beyond = aw.Box((2.0, 2.0, 2.0), (99.0, 0.0, 0.0))  # out of reach but within twice it: kept for clearances
    world = CollisionWorld(robot, aw.Scene((*far, edge, beyond)))
    assert world.n_left_out == 5000 and len(world.obstacle_of_geom) == 2
    assert world.in_collision(np.zeros(5)) and not world.in_collision(np.array([0.5, 0, 0, 0, 0]))
    alone = CollisionWorld(robot, aw.Scene((beyond,)), self_collision=False)
    assert alone.clearance(np.zeros(5)) == pytest.approx(98.0 - 50.0)  # the stretched tip to its near face
    # an independent check of the leaving out: every far box is farther than twice the reach from the origin
    for box in far:
        lo = np.abs(np.array(box.center)) - 0.5 * np.array(box.size)
        assert np.linalg.norm(np.maximum(lo, 0.0)) > 2 * robot.workspace_radius
    assert robot.workspace_radius == pytest.approx(50.0)
    p = aw.plan(robot, (22, 22), aw.Scene((*far, *aw.paper_scene(2))), seed=0, path=False)
    assert p.success


def test_plain_lists_and_arrays_make_the_same_obstacles_and_the_same_refusals(rng):
    """Scenes read plain Python numbers without numpy (the common case, quicker); the same obstacles and the
    same errors as the arrays' checked path, at the edges of what is allowed too."""
    import pinocchio as pin

    for _ in range(20):
        R = pin.Quaternion(*rng.normal(size=4)).normalized().matrix()
        center, size = rng.uniform(-1, 1, 3), rng.uniform(0.1, 1, 3)
        plain = aw.Box(size.tolist(), center.tolist(), rotation=R.tolist(), name="b")
        assert plain == aw.Box(size, center, rotation=R, name="b")
        assert plain.pieces()[0][1].isApprox(aw.Box(size, center, rotation=R).pieces()[0][1])
        assert aw.Cylinder(0.2, 0.5, center.tolist(), rotation=R.tolist()) == aw.Cylinder(
            np.float64(0.2), np.float64(0.5), center, rotation=R)
    near = np.eye(3)
    near[0, 0] += 5e-6  # within the orthonormality tolerance: kept as given
    assert aw.Box([1, 1, 1], rotation=near.tolist()).rotation == aw.Box([1, 1, 1], rotation=near).rotation
    bad = np.eye(3)
    bad[0, 1] = 1e-3  # not a rotation: refused alike
    flipped = np.diag([1.0, 1.0, -1.0])  # a reflection
    for rotation in (bad, flipped):
        with pytest.raises(aw.SceneError) as from_list:
            aw.Box([1, 1, 1], rotation=rotation.tolist())
        with pytest.raises(aw.SceneError) as from_array:
            aw.Box([1, 1, 1], rotation=rotation)
        assert str(from_list.value) == str(from_array.value)
    for value in ([1.0, float("nan"), 0.0], [1.0, 2e6, 0.0], [1, True, 0], [1.0, 2.0], [10**400, 0, 0]):
        with pytest.raises(aw.SceneError) as from_list:
            aw.Box([1, 1, 1], value)
        assert "Box center" in str(from_list.value)


def test_piece_boxes_hold_every_corner_of_rotated_pieces_tightly():
    """A rotated box's world box, against its eight corners placed by hand; a rotated cylinder's holds its rims."""
    from scipy.spatial.transform import Rotation

    rotation = Rotation.from_euler("xyz", [0.3, -0.7, 1.1]).as_matrix()
    box = aw.Box((0.4, 0.2, 0.1), (1.0, -2.0, 0.5), rotation=rotation)
    corners = np.array([[x, y, z] for x in (-0.2, 0.2) for y in (-0.1, 0.1) for z in (-0.05, 0.05)])
    world = corners @ rotation.T + np.array([1.0, -2.0, 0.5])
    (lo, hi), = box.piece_boxes()
    np.testing.assert_allclose(lo, world.min(axis=0), atol=1e-12)
    np.testing.assert_allclose(hi, world.max(axis=0), atol=1e-12)
    cylinder = aw.Cylinder(0.1, 0.6, (0.0, 0.0, 1.0), rotation=rotation)  # radius 0.1, length 0.6
    angles = np.linspace(0.0, 2 * np.pi, 721)
    rims = np.concatenate([np.column_stack([0.1 * np.cos(angles), 0.1 * np.sin(angles), np.full_like(angles, z)])
                           for z in (-0.3, 0.3)]) @ rotation.T + np.array([0.0, 0.0, 1.0])
    (lo, hi), = cylinder.piece_boxes()
    assert np.all(rims >= lo - 1e-12) and np.all(rims <= hi + 1e-12)


def test_a_robots_worlds_of_one_scene_share_its_near_pieces_and_a_pickled_scene_rebuilds_them():
    import pickle

    robot = aw.load_robot("panda")
    scene = aw.Scene((aw.Box((0.2, 0.2, 0.2), (0.5, 0.0, 0.3), name="near"),
                      aw.Sphere(0.1, (50.0, 0.0, 0.0), name="far")))
    exact, hulls = robot.collision_world(scene), robot.convex_hulls.collision_world(scene)
    assert exact is not hulls and exact.n_left_out == hulls.n_left_out == 1
    assert [piece[2] for piece in exact.pieces] == [piece[2] for piece in hulls.pieces]  # the same coal shapes
    copy = pickle.loads(pickle.dumps(scene))
    assert copy == scene and not copy._near
    kept, boxes, left_out = copy.pieces_near_origin(2.0 * robot.workspace_radius)
    assert [(i, k) for i, k, _, _ in kept] == [(0, 0)] and left_out == 1
    np.testing.assert_array_equal(boxes, exact.piece_boxes)
