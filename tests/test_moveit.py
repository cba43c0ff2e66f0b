"""MoveIt planning scenes in (``Scene.from_moveit``): PlanningScene YAML / dicts and the ``.scene`` text format.

Every expectation is computed by hand here (rotation matrices written out, points placed where a shape must or
must not reach) and checked both on the obstacles' fields and by collision (``Scene.obstacles_containing``, coal).
"""

import io
import math
import tarfile
from pathlib import Path

import numpy as np
import pytest
import yaml

import armswarm as aw
from armswarm.errors import SceneError, SceneFileNotFoundError

S = math.sqrt(0.5)  # sin 45 deg = cos 45 deg: a 90 degree rotation's quaternion has S, S
RZ90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
RX90 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
RY90 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])


def _obj(oid, primitives, poses, pose=None, **extra):
    out = {"id": oid, "primitives": primitives, "primitive_poses": poses, **extra}
    if pose is not None:
        out["pose"] = pose
    return out


def _scene(*objects, **extra):
    return {"name": "hand", "world": {"collision_objects": list(objects)}, **extra}


def _box(x, y, z):
    return {"type": "box", "dimensions": [x, y, z]}


def _pose(position=(0.0, 0.0, 0.0), orientation=(0.0, 0.0, 0.0, 1.0)):
    return {"position": list(position), "orientation": list(orientation)}


def _inside(scene, point) -> bool:
    return bool(scene.obstacles_containing(np.asarray(point, dtype=float)))


# ----------------------------------------------------------------------------- poses
def test_the_primitive_pose_is_composed_with_the_object_pose():
    # object: at (1, 2, 0.5), turned 90 deg about z; primitive: 0.3 along the object's x, turned 90 deg about x
    data = _scene(_obj("crate", [_box(0.6, 0.1, 0.2)], [_pose((0.3, 0, 0), (S, 0, 0, S))],
                       pose=_pose((1.0, 2.0, 0.5), (0, 0, S, S))))
    scene = aw.Scene.from_moveit(data)
    (box,) = scene.obstacles
    assert isinstance(box, aw.Box) and box.name == "crate" and box.size == (0.6, 0.1, 0.2)
    # p = p_obj + R_obj p_prim = (1, 2, 0.5) + Rz90 (0.3, 0, 0) = (1, 2.3, 0.5); R = Rz90 Rx90
    expected_rotation = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    np.testing.assert_allclose(RZ90 @ RX90, expected_rotation, atol=1e-15)  # the hand product, written out
    np.testing.assert_allclose(box.center, (1.0, 2.3, 0.5), atol=1e-6)
    np.testing.assert_allclose(np.array(box.rotation), expected_rotation, atol=1e-6)
    # so the box's 0.6 (its x) lies along world y, its 0.1 (y) along z and its 0.2 (z) along x
    c = np.array([1.0, 2.3, 0.5])
    for offset in [(0, 0.28, 0), (0, -0.28, 0), (0.09, 0, 0), (0, 0, 0.04)]:
        assert _inside(scene, c + offset), offset
    for offset in [(0.28, 0, 0), (0, 0, 0.28), (0.11, 0, 0), (0, 0, 0.06), (0, 0.31, 0)]:
        assert not _inside(scene, c + offset), offset
    # the other order (primitive pose first) would have put the centre at (1.3, 2, 0.5)
    assert not _inside(scene, (1.3, 2.0, 0.5))


def test_a_cylinder_lies_along_its_primitive_z_axis():
    # [height, radius]; turned 90 deg about y, its z axis points along world x
    data = _scene(_obj("pipe", [{"type": "cylinder", "dimensions": [1.0, 0.05]}],
                       [_pose((0.2, 0.1, 0.3), (0, S, 0, S))]))
    scene = aw.Scene.from_moveit(data)
    (cyl,) = scene.obstacles
    assert isinstance(cyl, aw.Cylinder) and cyl.length == 1.0 and cyl.radius == 0.05
    np.testing.assert_allclose(np.array(cyl.rotation), RY90, atol=1e-6)
    c = np.array([0.2, 0.1, 0.3])
    for t in (-0.45, 0.0, 0.45):
        assert _inside(scene, c + (t, 0, 0))  # along the rotated axis, within the half height
    assert _inside(scene, c + (0, 0.04, 0)) and _inside(scene, c + (0, 0, -0.04))  # within the radius
    for offset in [(0, 0.45, 0), (0, 0, 0.45), (0.55, 0, 0), (0, 0.06, 0), (0, 0, 0.06)]:
        assert not _inside(scene, c + offset), offset


