"""Paths for the Panda in clutter, re-checked densely by an independent model on the exact meshes."""

import numpy as np
import pytest

import armswarm as aw
from armswarm.bench import path_clutter
from armswarm.clutter import clutter_scene
from armswarm.path import MotionChecker, plan_path
from armswarm.problem import search_robot


@pytest.fixture(scope="module")
def panda_shelf():
    from armswarm.library import example_robot_data_dir

    if example_robot_data_dir() is None:
        pytest.skip("the Panda needs example-robot-data (the 'robots' extra)")
    robot = aw.load_robot("panda")
    return robot, clutter_scene("shelf", None, robot=robot)


def test_the_dense_checker_sees_a_path_through_an_obstacle(panda_shelf):
    robot, _ = panda_shelf
    wall = aw.Scene([aw.Box(size=(0.05, 2.0, 2.0), center=(0.45, 0.0, 0.5), name="wall")])
    checker = path_clutter._IndependentCollision(robot, wall)
    swing = np.array([path_clutter.PANDA_READY, path_clutter.PANDA_READY + np.array([0, 1.2, 0, 1.5, 0, 0, 0])])
    assert not checker.collides(swing[0])
    assert not path_clutter.densely_free(checker, swing)  # the arm sweeps through the wall
    assert path_clutter.densely_free(checker, swing[:1].repeat(2, axis=0))


def test_paths_in_a_shelf_are_free_on_the_exact_meshes_of_an_independent_model(panda_shelf):
    robot, scene = panda_shelf
    motion = MotionChecker(search_robot(robot, "auto").collision_world(scene))
    checker = path_clutter._IndependentCollision(robot, scene)
    rng = np.random.default_rng(3)
    goals = []
    while len(goals) < 3:  # free configurations with the hand inside the shelf's opening
        q = rng.uniform(robot.lower, robot.upper)
        if scene.region.contains(robot.fk(q)) and not robot.in_collision(q, scene):
            goals.append(q)
    for k, goal in enumerate(goals):
        result = plan_path(motion, path_clutter.PANDA_READY, goal, np.random.default_rng(k), max_iter=20_000,
                           time_budget_s=20.0)
        assert result.path is not None and result.certified, result.message
        np.testing.assert_array_equal(result.path[0], path_clutter.PANDA_READY)
        np.testing.assert_array_equal(result.path[-1], goal)
        assert path_clutter.densely_free(checker, result.path)
