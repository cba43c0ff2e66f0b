"""Plans as pages: what is animated (trajectory, path or straight line), the swarm record, save_plan_html."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import armswarm as aw
from armswarm.errors import InvalidInputError
from armswarm.viz import save_plan_html, trajectory_of, trajectory_source
from armswarm.viz.plan_html import plan_caption


def test_trajectory_is_used_when_present():
    traj = SimpleNamespace(t=np.array([1.0, 1.5, 3.0]), q=np.arange(6.0).reshape(3, 2))
    plan = SimpleNamespace(q=np.array([4.0, 5.0]), start=np.zeros(2), trajectory=traj)
    t, Q = trajectory_of(plan)
    assert t == pytest.approx([0.0, 0.5, 2.0]) and Q is traj.q
    assert trajectory_source(plan).startswith("timed path")


def test_path_waypoints_are_timed_by_distance():
    plan = SimpleNamespace(q=np.array([3.0, 0.0]), start=np.zeros(2), trajectory=None,
                           path=np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0]]))
    t, Q = trajectory_of(plan, duration=3.0)
    assert t == pytest.approx([0.0, 1.0, 3.0]) and Q[-1] == pytest.approx([3.0, 0.0])


def test_straight_line_without_path_or_trajectory():
    plan = SimpleNamespace(q=np.array([1.0, -1.0]), start=np.array([0.0, 1.0]))
    t, Q = trajectory_of(plan, duration=2.0, samples=5)
    assert t == pytest.approx(np.linspace(0, 2, 5))
    assert Q[0] == pytest.approx([0.0, 1.0]) and Q[-1] == pytest.approx([1.0, -1.0])
    assert "not collision-checked" in trajectory_source(plan)
    bad = SimpleNamespace(q=np.zeros(2), trajectory=SimpleNamespace(t=np.zeros(3), q=np.zeros((3, 5))))
    with pytest.raises(InvalidInputError):
        trajectory_of(bad)


def test_swarm_record_keeps_the_best_of_every_iteration(paper_plans):
    plan = paper_plans[2]
    assert len(plan.swarm_best) >= plan.iterations >= 1
    assert all(q.shape == (5,) for q in plan.swarm_best)
    seen = []
    robot = aw.load_robot("planar5")
    stopped = aw.plan(robot, (22, 22), aw.paper_scene(1), seed=0, swarm_tol="tol",
                      callback=lambda s: seen.append(s.iteration) or s.iteration >= 2)
    assert seen[:3] == [0, 1, 2] and len(stopped.swarm_best) == len(seen)


def test_caption_names_method_and_numbers(paper_plans):
    title, lines = plan_caption(paper_plans[2])
    assert "PSO-C" in title and "planar5" in title and "paper-2" in title
    text = " ".join(lines)
    for word in ("error", "clearance", "iteration", "ms", "success"):
        assert word in text
    assert f"{paper_plans[2].iterations} iteration{'' if paper_plans[2].iterations == 1 else 's'} ·" in text


def test_save_plan_html_layers(paper_plans, tmp_path):
    plan = paper_plans[1]
    with_ghosts = save_plan_html(plan, tmp_path / "a.html").read_text()
    without = save_plan_html(plan, tmp_path / "b.html", swarm=False).read_text()
    assert "best particle per iteration" in with_ghosts and "best particle per iteration" not in without
    given = save_plan_html(plan, tmp_path / "c.html", swarm_configs=[plan.start, plan.q], title="mine").read_text()
    assert "<title>mine</title>" in given and "best particle per iteration" in given
    no_obstacles = save_plan_html(paper_plans[0], tmp_path / "d.html").read_text()
    assert ">obstacles<" not in no_obstacles


def test_plan_without_robot_is_refused(tmp_path):
    with pytest.raises(InvalidInputError, match="no robot"):
        save_plan_html(SimpleNamespace(robot=None), tmp_path / "x.html")


def test_pose_goal_draws_its_frame(planar5, tmp_path):
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    plan = SimpleNamespace(robot=planar5, q=np.full(5, 0.2), start=np.zeros(5), goal=np.array([20.0, 20.0, 0.0]),
                           goal_rotation=rz, rotation_error=1e-3, error=1e-9, clearance=2.0, iterations=3,
                           time_s=0.01, method="de", scene=None, success=True, status="converged")
    page = save_plan_html(plan, tmp_path / "pose.html").read_text()
    assert "rotation error 0.001 rad" in page
    rec = aw.viz.plan_recorder(plan)
    frame = next(c for c in rec.window.lowered() if c["path"] == "/meshcat/armswarm/goal_frame"
                 and c["type"] == "set_transform")
    assert np.array(frame["matrix"]).reshape(4, 4).T[:3, :3] == pytest.approx(rz)
    with pytest.raises(InvalidInputError):
        rec.add_goal((0, 0, 0), rotation=np.ones((3, 3)), name="bad")
