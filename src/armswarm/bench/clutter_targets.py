"""Targets for the clutter benchmark: tips (and poses) of random collision-free configurations in a region.

Uniform random configurations within the joint limits are drawn in fixed-size batches from one seeded
generator; a batch is first filtered by forward kinematics (tip inside ``scene.region``: about 2 us per
configuration for a Panda), then by the exact collision check (``robot.in_collision``: the robot's own
geometry, exact meshes for ``load_robot("panda")``, self-collision pairs from the SRDF). Because the
batch size does not depend on ``n``, the first ``k`` targets of a larger set are the targets of a set
of ``k``. Position targets are the tips (3,), pose targets the full 4x4 tip placements of the same
configurations.

:func:`load_or_sample` keeps a set in an ``.npz`` file (seed, robot, scene and its geometry as JSON,
the generating configurations, tips, poses, sampling counts) and reuses it when the file matches.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..robot import Robot
from ..scene import Scene

BATCH = 8192


@dataclass(frozen=True)
class TargetSet:
    robot: str
    scene: str
    seed: int
    Q: np.ndarray       # (n, nq) generating configurations (collision-free, tip in region)
    tips: np.ndarray    # (n, 3)
    poses: np.ndarray   # (n, 4, 4)
    sampled: int        # configurations drawn
    in_region: int      # of those, with the tip in the region (then collision-checked)
    found: int          # of those, collision-free (>= n: the last batch may overshoot)

    def __len__(self) -> int:
        return len(self.Q)

    def goal(self, i: int, mode: str) -> np.ndarray:
        return self.tips[i] if mode == "position" else self.poses[i]

    @property
    def free_fraction(self) -> float:
        """Of the configurations with the tip in the region, the fraction that was collision-free."""
        return self.found / self.in_region if self.in_region else float("nan")


def sample_targets(robot: Robot, scene: Scene, n: int, seed: int, *, robot_name: str | None = None,
                   max_samples: int = 50_000_000) -> TargetSet:
    """``n`` random collision-free configurations of ``robot`` in ``scene`` with the tip in ``scene.region``."""
    if scene.region is None:
        raise ValueError(f"scene {scene.name!r} has no target region")
    rng = np.random.default_rng(seed)
    found: list[np.ndarray] = []
    sampled = in_region = 0
    count = 0
    while count < n:
        if sampled >= max_samples:
            raise RuntimeError(f"only {count} of {n} targets after {sampled} samples in {scene.name!r} "
                               f"({in_region} with the tip in the region)")
        Q = rng.uniform(robot.lower, robot.upper, size=(BATCH, robot.nq))
        sampled += BATCH
        Q = Q[scene.region.contains(robot.fk(Q))]
        in_region += len(Q)
        if len(Q):
            Q = Q[~robot.in_collision(Q, scene)]
            found.append(Q)
            count += len(Q)
    Q = np.concatenate(found)[:n]
    return TargetSet(robot_name or robot.name, scene.name, int(seed), Q, robot.fk(Q),
                     robot.fk_pose(Q).reshape(-1, 4, 4), sampled, in_region, count)


# Bumped when what "collision-free" means to the sampler changes, so older cached sets are redrawn
# (2: collision checks compute contacts, which catches penetrations coal 3.0.3 otherwise misses).
SAMPLER_VERSION = 2


def scene_fingerprint(scene: Scene) -> str:
    return json.dumps(scene.to_dict(), sort_keys=True)


def load_or_sample(robot: Robot, scene: Scene, n: int, seed: int, cache_dir: str | Path, *,
                   robot_name: str | None = None) -> TargetSet:
    """The cached set for (robot, scene, seed) when its file holds >= ``n`` targets of the same scene;
    else a new sample, saved."""
    name = robot_name or robot.name
    path = Path(cache_dir) / f"{name}_{scene.name}_seed{int(seed)}.npz"
    if path.is_file():
        with np.load(path, allow_pickle=False) as z:
            same = (int(z["version"]) == SAMPLER_VERSION if "version" in z.files else False) and (
                    str(z["scene_json"]) == scene_fingerprint(scene) and str(z["robot"]) == name
                    and list(z["joint_names"]) == list(robot.joint_names) and len(z["Q"]) >= n)
            if same:
                return TargetSet(name, scene.name, int(seed), z["Q"][:n], z["tips"][:n], z["poses"][:n],
                                 int(z["sampled"]), int(z["in_region"]), int(z["found"]))
    targets = sample_targets(robot, scene, n, seed, robot_name=name)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, version=SAMPLER_VERSION, Q=targets.Q, tips=targets.tips, poses=targets.poses, seed=int(seed),
             robot=name,
             scene=scene.name, scene_json=scene_fingerprint(scene), joint_names=np.array(robot.joint_names),
             region_center=np.array(scene.region.center), region_size=np.array(scene.region.size),
             sampled=targets.sampled, in_region=targets.in_region, found=targets.found)
    return targets
