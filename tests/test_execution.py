"""Execution under feedback control (armswarm.execution, armswarm.control): forward dynamics against the
analytic pendulum, computed torque against its closed-form torque and error dynamics, saturation at the
URDF's effort limits, the executed clearance against the pendulum's analytic distance, refused inputs,
and the page with the planned and the executed arm."""

from __future__ import annotations

import base64
import json
import math
import re

import numpy as np
import pytest
import umsgpack

import armswarm as aw
from armswarm.control import Dynamics, held_spectral_radius
from armswarm.errors import InvalidInputError, RobotModelError
from armswarm.path import Trajectory

MASS, LENGTH, BALL, G = 2.0, 0.5, 0.05, 9.81


def pendulum_urdf(effort: float | None = 100.0, *, second_link_mass: float | None = None,
                  second_link_offset: float = 0.2) -> str:
    """One link swinging about y, a point mass MASS at LENGTH below the axis (hanging at q = 0), a ball of
    radius BALL around it as its collision shape, the tip frame ``mass`` at it; ``effort=None``: no
    <limit> (a continuous joint); ``second_link_mass``: a second joint at the mass carrying that mass
    ``second_link_offset`` below it (0: no <inertial>)."""
    limit = f'<limit lower="-3" upper="3" velocity="10" effort="{effort:g}"/>' if effort is not None else ""
    kind = "revolute" if effort is not None else "continuous"
    second = ""
    if second_link_mass is not None:
        inertial = (f'<inertial><origin xyz="0 0 -{second_link_offset}"/><mass value="{second_link_mass}"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" '
                    'iyz="0"/></inertial>' if second_link_mass else "")
        second = (f'<link name="second">{inertial}</link><joint name="j2" type="revolute"><parent link="bob"/>'
                  f'<child link="second"/><origin xyz="0 0 -{LENGTH}"/><axis xyz="0 1 0"/>'
                  '<limit lower="-3" upper="3" velocity="10" effort="100"/></joint>')
    return f"""<robot name="pendulum">
  <link name="base"/>
  <link name="bob">
    <inertial><origin xyz="0 0 -{LENGTH}"/><mass value="{MASS}"/>
      <inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 -{LENGTH}"/><geometry><sphere radius="{BALL}"/></geometry></collision>
  </link>
  <joint name="j1" type="{kind}"><parent link="base"/><child link="bob"/><axis xyz="0 1 0"/>{limit}</joint>
  <link name="mass"/>
  <joint name="to_mass" type="fixed"><parent link="bob"/><child link="mass"/><origin xyz="0 0 -{LENGTH}"/></joint>
  {second}
</robot>"""


def bob_position(q: np.ndarray) -> np.ndarray:
    """Where the pendulum's mass is: R_y(q) (0, 0, -LENGTH)."""
    q = np.asarray(q, dtype=float).reshape(-1)
    return np.column_stack([-LENGTH * np.sin(q), np.zeros_like(q), -LENGTH * np.cos(q)])


class NoTorque:
    """A controller that commands nothing: the free swing."""

    def torque(self, dynamics, t, q, qd, q_ref, qd_ref, qdd_ref):
        return np.zeros(dynamics.nq)


@pytest.fixture(scope="module")
def pendulum() -> aw.Robot:
    return aw.Robot.from_urdf_string(pendulum_urdf(), tip="mass")


def _motion(robot: aw.Robot, a, b, *, velocity: float = 1.0, acceleration: float = 2.0) -> Trajectory:
    nq = robot.nq
    return Trajectory(np.array([a, b], dtype=float).reshape(2, nq), np.full(nq, velocity), np.full(nq, acceleration))


