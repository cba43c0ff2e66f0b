"""The fast model: compiled, conservative collision queries and planning (numba).

* :mod:`~armswarm.fast.geometry`: convex bodies and sphere covers that contain each collision geometry;
  obstacles as exact primitives (or hulls);
* :mod:`~armswarm.fast.model`: :class:`FastArm`, a robot's kinematics and bodies as arrays
  (``robot.fast_arm``, built once per robot);
* :mod:`~armswarm.fast.world`: :class:`FastWorld`, the fast model bound to one scene (``world.fast``);
* :mod:`~armswarm.fast.kernels`: the compiled kernels' names in one place, from
  :mod:`~armswarm.fast.layout` (the arrays' row layouts), :mod:`~armswarm.fast.kinematics` (forward
  kinematics), :mod:`~armswarm.fast.distance` (point distances, GJK), :mod:`~armswarm.fast.clearance`
  (clearance lower bounds) and :mod:`~armswarm.fast.proofs` (segment and arc proofs);
* :mod:`~armswarm.fast.tip`, :mod:`~armswarm.fast.ik`: the tip's kinematics, compiled local IK;
* :mod:`~armswarm.fast.planning`: RRT-Connect and shortcutting over proven motions.

Every clearance it reports is a lower bound on the exact geometry's, so whatever it proves free is free
on the robot's meshes; where it cannot prove, the exact model (coal) decides. (The package imports none
of its modules: the kernels compile, or load from numba's cache, on first use.)
"""


def warm_up() -> float:
    """Compile (or load from numba's cache) every kernel a plan uses, on a small planar arm beside a
    box: a plan with a path, its proof and timing, and a pose goal's local solves. Returns the wall
    time [s]: a minute or two on a fresh machine, well under a second once cached."""
    import time

    import numpy as np

    from .. import Box, Robot, plan

    started = time.perf_counter()
    arm = Robot.planar([1.0, 1.0, 1.0], limits=2.5, name="warm-up")
    box = Box((0.6, 0.6, 1.0), (1.5, 0.9, 0.0))
    plan(arm, (1.0, 2.0), box, seed=0)  # around the box: RRT-Connect, shortcuts, blended corners
    plan(arm, arm.fk_pose(np.array([0.4, 0.3, 0.2])), box, seed=0, path=False)
    return time.perf_counter() - started
