"""How :func:`armswarm.plan` plans, in one frozen, checked value: :class:`PlanSettings`.

Every option of ``plan()`` is a field here or in its swarm part (:class:`~armswarm.optim.SolverOptions`:
``method``, ``pop_size``, ``max_iter``, ``params``, ...). ``plan()``, :func:`armswarm.sweep.run_sweep`,
:func:`armswarm.batch.run_batch` and the CLI all build one with :meth:`PlanSettings.from_options`, which
refuses an unknown name with :class:`~armswarm.UnknownChoiceError` listing the valid ones, and checks
every value once, before anything runs. The problem itself (robot, goal, obstacles, start, seed) is not
part of it, so one settings value serves a whole sweep or batch.

Naming ``method`` (``from_options(method="de")``, ``plan(..., method="de")``, ``--method de``) runs that
optimiser's swarm first (``strategy="swarm"``, the paper's pipeline) unless ``strategy`` is named in the
same call; without it, the default pipeline (``strategy="auto"``) runs local solves first.

Values are also checked against each other: :meth:`PlanSettings.ignored_options` lists every option
whose value has no effect in the pipeline these settings run (``penalty`` when local solves go first,
``path_max_iter`` with OMPL, path options with ``path=False``, ...), and ``plan()``, ``run_sweep``,
``run_batch`` and ``solve_many`` warn about each with :class:`~armswarm.errors.OptionIgnoredWarning`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

from . import checks
from .choices import (  # noqa: F401 - the choice names are part of this module's API
    HANDOVER_MODES,
    PENALTIES,
    PREFERENCES,
    SEARCH_GEOMETRIES,
    STRATEGIES,
    TIMINGS,
    path_planner,
)
from .errors import InvalidInputError, OptionIgnoredWarning, UnknownChoiceError
from .optim import SolverOptions

# The seed paper's singularity band (sect. 3): a joint inside (-2.5 deg, 2.5 deg) is re-randomised.
PAPER_SINGULARITY_BAND_DEG = 2.5
# The default pipeline's swarm on the goal's self-motion manifold has at most this many members
# (:data:`armswarm.search.MANIFOLD_POP_SIZE`): each member costs a batch of local-solver steps.
MANIFOLD_POP_SIZE = 16


@dataclass(frozen=True)
class PlanSettings:
    """The options of :func:`armswarm.plan` (see there for what each does), checked on construction.

    Attributes:
        swarm: the optimiser's method and options (:class:`~armswarm.optim.SolverOptions`).
        strategy: ``"auto"``: local solves from the start and from seeds first, the swarm when they
            fail; ``"swarm"``: the swarm first, then the polish (the paper's pipeline). With
            ``swarm_tol="tol"`` (the swarm alone meets the tolerance) ``"auto"`` means ``"swarm"``.
            Naming ``method`` in :meth:`from_options` / :meth:`replace` (without ``strategy``) sets
            ``"swarm"``: the optimiser named is the one that searches.
        time_budget_s: wall time the goal-configuration search may take [s] (None: no bound but
            the swarm's ``max_iter``).
        prefer: which verified goal configuration to keep when several are found: ``"start"`` (the
            nearest to the start in joint space) or ``"clearance"`` (the farthest from obstacles).
        tol, rot_tol: goal tolerances (None: ``reach / 500`` and 0.01 rad).
        penalty: ``"paper"`` or ``"clearance"``.
        polish: refine the swarm's answer by damped least squares.
        singularity_band_deg: the paper's repair band (deg); None: the paper's 2.5 for planar arms,
            off otherwise; 0: off.
        self_collision: check non-adjacent links against each other.
        search_geometry: ``"auto"``, ``"exact"`` or ``"convex"``.
        swarm_tol: the goal cost at which the swarm hands over to the polish: ``"auto"``, ``"tol"``
            (or None, the same) or a number > 0.
        path: plan and certify a path from the start to the goal configuration.
        path_max_iter: RRT-Connect iterations; path_time_budget_s: its wall-time safety net [s].
        padding: minimum clearance between every moving link and every obstacle (length unit),
            honoured by the goal configuration, the path and the certification; 0 = touching only.
        timing: how the path is timed: ``"auto"`` (time-optimal with toppra when installed, else
            at rest at each waypoint), ``"toppra"`` or ``"stop"`` (:mod:`armswarm.path.timing`).
        velocity_scale, acceleration_scale: fractions in (0, 1] of the joint limits the trajectory uses.
        path_planner: a name in :data:`armswarm.path.PLANNERS`: ``"armswarm"`` (RRT-Connect on the fast
            model, else over the sampled check, :mod:`armswarm.path.rrt`) or ``"ompl:NAME"``, one of
            OMPL's planners (:mod:`armswarm.path.ompl_backend`, needs ``ompl``).
    """

    swarm: SolverOptions = field(default_factory=SolverOptions)
    strategy: str = "auto"
    time_budget_s: float | None = 1.0
    prefer: str = "start"
    tol: float | None = None
    rot_tol: float | None = None
    penalty: str = "paper"
    polish: bool = True
    singularity_band_deg: float | None = None
    self_collision: bool = True
    search_geometry: str = "auto"
    swarm_tol: float | str | None = "auto"
    path: bool = True
    path_max_iter: int = 3000
    path_time_budget_s: float = 20.0
    padding: float = 0.0
    timing: str = "auto"
    velocity_scale: float = 1.0
    acceleration_scale: float = 1.0
    path_planner: str = "armswarm"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        if not isinstance(self.swarm, SolverOptions):
            raise InvalidInputError(f"swarm must be an armswarm.optim.SolverOptions, got {type(self.swarm).__name__}")
        checks.choice(self.strategy, "strategy", STRATEGIES)
        set_(self, "time_budget_s", checks.positive(self.time_budget_s, "time_budget_s", "time in seconds",
                                                    none_ok=True))
        checks.choice(self.prefer, "prefer", PREFERENCES)
        set_(self, "tol", checks.positive(self.tol, "tol", none_ok=True))
        set_(self, "rot_tol", checks.positive(self.rot_tol, "rot_tol", "angle (rad)", none_ok=True))
        checks.choice(self.penalty, "penalty", PENALTIES)
        set_(self, "polish", checks.flag(self.polish, "polish"))
        band = self.singularity_band_deg
        if band is not None:
            if not (checks.is_real(band) and math.isfinite(band) and 0 <= band < 90):
                raise InvalidInputError(f"singularity_band_deg must be None or a number of degrees in [0, 90), "
                                        f"got {band!r}")
            set_(self, "singularity_band_deg", float(band))
        set_(self, "self_collision", checks.flag(self.self_collision, "self_collision"))
        checks.choice(self.search_geometry, "search_geometry", SEARCH_GEOMETRIES)
        mode = "tol" if self.swarm_tol is None else self.swarm_tol
        if isinstance(mode, str):
            checks.choice(mode, "swarm_tol", (*HANDOVER_MODES, "a number > 0"))
        elif not (checks.is_real(mode) and math.isfinite(mode) and mode > 0):
            raise InvalidInputError(f"swarm_tol must be 'auto', 'tol' or a finite number > 0, got {mode!r}")
        else:
            mode = float(mode)
        set_(self, "swarm_tol", mode)
        set_(self, "path", checks.flag(self.path, "path"))
        set_(self, "path_max_iter", checks.count(self.path_max_iter, "path_max_iter", 0))
        set_(self, "path_time_budget_s", checks.non_negative(self.path_time_budget_s, "path_time_budget_s",
                                                             "time in seconds"))
        set_(self, "padding", checks.non_negative(self.padding, "padding", "distance (length unit)"))
        checks.choice(self.timing, "timing", TIMINGS)
        for name in ("velocity_scale", "acceleration_scale"):
            value = getattr(self, name)
            if not (checks.is_real(value) and 0 < value <= 1):
                raise InvalidInputError(f"{name} must be a number in (0, 1], got {value!r}")
            set_(self, name, float(value))
        path_planner(self.path_planner)

    @property
    def method(self) -> str:
        """The swarm's method (``swarm.method``)."""
        return self.swarm.method

    def ignored_options(self) -> list[tuple[str, str]]:
        """``(option, why)`` for every option whose value has no effect in the pipeline these settings run
        (values other than the default only: a default cannot tell whether it was asked for); ``why``
        names the option and says when it would apply. ``plan()`` warns about each
        (:class:`~armswarm.errors.OptionIgnoredWarning`)."""
        out: list[tuple[str, str]] = []
        default, swarm = _DEFAULTS, self.swarm
        if self.local_first:
            swarm_first = "name a method (method='pso-c', --method pso-c) or set strategy='swarm'"
            applies = f"it applies when the swarm goes first: {swarm_first}"
            if self.penalty != default.penalty:
                out.append(("penalty", f"penalty={self.penalty!r} has no effect with strategy='auto' (local solves "
                                       "first; its swarm on the goal's self-motion manifold has its own penetration "
                                       f"cost); {applies}"))
            if not isinstance(self.swarm_tol, str):
                out.append(("swarm_tol", f"swarm_tol={self.swarm_tol:g} has no effect with strategy='auto' (no "
                                         f"hand-over from the swarm to the polish there); {applies}"))
            if swarm.pop_size > MANIFOLD_POP_SIZE and swarm.pop_size != default.swarm.pop_size:
                out.append(("pop_size", f"pop_size={swarm.pop_size} is capped at {MANIFOLD_POP_SIZE} with "
                                        "strategy='auto' (each member of its manifold swarm costs a batch of local "
                                        f"solves); the whole population searches when the swarm goes first: "
                                        f"{swarm_first}"))
        elif self.prefer != default.prefer:
            out.append(("prefer", f"prefer={self.prefer!r} has no effect when the swarm goes first (a named method, "
                                  "strategy='swarm' or swarm_tol='tol': the swarm's best is the answer); it applies "
                                  "to the default pipeline's local solves (leave method and strategy unset)"))
        if not self.path:
            for name in ("path_planner", "path_max_iter", "path_time_budget_s", "timing", "velocity_scale",
                         "acceleration_scale"):
                if getattr(self, name) != getattr(default, name):
                    out.append((name, f"{name}={getattr(self, name)!r} has no effect with path=False (no path is "
                                      "planned); it applies with path=True"))
        elif not path_planner(self.path_planner).iterations and self.path_max_iter != default.path_max_iter:
            out.append(("path_max_iter", f"path_max_iter={self.path_max_iter} has no effect with path_planner="
                                         f"{self.path_planner!r} (it plans until path_time_budget_s="
                                         f"{self.path_time_budget_s:g} s); it applies to path_planner='armswarm'"))
        restart = swarm.restart_after
        if restart is not None and restart != default.swarm.restart_after and restart >= swarm.max_iter:
            out.append(("restart_after", f"restart_after={restart} has no effect with max_iter={swarm.max_iter}: "
                                         "the swarm stops before that many stalled iterations; it applies with "
                                         "max_iter > restart_after"))
        return out

    def warn_ignored(self, stacklevel: int = 2, extra: list[tuple[str, str]] | None = None) -> None:
        """Warn (:class:`~armswarm.errors.OptionIgnoredWarning`) about each of :meth:`ignored_options`
        and ``extra``; ``stacklevel`` as for :func:`warnings.warn`, counted from the caller."""
        for _, why in [*self.ignored_options(), *(extra or [])]:
            warnings.warn(why, OptionIgnoredWarning, stacklevel=stacklevel + 1)

    @property
    def local_first(self) -> bool:
        """True when local solves run before the swarm (``strategy="auto"``, unless ``swarm_tol="tol"``)."""
        return self.strategy == "auto" and self.swarm_tol != "tol"

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Every option name ``plan()`` takes: these fields (but ``swarm``) and the swarm's options."""
        own = tuple(f.name for f in dataclasses.fields(cls) if f.name != "swarm")
        return (*own, *SolverOptions.names())

    @classmethod
    def from_options(cls, settings: PlanSettings | None = None, /, **options: Any) -> PlanSettings:
        """``settings`` (default: the defaults) with ``options`` changed; each name is one of :meth:`names`.

        Raises:
            UnknownChoiceError: an unknown option name (the valid ones are listed).
            InvalidInputError: a bad value, or ``repair`` (set by ``singularity_band_deg``).
        """
        if settings is None:
            try:  # a program planning many goals passes the same options every time: build them once
                # the value's type is part of the key: True and 1 are equal, but only one is a valid flag
                return _cached_settings(tuple((k, type(v), v) for k, v in sorted(options.items())))
            except TypeError:  # an unhashable value (x0, a params dict, ...)
                return cls().replace(**options)
        if not isinstance(settings, PlanSettings):
            raise InvalidInputError(f"settings must be an armswarm.PlanSettings, got {type(settings).__name__}")
        return settings.replace(**options) if options else settings

    def replace(self, **options: Any) -> PlanSettings:
        """A copy with some options changed, swarm options included (checked again). Naming ``method``
        without ``strategy`` selects ``strategy="swarm"``: the named optimiser searches."""
        if "repair" in options:
            raise InvalidInputError("repair is set by plan() (singularity_band_deg); pass singularity_band_deg "
                                    "instead")
        own = {f.name for f in dataclasses.fields(self)}
        for name in options:
            if name not in own and name not in SolverOptions.names():
                raise UnknownChoiceError("plan() option", name, self.names())
        swarm = {k: v for k, v in options.items() if k in SolverOptions.names()}
        mine = {k: v for k, v in options.items() if k not in swarm}
        if "method" in options and "strategy" not in options:
            mine["strategy"] = "swarm"
        if swarm:
            mine["swarm"] = mine.get("swarm", self.swarm).replace(**swarm)
        return dataclasses.replace(self, **mine)

    def to_dict(self) -> dict[str, Any]:
        """Plain values for JSON and CSV headers: every option except callables and initial points
        (``callback``, ``x0``: their presence only)."""
        out: dict[str, Any] = {k: getattr(self, k) for k in self.names() if k not in SolverOptions.names()}
        for name in SolverOptions.names():
            value = getattr(self.swarm, name)
            if name == "params":
                value = dataclasses.asdict(value)
            elif name in ("callback", "x0"):
                value = value is not None
            out[name] = value
        return out


_DEFAULTS = PlanSettings()


def check_against_goal(settings: PlanSettings, swarm_target: float, is_pose: bool) -> list[tuple[str, str]]:
    """The checks of ``settings`` that need the goal (its swarm target cost ``tol + rotation weight x
    rot_tol``, and whether it is a pose): raises :class:`~armswarm.InvalidInputError` for values that
    contradict each other there; returns the options (with why) that have no effect on this goal."""
    mode = settings.swarm_tol
    if not settings.polish and not isinstance(mode, str) and mode > swarm_target and not settings.local_first:
        raise InvalidInputError(
            f"swarm_tol={mode:g} with polish=False: the swarm would stop at goal cost {mode:g} and no polish would "
            f"finish, but the goal asks for {swarm_target:.4g} (its tolerances); give swarm_tol <= {swarm_target:.4g}, "
            "swarm_tol='tol', or keep the polish")
    if not is_pose and settings.rot_tol is not None:
        return [("rot_tol", f"rot_tol={settings.rot_tol:g} has no effect on a position goal; it applies to a pose "
                            "goal (a 4x4 matrix, pin.SE3, --quat or --rpy)")]
    return []


@functools.lru_cache(maxsize=64)
def _cached_settings(options: tuple[tuple[str, type, Any], ...]) -> PlanSettings:
    """:class:`PlanSettings` of hashable options (frozen, so one value can serve every call)."""
    return PlanSettings().replace(**{name: value for name, _, value in options})