def test_quaternions_are_x_y_z_w():
    # 90 deg about z as ROS writes it (scalar last): a long box along x turns to lie along y
    data = _scene(_obj("bar", [_box(1.0, 0.1, 0.1)], [_pose((0, 0, 1), (0, 0, 0.7071068, 0.7071068))]))
    scene = aw.Scene.from_moveit(data)
    np.testing.assert_allclose(np.array(scene[0].rotation), RZ90, atol=1e-6)
    assert _inside(scene, (0, 0.45, 1)) and _inside(scene, (0, -0.45, 1))
    assert not _inside(scene, (0.45, 0, 1)) and not _inside(scene, (-0.45, 0, 1))
    # read as (w, x, y, z) the same numbers would be a half turn about (0, 1, 1): the bar would stay along x


def test_poses_as_message_mappings_and_the_identity_for_missing_parts():
    mapping = {"position": {"x": 0.5, "y": -0.2, "z": 0.1}, "orientation": {"x": 0, "y": 0, "z": S, "w": S}}
    scene = aw.Scene.from_moveit(_scene(_obj("a", [_box(1.0, 0.1, 0.1)], [mapping]),
                                        _obj("b", [_box(0.1, 0.1, 0.1)], [{"position": [3, 0, 0]}]),
                                        _obj("c", [_box(0.1, 0.1, 0.1)], [{}])))
    a, b, c = scene.obstacles
    np.testing.assert_allclose(a.center, (0.5, -0.2, 0.1))
    np.testing.assert_allclose(np.array(a.rotation), RZ90, atol=1e-12)
    assert b.center == (3.0, 0.0, 0.0) and np.array_equal(np.array(b.rotation), np.eye(3))
    assert c.center == (0.0, 0.0, 0.0)


def test_a_nearly_unit_quaternion_is_normalised():
    scene = aw.Scene.from_moveit(_scene(_obj("a", [_box(1, 1, 1)], [_pose(orientation=(0, 0, 0, 1.0005))])))
    np.testing.assert_allclose(np.array(scene[0].rotation), np.eye(3), atol=1e-12)


# ----------------------------------------------------------------------------- shapes and names
def test_box_sphere_and_cylinder_by_name_and_by_number():
    by_name = [_box(0.2, 0.3, 0.4), {"type": "sphere", "dimensions": [0.25]},
               {"type": "cylinder", "dimensions": [0.6, 0.1]}]
    by_number = [{"type": 1, "dimensions": [0.2, 0.3, 0.4]}, {"type": 2, "dimensions": [0.25]},
                 {"type": 3, "dimensions": [0.6, 0.1]}]
    poses = [_pose((1, 0, 0)), _pose((0, 1, 0)), _pose((0, 0, 1))]
    named = aw.Scene.from_moveit(_scene(_obj("thing", by_name, poses)))
    numbered = aw.Scene.from_moveit(_scene(_obj("thing", by_number, poses)))
    assert named == numbered
    box, ball, cyl = named.obstacles
    assert isinstance(box, aw.Box) and box.size == (0.2, 0.3, 0.4) and box.center == (1.0, 0.0, 0.0)
    assert isinstance(ball, aw.Sphere) and ball.radius == 0.25 and ball.center == (0.0, 1.0, 0.0)
    assert isinstance(cyl, aw.Cylinder) and (cyl.length, cyl.radius) == (0.6, 0.1)  # [height, radius]
    assert _inside(named, (0, 1.24, 0)) and not _inside(named, (0, 1.26, 0))
    assert _inside(named, (0, 0, 1.29)) and not _inside(named, (0, 0, 1.31))  # half height 0.3 along z
    assert _inside(named, (0.09, 0, 1)) and not _inside(named, (0.11, 0, 1))  # radius 0.1 across


def test_names_are_the_object_id_or_id_slash_index():
    scene = aw.Scene.from_moveit(_scene(
        _obj("single", [_box(1, 1, 1)], [_pose((5, 0, 0))]),
        _obj("shelf", [_box(1, 1, 0.1), _box(1, 1, 0.1), _box(1, 1, 0.1)],
             [_pose((0, 0, 1)), _pose((0, 0, 2)), _pose((0, 0, 3))]),
        {"primitives": [_box(1, 1, 1)], "primitive_poses": [_pose((9, 0, 0))]},  # no id: by its index
    ))
    assert [ob.name for ob in scene] == ["single", "shelf/0", "shelf/1", "shelf/2", "object2"]
    assert [ob.center[2] for ob in scene.obstacles[1:4]] == [1.0, 2.0, 3.0]
    assert scene.name == "hand"