def test_free_swing_has_the_small_angle_period():
    robot = aw.Robot.from_urdf_string(pendulum_urdf(), tip="mass")
    theta0 = 0.01
    ex = aw.simulate(robot, _motion(robot, [0.0], [0.0]), controller=NoTorque(), settle_s=3.0, q0=[theta0],
                     rate_hz=2000)
    q = ex.q[:, 0]
    k = np.nonzero(np.sign(q[:-1]) != np.sign(q[1:]))[0]
    crossings = ex.t[k] - q[k] * (ex.t[k + 1] - ex.t[k]) / (q[k + 1] - q[k])
    period = 2 * np.mean(np.diff(crossings))
    # T = 2 pi sqrt(l/g) (1 + theta0^2 / 16 + ...)
    assert period == pytest.approx(2 * math.pi * math.sqrt(LENGTH / G) * (1 + theta0**2 / 16), rel=1e-6)
    assert len(crossings) >= 4


def test_free_swing_conserves_energy():
    robot = aw.Robot.from_urdf_string(pendulum_urdf(), tip="mass")
    ex = aw.simulate(robot, _motion(robot, [0.0], [0.0]), controller=NoTorque(), settle_s=2.0, q0=[1.2])
    q, qd = ex.q[:, 0], ex.qd[:, 0]
    energy = 0.5 * MASS * LENGTH**2 * qd**2 - MASS * G * LENGTH * np.cos(q)
    assert np.ptp(energy) < 1e-9 * MASS * G * LENGTH
    assert np.max(np.abs(qd)) > 1.0  # it swung
    assert ex.tip == pytest.approx(bob_position(q), abs=1e-12)


def test_computed_torque_commands_the_pendulum_closed_form(pendulum):
    ex = aw.simulate(pendulum, _motion(pendulum, [0.0], [1.2]))
    kp, kd = (2 * math.pi * 5.0) ** 2, 2 * (2 * math.pi * 5.0)
    traj = ex.trajectory
    _, _, qdd_ref = traj.evaluate_all(ex.t)
    qdd_ref[ex.t > traj.duration] = 0.0
    q, qd = ex.q[:, 0], ex.qd[:, 0]
    command = qdd_ref[:, 0] + kd * (ex.qd_ref[:, 0] - qd) + kp * (ex.q_ref[:, 0] - q)
    expected = MASS * LENGTH**2 * command + MASS * G * LENGTH * np.sin(q)
    assert ex.tau[:, 0] == pytest.approx(expected, abs=1e-9)
    assert ex.max_joint_error < 1e-4 and ex.final_joint_error < 1e-8 and not ex.saturated
    assert ex.t[-1] == pytest.approx(traj.duration + 0.5, abs=1e-3) and ex.completed


def test_exact_model_tracks_and_the_error_vanishes_with_the_step():
    robot = aw.load_robot("mbm-panda")
    a = robot.named_states["ready"]
    traj = _motion(robot, a, robot.clip(a + np.array([0.5, -0.4, 0.3, 0.5, -0.6, 0.4, 0.8])))
    errors = [aw.simulate(robot, traj, rate_hz=rate, settle_s=0.1).max_joint_error for rate in (500, 1000, 2000)]
    assert errors[2] < 1e-5
    # the torque's zero-order hold is the only error with the exact model: it shrinks as the step does
    assert errors[0] / errors[1] > 1.8 and errors[1] / errors[2] > 1.8


def test_an_initial_error_decays_as_the_critically_damped_closed_form():
    robot = aw.load_robot("mbm-panda")
    q = robot.named_states["ready"]
    E0 = 0.005  # small enough that no joint saturates (0.02 rad asks joint 6 for 15 N m beyond its 12)
    e0 = np.zeros(robot.nq)
    e0[1] = E0
    ex = aw.simulate(robot, _motion(robot, q, q), settle_s=0.4, q0=q + e0)
    assert not ex.saturated
    w = 2 * math.pi * 5.0
    e = ex.q[:, 1] - q[1]
    assert e == pytest.approx(E0 * (1 + w * ex.t) * np.exp(-w * ex.t), abs=E0 * 0.03)
    # the same error dynamics with the torque held over each step, stepped exactly
    dt = 1 / ex.rate_hz
    A = np.array([[1 - w**2 * dt**2 / 2, dt - 2 * w * dt**2 / 2], [-w**2 * dt, 1 - 2 * w * dt]])
    state, held = np.array([E0, 0.0]), []
    for _ in ex.t:
        held.append(state[0])
        state = A @ state
    assert e == pytest.approx(np.array(held), abs=E0 * 1e-3)
    others = np.delete(ex.q - q, 1, axis=1)
    assert np.max(np.abs(others)) < 1e-3 * E0  # the joints' errors are decoupled
    assert held_spectral_radius(w**2, 2 * w, dt) < 1


