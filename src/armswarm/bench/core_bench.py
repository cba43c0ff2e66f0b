"""Cost per configuration of Robot.fk / in_collision / clearance against the raw Pinocchio calls.

Run: ``python -m armswarm.bench.core_bench`` (prints a Markdown table). Each cell is the median
over repeats, ours and the raw call measured alternately in the same run so machine noise hits
both alike.
"""

from __future__ import annotations

import platform
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..library import example_robot_data_dir, load_robot
from ..robot import Robot
from ..scenarios import paper_scene
from ..scene import Box, Scene
from ..tables import markdown_table


def _median_time(fn: Callable[[], object], min_time_s: float = 0.05, repeats: int = 7) -> float:
    fn()  # warm-up (pool creation, caches)
    times = []
    for _ in range(repeats):
        n, start = 0, time.perf_counter()
        while True:
            fn()
            n += 1
            elapsed = time.perf_counter() - start
            if elapsed >= min_time_s:
                break
        times.append(elapsed / n)
    return float(np.median(times))


def panda_robot() -> Robot | None:
    """The Panda of example-robot-data with its exact mesh collision geometry, fingers locked; None if absent."""
    share = example_robot_data_dir()
    if share is None:
        return None
    desc = share / "robots" / "panda_description"
    return Robot.from_urdf(desc / "urdf" / "panda.urdf", tip="panda_hand_tcp", package_dirs=[share.parent],
                           srdf=desc / "srdf" / "panda.srdf",
                           locked_joints={"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0})


def panda_boxes() -> Scene:
    return Scene((Box((0.2, 0.6, 0.6), (0.55, 0.0, 0.3)), Box((1.2, 1.2, 0.04), (0.4, 0.0, -0.03)),
                  Box((0.3, 0.05, 0.5), (0.2, 0.45, 0.25))), name="three-boxes")


def raw_calls(robot: Robot, scene: Scene):
    """The same queries written directly against Pinocchio, as a user would without armswarm."""
    world = robot.collision_world(scene)
    model, geometry = robot.model, world.geometry
    data, gdata = model.createData(), pin.GeometryData(geometry)
    pool = pin.GeometryPool(model, geometry, world.threads)  # every pair, as a user would start
    # the call armswarm makes: coal's AABB tree when the world can use one (armswarm.collision)
    same = (pin.BroadPhaseManagerPool_DynamicAABBTreeCollisionManager(model, geometry, world.threads)
            if world.broadphase else pool)
    fid = robot.tip_frame_id

    def fk(Q):
        out = np.empty((len(Q), 3))
        for s, q in enumerate(Q):
            pin.forwardKinematics(model, data, q)
            out[s] = pin.updateFramePlacement(model, data, fid).translation
        return out

    def collide(Q):
        threads = world.threads if len(Q) >= 16 else 1
        return pin.computeCollisionsInParallel(threads, same, Q.T, True)

    def collide_pairs(Q):
        threads = world.threads if len(Q) >= 16 else 1
        return pin.computeCollisionsInParallel(threads, pool, Q.T, True)

    def collide_loop(Q):
        return [pin.computeCollisions(model, data, geometry, gdata, q, True) for q in Q]

    def distance(Q):
        out = np.empty(len(Q))
        for s, q in enumerate(Q):
            k = pin.computeDistances(model, data, geometry, gdata, q)
            out[s] = gdata.distanceResults[k].min_distance
        return out

    return fk, collide, collide_pairs, collide_loop, distance


def _measure(label: str, robot: Robot, scene: Scene, raw, Q: np.ndarray) -> dict:
    """One table row: µs per configuration of ours and the raw calls on the same batch Q."""
    fk, collide, collide_pairs, collide_loop, distance = raw
    S = len(Q)
    q_in = Q[0] if S == 1 else Q
    n_dist = min(S, 60 if robot.nq > 5 else 6000)  # mesh distances are slow: fewer of them
    Qd = Q[:n_dist]
    row = {"robot": label, "S": S}
    row["fk_us"] = _median_time(lambda: robot.fk(q_in)) / S * 1e6
    row["fk_raw_us"] = _median_time(lambda: fk(Q)) / S * 1e6
    row["collide_us"] = _median_time(lambda: robot.in_collision(q_in, scene)) / S * 1e6
    row["collide_raw_us"] = _median_time(lambda: collide(Q)) / S * 1e6
    row["collide_pairs_us"] = _median_time(lambda: collide_pairs(Q)) / S * 1e6
    row["collide_loop_us"] = _median_time(lambda: collide_loop(Q)) / S * 1e6
    row["broadphase"] = robot.collision_world(scene).broadphase
    row["clearance_us"] = _median_time(lambda: robot.clearance(Qd if S > 1 else q_in, scene)) / n_dist * 1e6
    row["clearance_raw_us"] = _median_time(lambda: distance(Qd)) / n_dist * 1e6
    return row


def run(sizes=(1, 60, 6000), seed: int = 0) -> list[dict]:
    rng = np.random.default_rng(seed)
    cases = [("planar5", load_robot("planar5"), paper_scene(2))]
    panda = panda_robot()
    if panda is not None:
        cases.append(("panda (meshes)", panda, panda_boxes()))
        cases.append(("panda (hulls)", panda.with_convex_hulls(), panda_boxes()))
    rows = []
    for label, robot, scene in cases:
        raw = raw_calls(robot, scene)
        for S in sizes:
            rows.append(_measure(label, robot, scene, raw, rng.uniform(robot.lower, robot.upper, size=(S, robot.nq))))
    return rows


def markdown(rows: list[dict]) -> str:
    header = ("robot", "S", "fk ours", "fk raw", "ratio", "in_collision ours", "raw, same call", "ratio",
              "raw, every pair (pool)", "raw loop", "clearance ours", "raw", "ratio")
    return markdown_table(header, ([
        r["robot"], r["S"], f"{r['fk_us']:.2f}", f"{r['fk_raw_us']:.2f}", f"{r['fk_us'] / r['fk_raw_us']:.2f}",
        f"{r['collide_us']:.2f}", f"{r['collide_raw_us']:.2f} ({'AABB tree' if r['broadphase'] else 'every pair'})",
        f"{r['collide_us'] / r['collide_raw_us']:.2f}", f"{r['collide_pairs_us']:.2f}", f"{r['collide_loop_us']:.2f}",
        f"{r['clearance_us']:.2f}", f"{r['clearance_raw_us']:.2f}", f"{r['clearance_us'] / r['clearance_raw_us']:.2f}",
    ] for r in rows))


def machine() -> str:
    import os

    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
            f"Python {platform.python_version()}, pin {pin.__version__}")


if __name__ == "__main__":
    result = run()
    print(f"µs per configuration; {machine()}\n")
    print(markdown(result))