def test_a_dict_a_bare_list_and_a_single_collision_object_give_the_same_obstacles():
    objects = [_obj("a", [_box(1, 2, 3)], [_pose((1, 1, 1))]), _obj("b", [_box(1, 1, 1)], [_pose((4, 0, 0))])]
    full = aw.Scene.from_moveit(_scene(*objects))
    assert aw.Scene.from_moveit(objects) == full
    assert aw.Scene.from_moveit({"collision_objects": objects}) == full  # the world part alone
    assert aw.Scene.from_moveit(objects[0]) == aw.Scene(full.obstacles[:1])
    assert aw.Scene.from_moveit({"world": {}}) == aw.Scene()  # a world without objects is empty


def test_operations_add_and_append_are_read():
    for op in (0, 2, "ADD", "APPEND", b"\x00"):
        scene = aw.Scene.from_moveit(_scene(_obj("a", [_box(1, 1, 1)], [_pose()], operation=op)))
        assert len(scene) == 1, op


def test_a_frame_named_as_the_world_is_read_and_world_frames_adds_one():
    for frame in ("", "world", "/world", "map"):
        scene = aw.Scene.from_moveit(_scene(_obj("a", [_box(1, 1, 1)], [_pose()], header={"frame_id": frame})))
        assert len(scene) == 1
    data = _scene(_obj("a", [_box(1, 1, 1)], [_pose((0.5, 0, 0))], header={"frame_id": "panda_link0"}))
    with pytest.raises(SceneError, match="frame 'panda_link0'"):
        aw.Scene.from_moveit(data)
    assert aw.Scene.from_moveit(data, world_frames=["panda_link0"])[0].center == (0.5, 0.0, 0.0)


# ----------------------------------------------------------------------------- files
YAML_SCENE = """\
name: ""
robot_model_name: panda
world:
  collision_objects:
    - id: table
      header: {frame_id: world}
      primitives:
        - type: box
          dimensions: [1.2, 0.8, 0.04]
      primitive_poses:
        - position: [0.5, 0, -0.02]
          orientation: [0, 0, 0, 1]
    - id: post
      pose:
        position: {x: 0.4, y: 0.3, z: 0.0}
        orientation: {x: 0, y: 0, z: 0.7071068, w: 0.7071068}
      primitives:
        - {type: cylinder, dimensions: [0.5, 0.03]}
        - {type: sphere, dimensions: [0.06]}
      primitive_poses:
        - {position: [0, 0, 0.25], orientation: [0, 0, 0, 1]}
        - {position: [0.1, 0, 0.5], orientation: [0, 0, 0, 1]}
  octomap:
    octomap: {binary: true, id: OcTree, resolution: 0.1, data: []}
"""


def test_a_yaml_file_is_read_and_named_by_its_stem(tmp_path):
    for suffix in (".yaml", ".yml", ".YAML"):
        path = tmp_path / f"kitchen{suffix}"
        path.write_text(YAML_SCENE, encoding="utf-8")
        scene = aw.Scene.from_moveit(path)
        assert scene.name == "kitchen"
        assert [ob.name for ob in scene] == ["table", "post/0", "post/1"]
        assert [ob.kind for ob in scene] == ["box", "cylinder", "sphere"]
        # the sphere sits 0.1 along the object's x, which the object's 90 deg about z turns to world y
        np.testing.assert_allclose(scene[2].center, (0.4, 0.4, 0.5), atol=1e-6)
        np.testing.assert_allclose(scene[1].center, (0.4, 0.3, 0.25), atol=1e-6)
    assert aw.Scene.from_moveit(str(path)) == scene  # a str path too
    assert aw.Scene.from_moveit(yaml.safe_load(YAML_SCENE)) == scene  # the same message as a dict


# MoveIt's .scene text (PlanningScene::saveGeometryToStream): the new format has the object's pose after
# its '* id' line and a subframe count after its shapes; a cylinder's line is "radius length".
NEW_SCENE = """\
kitchen
* table
0.5 0 -0.02
0 0 0 1
1
box
1.2 0.8 0.04
0 0 0
0 0 0 1
0.5 0.5 0.5 1
0
* post
0.4 0.3 0
0 0 0.7071068 0.7071068
2
cylinder
0.03 0.5
0 0 0.25
0 0 0 1
0 0 0 0
sphere
0.06
0.1 0 0.5
0 0 0 1
0 0 0 0
1
grip
0 0 0.5
0 0 0 1
.
"""

