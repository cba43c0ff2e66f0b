"""Row layouts of the fast model's flat arrays (packed by :mod:`armswarm.fast.model` and
:mod:`armswarm.fast.world`, read by the compiled kernels).

A joint (``arm[0]``): parent joint (-1: the world), kind (0 revolute, 1 prismatic), index in q, axis
(3, joint frame), placement in the parent's frame (3 x 4, row-major). A body (``arm[1]``): its joint
(-1: fixed to the world), bounding ball (centre 3, radius; joint frame), hull rounding, first and end
rows of its spheres (``arm[2]``) and hull vertices (``arm[3]``). An obstacle (``obs[0]``): kind,
position (3), rotation (3 x 3 row-major), size (3: box half sides; sphere radius; cylinder or capsule
radius and half length), rounding, bounding ball (centre, radius).
"""

ARM_PARENT, ARM_KIND, ARM_Q, ARM_AXIS, ARM_PLACEMENT, ARM_WIDTH = 0, 1, 2, 3, 6, 18
BODY_JOINT, BODY_BALL, BODY_ROUNDING, BODY_S0, BODY_S1, BODY_H0, BODY_H1, BODY_WIDTH = 0, 1, 5, 6, 7, 8, 9, 10
OBS_KIND, OBS_POS, OBS_ROT, OBS_SIZE, OBS_ROUNDING, OBS_BALL, OBS_WIDTH = 0, 1, 4, 13, 16, 17, 21
# obstacle kinds (OBS_KIND)
BOX, SPHERE, CYLINDER, CAPSULE, POLYTOPE = 0, 1, 2, 3, 4
