"""Bad input, one case a line: what was given, the error (class or CLI exit code) and words of its message.

Every case must be refused with a message that names what was wrong (InvalidInputError in the API; exit 2
and one line on stderr, no traceback, on the command line), never misread and never a raw ValueError,
TypeError, RecursionError or MemoryError.
"""

import json
import math

import numpy as np
import pytest

import armswarm as aw
from armswarm.cli import main
from armswarm.errors import InvalidInputError, RobotModelError, SceneError, UnknownChoiceError

# ----------------------------------------------------------------------------- scene files
BOX = 'type = "box"\ncenter = [30, 0, 0]\nsize = [1, 1, 1]\n'
SCENE_FILES = [
    # (file name, content, error class, words)
    ("radius.toml", '[[obstacles]]\ntype = "sphere"\ncenter = [30, 0, 0]\nradius = "big"\n', SceneError,
     "obstacle 0: Sphere radius must be a finite number > 0, got 'big'"),
    ("size.toml", '[[obstacles]]\ntype = "box"\ncenter = [30, 0, 0]\nsize = [1, "a", 1]\n', SceneError,
     "Box size must be 3 finite numbers, got [1, 'a', 1]"),
    ("number.json", '{"obstacles": [1]}', SceneError, "each obstacle is a table with a 'type'"),
    ("type.json", '{"obstacles": [{"type": ["box"], "center": [30, 0, 0], "size": [1, 1, 1]}]}',
     UnknownChoiceError, "unknown obstacle type ['box']; valid choices: box, prism"),
    ("name.json", '{"obstacles": [{"type": "box", "center": [30, 0, 0], "size": [1, 1, 1], "name": 5}]}',
     SceneError, "an obstacle name must be a string, got 5"),
    ("scene_name.json", '{"name": ["a"], "obstacles": []}', SceneError, "a scene name must be a string"),
    ("singular.toml", "[[obstacle]]\n" + BOX, SceneError, "no key 'obstacle'; did you mean 'obstacles'?"),
    ("no_center.toml", '[[obstacles]]\ntype = "box"\nsize = [1, 1, 1]\n', SceneError,
     "a box obstacle needs 'center'"),
    ("no_size.toml", '[[obstacles]]\ntype = "box"\ncenter = [1, 1, 1]\n', SceneError, "a box obstacle needs 'size'"),
    ("centre.toml", '[[obstacles]]\ntype = "box"\ncentre = [30, 0, 0]\nsize = [1, 1, 1]\n', SceneError,
     "no field 'centre'; did you mean 'center'?"),
    ("radius_typo.toml", '[[obstacles]]\ntype = "sphere"\ncenter = [30, 0, 0]\nradious = 2\n', SceneError,
     "no field 'radious'; did you mean 'radius'?"),
    ("digits.json", '{"obstacles": [{"type": "box", "center": [%s, 0, 0], "size": [1, 1, 1]}]}' % ("1" * 400),
     SceneError, "Box center must be 3 finite numbers"),
    ("far.json", '{"obstacles": [{"type": "box", "center": [1e300, 0, 0], "size": [1, 1, 1]}]}', SceneError,
     "Box center must be within +-1e+06"),
    ("huge.json", '{"obstacles": [{"type": "sphere", "center": [0, 0, 0], "radius": 1e9}]}', SceneError,
     "Sphere radius must be within +-1e+06"),
    ("utf8.toml", b'name = "\xff\xfe"\n', SceneError, "is not valid UTF-8 text (byte 8)"),
    ("utf8.json", b'{"name": "\xff"}', SceneError, "is not valid UTF-8 text (byte 10)"),
    ("deep.json", "[" * 100_000 + "]" * 100_000, SceneError, "nested too deeply"),
    ("list.json", "[1, 2]", SceneError, "must hold a table with an 'obstacles' list"),
    ("duplicate.json", '{"obstacles": [{"type": "box", "center": [30, 0, 0], "size": [1, 1, 1], "name": "a"}, '
                       '{"type": "sphere", "center": [-30, 0, 0], "radius": 1, "name": "a"}]}', SceneError,
     "obstacles 0 and 1 are both named 'a'"),
    ("implicit_duplicate.json", '{"obstacles": [{"type": "box", "center": [30, 0, 0], "size": [1, 1, 1], '
                                '"name": "box1"}, {"type": "box", "center": [-30, 0, 0], "size": [1, 1, 1]}]}',
     SceneError, "obstacles 0 and 1 are both named 'box1'"),
    ("spike.json", '{"obstacles": [{"type": "prism", "vertices": [[0, 0], [10, 0], [10, 5], [20, 5], [10, 5], '
                   '[10, 10], [0, 10]]}]}', SceneError, "Prism polygon is self-intersecting"),
    ("figure8.json", '{"obstacles": [{"type": "prism", "vertices": [[0, 0], [5, 5], [10, 0], [10, 10], [5, 5], '
                     '[0, 10]]}]}', SceneError, "Prism polygon is self-intersecting"),
    ("crossing.json", '{"obstacles": [{"type": "prism", "vertices": [[0, 0], [10, 10], [10, 0], [0, 4]]}]}',
     SceneError, "Prism polygon is self-intersecting"),
    ("z.json", '{"obstacles": [{"type": "prism", "vertices": [[0, 0], [1, 0], [0, 1]], "z_min": "low"}]}',
     SceneError, "Prism z_min must be a finite number"),
]