# the old format: no object pose (shapes in the world frame), no subframes
OLD_SCENE = """\
(noname)
* table
1
box
1.2 0.8 0.04
0.5 0 -0.02
0 0 0 1
0.5 0.5 0.5 1
* post
2
cylinder
0.03 0.5
0.4 0.3 0.25
0 0 0.7071068 0.7071068
0 0 0 0
sphere
0.06
0.4 0.4 0.5
0 0 0 1
0 0 0 0
.
"""


def test_the_new_scene_format_matches_the_same_scene_as_yaml(tmp_path):
    path = tmp_path / "kitchen.scene"
    path.write_text(NEW_SCENE, encoding="utf-8")
    scene = aw.Scene.from_moveit(path)
    assert scene.name == "kitchen"
    post = scene[1]
    assert isinstance(post, aw.Cylinder) and (post.radius, post.length) == (0.03, 0.5)
    reference = tmp_path / "ref.yaml"
    reference.write_text(YAML_SCENE, encoding="utf-8")
    expected = aw.Scene.from_moveit(reference)
    assert [ob.name for ob in scene] == [ob.name for ob in expected]
    for ours, theirs in zip(scene, expected):
        a, b = ours.to_dict(), theirs.to_dict()
        assert a.keys() == b.keys() and a["type"] == b["type"]
        for key in a:
            if key not in ("type", "name"):
                np.testing.assert_allclose(a[key], b[key], atol=1e-6, err_msg=f"{ours.name} {key}")


def test_the_old_scene_format_has_world_poses(tmp_path):
    path = tmp_path / "old.scene"
    path.write_text(OLD_SCENE, encoding="utf-8")
    scene = aw.Scene.from_moveit(path)
    assert scene.name == "old"  # "(noname)" is no name: the file's stem
    assert [ob.name for ob in scene] == ["table", "post/0", "post/1"]
    np.testing.assert_allclose(scene[0].center, (0.5, 0, -0.02))
    np.testing.assert_allclose(scene[2].center, (0.4, 0.4, 0.5))
    assert (scene[1].radius, scene[1].length) == (0.03, 0.5)
    assert _inside(scene, (0.4, 0.3, 0.49)) and not _inside(scene, (0.4, 0.3, 0.51))  # the pipe's top end
    assert _inside(scene, (0.4, 0.4, 0.55)) and not _inside(scene, (0.4, 0.4, 0.57))  # the ball
    assert _inside(scene, (1.05, 0.35, -0.02)) and not _inside(scene, (1.05, 0.35, 0.005))  # the table


def test_an_empty_scene_file(tmp_path):
    path = tmp_path / "empty.scene"
    path.write_text("nothing here\n.\n", encoding="utf-8")
    scene = aw.Scene.from_moveit(path)
    assert len(scene) == 0 and scene.name == "nothing here"


# ----------------------------------------------------------------------------- errors
def _with_prim(prim, pose=None):
    return _scene(_obj("thing", [prim], [pose or _pose()]))


