"""The centre of plan(): one checked settings value, an inspectable problem, the collision world bound
once, and the stages that plan() is made of."""

import ast
import math
import pathlib

import numpy as np
import pinocchio as pin
import pytest
from import_graph import import_target

import armswarm as aw
from armswarm.errors import InvalidInputError, UnknownChoiceError
from armswarm.goal import Goal, rotation_angle
from armswarm.optim import Solver, SolverOptions

SRC = pathlib.Path(aw.__file__).parent


def test_an_unknown_option_is_refused_before_anything_runs_listing_the_valid_ones(planar5):
    calls = []
    with pytest.raises(UnknownChoiceError) as info:
        aw.plan(planar5, (22, 22), aw.paper_scene(2), pop_sise=30, callback=lambda s: calls.append(s))
    assert "pop_sise" in str(info.value) and "pop_size" in info.value.choices and "path_max_iter" in info.value.choices
    assert calls == []  # the swarm never started
    with pytest.raises(UnknownChoiceError, match="unknown optimizer option 'elites'"):
        Solver(lambda X: X.sum(axis=1), [(-1, 1)] * 3, "pso-c", elites=3)


def test_settings_are_checked_once_on_construction_and_frozen():
    s = aw.PlanSettings.from_options(method="de", pop_size=30, tol=0.5, swarm_tol="tol")
    assert s.method == "de" and s.swarm.pop_size == 30 and s.tol == 0.5 and s.swarm_tol == "tol"
    with pytest.raises(AttributeError):
        s.tol = 1.0
    for bad, match in [(dict(tol=True), "tol must be a finite number > 0"),
                       (dict(path_max_iter=-1), "path_max_iter must be an integer >= 0"),
                       (dict(path_time_budget_s=float("nan")), "path_time_budget_s must be a finite"),
                       (dict(singularity_band_deg=200), r"singularity_band_deg must be None or a number of degrees"),
                       (dict(method="de", pop_size=3), "needs pop_size >= 4"),
                       (dict(search_geometry="hull"), "unknown search_geometry 'hull'")]:
        with pytest.raises(InvalidInputError, match=match):
            aw.PlanSettings.from_options(**bad)
    assert aw.PlanSettings.from_options(tol=np.float32(0.1)).tol == pytest.approx(0.1)
    assert s.replace(method="pso-w").swarm.params == aw.PlanSettings().swarm.replace(method="pso-w").params


def test_a_settings_value_plans_exactly_as_the_same_keywords(planar5):
    kw = dict(method="qpso-c", pop_size=40, swarm_tol="tol", path=False)
    a = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=3, **kw)
    b = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=3, settings=aw.PlanSettings.from_options(**kw))
    np.testing.assert_array_equal(a.q, b.q)
    assert (a.iterations, a.evaluations, a.method) == (b.iterations, b.evaluations, "qpso-c")


def test_the_problem_is_an_inspectable_value_with_the_worlds_bound_once(planar5):
    scene = aw.paper_scene(2)
    problem = aw.build_problem(planar5, (22, 22), scene, tol=0.2, swarm_tol="auto")
    assert problem.goal.tol == 0.2 and problem.handover == pytest.approx(5.0) and problem.hands_over
    assert problem.search is planar5.collision_world(scene)  # planar5 has no meshes: searched as it is
    assert problem.exact is problem.search
    assert problem.singularity_band_rad == pytest.approx(math.radians(2.5))  # planar: the paper's band
    np.testing.assert_array_equal(problem.start, np.zeros(5))
    with pytest.raises(AttributeError):
        problem.handover = 1.0


def test_mesh_robots_search_their_cached_hulls_and_nothing_is_written_onto_the_robot(panda):
    shelf = aw.load_scene("shelf")
    before = set(vars(panda))
    problem = aw.build_problem(panda, (0.5, 0.0, 0.3), shelf)
    assert problem.search.robot is panda.convex_hulls is panda.with_convex_hulls()
    assert problem.exact.robot is panda and problem.search is not problem.exact
    added = set(vars(panda)) - before
    # only the robot's own cached properties, declared on the class
    assert added <= {"convex_hulls", "has_meshes", "is_planar", "workspace_radius"}, added
    hulls = panda.convex_hulls
    assert not hulls.has_meshes and hulls.convex_hulls is hulls
    assert hulls.self_collision_pairs == panda.self_collision_pairs


def test_the_world_answers_every_collision_question_of_its_robot_and_scene(planar5, rng):
    scene = aw.paper_scene(2)
    world = planar5.collision_world(scene)
    Q = rng.uniform(planar5.lower, planar5.upper, size=(200, 5))
    hit = world.in_collision(Q)
    np.testing.assert_array_equal(hit, planar5.in_collision(Q, scene))
    assert 0 < hit.sum() < len(Q)
    assert [world.collides(q) for q in Q] == list(hit)  # the unchecked single call agrees
    np.testing.assert_array_equal(world.clearance(Q) <= 0, hit)
    q = Q[np.flatnonzero(hit)[0]]
    assert world.colliding_pairs(q) == planar5.colliding_pairs(q, scene) != []
    padded = world.with_margin(1.0)
    assert padded is planar5.collision_world(scene, margin=1.0) and padded.margin == 1.0
    assert np.all(padded.in_collision(Q) >= hit)
    with pytest.raises(InvalidInputError, match="Q must have shape"):
        world.in_collision(np.zeros(4))


