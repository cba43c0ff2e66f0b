"""Seeing a plan: Jupyter's inline page, show(), the default camera's framing, the robot's legend swatch."""

from __future__ import annotations

import html
import json
import re
import sys
from pathlib import Path

import numpy as np
import pytest

import armswarm as aw
from armswarm.viz import Recorder
from armswarm.viz.arm import LINK_COLOR
from armswarm.viz.camera import frame_box
from armswarm.viz.plan_html import plan_recorder

sys.path.insert(0, str(Path(__file__).parent))
from test_viz_camera import _ndc  # noqa: E402  the independent lookAt projection

SHELF_GOAL = (0.6, 0.1, 0.25)  # between the shelf's walls, under its board


@pytest.fixture(scope="module")
def shelf_plan():
    robot = aw.load_robot("panda-lite")
    plan = aw.plan(robot, SHELF_GOAL, aw.load_scene("shelf"), tol=1e-3, seed=0)
    assert plan.success
    return plan


def _sight_hits(scene, eye, point):
    """Obstacles containing some point of the segment eye -> point (stopping 2 cm short of the point)."""
    eye, point = np.asarray(eye, float), np.asarray(point, float)
    stop = 1 - 0.02 / np.linalg.norm(point - eye)
    return {name for u in np.linspace(0, stop, 400) for name in scene.obstacles_containing(eye + u * (point - eye))}


def test_the_default_camera_sees_a_goal_inside_the_shelf_that_the_old_view_hid(shelf_plan):
    rec = plan_recorder(shelf_plan)
    old = frame_box(*rec.bounds())  # the former default: everything, from azimuth -60, elevation 30
    assert _sight_hits(shelf_plan.scene, old.position, shelf_plan.goal)  # a wall hid the hand
    view = rec.camera()
    assert not _sight_hits(shelf_plan.scene, view.position, shelf_plan.goal)
    robot = shelf_plan.robot
    points = np.vstack([shelf_plan.goal, robot.link_positions(shelf_plan.q), robot.link_positions(shelf_plan.start)])
    assert np.all(np.abs(_ndc(view, points, 4 / 3)) <= 1.0)  # the goal and both arms are in the picture


def test_a_small_arm_in_a_large_cell_fills_the_view_unless_the_scene_is_asked_for(tmp_path):
    robot = aw.load_robot("panda-lite")
    cell = aw.Scene([aw.Box(size=(20, 20, 0.1), center=(0, 0, -0.06)), aw.Box(size=(0.1, 20, 4), center=(9, 0, 2))])
    plan = aw.plan(robot, (0.4, 0.2, 0.5), cell, seed=0)
    framed = plan_recorder(plan).camera()
    whole = plan_recorder(plan, camera="scene").camera()
    distance = np.linalg.norm(framed.position - framed.target)
    assert distance < 4 * robot.reach < np.linalg.norm(whole.position - whole.target)
    fixed = plan_recorder(plan, camera=((3, 0, 1), (0, 0, 0.5))).camera()
    np.testing.assert_allclose(fixed.position, [3, 0, 1])
    with pytest.raises(aw.InvalidInputError, match="camera must be"):
        plan.save_html(tmp_path / "x.html", camera="top")


def test_repr_html_is_the_whole_page_escaped_in_an_iframe(paper_plans, tmp_path):
    plan = paper_plans[2]
    snippet = plan._repr_html_()
    match = re.fullmatch(r'<div><iframe srcdoc="([^"]*)" style="[^"]*" sandbox="allow-scripts"></iframe></div>', snippet)
    assert match, snippet[:200]
    inline = html.unescape(match.group(1))
    page = plan.save_html(tmp_path / "p.html").read_text(encoding="utf-8")
    # the same page, up to the random uuids meshcat gives its geometries inside the command blobs
    commands = re.compile(r'(<script type="application/json" id="armswarm-commands">)(.*?)(</script>)', re.S)
    assert commands.sub(r"\1\3", inline) == commands.sub(r"\1\3", page)
    assert len(json.loads(commands.search(inline).group(2))) == len(json.loads(commands.search(page).group(2))) > 20


def test_show_writes_the_page_and_opens_it_in_the_browser(paper_plans, tmp_path, monkeypatch):
    opened = []
    monkeypatch.setattr("webbrowser.open", opened.append)
    path = paper_plans[2].show(tmp_path / "shown.html")
    assert opened == [path.resolve().as_uri()] and path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_show_in_a_notebook_displays_the_inline_page(paper_plans, monkeypatch):
    pytest.importorskip("IPython")
    import IPython.display

    import armswarm.result

    shown = []
    monkeypatch.setattr(armswarm.result, "_in_notebook", lambda: True)
    monkeypatch.setattr(IPython.display, "display", shown.append)
    assert paper_plans[2].show() is None
    assert shown[0].data.startswith('<div><iframe srcdoc="&lt;!DOCTYPE html&gt;')


def _swatch(rec):
    return re.search(r'class="swatch" style="background:([^"]*)"></span>robot', rec.caption()).group(1)


def test_the_robot_swatch_shows_its_urdf_colours_largest_first(tiny, planar5):
    rec = Recorder()
    rec.add_robot(tiny, label="robot")
    # the red box (area 0.035 m^2) and the default-coloured rest (about 0.067 m^2)
    assert html.unescape(_swatch(rec)) == f"linear-gradient(90deg, #{LINK_COLOR:06x} 0% 50%, #cc1a1a 50% 100%)"
    collision = Recorder()
    collision.add_robot(planar5, label="robot")  # drawn from collision shapes: the link colour
    assert _swatch(collision) == f"#{LINK_COLOR:06x}"


def test_a_robot_from_pinocchio_models_is_drawn_from_its_visual_model(tiny_urdf, tmp_path):
    import pinocchio as pin

    path = tmp_path / "tiny.urdf"
    path.write_text(tiny_urdf)
    model, collision, visual = pin.buildModelsFromUrdf(str(path))
    robot = aw.Robot.from_pinocchio((model, collision, visual), tip="tip")
    rec = Recorder()
    drawing = rec.add_robot(robot, label="robot")
    assert drawing.source == "visual" and "#cc1a1a" in html.unescape(_swatch(rec))
    bare = aw.Robot.from_pinocchio((model, collision), tip="tip")  # no visual model: its collision shapes
    rec = Recorder()
    assert rec.add_robot(bare, label="robot").source == "collision"
    plan = aw.plan(bare, bare.fk(bare.clip(np.full(3, 0.4))), seed=0)
    assert plan.save_html(tmp_path / "bare.html").stat().st_size > 100_000