ERRORS = [
    # (message, words of the error)
    (_scene({"id": "m", "meshes": [{"triangles": [], "vertices": []}], "mesh_poses": [_pose()]}), "has meshes: it is a mesh"),
    (_scene({"id": "p", "planes": [{"coef": [0, 0, 1, 0]}], "plane_poses": [_pose()]}), "has planes: it is a plane"),
    (_with_prim({"type": "cone", "dimensions": [1, 0.5]}), "cone"),
    (_with_prim({"type": 4, "dimensions": [1, 0.5]}), "cone"),
    (_with_prim({"type": 5, "dimensions": [1, 0.5]}), "prism"),
    (_with_prim({"type": "torus", "dimensions": [1]}), "type 'torus'"),
    (_with_prim({"type": ["box"], "dimensions": [1, 1, 1]}), r"has type \['box'\]"),
    (_with_prim({"type": {"box": 1}, "dimensions": [1, 1, 1]}), "has type"),
    (_with_prim({"type": True, "dimensions": [1, 1, 1]}), "has type"),
    ({"world": {"collision_objects": [], "octomap": {"octomap": {"resolution": 0.1, "data": [1, 2, 3]}}}},
     "octomap"),
    ({"robot_state": {"attached_collision_objects": [{"link_name": "hand", "object": {"id": "cup"}}]},
      "world": {"collision_objects": []}}, "attached"),
    (_scene(_obj("a", [_box(1, 1, 1)], [_pose()], header={"frame_id": "base_link"})), "frame 'base_link'"),
    (_with_prim({"type": "box", "dimensions": [1, 1]}), r"\(box\) needs dimensions \[x, y, z\]"),
    (_with_prim({"type": "sphere", "dimensions": [1, 2]}), r"\(sphere\) needs dimensions \[radius\]"),
    (_with_prim({"type": "cylinder", "dimensions": [1]}), r"\(cylinder\) needs dimensions \[height, radius\]"),
    (_with_prim(_box(1, 0, 1)), "> 0"),
    (_with_prim({"type": "sphere", "dimensions": [-0.1]}), "> 0"),
    (_with_prim({"type": "cylinder", "dimensions": [1, 0]}), "> 0"),
    (_with_prim({"type": "box", "dimensions": [1, "a", 1]}), "not numbers"),
    (_with_prim(_box(1, 1, 1), _pose(orientation=(0, 0, 0, 2))), "unit quaternion"),
    (_with_prim(_box(1, 1, 1), _pose(orientation=(0, 0, 0, 1.002))), "unit quaternion"),
    (_with_prim(_box(1, 1, 1), _pose(orientation=(0, 0, 0, 0))), "unit quaternion"),
    (_scene(_obj("a", [_box(1, 1, 1)], [_pose()], pose=_pose(orientation=(0.1, 0, 0, 0.5)))), "unit quaternion"),
    (_with_prim(_box(1, 1, 1), {"position": [0, 0]}), "position must be 3"),
    (_with_prim(_box(1, 1, 1), {"position": [0, 0, 0], "orientation": {"x": 0, "y": 0, "z": 0}}), "missing w"),
    (_with_prim(_box(1, 1, 1), {"positon": [0, 0, 0]}), "no field 'positon'"),
    (_scene(_obj("a", [_box(1, 1, 1), _box(1, 1, 1)], [_pose()])), "2 primitives but 1 primitive_poses"),
    (_scene(_obj("a", [_box(1, 1, 1)], [_pose()], operation=1)), "operation 1"),
    (_scene(_obj("a", [_box(1, 1, 1)], [_pose()], operation="REMOVE")), "operation 'REMOVE'"),
    (_scene(_obj("a", [_box(1, 1, 1)], [_pose()], operation=3)), "operation 3"),
    ({"name": "x"}, "needs 'world: collision_objects'"),
    (5, "takes a .yaml/.scene file or a PlanningScene dict, got int"),
    ("not a dict".split(), "collision object 0 must be a mapping"),
    ({"robot_state": {}, "world": [1]}, "'world' must be a mapping"),
    ({"world": {"collision_objects": {"a": 1}}}, "must be a list"),
    (_scene(_obj(7, [_box(1, 1, 1)], [_pose()])), "'id' must be a string"),
]


@pytest.mark.parametrize("message, words", ERRORS)
def test_what_cannot_be_read_is_refused_with_a_message_naming_it(message, words):
    with pytest.raises(SceneError, match=words):
        aw.Scene.from_moveit(message)


def test_a_strange_octomap_field_is_no_crash():
    # a world whose octomap is not a message (a list): no octomap data to refuse, and no AttributeError
    scene = aw.Scene.from_moveit({"world": {"collision_objects": [], "octomap": {"octomap": [1]}}})
    assert len(scene) == 0


SCENE_TEXT_ERRORS = [
    ("short.scene", NEW_SCENE[: NEW_SCENE.index("sphere")], "ends where"),
    ("no_dot.scene", NEW_SCENE[: -2], "ends where"),
    ("old_short.scene", OLD_SCENE.replace("0.06\n0.4 0.4 0.5\n0 0 0 1\n0 0 0 0\n.\n", "0.06\n"), "ends where"),
    ("mesh.scene", "s\n* m\n1\nmesh\n3 1\n0 0 0\n1 0 0\n0 1 0\n0 0 0\n0 1 2\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n", "mesh"),
    ("cone.scene", "s\n* c\n1\ncone\n0.1 0.5\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n", "cone"),
    ("dims.scene", "s\n* c\n1\nbox\n0.1 0.5\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n", "dimensions must be 3 numbers"),
    ("zero.scene", "s\n* c\n1\nsphere\n0\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n", "> 0"),
    ("quat.scene", "s\n* c\n1\nsphere\n1\n0 0 0\n0 0 0 3\n0 0 0 0\n.\n", "line 7: .*unit quaternion"),
    ("count.scene", "s\n* c\n1.5\nsphere\n1\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n", "shape count must be a whole number"),
    ("subframes.scene", "s\n* c\n0 0 0\n0 0 0 1\n0\n1.5\n.\n", "subframe count must be a whole number"),
    ("after.scene", "s\n* c\n1\nsphere\n1\n0 0 0\n0 0 0 1\n0 0 0 0\n.\nmore\n", "after the final"),
    ("star.scene", "* c\n1\nsphere\n1\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n", "first line is the scene's name"),
    ("nan.scene", "s\n* c\n1\nsphere\nnan\n0 0 0\n0 0 0 1\n0 0 0 0\n.\n", "must be 1 numbers"),
]