def test_load_robot_takes_a_urdf_path_as_the_cli_does(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(aw.library.robot_path("planar5").read_text())
    robot = aw.load_robot(path, tip="tip")
    assert robot.nq == 5 and robot.tip == "tip"
    assert aw.load_robot(str(path)).reach == pytest.approx(50.0)
    with pytest.raises(UnknownChoiceError, match=r"<file>\.urdf"):
        aw.load_robot("arm.stl")


def test_one_rotation_error_the_angle_of_the_so3_log(rng):
    R_goal = pin.exp3(rng.normal(size=3))
    Rs = np.array([pin.exp3(rng.normal(size=3) * s) for s in (1e-9, 1e-4, 0.5, 2.0, 3.1)])
    Rs = np.einsum("ij,sjk->sik", R_goal, Rs)
    batch = rotation_angle(R_goal, Rs)
    for R, angle in zip(Rs, batch):
        exact = np.linalg.norm(pin.log3(R_goal.T @ R))
        assert angle == pytest.approx(exact, rel=1e-7, abs=1e-15) and rotation_angle(R_goal, R) == angle
    goal = Goal.parse(np.block([[R_goal, np.ones((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]]), reach=1.0)
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = Rs[2], (1.0, 1.0, 4.0)
    assert goal.errors(pose) == pytest.approx((3.0, batch[2]))


def test_fk_and_fk_pose_are_one_loop_that_agrees_with_pinocchio(panda_lite, rng):
    Q = rng.uniform(panda_lite.lower, panda_lite.upper, size=(20, panda_lite.nq))
    poses = panda_lite.fk_pose(Q)
    np.testing.assert_array_equal(panda_lite.fk(Q), poses[:, :3, 3])
    data = panda_lite.model.createData()
    for q, pose in zip(Q, poses):
        pin.framesForwardKinematics(panda_lite.model, data, q)
        np.testing.assert_allclose(pose, data.oMf[panda_lite.tip_frame_id].homogeneous, atol=1e-12)
    chain = panda_lite.chain
    assert chain.joints == list(range(1, panda_lite.model.njoints)) and panda_lite.reach == chain.reach
    np.testing.assert_allclose(panda_lite.link_positions(Q[0])[-1], poses[0][:3, 3], atol=1e-12)


def test_a_plan_flattens_into_one_set_of_named_columns(planar5):
    p = aw.plan(planar5, (22, 22), aw.paper_scene(2), seed=0, path=True)
    row = p.row()
    assert [k for k in row if k.startswith("q")] == [f"q{i}" for i in range(5)]
    assert row["success"] is True and row["error"] == p.error and row["q3"] == p.q[3]
    assert row["path_waypoints"] == len(p.path) and row["duration_s"] == p.trajectory.duration
    assert all(isinstance(v, (bool, int, float, str, type(None))) for v in row.values())


def test_solver_options_are_one_checked_value_shared_by_solver_and_minimize():
    options = SolverOptions("de", pop_size=20, max_iter=15, n_elites=2)
    a = Solver(lambda X: (X**2).sum(axis=1), [(-2, 2)] * 3, seed=1, options=options).run()
    b = aw.minimize(lambda X: (X**2).sum(axis=1), [(-2, 2)] * 3, "de", seed=1, pop_size=20, max_iter=15, n_elites=2)
    np.testing.assert_array_equal(a.x, b.x)
    assert a.n_iter == b.n_iter == 15
    with pytest.raises(InvalidInputError, match="contradicts options.method"):
        Solver(lambda X: X.sum(axis=1), [(-1, 1)] * 3, "pso-w", options=options)


def _imports(module_file: pathlib.Path, package: str) -> set[str]:
    """Modules of ``armswarm`` this file imports (module-level or inside functions)."""
    out = set()
    for node in ast.walk(ast.parse(module_file.read_text())):
        if isinstance(node, ast.ImportFrom):
            target = import_target(node, package)
            out |= {target, *(f"{target}.{a.name}" for a in node.names)}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return {m for m in out if m.startswith("armswarm")}


def test_the_import_graph_has_no_cycle():
    modules = {}
    for f in SRC.rglob("*.py"):
        rel = f.relative_to(SRC.parent).with_suffix("")
        name = ".".join(rel.parts[:-1] if f.name == "__init__.py" else rel.parts)
        modules[name] = (f, name if f.name == "__init__.py" else name.rsplit(".", 1)[0])
    graph = {m: {t for t in _imports(f, pkg) if t in modules and t != m and not (m == "armswarm")}
             for m, (f, pkg) in modules.items()}
    state: dict[str, int] = {}

    def visit(m, trail):
        state[m] = 1
        for t in graph[m]:
            if state.get(t) == 1:
                raise AssertionError(" -> ".join([*trail, m, t]))
            if t not in state:
                visit(t, [*trail, m])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [])
    assert not {t for t in graph["armswarm.viz.plan_html"] if t.startswith("armswarm.planner")}


def test_settings_flatten_to_plain_json_values():
    import json

    s = aw.PlanSettings.from_options(method="qpso-w", tol=0.01, x0=np.zeros(5), callback=lambda state: False)
    d = s.to_dict()
    assert json.loads(json.dumps(d)) == d
    assert d["method"] == "qpso-w" and d["tol"] == 0.01 and d["x0"] is True and d["callback"] is True
    assert d["params"] == {"c1": 0.4, "c2": 0.6, "w_start": 0.9, "w_end": 0.4, "w_iters": 100, "qa_share": 0.3}
    assert set(d) == set(aw.PlanSettings.names())