@pytest.mark.parametrize("name, content, error, words", SCENE_FILES, ids=[c[0] for c in SCENE_FILES])
def test_bad_scene_files(tmp_path, name, content, error, words):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(error) as info:
        aw.Scene.from_file(path)
    assert words in str(info.value)
    assert isinstance(info.value, InvalidInputError)


@pytest.mark.parametrize("name, content, error, words", SCENE_FILES[:8], ids=[c[0] for c in SCENE_FILES[:8]])
def test_bad_scene_files_on_the_command_line_exit_2_in_one_line(tmp_path, capsys, name, content, error, words):
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    assert main(["plan", "--goal", "22", "22", "--scene", str(path)]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_simple_prisms_are_still_accepted():
    square_with_repeats = aw.Prism([(0, 0), (1, 0), (1, 0), (1, 1), (0, 1), (0, 0)])  # repeated vertex, closed ring
    assert len(square_with_repeats.vertices_xy) == 4
    l_shape = aw.Prism([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    assert not l_shape.is_convex and len(l_shape.convex_parts()) == 4
    assert aw.Prism([(0, 0), (1, 0), (2, 0), (2, 1)]).vertices_xy[1] == (1.0, 0.0)  # collinear vertex kept


# ----------------------------------------------------------------------------- other files
FILES = [
    # (argv with {f} for the file, file content, words)
    (["plan", "--goal", "22", "22", "--robot", "{f}.urdf"], b'<robot name="\xff"><link name="a"/></robot>',
     "is not valid UTF-8 text (byte 13)"),
    (["batch", "--goals", "{f}.csv", "--out", "{d}/o.csv"], b"x,y\n22,\xff22\n", "is not valid UTF-8 text (byte 7)"),
    (["batch", "--goals", "{f}.csv", "--out", "{d}/o.csv"], b"x,y\n22," + b"2" * 200_000 + b"\n",
     "field larger than field limit"),
    (["batch", "--goals", "{f}.csv", "--out", "{d}/o.csv"], b"x,y\n22," + b"1" * 400 + b"\n", "is not finite"),
    (["batch", "--goals", "{f}.json", "--out", "{d}/o.csv"], b'[{"position": [1, \xff]}]',
     "is not valid UTF-8 text (byte 18)"),
    (["batch", "--goals", "{f}.json", "--out", "{d}/o.csv"], b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
]


@pytest.mark.parametrize("argv, content, words", FILES)
def test_bad_files_exit_2_in_one_line(tmp_path, capsys, argv, content, words):
    stem = tmp_path / "f"
    suffix = next(a for a in argv if "{f}" in a).split("{f}")[1]
    (tmp_path / f"f{suffix}").write_bytes(content)
    assert main([a.format(f=stem, d=tmp_path) for a in argv]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1


# ----------------------------------------------------------------------------- command line
CLI = [
    # (argv, exit code, words on stderr)
    (["plan", "--goal", "1" * 400, "22"], 2, "argument --goal: expected a finite number"),
    (["plan", "--goal", "22", "22", "--start", "0", "0", "0", "0", "inf"], 2, "--start: 'inf' is not finite"),
    (["plan", "--goal", "22", "22", "--seed", "-1"], 2, "argument --seed: expected a whole number >= 0"),
    (["plan", "--goal", "22", "22", "--pop-size", "1000000000"], 2, "pop_size must be at most 100,000"),
    (["plan", "--goal", "22", "22", "--tol", "nan"], 2, "tol must be a finite number > 0, got nan"),
    (["plan", "--goal", "22", "22", "--bogus"], 2, "unrecognized arguments: --bogus"),
    (["bench", "paper", "--runs", "0"], 2, "argument --runs: expected a whole number >= 1, got '0'"),
    (["bench", "ik", "--targets", "0"], 2, "argument --targets: expected a whole number >= 1, got '0'"),
    (["sweep", "--runs", "1", "--connect-timeout", "nan", "--workers", "1", "--no-plot"], 2,
     "connect_timeout_s must be a finite number of seconds > 0"),
]


@pytest.mark.parametrize("argv, code, words", CLI, ids=[" ".join(c[0])[:40] for c in CLI])
def test_bad_command_lines_give_one_line(capsys, argv, code, words):
    try:
        got = main(argv)
    except SystemExit as exc:  # argparse's errors
        got = exc.code
    assert got == code
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


@pytest.mark.parametrize("argv, kind", [
    (["plan", "--goal", "22", "22", "--scene", "nope.toml", "--json"], "SceneFileNotFoundError"),
    (["plan", "--goal", "22", "22", "--pop-size", "1000000000", "--json"], "InvalidInputError"),
    (["plan", "--goal", "22", "22", "--json", "--bogus"], "UsageError"),
    (["bench", "paper", "--runs", "0", "--json"], "UsageError"),
])
def test_json_reports_input_errors_as_one_json_object(capsys, argv, kind):
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    out = capsys.readouterr().out
    data = json.loads(out)
    assert data["kind"] == kind and data["exit_code"] == 2 and data["error"]
    assert len(out.strip().splitlines()) == 1


# ----------------------------------------------------------------------------- API
@pytest.fixture(scope="module")
def planar5():
    return aw.load_robot("planar5")


NOT_NUMBERS = ["ab", None, {"x": 1}, [[1, 2], [3]], [1, "a"], [1, None], [10 ** 400, 0], [True, 2.0]]


@pytest.mark.parametrize("goal", NOT_NUMBERS, ids=repr)
def test_goals_that_are_not_numbers(planar5, goal):
    with pytest.raises(InvalidInputError, match="goal must be a position"):
        aw.build_problem(planar5, goal)


@pytest.mark.parametrize("start", [s for s in NOT_NUMBERS if s is not None and not isinstance(s, str)]
                         + [[0, 0, 0, 0, "a"], [0.0] * 4], ids=repr)
def test_starts_that_are_not_joint_values(planar5, start):
    with pytest.raises(InvalidInputError, match="start must be 5 finite joint values"):
        aw.build_problem(planar5, (22, 22), start=start)


def test_a_start_name_the_robot_does_not_have(planar5):
    with pytest.raises(InvalidInputError, match="start 'ab' is not a named state"):
        aw.build_problem(planar5, (22, 22), start="ab")


@pytest.mark.parametrize("make, words", [
    (lambda v: aw.Box(v, (30, 0, 0)), "Box size must be 3 finite numbers"),
    (lambda v: aw.Box((1, 1, 1), v), "Box center must be 3 finite numbers"),
    (lambda v: aw.Sphere(v, (30, 0, 0)), "Sphere radius must be a finite number > 0"),
    (lambda v: aw.Capsule(1.0, v, (30, 0, 0)), "Capsule length must be a finite number > 0"),
    (lambda v: aw.Prism(v), "Prism vertices must be a list of finite (x, y) pairs"),
])
@pytest.mark.parametrize("value", NOT_NUMBERS, ids=repr)
def test_obstacle_sizes_and_places_that_are_not_numbers(make, words, value):
    with pytest.raises(SceneError) as info:
        make(value)
    assert words in str(info.value)


def test_numpy_scalars_are_numbers(planar5):
    problem = aw.build_problem(planar5, (np.float32(22), np.int64(22)), tol=np.float32(0.1))
    assert problem.goal.position.tolist() == [22.0, 22.0, 0.0] and math.isclose(problem.goal.tol, 0.1, rel_tol=1e-6)
    assert aw.Sphere(np.float32(2), (np.int32(30), 0, 0)).radius == 2.0


@pytest.mark.parametrize("options, words", [
    ({"tol": True}, "tol must be a finite number > 0, got True"),
    ({"path_max_iter": -1}, "path_max_iter must be an integer >= 0"),
    ({"time_budget_s": math.nan}, "time_budget_s must be a finite time in seconds > 0"),
    ({"singularity_band_deg": math.nan}, "singularity_band_deg must be None or a number of degrees in [0, 90)"),
    ({"singularity_band_deg": 200}, "singularity_band_deg must be None or a number of degrees in [0, 90)"),
    ({"pop_size": 10 ** 9}, "pop_size must be at most 100,000"),
    ({"max_iter": "5"}, "max_iter must be an integer >= 0"),
])
def test_bad_settings(options, words):
    with pytest.raises(InvalidInputError) as info:
        aw.PlanSettings.from_options(**options)
    assert words in str(info.value)


@pytest.mark.parametrize("name", ["", 5, "a\x00b"])
def test_bad_robot_names(name):
    with pytest.raises(InvalidInputError, match="a robot name"):
        aw.Robot.planar([10, 10], name=name)


def test_a_robot_whose_tip_cannot_move_is_refused_with_the_reason():
    from armswarm.urdf import planar_urdf

    robot = aw.Robot(planar_urdf([10.0, 10.0]), tip="link1")  # link1's origin is joint 1: reach 0
    assert robot.reach == 0
    with pytest.raises(InvalidInputError, match="cannot move its tip 'link1' .reach 0"):
        aw.plan(robot, (5, 0))


def test_a_malformed_robot_is_still_a_robot_model_error():
    with pytest.raises(RobotModelError, match="malformed URDF XML"):
        aw.Robot.from_urdf_string("<robot")


@pytest.mark.parametrize("Q", NOT_NUMBERS + [[0, 0, 0, 0, True]], ids=repr)
def test_joint_coordinates_that_are_not_numbers(planar5, Q):
    for query in (planar5.fk, planar5.in_collision, planar5.clearance):
        with pytest.raises(InvalidInputError, match=r"Q must (be joint coordinates|have shape)"):
            query(Q)


@pytest.mark.parametrize("options, words", [
    ({"link_lengths": "ab"}, "link_lengths must be one or more finite lengths > 0"),
    ({"link_lengths": [1, "a"]}, "link_lengths must be one or more finite lengths > 0"),
    ({"link_lengths": [1, 2], "limits": "x"}, "limits must be a bound b > 0"),
    ({"link_lengths": [1, 2], "link_radius": "r"}, "link_radius must be a finite length >= 0"),
])
def test_bad_planar_arms(options, words):
    with pytest.raises(InvalidInputError) as info:
        aw.Robot.planar(**options)
    assert words in str(info.value)


@pytest.mark.parametrize("value", [[1.0, 2, 3.5], (1, 2, 3), [[1.0, 0.0], [0, 1]], [], [1e300, -1e300]])
def test_plain_numbers_read_as_numpy_reads_them(value):
    from armswarm.checks import real_array

    arr = real_array(value, "x", "numbers")
    assert arr.dtype == float
    np.testing.assert_array_equal(arr, np.asarray(value, dtype=float))


@pytest.mark.parametrize("value", [[1.0, float("nan")], [[1.0, 2.0], [float("inf"), 0.0]], [[1.0, 2.0], [3.0]],
                                   [10 ** 400, 1.0], [True, 1.0], [[1.0, False]], [1.0, "2"], [None, 1.0],
                                   [[1.0, [2.0]], [3.0, 4.0]]])
def test_plain_lists_with_a_bad_entry_are_refused(value):
    from armswarm.checks import real_array

    with pytest.raises(aw.InvalidInputError, match="x must be numbers, got"):
        real_array(value, "x", "numbers")
