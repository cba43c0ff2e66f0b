import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))  # the tests' own independent helpers (geometry2d)

import armswarm as aw  # noqa: E402


@pytest.fixture(scope="session", autouse=True)
def compiled_kernels() -> None:
    """The fast model's numba kernels compiled (or loaded from numba's cache) before any test runs: the
    first compile on a fresh machine takes a minute or two, which no test's time bound is about."""
    from armswarm.fast import warm_up

    warm_up()


@pytest.fixture(scope="session")
def planar5() -> aw.Robot:
    return aw.load_robot("planar5")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def panda_lite() -> aw.Robot:
    return aw.load_robot("panda-lite")


@pytest.fixture
def panda() -> aw.Robot:
    """A freshly loaded Panda (example-robot-data, exact meshes); skipped without the 'robots' extra."""
    from armswarm.library import example_robot_data_dir

    if example_robot_data_dir() is None:
        pytest.skip("needs the 'robots' extra (example-robot-data): pip install 'armswarm[robots]'")
    return aw.load_robot("panda")
