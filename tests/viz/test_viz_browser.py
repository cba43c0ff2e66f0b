"""The pages in real headless Chromium, offline: they load from file://, raise no errors, draw, and animate.

Needs the playwright package and Debian's /usr/bin/chromium (or $ARMSWARM_CHROMIUM); skipped
without them, except when $CI is set, where a missing browser fails.
"""

from __future__ import annotations

import io
import subprocess
import sys

import meshcat.geometry as mg
import numpy as np
import pytest
from PIL import Image

from armswarm.viz import Recorder, frame_box
from armswarm.viz.browser import next_frames, open_page
from armswarm.viz.recorder import OBSTACLE_COLOR
from armswarm.viz.screenshot import main as screenshot_main
from armswarm.viz.screenshot import screenshot_pages


def _image(png: bytes) -> np.ndarray:
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def _near(img: np.ndarray, color: int, tol: int = 60) -> float:
    """Fraction of pixels within ``tol`` (per channel, after allowing for shading) of a hue like ``color``."""
    rgb = np.array([(color >> s) & 255 for s in (16, 8, 0)])
    # shading scales a colour: compare directions (chromaticity) and demand some saturation
    norm = np.linalg.norm(img, axis=2, keepdims=True) + 1e-9
    cos = (img / norm) @ (rgb / np.linalg.norm(rgb))
    saturated = (img.max(axis=2) - img.min(axis=2)) > tol
    return float(np.mean((cos > 0.985) & saturated))


@pytest.fixture(scope="module")
def loaded(browser, paper_page):
    page, log = open_page(browser, paper_page, size=(960, 600))
    yield page, log
    page.context.close()


def test_page_loads_offline_without_errors(loaded):
    page, log = loaded
    assert log.blocked == [], f"the page tried to reach the network: {log.blocked}"
    assert log.page_errors == [] and log.console_errors == []
    assert page.evaluate("window.armswarm.ready") is True
    assert page.evaluate("window.armswarm.commands") > 20
    assert page.url.startswith("file://")


def test_screenshot_shows_robot_and_obstacles(loaded):
    page, _ = loaded
    page.evaluate("window.armswarm.seek(window.armswarm.duration)")
    next_frames(page, 3)
    img = _image(page.screenshot())
    colors = len(np.unique(img.reshape(-1, 3), axis=0))
    assert colors > 500, f"a nearly blank picture ({colors} colours)"
    assert _near(img, OBSTACLE_COLOR) > 0.02, "no obstacle-coloured pixels"
    assert _near(img, 0x4C72B0) > 0.005, "no robot-coloured pixels"
    page.evaluate("window.armswarm.play()")


def test_the_animation_plays(loaded):
    page, _ = loaded
    page.evaluate("window.armswarm.viewer.animator.reset(); window.armswarm.play()")
    page.wait_for_timeout(700)  # past the first hold: the arm is moving
    t1 = page.evaluate("window.armswarm.viewer.animator.time")
    a = _image(page.screenshot())
    page.wait_for_timeout(800)
    t2 = page.evaluate("window.armswarm.viewer.animator.time")
    b = _image(page.screenshot())
    assert t2 != t1
    changed = np.mean(np.any(a != b, axis=2))
    assert changed > 0.001, "two moments of the animation look the same"


def test_network_requests_would_be_caught(browser, tmp_path):
    rec = Recorder(title="probe")
    rec.vis["x"].set_object(mg.Sphere(1.0))
    path = rec.write_html(tmp_path / "probe.html")
    text = path.read_text().replace("</body>", '<img src="https://example.invalid/x.png"></body>')
    path.write_text(text)
    page, log = open_page(browser, path)
    page.context.close()
    assert log.blocked == ["https://example.invalid/x.png"]  # the guard itself works


def test_pinocchio_drawn_page_loads(browser, tiny, tiny_urdf, tmp_path):
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

    rec = Recorder(view="3d")
    viz = MeshcatVisualizer(tiny.model, tiny.collision_model, pin.buildGeomFromUrdfString(tiny.model, tiny_urdf,
                                                                                         pin.VISUAL))
    viz.initViewer(viewer=rec.vis)
    viz.loadViewerModel()
    for k, q in enumerate(np.linspace([0, 0, 0], [1.0, 0.5, -0.5], 10)):
        with rec.window.at_time(0.1 * k):
            viz.display(q)
    rec.set_camera(view=frame_box([-0.5, -0.5, 0], [0.5, 0.5, 0.6]))
    page, log = open_page(browser, rec.write_html(tmp_path / "pin.html"), size=(640, 400))
    img = _image(page.screenshot())
    page.context.close()
    assert log.blocked == [] and log.page_errors == [] and log.console_errors == []
    assert _near(img, 0xCC1A1A) > 0.0005  # the red link of the URDF


def test_screenshot_pages_at_a_time(browser, paper_page, tmp_path):
    (start,) = screenshot_pages([(paper_page, tmp_path / "start.png")], time=0.0, size=(640, 400), browser=browser)
    (end,) = screenshot_pages([(paper_page, tmp_path / "end.png")], size=(640, 400), browser=browser)
    a, b = _image(start.read_bytes()), _image(end.read_bytes())
    assert a.shape == (400, 640, 3) and np.mean(np.any(a != b, axis=2)) > 0.001  # start pose vs goal pose


def test_screenshot_command_line(browser, paper_page, tmp_path):
    png = tmp_path / "shot.png"
    done = subprocess.run([sys.executable, "-m", "armswarm.viz.screenshot", str(paper_page), str(png),
                           "--size", "640x400", "--time", "1.0"], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert Image.open(png).size == (640, 400)
    with pytest.raises(SystemExit):  # pages and PNGs come in pairs
        screenshot_main([str(paper_page)])
    assert screenshot_main([str(tmp_path / "missing.html"), str(png)]) == 2


def test_screenshots_hide_meshcat_controls(browser, paper_page):
    from armswarm.viz.browser import hide_controls

    page, _ = open_page(browser, paper_page, size=(640, 400))
    try:
        visible = "() => [...document.querySelectorAll('.dg.main')].some(e => getComputedStyle(e).display !== 'none')"
        assert page.evaluate(visible) is True  # the viewer has its "Open Controls" panel
        assert "Open Controls" in page.evaluate("document.body.innerText")
        hide_controls(page)
        assert page.evaluate(visible) is False
    finally:
        page.context.close()


def test_the_inline_notebook_page_runs_in_its_iframe(browser, paper_plans, tmp_path):
    host = tmp_path / "notebook.html"
    host.write_text(f"<!DOCTYPE html><html><body>{paper_plans[2]._repr_html_()}</body></html>", encoding="utf-8")
    context = browser.new_context(viewport={"width": 800, "height": 560})
    try:
        page = context.new_page()
        errors = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.goto(host.resolve().as_uri(), wait_until="load")
        (frame,) = [f for f in page.frames if f is not page.main_frame]
        frame.wait_for_function("() => window.armswarm && window.armswarm.ready === true", timeout=30_000)
        assert errors == [] and frame.evaluate("window.armswarm.commands") > 20
    finally:
        context.close()
