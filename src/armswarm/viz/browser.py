"""Open a written page in headless Chromium (playwright), offline: every non-``file:`` request is refused.

Used by :mod:`armswarm.viz.screenshot` and by the tests. Needs the ``playwright`` Python package and
a Chromium binary already on the machine (Debian's ``/usr/bin/chromium``, or ``ARMSWARM_CHROMIUM``);
nothing is downloaded (``playwright install`` is never needed).
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..errors import ArmswarmError, InvalidInputError

CHROMIUM_ARGS = (
    "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
    "--disable-sync", "--no-first-run", "--disable-quic",
)
CHROMIUM_CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "chromium", "chromium-browser")
READY_TIMEOUT_MS = 30_000


class BrowserNotFoundError(ArmswarmError, FileNotFoundError):
    """No Chromium binary (or no playwright package) to render pages with."""


def _executable(candidate: str) -> str | None:
    path = shutil.which(candidate) or candidate
    return path if Path(path).is_file() and os.access(path, os.X_OK) else None


def find_chromium(executable: str | os.PathLike | None = None) -> str:
    """Path of the Chromium to use: ``executable``, else ``$ARMSWARM_CHROMIUM``, else the usual places."""
    if executable:
        path = _executable(str(executable))
        if path is None:
            raise BrowserNotFoundError(f"Chromium not found (or not executable) at {executable}")
        return path
    for candidate in (os.environ.get("ARMSWARM_CHROMIUM"), *CHROMIUM_CANDIDATES):
        path = _executable(candidate) if candidate else None
        if path:
            return path
    raise BrowserNotFoundError("no Chromium found (looked at $ARMSWARM_CHROMIUM, " + ", ".join(CHROMIUM_CANDIDATES)
                               + "); install Debian's chromium (apt-get install chromium) or set ARMSWARM_CHROMIUM")


@dataclass
class PageLog:
    """What a page did while loaded: ``blocked`` non-file requests (refused), console and page errors."""

    blocked: list[str] = field(default_factory=list)
    console_errors: list[str] = field(default_factory=list)
    page_errors: list[str] = field(default_factory=list)


@contextlib.contextmanager
def chromium(executable: str | os.PathLike | None = None) -> Iterator[Any]:
    """A headless playwright Chromium browser, closed on exit."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        raise BrowserNotFoundError("the playwright Python package is needed to render pages: pip install "
                                   "'armswarm[viz]' (playwright; it uses the system Chromium, no browser download "
                                   "is needed)") from None
    path = find_chromium(executable)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=path, args=list(CHROMIUM_ARGS), headless=True)
        try:
            yield browser
        finally:
            browser.close()


def open_page(browser: Any, html_path: str | os.PathLike, *, size: tuple[int, int] = (1280, 720),
              timeout_ms: int = READY_TIMEOUT_MS) -> tuple[Any, PageLog]:
    """Load ``html_path`` from ``file://`` in a new page of ``size`` (px), refusing every other request.

    Returns (page, log) once the page's commands have all run (``window.armswarm.ready``) and two
    frames were drawn. Close the page (``page.context.close()``) when done.
    """
    path = Path(html_path).resolve()
    if not path.is_file():
        raise InvalidInputError(f"no page to open at {path}")
    width, height = (int(v) for v in size)
    if width < 16 or height < 16:
        raise InvalidInputError(f"page size must be at least 16 x 16 px, got {size!r}")
    log = PageLog()
    context = browser.new_context(viewport={"width": width, "height": height}, device_scale_factor=1,
                                  service_workers="block")
    page = context.new_page()

    def route(r: Any) -> None:
        url = r.request.url
        if url.startswith("file:"):
            r.continue_()
        else:
            log.blocked.append(url)
            r.abort()

    page.route("**/*", route)
    page.on("console", lambda m: log.console_errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: log.page_errors.append(str(e)))
    page.goto(path.as_uri(), wait_until="load", timeout=timeout_ms)
    page.wait_for_function("() => window.armswarm && window.armswarm.ready === true", timeout=timeout_ms)
    next_frames(page)
    return page, log


def next_frames(page: Any, n: int = 2) -> None:
    """Wait until the browser has drawn ``n`` more animation frames."""
    page.evaluate("(n) => new Promise(done => { const step = k => k ? requestAnimationFrame(() => step(k - 1))"
                  " : done(); step(n); })", n)


# meshcat's dat.GUI panel ("Open Controls"): useful in a live page, clutter in a picture.
HIDE_CONTROLS_CSS = ".dg.ac, .dg.main { display: none !important; }"


def hide_controls(page: Any) -> None:
    """Hide meshcat's control panel (the "Open Controls" bar) in an open page, e.g. before a screenshot."""
    page.add_style_tag(content=HIDE_CONTROLS_CSS)