def test_a_trajectory_beyond_the_effort_limit_saturates_and_tracks_worse():
    weak = aw.Robot.from_urdf_string(pendulum_urdf(effort=6.0), tip="mass")  # gravity alone needs 9.81 at 90 deg
    free = aw.Robot.from_urdf_string(pendulum_urdf(effort=None), tip="mass")
    a, b = [0.0], [1.5]
    clipped = aw.simulate(weak, _motion(weak, a, b))
    unlimited = aw.simulate(free, _motion(free, a, b))
    assert clipped.saturated and clipped.saturated_joints == ("j1",) and clipped.saturated_steps > 100
    assert np.max(np.abs(clipped.tau)) == pytest.approx(6.0) and clipped.peak_torque[0] > 6.0
    assert not unlimited.saturated and unlimited.unlimited_joints == ("j1",) and unlimited.effort_limit[0] == np.inf
    assert clipped.max_joint_error > 100 * unlimited.max_joint_error and clipped.max_joint_error > 0.1
    assert "no effort limit" in unlimited.summary()


def test_the_executed_clearance_is_the_pendulums_analytic_distance(pendulum):
    center, radius = np.array([-0.45, 0.0, -0.1]), 0.04
    scene = aw.Scene([aw.Sphere(radius=radius, center=tuple(center))])
    runs = {}
    for goal, touches in ((0.9, False), (1.5, True)):
        ex = runs[goal] = aw.simulate(pendulum, _motion(pendulum, [0.0], [goal]), scene)
        analytic = np.linalg.norm(bob_position(ex.q[:, 0]) - center, axis=1) - BALL - radius
        planned = np.linalg.norm(bob_position(ex.q_ref[:, 0]) - center, axis=1) - BALL - radius
        assert ex.clearance == pytest.approx(analytic.min(), abs=1e-9)
        assert ex.planned_clearance == pytest.approx(planned.min(), abs=1e-9)
        assert ex.touched is touches and ex.self_clearance == math.inf  # one link: no pair of its own
        if touches:
            assert ex.first_contact_s == pytest.approx(ex.t[np.argmax(analytic <= 0)])
        else:
            assert ex.first_contact_s is None and ex.clearance > 0
    sparse = aw.simulate(pendulum, _motion(pendulum, [0.0], [0.9]), scene, clearance_every=50)
    checked = np.append(np.arange(0, len(sparse.t), 50), len(sparse.t) - 1)
    analytic = np.linalg.norm(bob_position(sparse.q[checked, 0]) - center, axis=1) - BALL - radius
    assert sparse.clearance == pytest.approx(analytic.min(), abs=1e-9) and sparse.clearance >= runs[0.9].clearance


