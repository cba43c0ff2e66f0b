"""Static HTML animations of plans and scenes, drawn with meshcat's command protocol and no server.

- :class:`Recorder`: build a scene (robots, obstacles, goal, configurations, keyframes) and write
  one self-contained ``.html`` page that plays in any browser, offline.
- :func:`save_plan_html`: a :class:`~armswarm.Plan` as such a page (what ``Plan.save_html`` calls);
  :func:`save_execution_html`: planned and executed motion together (``Execution.save_html``);
  :func:`save_task_html`: a manipulation task's phases in one page, the objects it moves with them.
- :class:`RecorderVisualizer`: a ``meshcat.Visualizer`` whose window records commands
  (:class:`RecordingWindow`), for code written against meshcat or Pinocchio's ``MeshcatVisualizer``.
- :func:`screenshot_html`: a PNG of a page, in headless Chromium (needs playwright and a Chromium).

Modules: ``window`` (recording), ``html`` (the page), ``shapes`` (meshes), ``arm`` (drawing a
robot), ``camera`` (framing), ``recorder`` (the scene API), ``plan_html`` (plans), ``browser`` and
``screenshot`` (rendering in Chromium).
"""

import warnings

with warnings.catch_warnings():  # meshcat imports its zmq server module, which pyzmq calls deprecated
    warnings.simplefilter("ignore", DeprecationWarning)
    import meshcat  # noqa: F401

from .arm import ArmDrawing  # noqa: E402
from .camera import CameraView, frame_box  # noqa: E402
from .plan_html import (  # noqa: E402
    plan_recorder,
    save_execution_html,
    save_plan_html,
    trajectory_of,
    trajectory_source,
)
from .recorder import Recorder  # noqa: E402
from .task_html import TaskPhase, save_task_html, task_recorder  # noqa: E402
from .window import RecorderVisualizer, RecordingWindow, SetCamTarget  # noqa: E402


def screenshot_html(*args, **kwargs):
    """See :func:`armswarm.viz.screenshot.screenshot_html` (imported on first use: it needs playwright)."""
    from .screenshot import screenshot_html as shoot

    return shoot(*args, **kwargs)


__all__ = [
    "Recorder", "save_plan_html", "save_execution_html", "TaskPhase", "save_task_html", "task_recorder",
    "plan_recorder", "trajectory_of", "trajectory_source",
    "RecorderVisualizer", "RecordingWindow", "SetCamTarget", "ArmDrawing", "CameraView", "frame_box",
    "screenshot_html",
]
