"""A plan in a live meshcat server: a real meshcat-server process, asked back for the scene it keeps."""

from __future__ import annotations

import base64
import re

import pytest
import umsgpack

import armswarm as aw
from armswarm.viz.live import LIVE_COMMANDS, live_visualizer
from armswarm.viz.plan_html import plan_recorder


@pytest.fixture
def server():
    meshcat = pytest.importorskip("meshcat")
    vis = meshcat.Visualizer()  # starts meshcat-server in a subprocess of this test
    yield vis
    vis.window.server_proc.kill()
    vis.window.server_proc.wait(timeout=30)


def test_a_plan_sent_to_a_live_server_is_the_scene_it_keeps(paper_plans, server):
    plan = paper_plans[2]
    assert plan.show(meshcat=server) is server
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)', server.static_html())
    kept = [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]
    expected = [c for c in plan_recorder(plan).window.lowered() if c["type"] in LIVE_COMMANDS]
    paths = {(c["type"], c["path"]) for c in kept}
    assert {(c["type"], c["path"]) for c in expected if c["type"] != "delete"} <= paths
    assert any(c["type"] == "set_animation" for c in kept)
    assert any("/armswarm/robot" in c["path"] for c in kept) and any("/armswarm/obstacles" in c["path"] for c in kept)


def test_live_targets_that_are_not_servers_are_refused():
    from armswarm.viz import RecorderVisualizer

    with pytest.raises(aw.InvalidInputError, match="zmq URL"):
        live_visualizer("http://localhost:7000")
    with pytest.raises(aw.InvalidInputError, match="no server connection"):
        live_visualizer(RecorderVisualizer())
