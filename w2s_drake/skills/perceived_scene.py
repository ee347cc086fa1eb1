"""The perceived scene: what the robot's collision checks and planner use at
deployment, built from its scene observation instead of the scene's own meshes.

The observation's obstacle cloud (world frame, table left out) is voxelised on a
grid of ``voxel_m`` cells; every occupied cell becomes a fixed box, and runs of
occupied cells along x are merged into one longer box (fewer collision geometries,
the same occupied volume). The target is the axis-aligned box around its observed
points, fixed, so the gaze and visibility checks aim at what was seen. The table is
known (its plane is removed from the clouds) and kept as the scene gives it. In a
place scene the observed target is the container (its box is the perceived
container), and the held object is kept as the scene gives it: the robot knows what
it holds (its grasp is the hand's), and the collision checks carry it in the hand.

What this geometry misses: space the cameras never saw (behind and under objects)
counts as free, and a surface is as thick as one cell. The margins of the sampler,
the optimiser and the planner (2, 2 and 1 cm) absorb the cloud's noise (docs:
DESIGN §4 perception) but not unseen parts; the simulation always judges
collisions on the true geometry, so an unseen part that is hit fails the episode.
"""

import dataclasses as dc

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.scenes import spec as sp


@dc.dataclass
class PerceivedSceneConfig:
    """How observed clouds become collision geometry."""

    # Voxel edge, m.
    voxel_m: float = 0.03
    # Cells with fewer observed points than this are noise, not obstacles.
    min_points: int = 1
    # The target's box grows by this on every side, m (its unseen far side).
    target_pad_m: float = 0.01

    def __post_init__(self):
        if not 0.005 <= self.voxel_m <= 0.2:
            raise ValueError(
                f"PerceivedSceneConfig.voxel_m: {self.voxel_m} is not in [0.005, 0.2]"
            )
        if self.min_points < 1 or not self.target_pad_m >= 0:
            raise ValueError("PerceivedSceneConfig: min_points >= 1, target_pad_m >= 0")


def _fixed_box(name: str, lo: np.ndarray, hi: np.ndarray, rgba) -> sp.SceneObject:
    return sp.SceneObject(
        name=name,
        shape=sp.Box(size=(hi - lo).tolist()),
        X_WO=Transform(RigidTransform((lo + hi) / 2)),
        fixed=True,
        rgba=list(rgba),
        source="perceived",
    )


def voxel_boxes(
    points_W: np.ndarray, *, voxel_m: float, min_points: int = 1
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Occupied cells of points_W (N, 3), merged into x-runs: [(lo, hi)] corners, m.

    Cells are aligned to the world grid (multiples of voxel_m); a cell is occupied
    when it holds at least ``min_points`` points. Boxes stay above z = 0 (the table
    plane) so none sinks into the known table.
    """
    points_W = np.asarray(points_W, float).reshape(-1, 3)
    if len(points_W) == 0:
        return []
    cells, counts = np.unique(
        np.floor(points_W / voxel_m).astype(np.int64), axis=0, return_counts=True
    )
    cells = cells[counts >= min_points]
    # np.unique sorts rows lexicographically (x, y, z): regroup by (y, z), then x.
    order = np.lexsort((cells[:, 0], cells[:, 2], cells[:, 1]))
    cells = cells[order]
    boxes = []
    start = 0
    for i in range(1, len(cells) + 1):
        run_ends = (
            i == len(cells)
            or cells[i, 1] != cells[i - 1, 1]
            or cells[i, 2] != cells[i - 1, 2]
            or cells[i, 0] != cells[i - 1, 0] + 1
        )
        if run_ends:
            lo = cells[start] * voxel_m
            hi = (cells[i - 1] + 1) * voxel_m
            lo = np.array([lo[0], lo[1], max(lo[2], 1e-3)], float)
            hi = np.asarray(hi, float)
            if hi[2] > lo[2] + 1e-4:
                boxes.append((lo, hi))
            start = i
    return boxes


def PerceivedScene(
    *,
    scene: sp.SceneSpec,
    target_W: np.ndarray,
    obstacles_W: np.ndarray,
    config: PerceivedSceneConfig | None = None,
) -> sp.SceneSpec:
    """The scene as the robot perceived it (see the module docstring).

    Args:
        scene: the true scene; only its table, env type, seed and task are read.
        target_W: the observed target cloud (N, 3), world frame, m.
        obstacles_W: the observed obstacle cloud (M, 3), may be empty.

    Raises:
        ValueError: the target cloud is empty.
    """
    config = config or PerceivedSceneConfig()
    target_W = np.asarray(target_W, float).reshape(-1, 3)
    if len(target_W) == 0:
        raise ValueError("the perceived scene needs observed target points (none)")
    pad = config.target_pad_m
    t_lo, t_hi = target_W.min(axis=0) - pad, target_W.max(axis=0) + pad
    t_lo[2] = max(t_lo[2], 1e-3)
    # Place: the observed target is the container (a solid box: starts and reaches
    # stay above it); the held object is the robot's own (the true one, known with
    # its grasp, never observed as an obstacle) and is carried in the hand.
    name = "container" if scene.task == "place" else "target"
    seen = _fixed_box(name, t_lo, t_hi, [0.2, 0.8, 0.2, 1.0])
    target, container = seen, None
    if scene.task == "place":
        target, container = scene.require_target("the held object"), seen
    structure = [
        _fixed_box(f"voxels_{i}", lo, hi, [0.6, 0.6, 0.6, 1.0])
        for i, (lo, hi) in enumerate(
            voxel_boxes(
                obstacles_W, voxel_m=config.voxel_m, min_points=config.min_points
            )
        )
    ]
    perceived = sp.SceneSpec(
        env_type=scene.env_type,
        seed=scene.seed,
        task=scene.task,
        table=scene.table,
        target=target,
        obstacles=[],
        structure=structure,
        container=container,
    )
    perceived.validate()
    return perceived
