"""Clutter scene families, target regions, targets, the exact pose checker and the clutter IK runner."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import armswarm as aw
from armswarm.bench.clutter_targets import load_or_sample, sample_targets
from armswarm.bench.exact_check import ExactPoseChecker
from armswarm.clutter import FAMILIES, PANDA_REACH, PARAMETERS, clutter_scene, family_parameters
from armswarm.scenarios import shelf_scene
from armswarm.scene import Region

SCENES = Path(__file__).parents[1] / "examples" / "scenes"


@pytest.fixture(scope="module")
def panda() -> aw.Robot:
    try:
        return aw.load_robot("panda")
    except aw.RobotModelError as exc:
        pytest.skip(f"the Panda needs example-robot-data (extra 'robots'): {exc}")


@pytest.mark.parametrize("family", FAMILIES)
def test_canonical_scene_loads_by_name_and_from_its_file_with_its_region(family):
    scene = aw.load_scene(family)
    assert scene == clutter_scene(family) and scene.name == family
    assert isinstance(scene.region, Region) and scene.region == clutter_scene(family).region
    from_file = aw.Scene.from_file(SCENES / f"{family}.toml")
    assert from_file == scene and from_file.region == scene.region and from_file.name == family
    # the region is free space with room for a tip: no obstacle holds its centre
    assert scene.obstacles_containing(scene.region.center) == []
    assert scene[0].name == "table" and scene[0].bounds()[1][2] == pytest.approx(-0.005)


def test_the_shelf_family_is_the_existing_shelf_scene():
    assert clutter_scene("shelf") == shelf_scene() == aw.load_scene("shelf")
    assert [ob.to_dict() for ob in clutter_scene("shelf")] == [ob.to_dict() for ob in shelf_scene()]


@pytest.mark.parametrize("family", FAMILIES)
def test_variants_differ_with_the_seed_and_repeat_for_one_seed(family):
    a, b, again = clutter_scene(family, 1), clutter_scene(family, 2), clutter_scene(family, 1)
    assert a != b and a.region != b.region and a != clutter_scene(family)
    assert a == again and a.region == again.region and a.name == again.name == f"{family}-v1"
    for seed in range(20):
        p = family_parameters(family, seed)
        for key, (_, lo, hi) in PARAMETERS[family].items():
            assert lo <= p[key] <= hi


@pytest.mark.parametrize("family", FAMILIES)
def test_scaling_by_reach_scales_every_length_but_keeps_the_table_top(family):
    base, small = clutter_scene(family, 3), clutter_scene(family, 3, reach=0.85 * PANDA_REACH)
    np.testing.assert_allclose(small.region.size, 0.85 * np.array(base.region.size), atol=1e-12)
    np.testing.assert_allclose(small.region.center, 0.85 * np.array(base.region.center), atol=1e-12)
    for a, b in zip(base.obstacles[1:], small.obstacles[1:]):
        np.testing.assert_allclose(b.size, 0.85 * np.array(a.size), atol=1e-12)
    assert small[0].bounds()[1][2] == pytest.approx(-0.005)


def test_panda_reach_constant_is_the_robots(panda):
    assert panda.reach == pytest.approx(PANDA_REACH, abs=1e-12)


def test_region_contains_and_validates():
    region = Region((0.5, 0.0, 0.2), (0.2, 0.4, 0.1))
    assert region.contains((0.5, 0.19, 0.25)) and not region.contains((0.5, 0.21, 0.2))
    assert region.contains(np.array([[0.45, 0, 0.18], [0.7, 0, 0.2]])).tolist() == [True, False]
    with pytest.raises(aw.SceneError, match="Region size"):
        Region((0, 0, 0), (0.1, 0.0, 0.1))
    with pytest.raises(aw.SceneError, match="region"):
        aw.Scene.from_dict({"obstacles": [], "region": {"center": [0, 0, 0]}})


@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_scene_file_round_trip_keeps_the_region(tmp_path, suffix):
    scene = clutter_scene("poles", 5)
    back = aw.Scene.from_file(scene.to_file(tmp_path / f"poles{suffix}"))
    assert back == scene and back.region == scene.region and back.name == scene.name
    unnamed = aw.Scene(scene.obstacles, region=scene.region)  # the file's stem becomes the name
    back = aw.Scene.from_file(unnamed.to_file(tmp_path / f"stem{suffix}"))
    assert back.name == "stem" and back.region == scene.region
    plain = aw.Scene.from_file(aw.Scene(scene.obstacles).to_file(tmp_path / f"plain{suffix}"))
    assert plain.region is None and "region" not in (tmp_path / f"plain{suffix}").read_text()


def test_a_region_takes_no_part_in_equality_or_the_collision_cache():
    scene = clutter_scene("bin")
    assert aw.Scene(scene.obstacles) == scene and hash(aw.Scene(scene.obstacles)) == hash(scene)


@pytest.mark.parametrize("family", FAMILIES)
def test_targets_are_free_and_in_region_by_an_independent_check(panda, family):
    scene = clutter_scene(family, 7)
    targets = sample_targets(panda, scene, 4, seed=1)
    checker = ExactPoseChecker(panda, scene)  # its own Pinocchio + coal model from the URDF
    assert len(targets) == 4 and targets.Q.shape == (4, 7) and targets.poses.shape == (4, 4, 4)
    for q, tip, pose in zip(targets.Q, targets.tips, targets.poses):
        verdict = checker.check(q, pose, tol=1e-9, rot_tol=1e-9)
        assert verdict.ok and not verdict.collision and verdict.within_limits
        independent = checker.tip_pose(q)
        np.testing.assert_allclose(independent, pose, atol=1e-12)
        np.testing.assert_allclose(independent[:3, 3], tip, atol=1e-12)
        lo, hi = np.array(scene.region.center) - np.array(scene.region.size) / 2, \
            np.array(scene.region.center) + np.array(scene.region.size) / 2
        assert np.all(lo <= tip) and np.all(tip <= hi)


def test_targets_repeat_for_a_seed_and_a_smaller_set_is_a_prefix(panda):
    scene = clutter_scene("shelf", 2)
    a, b = sample_targets(panda, scene, 6, seed=3), sample_targets(panda, scene, 3, seed=3)
    np.testing.assert_array_equal(a.Q[:3], b.Q)
    assert not np.array_equal(sample_targets(panda, scene, 3, seed=4).Q, b.Q)


def test_targets_are_cached_and_reused(panda, tmp_path):
    scene = clutter_scene("enclosure", 4)
    first = load_or_sample(panda, scene, 5, 0, tmp_path, robot_name="panda")
    files = list(tmp_path.glob("*.npz"))
    assert len(files) == 1 and "panda_enclosure-v4_seed0" in files[0].name
    with np.load(files[0]) as z:
        assert int(z["seed"]) == 0 and str(z["robot"]) == "panda" and str(z["scene"]) == scene.name
        np.testing.assert_array_equal(z["Q"], first.Q)
    mtime = files[0].stat().st_mtime_ns
    again = load_or_sample(panda, scene, 3, 0, tmp_path, robot_name="panda")
    np.testing.assert_array_equal(again.Q, first.Q[:3])
    assert files[0].stat().st_mtime_ns == mtime  # read, not resampled
    other = clutter_scene("enclosure", 5)  # a different scene never reads this file
    assert load_or_sample(panda, other, 2, 0, tmp_path, robot_name="panda").scene == other.name


def test_kinova_targets_in_a_scaled_family():
    kinova = aw.load_robot("kinova")
    scene = clutter_scene("bin", 1, robot=kinova)
    assert scene.name.endswith("-x0.851")
    targets = sample_targets(kinova, scene, 2, seed=0)
    assert scene.region.contains(targets.tips).all() and not kinova.in_collision(targets.Q, scene).any()
    checker = ExactPoseChecker(kinova, scene)
    assert all(checker.check(q, tip, 1e-9).ok for q, tip in zip(targets.Q, targets.tips))


def test_exact_checker_measures_rotation_error_and_limits(panda):
    scene = clutter_scene("shelf")
    q = sample_targets(panda, scene, 1, seed=0).Q[0]
    checker = ExactPoseChecker(panda, scene)
    pose = checker.tip_pose(q)
    turned = pose.copy()
    turned[:3, :3] = pose[:3, :3] @ pin.rpy.rpyToMatrix(0.0, 0.0, 0.02)
    v = checker.check(q, turned, tol=1e-3, rot_tol=0.01)
    assert v.rot_error == pytest.approx(0.02, abs=1e-9) and not v.ok
    assert checker.check(q, turned, tol=1e-3, rot_tol=0.03).ok
    moved = pose[:3, 3] + [0.0, 0.002, 0.0]
    v = checker.check(q, moved, tol=1e-3)
    assert v.error == pytest.approx(0.002, abs=1e-12) and np.isnan(v.rot_error) and not v.ok
    outside = q.copy()
    outside[3] = panda.upper[3] + 0.01
    assert not checker.check(outside, checker.tip_pose(outside), tol=1e-3, rot_tol=0.01).within_limits
    assert not checker.check(None, moved, tol=1e-3).ok


def test_runner_writes_rows_summary_and_plot(panda, tmp_path):
    from armswarm.bench import ik as clutter_ik

    rows = clutter_ik.run("panda", ["shelf", "bin"], 1, "position", systems=["armswarm"], variants=1,
                          cache_dir=tmp_path / "targets", progress=False)
    assert [(r["system"], r["family"]) for r in rows] == [("armswarm", "shelf"), ("armswarm", "bin")]
    for r in rows:
        assert r["verified"] == (r["claimed"] and r["error"] <= 1e-3 and not r["exact_collision"])
        assert r["time_s"] > 0 and r["evaluations"] > 0
    paths = clutter_ik.write_outputs(rows, tmp_path, "t", "test")
    assert paths["png"].stat().st_size > 1000 and "| all | armswarm | 2 |" in paths["md"].read_text()
    assert paths["csv"].read_text().count("\n") == 3


def test_interleaving_is_target_by_target(panda, tmp_path, monkeypatch):
    from armswarm.bench import ik as clutter_ik

    class Fake:
        supports = ("position", "pose")

        def __init__(self, name):
            self.name = name

        def set_scene(self, scene):
            pass

        def solve(self, goal, seed):
            return None, False, None

    monkeypatch.setattr(clutter_ik, "make_system", lambda name, *a, **k: Fake(name))
    rows = clutter_ik.run("panda", ["shelf"], 3, "pose", systems=["armswarm", "klampt"], variants=2,
                          cache_dir=tmp_path, progress=False)
    assert [(r["target"], r["system"]) for r in rows] == [(i, s) for i in range(3) for s in ("armswarm", "klampt")]
    assert len({r["scene"] for r in rows}) == 2 and not any(r["verified"] for r in rows)


@pytest.mark.parametrize("peer", ["klampt", "pyroboplan"])
def test_peer_solves_a_shelf_target_verified(panda, peer):
    pytest.importorskip(peer, reason=f"the {peer} peer is optional (pip install {peer}); make test needs no peer")
    from armswarm.bench.peers import PEERS

    scene = clutter_scene("shelf")
    targets = sample_targets(panda, scene, 3, seed=5)
    checker = ExactPoseChecker(panda, scene)
    for mode in ("position", "pose"):
        system = PEERS[peer](panda, mode, 1e-3, 0.01)
        system.set_scene(scene)
        solved = 0
        for i in range(3):
            q, claimed, _ = system.solve(targets.goal(i, mode), seed=i)
            if claimed:
                solved += 1
                assert checker.check(q, targets.goal(i, mode), 1e-3, 0.01 if mode == "pose" else None).ok
        assert solved >= 1, (peer, mode)
