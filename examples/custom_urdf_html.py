"""HTML animations for robots other than the paper's: a longer planar arm, a small 3-D arm, a Panda.

    python examples/custom_urdf_html.py [--out custom-html]

writes
    planar6.html      Robot.planar with other link lengths, an L-shaped prism and a disc
    tiny3d.html       a 4-DOF arm written below as URDF text (visual boxes and cylinders), over a wall
    tiny3d-pin.html   the same arm drawn by Pinocchio's own MeshcatVisualizer into the recorder
    panda.html        the Franka Panda with its visual meshes, reaching into a shelf
                      (only when the example-robot-data package is installed)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import armswarm as aw
from armswarm.library import example_robot_data_dir
from armswarm.viz import Recorder, save_plan_html, trajectory_of

# A small spatial arm: yaw at the base, then three pitch joints; lengths in metres.
TINY3D_URDF = """<?xml version="1.0"?>
<robot name="tiny3d">
  <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="blue"><color rgba="0.25 0.42 0.75 1"/></material>
  <material name="dark"><color rgba="0.15 0.16 0.2 1"/></material>
  <link name="base_link">
    <visual><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.07" length="0.05"/></geometry>
      <material name="grey"/></visual>
    <collision><origin xyz="0 0 0.025"/><geometry><cylinder radius="0.07" length="0.05"/></geometry></collision>
  </link>
  <joint name="yaw" type="revolute">
    <parent link="base_link"/><child link="turret"/><origin xyz="0 0 0.05"/><axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="10" velocity="2"/>
  </joint>
  <link name="turret">
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.045" length="0.1"/></geometry>
      <material name="dark"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.045" length="0.1"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/><child link="upper_arm"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-1.9" upper="1.9" effort="10" velocity="2"/>
  </joint>
  <link name="upper_arm">
    <visual><origin xyz="0 0 0.15"/><geometry><box size="0.05 0.05 0.3"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0 0 0.15"/><geometry><box size="0.05 0.05 0.3"/></geometry></collision>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/><origin xyz="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="10" velocity="2"/>
  </joint>
  <link name="forearm">
    <visual><origin xyz="0 0 0.125"/><geometry><box size="0.04 0.04 0.25"/></geometry><material name="blue"/></visual>
    <collision><origin xyz="0 0 0.125"/><geometry><box size="0.04 0.04 0.25"/></geometry></collision>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="forearm"/><child link="hand"/><origin xyz="0 0 0.25"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="2"/>
  </joint>
  <link name="hand">
    <visual><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry>
      <material name="dark"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><cylinder radius="0.02" length="0.1"/></geometry></collision>
  </link>
  <joint name="tool" type="fixed"><parent link="hand"/><child link="tip"/><origin xyz="0 0 0.12"/></joint>
  <link name="tip"/>
</robot>
"""

TINY3D_SCENE = aw.Scene((
    aw.Box(size=(0.8, 0.9, 0.04), center=(0.25, 0.0, -0.03), name="table"),
    aw.Box(size=(0.05, 0.5, 0.22), center=(0.32, 0.0, 0.11), name="wall"),
    aw.Sphere(radius=0.06, center=(0.15, 0.3, 0.4), name="ball"),
), name="wall")


def planar6(out: Path) -> Path:
    """A 6-link planar arm of other lengths among an L-shaped prism and a disc."""
    robot = aw.Robot.planar([12, 10, 8, 6, 4, 3], limits=np.radians(120), name="planar6")
    scene = aw.Scene((aw.Prism([(15, 5), (30, 5), (30, 20), (24, 20), (24, 11), (15, 11)], name="L-block"),
                      aw.Sphere(radius=4.0, center=(8.0, 20.0, 0.0), name="disc")), name="L-and-disc")
    plan = aw.plan(robot, (28, 26), scene, method="de", seed=1)
    return save_plan_html(plan, out / "planar6.html")


def tiny3d(out: Path) -> Path:
    """The 4-DOF arm above reaching over a wall; its URDF visuals are drawn."""
    robot = aw.Robot.from_urdf_string(TINY3D_URDF, tip="tip")
    plan = aw.plan(robot, (0.45, 0.05, 0.12), TINY3D_SCENE, method="pso-c", seed=0)
    return save_plan_html(plan, out / "tiny3d.html")


def tiny3d_pinocchio(out: Path) -> Path:
    """The same arm drawn by Pinocchio's MeshcatVisualizer into a Recorder, keyframe by keyframe."""
    import pinocchio as pin
    from pinocchio.visualize import MeshcatVisualizer

    robot = aw.Robot.from_urdf_string(TINY3D_URDF, tip="tip")
    visual = pin.buildGeomFromUrdfString(robot.model, TINY3D_URDF, pin.VISUAL)
    rec = Recorder(title="tiny3d, drawn by pinocchio.visualize.MeshcatVisualizer", view="3d")
    viz = MeshcatVisualizer(robot.model, robot.collision_model, visual)
    viz.initViewer(viewer=rec.vis)  # rec.vis is a meshcat Visualizer that records
    viz.loadViewerModel(rootNodeName="pinocchio")
    rec.add_obstacles(TINY3D_SCENE)
    plan = aw.plan(robot, (0.45, 0.05, 0.12), TINY3D_SCENE, method="pso-c", seed=0)
    rec.add_goal(plan.goal, radius=0.02)
    t, Q = trajectory_of(plan)
    viz.display(Q[0])
    for tk, q in zip(t, Q):
        with rec.at_time(tk):  # set_transform commands become animation keys
            viz.display(q)
    rec.add_trace(robot.fk(Q))
    rec.include([-0.2, -0.35, 0.0], [0.65, 0.4, 0.5])  # the arm, drawn by Pinocchio, is not measured
    rec.set_caption(lines=[f"{plan.status}, error {plan.error:.2e} m, clearance {plan.clearance:.3f} m"])
    return rec.write_html(out / "tiny3d-pin.html")


def panda(out: Path) -> Path | None:
    """The Franka Panda (example-robot-data) reaching into the shelf scene; None when not installed."""
    share = example_robot_data_dir()
    if share is None:
        print("example-robot-data is not installed: no panda.html")
        return None
    urdf = share / "robots" / "panda_description" / "urdf" / "panda.urdf"
    robot = aw.Robot.from_urdf(urdf, tip="panda_hand_tcp", package_dirs=[share.parent],
                               locked_joints={"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02})
    shelf = aw.Scene.from_file(Path(__file__).parent / "scenes" / "shelf.toml")
    # The Panda's base mesh dips below z = 0, into the shelf scene's table top: leave the table out.
    scene = aw.Scene(tuple(ob for ob in shelf if ob.name != "table"), name="shelf")
    plan = aw.plan(robot, (0.55, 0.0, 0.25), scene, method="pso-c", seed=0,
                   start=[0.0, -0.6, 0.0, -2.2, 0.0, 1.6, 0.8])
    return save_plan_html(plan, out / "panda.html")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("custom-html"), help="folder for the pages")
    args = parser.parse_args()
    for make in (planar6, tiny3d, tiny3d_pinocchio, panda):
        page = make(args.out)
        if page is not None:
            print(f"{page}  ({page.stat().st_size / 1e6:.2f} MB)")


if __name__ == "__main__":
    main()
