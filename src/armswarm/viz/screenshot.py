"""PNG screenshots of written pages, in headless Chromium, offline.

Command line::

    python -m armswarm.viz.screenshot page.html page.png [--time 2.5] [--size 1280x720]
    python -m armswarm.viz.screenshot a.html a.png b.html b.png ...

Without ``--time`` the picture shows the end of the animation (the arm at its goal).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..errors import ArmswarmError, InvalidInputError
from .browser import chromium, hide_controls, next_frames, open_page


def _shoot(browser: Any, html_path: Path, png_path: Path, time: float | None, size: tuple[int, int]) -> Path:
    page, log = open_page(browser, html_path, size=size)
    try:
        errors = log.page_errors + log.console_errors
        if errors:
            raise ArmswarmError(f"{html_path} raised JavaScript errors: {'; '.join(errors[:3])}")
        duration = float(page.evaluate("window.armswarm.duration"))
        t = duration if time is None else float(time)
        page.evaluate("(t) => window.armswarm.seek(t)", t)
        hide_controls(page)
        next_frames(page, 3)
        png_path.parent.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(png_path))
    finally:
        page.context.close()
    return png_path


def screenshot_pages(pairs: Sequence[tuple[str | os.PathLike, str | os.PathLike]], *, time: float | None = None,
                     size: tuple[int, int] = (1280, 720), executable: str | os.PathLike | None = None,
                     browser: Any = None) -> list[Path]:
    """Screenshot several (html, png) pairs with one browser; returns the PNG paths.

    Args:
        pairs: (page to open, PNG to write) pairs.
        time: animation time shown (s); None = the animation's end.
        size: viewport (width, height) in px.
        executable: Chromium binary; default ``$ARMSWARM_CHROMIUM`` or ``/usr/bin/chromium``.
        browser: an open playwright browser to use (e.g. from :func:`armswarm.viz.browser.chromium`);
            default: launch one for these pairs.
    """
    if time is not None and not time >= 0:
        raise InvalidInputError(f"time must be >= 0 seconds, got {time!r}")
    missing = [str(h) for h, _ in pairs if not Path(h).is_file()]
    if missing:
        raise InvalidInputError(f"no page to open at {', '.join(missing)}")
    if browser is not None:
        return [_shoot(browser, Path(h), Path(p), time, size) for h, p in pairs]
    with chromium(executable) as launched:
        return [_shoot(launched, Path(h), Path(p), time, size) for h, p in pairs]


def screenshot_html(html_path: str | os.PathLike, png_path: str | os.PathLike, *, time: float | None = None,
                    size: tuple[int, int] = (1280, 720), executable: str | os.PathLike | None = None) -> Path:
    """Write a PNG of the page ``html_path`` at animation ``time`` (s; None = the end); returns its path."""
    return screenshot_pages([(html_path, png_path)], time=time, size=size, executable=executable)[0]


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"size is WIDTHxHEIGHT in px, e.g. 1280x720, not {text!r}") from None


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m armswarm.viz.screenshot",
                                     description="PNG screenshots of armswarm HTML pages (headless Chromium, offline).")
    parser.add_argument("files", nargs="+", help="page.html page.png [page2.html page2.png ...]")
    parser.add_argument("--time", type=float, default=None, help="animation time in s (default: the end)")
    parser.add_argument("--size", type=_size, default=(1280, 720), help="viewport WIDTHxHEIGHT (default 1280x720)")
    parser.add_argument("--chromium", default=None, help="Chromium binary (default $ARMSWARM_CHROMIUM or "
                                                          "/usr/bin/chromium)")
    args = parser.parse_args(argv)
    if len(args.files) % 2:
        parser.error("give pages and PNG files in pairs: page.html page.png ...")
    pairs = list(zip(args.files[::2], args.files[1::2]))
    try:
        for png in screenshot_pages(pairs, time=args.time, size=args.size, executable=args.chromium):
            print(png)
    except (ArmswarmError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
