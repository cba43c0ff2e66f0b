"""A plan (or any :class:`~armswarm.viz.Recorder` scene) sent to a live meshcat server, for those who run one.

The recorded commands are the very msgpack blobs meshcat's own ``Visualizer`` sends, so a running
``meshcat-server`` (or one this starts) shows the same scene and animation as the offline page, in
every browser connected to it; orbit, the animation controls and the control panel work as usual.
The page's own camera command (``set_target``, which meshcat 0.3's server does not know) is left out.
"""

from __future__ import annotations

from typing import Any

import umsgpack

from ..errors import InvalidInputError
from .recorder import Recorder

# The commands meshcat's zmq server forwards (meshcat.servers.zmqserver.MESHCAT_COMMANDS); it
# would never answer any other one.
LIVE_COMMANDS = ("set_transform", "set_object", "delete", "set_property", "set_animation")


def live_visualizer(meshcat_target: Any = True) -> Any:
    """A ``meshcat.Visualizer``: the one given, one connected to a zmq URL (``"tcp://127.0.0.1:6000"``),
    or, for ``True``, one with a new server (meshcat prints the URL to open)."""
    import meshcat

    if isinstance(meshcat_target, meshcat.Visualizer):
        if getattr(meshcat_target.window, "zmq_socket", None) is None:
            raise InvalidInputError("this meshcat.Visualizer has no server connection (a recording one?); "
                                    "pass meshcat.Visualizer() or a zmq URL")
        return meshcat_target
    if meshcat_target is True:
        return meshcat.Visualizer()
    if isinstance(meshcat_target, str) and meshcat_target.startswith(("tcp://", "ipc://")):
        return meshcat.Visualizer(zmq_url=meshcat_target)
    raise InvalidInputError("meshcat must be True (start a server), a zmq URL such as tcp://127.0.0.1:6000 or a "
                            f"meshcat.Visualizer, got {meshcat_target!r}")


def send_recording(rec: Recorder, vis: Any) -> int:
    """Send ``rec``'s commands to the live visualizer ``vis``; returns how many were sent."""
    socket = vis.window.zmq_socket
    sent = 0
    for blob in rec.commands():
        data = umsgpack.unpackb(blob)
        if data.get("type") not in LIVE_COMMANDS:
            continue
        socket.send_multipart([data["type"].encode("utf-8"), str(data.get("path", "")).encode("utf-8"), blob])
        socket.recv()
        sent += 1
    return sent


def show_live(plan: Any, meshcat_target: Any = True, *, swarm: bool = True, camera: Any = None) -> Any:
    """Draw ``plan`` (robot, obstacles, goal, animation, swarm ghosts) in a live meshcat viewer; returns the
    ``meshcat.Visualizer`` (its ``url()`` is the page to open)."""
    from .plan_html import plan_recorder

    vis = live_visualizer(meshcat_target)
    send_recording(plan_recorder(plan, swarm=swarm, camera=camera), vis)
    return vis