@pytest.mark.parametrize("name, text, words", SCENE_TEXT_ERRORS)
def test_a_broken_scene_file_is_refused(tmp_path, name, text, words):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SceneError, match=words):
        aw.Scene.from_moveit(path)


def test_file_errors(tmp_path):
    with pytest.raises(SceneFileNotFoundError, match="not found") as caught:
        aw.Scene.from_moveit(tmp_path / "missing.yaml")
    assert isinstance(caught.value, FileNotFoundError)
    other = tmp_path / "scene.toml"
    other.write_text(YAML_SCENE, encoding="utf-8")
    with pytest.raises(SceneError, match=r"\.yaml, \.yml or \.scene, not \.toml"):
        aw.Scene.from_moveit(other)
    bad = tmp_path / "bad.yaml"
    bad.write_text("world: [unclosed\n", encoding="utf-8")
    with pytest.raises(SceneError, match="cannot parse"):
        aw.Scene.from_moveit(bad)
    wrong = tmp_path / "frame.yaml"
    wrong.write_text(YAML_SCENE.replace("frame_id: world", "frame_id: odom"), encoding="utf-8")
    with pytest.raises(SceneError, match=r"frame\.yaml.*frame 'odom'"):  # the file is named in the message
        aw.Scene.from_moveit(wrong)
    with pytest.raises(SceneError, match="takes a .yaml/.scene file or a PlanningScene dict"):
        aw.Scene.from_moveit(3.5)


# ----------------------------------------------------------------------------- MotionBenchMaker
MBM_TARBALL = Path("/work/shared/mbm/problems.tar.bz2")
MBM_EXTRACTED = Path("/tmp/mbm")


def _mbm_scene_text(relative: str) -> str:
    extracted = MBM_EXTRACTED / relative
    if extracted.is_file():
        return extracted.read_text(encoding="utf-8")
    if not MBM_TARBALL.is_file():
        pytest.skip("the MotionBenchMaker problems are not available here")
    with tarfile.open(MBM_TARBALL) as archive:
        try:
            member = archive.extractfile(relative)
        except KeyError:
            pytest.skip(f"{relative} is not in {MBM_TARBALL}")
        return io.TextIOWrapper(member, encoding="utf-8").read()


@pytest.mark.parametrize("relative, kinds", [
    ("problems/cage_panda/scene0001.yaml", {"box": 8}),
    ("problems/bookshelf_small_panda/scene0001.yaml", {"box": 4, "cylinder": 3}),
    ("problems/table_pick_panda/scene0001.yaml", {"box": 10, "cylinder": 2}),
])
def test_a_motionbenchmaker_scene_is_read(tmp_path, relative, kinds):
    text = _mbm_scene_text(relative)
    path = tmp_path / Path(relative).name
    path.write_text(text, encoding="utf-8")
    scene = aw.Scene.from_moveit(path)
    assert scene.name == "scene0001"
    found = {}
    for ob in scene:
        found[ob.kind] = found.get(ob.kind, 0) + 1
    assert found == kinds
    # each object's one primitive at its own pose (no object poses in these files): the box's centre is there
    message = yaml.safe_load(text)
    for obj, ob in zip(message["world"]["collision_objects"], scene):
        assert ob.name == obj["id"]
        np.testing.assert_allclose(ob.center, obj["primitive_poses"][0]["position"], atol=1e-12)
        if ob.kind == "box":
            assert list(ob.size) == pytest.approx(obj["primitives"][0]["dimensions"])
        else:
            height, radius = obj["primitives"][0]["dimensions"]
            assert (ob.length, ob.radius) == pytest.approx((height, radius))
        assert _inside(scene, ob.center)
