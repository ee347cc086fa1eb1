"""The perceived scene: voxel boxes cover every observed point, stay above the
table, merge runs; the scene they make is valid and refuses an empty target."""

import numpy as np
import pytest

from w2s_drake.scenes import spec as sp
from w2s_drake.skills.perceived_scene import (
    PerceivedScene,
    PerceivedSceneConfig,
    voxel_boxes,
)


def inside(points, boxes, tol=1e-9):
    return np.array(
        [
            any(np.all(p >= lo - tol) and np.all(p <= hi + tol) for lo, hi in boxes)
            for p in points
        ]
    )


def test_every_point_is_inside_a_box_and_runs_are_merged():
    rng = np.random.default_rng(0)
    # A 30 cm x 3 cm x 3 cm bar along x, and scattered points.
    bar = np.column_stack(
        [rng.uniform(0.30, 0.60, 400), rng.uniform(0.00, 0.03, 400), [0.05] * 400]
    )
    scattered = rng.uniform([0.2, -0.3, 0.0], [0.7, 0.3, 0.4], (100, 3))
    points = np.vstack([bar, scattered])
    boxes = voxel_boxes(points, voxel_m=0.03)
    assert inside(points[points[:, 2] >= 1e-3], boxes).all()
    assert all(lo[2] >= 1e-3 - 1e-12 and np.all(hi > lo) for lo, hi in boxes)
    # The bar is one run of 10 cells: one box 30 cm long.
    longest = max(hi[0] - lo[0] for lo, hi in boxes)
    assert longest == pytest.approx(0.30, abs=1e-9)
    cells = np.unique(np.floor(points / 0.03).astype(int), axis=0)
    assert len(boxes) < len(cells)
    assert voxel_boxes(np.zeros((0, 3)), voxel_m=0.03) == []


def test_sparse_cells_are_dropped_with_min_points():
    points = np.array([[0.5, 0.0, 0.1], [0.501, 0.001, 0.101], [0.8, 0.2, 0.3]])
    boxes = voxel_boxes(points, voxel_m=0.03, min_points=2)
    assert len(boxes) == 1 and inside(points[:2], boxes).all()


def test_the_perceived_scene_is_valid_and_needs_a_target():
    scene = sp.SceneSpec(env_type=2, seed=4, task="grasp")
    target = np.array([[0.5, 0.0, 0.02], [0.55, 0.04, 0.12]])
    obstacles = np.array([[0.4, 0.2, 0.05], [0.41, 0.2, 0.05], [0.6, -0.2, 0.2]])
    perceived = PerceivedScene(scene=scene, target_W=target, obstacles_W=obstacles)
    assert perceived.target.fixed and perceived.table == scene.table
    size = np.array(perceived.target.shape.size)
    np.testing.assert_allclose(size, [0.07, 0.06, 0.12], atol=1e-9)
    assert len(perceived.structure) == 2 and not perceived.obstacles
    assert (perceived.env_type, perceived.seed) == (2, 4)
    with pytest.raises(ValueError, match="target points"):
        PerceivedScene(scene=scene, target_W=np.zeros((0, 3)), obstacles_W=obstacles)
    with pytest.raises(ValueError, match="voxel_m"):
        PerceivedSceneConfig(voxel_m=0.0)
