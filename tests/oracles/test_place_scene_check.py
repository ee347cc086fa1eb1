"""The place scene's oracle check (oracles/place_scene_check.py)."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from w2s_test_meshes import write_tray_obj

from w2s_drake.oracles import place_scene_check as psc
from w2s_drake.oracles.oracle_episode import scene_oracle
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.start_pose import X_TcpCamera

TRAY_XY = (0.5, 0.0)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A throw-away cache for the tray's decomposition and the box's grasps."""
    root = tmp_path_factory.mktemp("w2s_place_cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("W2S_DRAKE_CACHE", str(root))
        yield root


def _place_scene(root, *, held_size=(0.04, 0.04, 0.08), lid_gap=None):
    """A tray on the open table, a box waiting beside the robot to be held; with
    ``lid_gap`` a board that much above the tray's rim covers it."""
    tray = write_tray_obj(root / "tray.obj")
    container = sp.SceneObject(
        name="container",
        shape=sp.Mesh(path=tray),
        X_WO=Transform(RigidTransform([*TRAY_XY, 0.025])),
        mass=0.3,
    )
    held = sp.SceneObject(
        name="target",
        shape=sp.Box(size=list(held_size)),
        X_WO=Transform(RigidTransform([0.3, 0.42, held_size[2] / 2])),
        mass=0.15,
    )
    structure = []
    if lid_gap is not None:
        lid = sp.SceneObject(
            name="lid",
            shape=sp.Box(size=[0.4, 0.4, 0.02]),
            X_WO=Transform(RigidTransform([*TRAY_XY, 0.05 + lid_gap + 0.01])),
            fixed=True,
        )
        structure.append(lid)
    return sp.SceneSpec(
        env_type=1,
        seed=4,
        task="place",
        target=held,
        container=container,
        structure=structure,
    )


def test_release_rotation_points_the_camera_at_the_container():
    p_WK = np.array([0.5, 0.2, 0.05])
    for elevation in psc.RELEASE_ELEVATIONS:
        R_WE = psc.release_rotation(p_WK, elevation, azimuth=0.3, roll=0.5)
        z_C = (R_WE @ X_TcpCamera.rotation()).matrix()[:, 2]
        # The camera looks down at the elevation asked for ...
        assert np.degrees(np.arcsin(-z_C[2])) == pytest.approx(elevation, abs=1e-6)
        # ... from the robot's side of the container, turned by the azimuth.
        bearing = np.arctan2(p_WK[1], p_WK[0])
        assert np.arctan2(z_C[1], z_C[0]) == pytest.approx(bearing + 0.3, abs=1e-6)


def test_a_covered_container_is_rejected_at_the_open_side_step(cache):
    verdict = psc.place_oracle_completes(_place_scene(cache, lid_gap=0.05))
    assert not verdict
    assert verdict.reason.startswith("no release pose through the open side"), (
        verdict.reason
    )


def test_a_held_object_wider_than_the_hand_is_rejected_at_the_first_step(cache):
    scene = _place_scene(cache, held_size=(0.09, 0.09, 0.09))
    verdict = scene_oracle("place")(scene)
    assert not verdict
    assert verdict.reason == "no grasp of the held object from above"
    with pytest.raises(ValueError, match="place scene"):
        psc.place_oracle_completes(sp.SceneSpec(task="grasp", target=scene.target))


@pytest.mark.slow
def test_an_open_tray_place_scene_is_accepted(cache):
    # Grasp annotation, physics validation of the held grasp and the oracle run.
    scene = _place_scene(cache)
    verdict = psc.place_oracle_completes(scene)
    assert verdict, verdict.reason
    # The scene itself is left as it was: the held object still waits on the table.
    assert scene.target.X_WO.GetDeterministicValue().translation()[2] == 0.04
