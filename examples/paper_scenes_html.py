"""The seed paper's three scenes as HTML animations (and, optionally, PNG screenshots).

The paper's 5-DOF planar arm reaches for (22, 22) among 0, 1 and 2 rectangles; each page shows
the arm moving from its start to the plan's goal configuration, the tip's path, the obstacles,
the goal and faint ghosts of the swarm's best configuration per iteration.

    python examples/paper_scenes_html.py                     # writes paper-html/paper-scene-{0,1,2}.html
    python examples/paper_scenes_html.py --out out --method de --seed 3
    python examples/paper_scenes_html.py --screenshots docs  # also docs/paper-scene-{0,1,2}.png (Chromium)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import armswarm as aw
from armswarm.scenarios import PAPER_GOAL
from armswarm.viz import save_plan_html


def write_pages(out: Path, method: str = "pso-c", seed: int = 0) -> list[Path]:
    """Plan the three paper scenes and write one page each; returns the page paths."""
    robot = aw.load_robot("planar5")
    pages = []
    for n in (0, 1, 2):
        # the paper's setting: the named method's swarm alone meets the tolerance, then the polish
        plan = aw.plan(robot, PAPER_GOAL, aw.paper_scene(n), method=method, swarm_tol="tol", seed=seed)
        page = save_plan_html(plan, out / f"paper-scene-{n}.html")
        print(f"{page}  ({page.stat().st_size / 1e6:.2f} MB)  {plan.status}, error {plan.error:.2e}, "
              f"{plan.iterations} iterations")
        pages.append(page)
    return pages


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("paper-html"), help="folder for the pages")
    parser.add_argument("--method", default="pso-c", choices=["de", "pso-w", "pso-c", "qpso-w", "qpso-c"])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--screenshots", type=Path, default=None,
                        help="also write paper-scene-N.png here (needs playwright and a Chromium)")
    args = parser.parse_args()
    pages = write_pages(args.out, args.method, args.seed)
    if args.screenshots is not None:
        from armswarm.viz.screenshot import screenshot_pages

        for png in screenshot_pages([(page, args.screenshots / page.with_suffix(".png").name) for page in pages]):
            print(png)


if __name__ == "__main__":
    main()