def test_a_robot_without_inertias_is_refused_naming_its_links(planar5):
    with pytest.raises(RobotModelError, match="cannot be simulated") as info:
        aw.simulate(planar5, _motion(planar5, np.zeros(5), np.full(5, 0.3)))
    for link in ("link1", "link5"):
        assert link in str(info.value)
    assert isinstance(info.value, InvalidInputError)
    # one massless link at the end of a chain that otherwise has mass: only it is named
    two = aw.Robot.from_urdf_string(pendulum_urdf(second_link_mass=0.0))
    with pytest.raises(RobotModelError, match=r"joint j2 moves no inertia \(link without mass \(no <inertial> in the URDF\): second\)"):
        Dynamics(two)
    Dynamics(aw.Robot.from_urdf_string(pendulum_urdf(second_link_mass=0.5)))  # with a mass it is fine
    on_axis = aw.Robot.from_urdf_string(pendulum_urdf(second_link_mass=0.5, second_link_offset=0))
    with pytest.raises(RobotModelError, match="joint j2 moves no inertia \\(the masses it moves lie on its axis"):
        Dynamics(on_axis)  # a point mass on the joint's own axis: nothing for j2 to turn


@pytest.mark.parametrize("options, words", [
    ({"rate_hz": 0}, "rate_hz"), ({"rate_hz": "fast"}, "rate_hz"), ({"rate_hz": math.nan}, "rate_hz"),
    ({"rate_hz": 5}, "unstable at rate_hz=5"), ({"rate_hz": 1e9}, "control steps"),
    ({"settle_s": -1}, "settle_s"), ({"controller": object()}, "controller must be"),
    ({"controller": "pd"}, "controller must be"), ({"q0": [0.0, 1.0]}, "q0"), ({"qd0": "x"}, "qd0"),
    ({"clearance_every": 0}, "clearance_every"),
    ({"controller": aw.ComputedTorque(kp=[1.0, 2.0])}, "one per joint"),
])
def test_bad_options_are_refused(pendulum, options, words):
    with pytest.raises(InvalidInputError, match=re.escape(words)):
        aw.simulate(pendulum, _motion(pendulum, [0.0], [0.5]), **options)


def test_bad_gains_and_trajectories_are_refused(pendulum):
    for gains in ({"kp": -1.0}, {"kd": [1.0, math.inf]}, {"kp": "high"}, {"frequency_hz": 0}, {"damping": -0.5}):
        with pytest.raises(InvalidInputError, match="ComputedTorque"):
            aw.ComputedTorque(**gains)
    with pytest.raises(InvalidInputError, match="trajectory must be"):
        aw.simulate(pendulum, np.zeros((3, 1)))
    with pytest.raises(InvalidInputError, match="robot has 1 joints"):
        aw.simulate(pendulum, Trajectory(np.zeros((2, 2)) + [[0, 0], [1, 1]], np.ones(2), np.ones(2)))


def test_user_gains_per_joint_set_the_error_dynamics(pendulum):
    ct = aw.ComputedTorque(kp=400.0, kd=[10.0])
    kp, kd = ct.gains(1)
    assert kp.tolist() == [400.0] and kd.tolist() == [10.0]
    assert aw.ComputedTorque(frequency_hz=2.0, damping=0.5).gains(3)[1] == pytest.approx([2 * 0.5 * 2 * math.pi * 2] * 3)
    ex = aw.simulate(pendulum, _motion(pendulum, [0.0], [0.0]), controller=ct, q0=[0.01], settle_s=1.0)
    # underdamped (zeta = 10 / (2 * 20) = 0.25): it overshoots, as e'' + 10 e' + 400 e = 0 does
    wd = math.sqrt(400 - 25)
    closed = 0.01 * np.exp(-5 * ex.t) * (np.cos(wd * ex.t) + 5 / wd * np.sin(wd * ex.t))
    assert ex.q[:, 0] == pytest.approx(closed, abs=0.01 * 0.05)
    zeta = 0.25
    assert ex.q[:, 0].min() == pytest.approx(-0.01 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=0.02)


def _blobs(page: str) -> list[dict]:
    match = re.search(r'<script type="application/json" id="armswarm-commands">(.*?)</script>', page, re.S)
    assert match
    return [umsgpack.unpackb(base64.b64decode(b)) for b in json.loads(match.group(1))]


