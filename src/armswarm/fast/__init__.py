"""The fast model: compiled, conservative collision queries and planning (numba).

* :mod:`~armswarm.fast.geometry`: convex bodies and sphere covers that contain each collision geometry;
  obstacles as exact primitives (or hulls);
* :mod:`~armswarm.fast.model`: :class:`FastArm`, a robot's kinematics and bodies as arrays
  (``robot.fast_arm``, built once per robot);
* :mod:`~armswarm.fast.world`: :class:`FastWorld`, the fast model bound to one scene (``world.fast``);
* :mod:`~armswarm.fast.kernels`: forward kinematics, clearance lower bounds, segment and arc proofs;
* :mod:`~armswarm.fast.planning`: RRT-Connect and shortcutting over proven motions.

Every clearance it reports is a lower bound on the exact geometry's, so whatever it proves free is free
on the robot's meshes; where it cannot prove, the exact model (coal) decides. (The package imports none
of its modules: the kernels compile, or load from numba's cache, on first use.)
"""
