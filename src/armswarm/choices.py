"""The names every choice of ``plan()`` offers, and the registry of path planners: a leaf module.

It imports nothing of armswarm but its errors, and no third-party package; the settings module
(:class:`~armswarm.settings.PlanSettings`) imports only it, ``checks`` and ``optim``, so neither of them
pulls in Pinocchio, coal, numba or a planner. (Importing any ``armswarm`` module still runs the
package's ``__init__``, which loads the whole API: the lightness is of the modules' own imports, which
``tests/test_structure.py`` checks.) The modules that implement a choice read its names here.

**Path planners.** :data:`PLANNERS` maps each ``path_planner`` name to a :class:`PathPlanner`: a
callable with one signature,

.. code-block:: python

    planner(motion, start, goals, rng, *, max_iter, time_budget_s) -> PathResult

where ``motion`` is the :class:`~armswarm.path.MotionChecker` of the search world, ``start`` the
(nq,) start configuration, ``goals`` (G, nq) goal configurations of which any will do (the straight
segment to each has already been tried), ``rng`` a ``np.random.Generator``, ``max_iter`` the
iteration budget (``path_max_iter``; a planner bounded only by time ignores it) and ``time_budget_s``
its wall time [s]. It returns a :class:`~armswarm.path.PathResult` whose ``certified`` is True only
for a path proven collision-free on the exact geometry (``MotionChecker.certify``). A planner's module
is imported on its first call. A new planner is one module and one :func:`register_planner` call,
here for the bundled ones or in the user's code::

    armswarm.choices.register_planner("mine", "my_package.paths:plan_mine", summary="...")
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .errors import InvalidInputError

PENALTIES = ("paper", "clearance")
STRATEGIES = ("auto", "swarm")
PREFERENCES = ("start", "clearance")
SEARCH_GEOMETRIES = ("auto", "exact", "convex")
HANDOVER_MODES = ("auto", "tol")
TIMINGS = ("auto", "blend", "toppra", "stop")
# OMPL's planners armswarm offers by name (geometric planners that need no optimisation objective
# beyond path length).
OMPL_PLANNERS = ("RRTConnect", "RRT", "RRTstar", "BITstar", "PRM", "PRMstar", "KPIECE1", "BKPIECE1", "LBKPIECE1",
                 "InformedRRTstar", "SORRTstar", "AORRTC")


@dataclass(frozen=True)
class PathPlanner:
    """One registered path planner (module docstring for the call's signature).

    Attributes:
        name: the ``path_planner`` value that selects it (``"family:NAME"`` for one of a family).
        target: its function, or ``"module:function"``, imported on the first call.
        summary: what it does, in a few words (the CLI's help).
        options: keyword arguments it always gets (OMPL's planner name, say).
        iterations: whether it reads ``max_iter``; False: only ``time_budget_s`` bounds it (and
            ``path_max_iter`` gets an :class:`~armswarm.errors.OptionIgnoredWarning`).
        fast_model_first: ``plan()`` first tries the compiled planner on the fast model
            (:func:`armswarm.path.fast.fast_path`) and calls this one only where that fails.
        requires: the optional package it needs (for the messages), or None.
    """

    name: str
    target: Callable[..., Any] | str
    summary: str
    options: dict[str, Any] = field(default_factory=dict)
    iterations: bool = True
    fast_model_first: bool = False
    requires: str | None = None

    @property
    def family(self) -> str:
        """The part of the name before ``:`` (``"ompl"``), or the whole name."""
        return self.name.partition(":")[0]

    def function(self) -> Callable[..., Any]:
        """The planner's function (its module imported now, if it was not yet)."""
        if callable(self.target):
            return self.target
        module, _, name = self.target.partition(":")
        return getattr(importlib.import_module(module), name)

    def __call__(self, motion: Any, start: Any, goals: Any, rng: Any, *, max_iter: int,
                 time_budget_s: float) -> Any:
        return self.function()(motion, start, goals, rng, max_iter=max_iter, time_budget_s=time_budget_s,
                               **self.options)


PLANNERS: dict[str, PathPlanner] = {}


def register_planner(name: str, target: Callable[..., Any] | str, *, summary: str, iterations: bool = True,
                     fast_model_first: bool = False, requires: str | None = None, **options: Any) -> PathPlanner:
    """Add a path planner to :data:`PLANNERS` under ``name`` (:class:`PathPlanner` for the arguments);
    a name already registered is refused."""
    if not isinstance(name, str) or not name or name != name.strip():
        raise InvalidInputError(f"a planner's name must be a non-empty string without surrounding spaces, got {name!r}")
    if name in PLANNERS:
        raise InvalidInputError(f"a path planner named {name!r} is registered already")
    if not (callable(target) or (isinstance(target, str) and ":" in target)):
        raise InvalidInputError(f"a planner's target must be a function or 'module:function', got {target!r}")
    entry = PathPlanner(name, target, summary, dict(options), iterations, fast_model_first, requires)
    PLANNERS[name] = entry
    return entry


def planner_choices() -> str:
    """Every planner name in words: ``'armswarm' or 'ompl:NAME' with NAME one of RRTConnect, ...``."""
    families: dict[str, list[str]] = {}
    for name, entry in PLANNERS.items():
        families.setdefault(entry.family, []).append(name.partition(":")[2])
    words = [f"'{family}'" if members == [""] else f"'{family}:NAME' with NAME one of {', '.join(members)}"
             for family, members in families.items()]
    return words[0] if len(words) == 1 else f"{', '.join(words[:-1])} or {words[-1]}"


def planner_help() -> str:
    """The CLI's help for ``--path-planner``: the names, what the default does, and what the others need."""
    needs = sorted({f"{entry.family}:NAME needs the {entry.requires} extra" for entry in PLANNERS.values()
                    if entry.requires})
    return f"{planner_choices()} (default armswarm: {PLANNERS['armswarm'].summary}; {'; '.join(needs)})"


def path_planner(name: Any) -> PathPlanner:
    """The registered planner called ``name``; :class:`~armswarm.InvalidInputError` listing the names otherwise."""
    if not isinstance(name, str):
        raise InvalidInputError(f"path_planner must be a string ({planner_choices()}), got {name!r}")
    if name not in PLANNERS:
        raise InvalidInputError(f"path_planner must be {planner_choices()}; got {name!r}")
    return PLANNERS[name]


register_planner("armswarm", "armswarm.path.rrt:plan_path", fast_model_first=True, straight_first=False,
                 summary="RRT-Connect on the fast model where the robot has one, else over the sampled check")
for _name in OMPL_PLANNERS:
    register_planner(f"ompl:{_name}", "armswarm.path.ompl_backend:plan_path_ompl", planner=_name, iterations=False,
                     requires="ompl", summary=f"OMPL's {_name} on the same checks and proof (needs the ompl extra)")
del _name
