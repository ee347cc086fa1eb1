"""Grasp demonstrations in approach bands (oracles/approach_bands.py)."""

import numpy as np
import pytest
import trimesh
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.datasets.episode import APPROACH_BANDS, EpisodeSpec
from w2s_drake.oracles import approach_bands as ab
from w2s_drake.oracles import scene_grasps as sg
from w2s_drake.oracles.grasp_annotations import (
    GraspSamplerConfig,
    sample_antipodal_grasps,
)
from w2s_drake.scenes import spec as sp


def _box_scene(size, p_xy=(0.5, 0.1), yaw=0.4):
    target = sp.SceneObject(
        name="target",
        shape=sp.Box(size=list(size)),
        X_WO=Transform(
            RigidTransform(RotationMatrix.MakeZRotation(yaw), [*p_xy, size[2] / 2])
        ),
        mass=0.2,
    )
    return sp.SceneSpec(task="grasp", target=target)


def _candidates(scene, size):
    mesh = trimesh.creation.box(size)
    grasps = sample_antipodal_grasps(
        mesh, rng=np.random.default_rng(0), config=GraspSamplerConfig(candidates=400)
    )
    X_WO = scene.target.X_WO.GetDeterministicValue()
    return sg.scene_grasp_candidates(
        grasps,
        X_WO,
        sg.scene_surface_points(scene),
        sg.target_surface_points(mesh),
        pregrasp=0.08,
    )


def test_approach_angle_from_straight_down():
    down = RigidTransform(RotationMatrix.MakeXRotation(np.pi))
    assert ab.approach_angle(down) == pytest.approx(0.0)
    assert ab.in_band(down, "top") and not ab.in_band(down, "oblique")
    for angle, band in ((45.0, "oblique"), (90.0, "horizontal"), (99.0, "horizontal")):
        X = down @ RigidTransform(RotationMatrix.MakeXRotation(np.deg2rad(angle)))
        assert ab.approach_angle(X) == pytest.approx(angle)
        assert ab.in_band(X, band)
    with pytest.raises(ValueError, match="band 'side' is not one of top"):
        ab.band_grasps([], "side")


def test_a_raised_box_has_grasps_in_every_band_and_each_lies_in_its_band():
    size = (0.04, 0.04, 0.1)
    scene = _box_scene(size)
    X_before = scene.target.X_WO.GetDeterministicValue()
    board = ab.raise_on_board(np.random.default_rng(1), scene, None)
    height = board.shape.size[2]
    assert ab.BOARD_HEIGHT[0] <= height <= ab.BOARD_HEIGHT[1]
    assert scene.structure == [board] and board.fixed
    # The target stands on the board's top as it stood on the table, its
    # footprint (a turned 4 cm square) inside the top, 1 cm from its edges.
    X_after = scene.target.X_WO.GetDeterministicValue()
    np.testing.assert_allclose(
        X_after.translation() - X_before.translation(), [0, 0, height]
    )
    half = np.asarray(board.shape.size[:2]) / 2
    reach = 0.02 * (abs(np.cos(0.4)) + abs(np.sin(0.4)))
    np.testing.assert_allclose(half, reach + ab.BOARD_MARGIN)
    candidates = _candidates(scene, size)
    for band, (lo, hi) in APPROACH_BANDS.items():
        inside = ab.band_grasps(candidates, band)
        assert inside, band
        assert all(lo <= ab.approach_angle(c.X_WG) < hi for c in inside)
    assert sum(len(ab.band_grasps(candidates, b)) for b in APPROACH_BANDS) == len(
        candidates
    )


def test_a_band_no_grasp_falls_into_is_a_clear_reason():
    # A plate 2 cm thick on the table: only grasps from above leave the hand clear
    # of the table (a tilted hand's fingertips would be in it).
    size = (0.1, 0.06, 0.02)
    scene = _box_scene(size)
    candidates = _candidates(scene, size)
    assert candidates and ab.band_grasps(candidates, "top") == candidates
    assert not ab.band_grasps(candidates, "horizontal")
    reason = ab.no_grasp_in_band("plate/0/0", "horizontal", candidates)
    angles = [ab.approach_angle(c.X_WG) for c in candidates]
    assert reason == (
        "plate/0/0: no grasp in the horizontal band (60-100 deg from straight "
        f"down; its {len(candidates)} clear grasps approach at "
        f"{min(angles):.0f}-{max(angles):.0f} deg)"
    )
    assert ab.no_grasp_in_band("x/0/0", "top", []).endswith("(no clear grasp at all)")


@pytest.mark.slow
def test_a_horizontal_band_episode_grasps_from_the_side():
    # A library episode (cold caches: grasp validation of the object included).
    from w2s_drake.oracles.oracle_episode import run_oracle_episode

    spec = EpisodeSpec(task="grasp", index=0, seed=1, approach_band="horizontal")
    record = run_oracle_episode(spec)
    assert record.spec.approach_band == "horizontal"
    assert record.success, record.failure_reason
    # Where the gripper closed, the hand approached 60-100 degrees from down.
    X_WE = RigidTransform(record.X_WE[-1])
    assert 60.0 - 3.0 <= ab.approach_angle(X_WE) < 100.0


def _no_physics(*args, **kwargs):
    raise AssertionError("validated in physics although validation is off")


class _RecordingCache:
    def __init__(self, verdicts):
        self.verdicts, self.calls = dict(verdicts), []

    def get(self, key):
        self.calls.append(("get", key))
        return self.verdicts.get(key)

    def put(self, key, *verdict):
        self.calls.append(("put", key))


def test_unvalidated_grasps_skip_the_physics_and_the_cache(monkeypatch):
    from w2s_drake.oracles import grasp_validation as gv

    monkeypatch.setattr(gv, "validate_grasp_in_station", _no_physics)
    candidates = [(0, "X0"), (1, "X1"), (2, "X2")]
    cache = _RecordingCache({1: (False, "dropped")})
    kept = list(
        gv.iter_valid_grasps(
            iter(candidates),
            scene=None,
            widths=[0.05] * 3,
            cache=cache,
            max_validations=0,
            validate=False,
        )
    )
    # Every candidate, the cached failure included, in order; the cache untouched.
    assert kept == candidates and cache.calls == []
    # Validated (the default), the cached failure is skipped and, the budget of 2
    # spent on the two cached grasps, the search stops before the unknown one.
    cache = _RecordingCache({0: (True, ""), 1: (False, "dropped")})
    kept = list(
        gv.iter_valid_grasps(
            iter(candidates),
            scene=None,
            widths=[0.05] * 3,
            cache=cache,
            max_validations=2,
        )
    )
    assert kept == [(0, "X0")] and ("get", 2) not in cache.calls


@pytest.mark.slow
def test_an_unvalidated_banded_episode_runs_without_validation(monkeypatch):
    from w2s_drake.oracles import oracle_episode

    monkeypatch.setattr(ab, "validate_grasp_in_station", _no_physics)
    spec = EpisodeSpec(task="grasp", index=0, seed=1, approach_band="horizontal")
    record = oracle_episode.run_unvalidated_oracle_episode(spec)
    # Its first grasp with a start succeeds in the episode itself, from the side.
    assert record.success, record.failure_reason
    assert 60.0 - 3.0 <= ab.approach_angle(RigidTransform(record.X_WE[-1])) < 100.0