def _tracks(blobs: list[dict]) -> dict[str, dict[str, list]]:
    """Animated node path -> track name -> keys (time in frames, value)."""
    out: dict[str, dict[str, list]] = {}
    for blob in blobs:
        if blob.get("type") == "set_animation":
            for clip in blob["animations"]:
                out[clip["path"]] = {track["name"]: track["keys"] for track in clip["clip"]["tracks"]}
    return out


ROOT = "/meshcat/armswarm/"


def test_the_page_shows_the_planned_and_the_executed_arm(pendulum, tmp_path):
    scene = aw.Scene([aw.Sphere(radius=0.04, center=(-0.45, 0.0, -0.1))])
    ex = aw.simulate(pendulum, _motion(pendulum, [0.0], [0.9]), scene, settle_s=0.5)
    page = ex.save_html(tmp_path / "pendulum.html").read_text()
    blobs = _blobs(page)
    objects = {b["path"] for b in blobs if b.get("type") == "set_object"}
    assert {ROOT + "robot/j01_j1/bob_0", ROOT + "executed/j01_j1/bob_0", ROOT + "executed_trace"} <= objects
    tracks = _tracks(blobs)
    planned, executed = tracks[ROOT + "robot/j01_j1"], tracks[ROOT + "executed/j01_j1"]
    # every key poses its arm at its own motion: the rotation about y by q at that time (after a 0.5 s rest)
    fps, hold = 30.0, 0.5
    for keys, q in ((executed[".quaternion"], ex.q[:, 0]), (planned[".quaternion"], ex.q_ref[:, 0])):
        for key in keys[1::7]:
            x, y, z, w = key["value"]
            at = min(max(key["time"] / fps - hold, 0.0), ex.t[-1])
            assert 2 * math.atan2(y, w) == pytest.approx(np.interp(at, ex.t, q), abs=1e-6) and abs(x) + abs(z) < 1e-9
    assert "executed arm" in page and "max joint error" in page


def test_panda_plan_executes_within_a_millimetre_without_contact(tmp_path):
    robot = aw.load_robot("mbm-panda")
    scene = aw.Scene([aw.Box(size=(0.1, 0.1, 0.4), center=(0.45, 0.0, 0.45))], name="post")
    start = robot.named_states["ready"]
    plan = aw.plan(robot, (0.35, 0.35, 0.4), scene, start=start, tol=1e-3, seed=0)
    assert plan.success and plan.trajectory is not None
    ex = plan.simulate()
    assert ex.completed and not ex.saturated and not ex.touched
    assert ex.max_joint_error < 1e-3 and ex.max_tip_error < 1e-3 and ex.final_tip_error < 1e-6
    assert ex.clearance > 0 and ex.clearance == pytest.approx(ex.planned_clearance, abs=1e-3)
    assert ex.clearance == pytest.approx(robot.clearance(ex.q, scene, self_collision=False).min())
    assert ex.self_clearance == pytest.approx(ex.planned_self_clearance, abs=1e-3) and ex.self_clearance > 0
    # the same path three times as fast: the wrist's 12 N m no longer suffice, and the motion drifts off the plan
    fast = Trajectory(plan.path, plan.trajectory.velocity_limit * 3, plan.trajectory.acceleration_limit * 6)
    hurried = aw.simulate(robot, fast, scene)
    assert hurried.saturated and set(hurried.saturated_joints) <= set(robot.joint_names[4:])
    assert hurried.max_joint_error > 100 * ex.max_joint_error
    blobs = _blobs(plan.save_html(tmp_path / "panda.html", execution=ex).read_text())
    assert ROOT + "executed/j01_panda_joint1" in _tracks(blobs) and ROOT + "robot/j01_panda_joint1" in _tracks(blobs)
    assert ex.save_html(tmp_path / "same.html").read_text().count("executed arm") >= 1
    no_path = aw.plan(robot, (0.35, 0.35, 0.4), scene, start=start, tol=1e-3, seed=0, path=False)
    with pytest.raises(InvalidInputError, match="no trajectory"):
        no_path.simulate()
