"""One bounded look at a Dask scheduler address before ``distributed.Client`` connects to it.

``distributed.Client`` waits forever on a server that accepts the connection and never answers (its
timeout covers the TCP connect only), and an address it cannot parse leaves a half-built client that
prints a traceback when collected; :func:`scheduler_refusal` fails cleanly first, within its timeout.
Used by :class:`armswarm.executor.Executor`; needs the optional dependency ``distributed``.
"""

from __future__ import annotations

import reprlib
from typing import Any

__all__ = ["scheduler_refusal", "tcp_refusal"]


def scheduler_refusal(address: str, timeout_s: float) -> str | None:
    """Why the Dask scheduler at ``address`` cannot be used (a phrase for an error message), or None when a
    scheduler answered. Asks it who it is, within ``timeout_s`` in all, on its own event loop in a thread
    of its own."""
    import asyncio
    from concurrent.futures import ThreadPoolExecutor
    from concurrent.futures import TimeoutError as FutureTimeout

    from distributed.comm import connect

    async def identity() -> Any:
        # connect()'s own timeout is shorter, so a connection made and never answered (no handshake)
        # is what reaches the outer bound below
        comm = await connect(address, timeout=0.6 * timeout_s)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    async def bounded() -> Any:
        return await asyncio.wait_for(identity(), timeout_s)

    refusal = tcp_refusal(address, 0.5 * timeout_s)
    if refusal is not None:
        return refusal
    pool = ThreadPoolExecutor(1, thread_name_prefix="armswarm-dask-probe")
    try:
        reply = pool.submit(asyncio.run, bounded()).result(timeout_s + 5)
    except (asyncio.TimeoutError, FutureTimeout):
        return "it accepted the connection but did not answer"
    except (OSError, ValueError, TypeError) as exc:
        return str(exc) or type(exc).__name__
    except Exception as exc:  # e.g. an HTTP server (the dashboard's port): its reply read as a frame length
        return (f"what answered does not speak Dask's protocol: {type(exc).__name__}; is it the scheduler's port "
                "(8786 by default), not the dashboard's?")
    finally:
        pool.shutdown(wait=False)
    if not isinstance(reply, dict) or reply.get("type") != "Scheduler":
        return f"what answered is not a Dask scheduler: {reprlib.repr(reply)}"
    return None


def tcp_refusal(address: str, timeout_s: float) -> str | None:
    """Why a plain TCP connection to a ``tcp://`` ``address`` fails, or None when it is made (or the address
    is not plain TCP): tried before Dask's handshake because ``distributed.comm.connect`` retries a refused
    connection until its timeout and then reports only the timeout."""
    import socket

    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme != "tcp":
            return None
        host, port = parse_host_port(location)
    except (ValueError, TypeError):
        return None  # the handshake names the bad address
    try:
        socket.create_connection((host, port), timeout=timeout_s).close()
    except ConnectionRefusedError:
        return "the connection was refused: nothing listens at that address and port"
    except TimeoutError:
        return "the connection attempt got no answer: a wrong host, or a firewall in between"
    except OSError as exc:
        return str(exc) or type(exc).__name__
    return None
