"""Fixtures of the viz tests: small robots, paper plans with their swarm record, written pages, a browser."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import armswarm as aw
from armswarm.viz import save_plan_html

# A 3-joint spatial arm with <visual> boxes and cylinders (and materials), metres.
TINY_URDF = """<?xml version="1.0"?>
<robot name="tiny">
  <material name="red"><color rgba="0.8 0.1 0.1 1"/></material>
  <link name="base"><visual><geometry><cylinder radius="0.05" length="0.04"/></geometry></visual></link>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0 0 0.02"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l1">
    <visual><origin xyz="0 0 0.1"/><geometry><box size="0.04 0.04 0.2"/></geometry><material name="red"/></visual>
    <collision><origin xyz="0 0 0.1"/><geometry><box size="0.04 0.04 0.2"/></geometry></collision>
  </link>
  <joint name="pitch" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l2">
    <visual><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.02" length="0.2"/></geometry></visual>
    <collision><origin xyz="0 0 0.1"/><geometry><cylinder radius="0.02" length="0.2"/></geometry></collision>
  </link>
  <joint name="pitch2" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <link name="l3">
    <visual><origin xyz="0 0 0.05"/><geometry><sphere radius="0.03"/></geometry></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><sphere radius="0.03"/></geometry></collision>
  </link>
  <joint name="tool" type="fixed"><parent link="l3"/><child link="tip"/><origin xyz="0 0 0.1"/></joint>
  <link name="tip"/>
</robot>
"""


@pytest.fixture(scope="session")
def tiny() -> aw.Robot:
    return aw.Robot.from_urdf_string(TINY_URDF, tip="tip")


@pytest.fixture(scope="session")
def tiny_urdf() -> str:
    return TINY_URDF


@pytest.fixture(scope="session")
def paper_plans() -> dict[int, aw.Plan]:
    """The paper's three scenes, planned once (pso-c, seed 0), with the swarm's best per iteration."""
    robot = aw.load_robot("planar5")
    return {n: aw.plan(robot, (22, 22), aw.paper_scene(n), method="pso-c", seed=0, strategy="swarm") for n in (0, 1, 2)}


@pytest.fixture(scope="session")
def paper_page(paper_plans, tmp_path_factory) -> Path:
    """The two-obstacle scene's page."""
    return save_plan_html(paper_plans[2], tmp_path_factory.mktemp("pages") / "paper-2.html")


@pytest.fixture(scope="session")
def browser():
    """Headless Chromium (Debian's); skipped when missing, except under CI, where that fails."""
    from armswarm.viz.browser import BrowserNotFoundError, chromium, find_chromium

    try:
        import playwright.sync_api  # noqa: F401

        find_chromium()
    except (ImportError, BrowserNotFoundError) as exc:
        if os.environ.get("CI"):
            pytest.fail(f"CI needs a browser for the viz tests: {exc}")
        pytest.skip(f"no browser: {exc}")
    with chromium() as b:
        yield b


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)
