"""Solve many goals for one robot and scene: goals from a CSV, solutions streamed to a CSV, resumable.

Goals CSV: a header naming ``x`` and ``y`` and optionally ``z`` (default 0) and ``id`` (any order,
any case; other columns are ignored), then one goal position per row in the robot's length unit.
Without an ``id`` column a goal's id is its 0-based row number among the data rows. Ids must be
unique. Pose goals add an orientation: the columns ``qw, qx, qy, qz`` (a unit quaternion, scalar
first) or ``roll, pitch, yaw`` (rad, about the fixed x, y, z axes, as in URDF); a row whose
orientation cells are all empty is a position goal.

Solutions CSV (one row per goal, in the order the goals finish; sort by ``id`` if needed):

    id, x, y, z, [qw, qx, qy, qz,] success, status, error, [rotation_error,] clearance, swarm_error,
    iterations, evaluations, time_s, seed, q0 ... q{nq-1}, <joint names>, path_waypoints, duration_s,
    message

The bracketed columns are there when some goal is a pose (the goal's orientation as a quaternion,
scalar first, w >= 0; empty for position goals). ``q0..q{nq-1}`` is the goal configuration (rad,
or the length unit for prismatic joints), also for a failed goal (its best try), in the order of
``robot.joint_names``; the same values follow under the joints' own names (``panda_joint1``, ...),
so a reader can pick a joint by name or by position (``q_<name>`` for every joint when some joint's
name is also one of these columns). ``error`` is the tip's distance to the goal after the polish,
``rotation_error`` the orientation error (rad), ``clearance`` the configuration's minimum signed
distance to obstacles and itself (``inf`` with no obstacle), rounded to 1e-5 of the reach
(:func:`round_clearance`: the same on every backend); ``time_s`` the plan's wall time [s]; ``seed``
the plan's seed. With ``path=True`` (``--path``) ``success`` also requires a certified collision-free
path from the start configuration, and ``path_waypoints`` / ``duration_s`` describe it; the default
is no path (``path=False``: goal configurations only, several times faster), and those columns are
empty. Each goal's search has ``plan()``'s time budget (``time_budget_s``, default 1 s); a goal that
needs longer fails with ``time_budget``, and with the budget ``None`` (``--time-budget none``) every
row depends only on the seed, never on the machine's speed. ``start`` (``--start``) is the start
configuration of every goal (the path's start, and where the local solves begin). Floats are
written with Python's ``repr``, so they read back exactly. :func:`solve_many` solves the same goals
into arrays, without a file.

A goals file ending in ``.json`` is a list of goals instead: ``{"position": [x, y, z]}``, optionally with
``"quat": [w, x, y, z]`` or ``"rpy": [roll, pitch, yaw]``, or ``{"pose": [[...], [...], [...], [0, 0, 0, 1]]}``
(a 4x4 homogeneous matrix), each with an optional ``"id"``.

Streaming and resume: each row is written as soon as its goal is solved, so an interrupted run
keeps every finished goal. Beside ``out`` the batch keeps ``<out>.meta.json``, the record of the
problem its rows answer (:func:`run_record`: robot, scene, seed, every plan setting). ``resume=True``
checks before touching anything: the file must be a solutions CSV with this robot's columns, its
record must match this run (else the error names what differs: "seed: 0 in the file, 3 now"), and
every kept row must be for the position its id now asks for (a goals file without an ``id``
column numbers its rows, so inserting a goal shifts the ids after it: that is refused, not
misread). Only then a final line cut off mid-write is dropped and the missing goals are solved;
rows already written, successful or not, are kept (a goal's seed depends only on the batch seed
and its id, so solving it again would give the same row). A file that fails a check is left as
it is. The output is locked (``fcntl.flock``) while a batch writes it: a second batch on the same
file is refused at once. If the disk refuses a row (full, say), the run stops with
:class:`~armswarm.errors.OutputError`; the rows written stay and ``resume`` finishes the run.

Streams: ``out="-"`` (or a path to the standard output, ``/dev/stdout``) writes the CSV to
``sys.stdout``; a device or named pipe (``/dev/null``, ``mkfifo``) is written as it is. Both get the
header and the rows in order and nothing beside them (no run record, no lock); ``resume`` is refused.
"""

from __future__ import annotations

# The names marked F401 are importable from here too, as when the batch was one module.
from ..goal import matrix_quaternion  # noqa: F401
from ..many import (
    CLEARANCE_RESOLUTION_PER_REACH,  # noqa: F401
    BatchGoal,
    BatchProblem,  # noqa: F401
    BatchTask,  # noqa: F401
    ManySolutions,
    Solution,
    batch_settings,
    round_clearance,  # noqa: F401
    solve_goal,  # noqa: F401
    solve_many,
)
from . import columns, goals, output, record, resume, running  # noqa: F401
from .columns import joint_columns, solution_columns  # noqa: F401
from .goals import GoalsFileNotFoundError, read_goals
from .output import _write_all, check_distinct_paths  # noqa: F401
from .record import RECORD_FORMAT, record_differences, record_path, run_record
from .resume import completed_goals
from .running import BatchResult, run_batch

__all__ = ["BatchGoal", "BatchResult", "GoalsFileNotFoundError", "ManySolutions", "RECORD_FORMAT", "Solution",
           "batch_settings", "check_distinct_paths", "completed_goals", "read_goals", "record_differences",
           "record_path", "run_batch", "run_record", "solution_columns", "solve_many"]
