"""Compiled kernels of the fast model (numba, ``cache=True``: compiled once per machine, then loaded).

Everything here works on a few flat arrays, packed by :mod:`armswarm.fast.model` (the arm: the tuple
``arm``) and :mod:`armswarm.fast.world` (the obstacles: the tuple ``obs``); the row layouts are the
``ARM_*``, ``BODY_*`` and ``OBS_*`` constants of :mod:`~armswarm.fast.layout`. (Few arrays, passed one by
one to the helpers: numba pays for every array a call passes, so a helper that took the tuples would cost
more than the distance it computes.)

* :func:`fk`: the joint placements of one configuration (Pinocchio's recursion: parent placement x
  joint placement x joint motion);
* :func:`clearances_at`: per *component* (each moving collision body against every obstacle, then each
  self-collision pair) a lower bound on the exact geometry's distance, computed only as far as the
  caller needs it. Three levels, each a valid lower bound on its own: the body's bounding ball, its
  sphere cover, and, when those come within ``fine``, GJK on the body's convex hull (the separation
  ``-(h_A(-u) + h_B(u))`` along a direction ``u``, valid at every GJK iteration, starting from the
  direction that separated the pair last time);
* :func:`prove_segment`: a straight joint-space segment is collision-free when, for each component,
  the clearances at its two ends add up to more than how far any point of that body (relative to its
  partner, for a self pair) can move along it (``motion_radii @ |b - a|``); otherwise the midpoint is
  evaluated and the halves are judged, breadth first (a collision is met early), each only for the
  components still open and each midpoint only as far as its halves need.

The kernels live by job in :mod:`~armswarm.fast.layout` (the row layouts), :mod:`~armswarm.fast.kinematics`,
:mod:`~armswarm.fast.distance` (point distances, supports, GJK), :mod:`~armswarm.fast.clearance`,
:mod:`~armswarm.fast.proofs` and :mod:`~armswarm.fast.rng`; this module gathers their names. The planners
over these proofs are in :mod:`armswarm.fast.planning`.
"""

from __future__ import annotations

from .clearance import clearances, clearances_at, context, fixed_clearance, min_clearances
from .distance import (
    GJK_ITERATIONS,
    GJK_REL_TOL,
    _body_support,
    _closest_on_triangle,
    _obstacle_support,
    gjk,
    point_distance,
)
from .kinematics import fk, joint_placements
from .layout import (
    ARM_AXIS,
    ARM_KIND,
    ARM_PARENT,
    ARM_PLACEMENT,
    ARM_Q,
    ARM_WIDTH,
    BODY_BALL,
    BODY_H0,
    BODY_H1,
    BODY_JOINT,
    BODY_ROUNDING,
    BODY_S0,
    BODY_S1,
    BODY_WIDTH,
    BOX,
    CAPSULE,
    CYLINDER,
    OBS_BALL,
    OBS_KIND,
    OBS_POS,
    OBS_ROT,
    OBS_ROUNDING,
    OBS_SIZE,
    OBS_WIDTH,
    POLYTOPE,
    SPHERE,
)
from .proofs import proof_work, prove_arc, prove_arcs, prove_segment, prove_segments
from .rng import rng_next

__all__ = [
    "ARM_AXIS", "ARM_KIND", "ARM_PARENT", "ARM_PLACEMENT", "ARM_Q", "ARM_WIDTH", "BODY_BALL", "BODY_H0", "BODY_H1",
    "BODY_JOINT", "BODY_ROUNDING", "BODY_S0", "BODY_S1", "BODY_WIDTH", "BOX", "CAPSULE", "CYLINDER", "GJK_ITERATIONS",
    "GJK_REL_TOL", "OBS_BALL", "OBS_KIND", "OBS_POS", "OBS_ROT", "OBS_ROUNDING", "OBS_SIZE", "OBS_WIDTH", "POLYTOPE",
    "SPHERE", "clearances", "clearances_at", "context", "fixed_clearance", "fk", "gjk", "joint_placements",
    "min_clearances",
    "point_distance", "proof_work", "prove_arc", "prove_arcs", "prove_segment", "prove_segments", "rng_next",
    # private, tested on their own (tests/test_fast_model.py)
    "_body_support", "_closest_on_triangle", "_obstacle_support",
]
