"""StationConfig.weld_obstacles: the obstacles welded at rest, the target free."""

import dataclasses as dc

import numpy as np
from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed
from pydrake.math import RigidTransform

from w2s_drake.scenes import spec as sp
from w2s_drake.station.benchmarks import bench_scene
from w2s_drake.station.station import MakeStation, StationConfig
from w2s_drake.station.welded_obstacles import with_obstacles_welded


def _floating_names(station) -> set[str]:
    plant = station.plant
    return {plant.get_body(b).name() for b in plant.GetFloatingBaseBodies()}


def test_weld_obstacles_leaves_only_the_target_free():
    scene = bench_scene()
    free = MakeStation(scene=scene, config=StationConfig())
    assert _floating_names(free) == {"target", "left", "right"}
    welded = MakeStation(scene=scene, config=StationConfig(weld_obstacles=True))
    assert _floating_names(welded) == {"target"}
    assert welded.scene_bodies.target == free.scene_bodies.target
    assert welded.plant.num_positions() == free.plant.num_positions() - 14
    # The spec given is not changed; the station's scene says what it holds.
    assert not any(o.fixed for o in scene.obstacles)
    assert all(o.fixed for o in welded.scene.obstacles)


def test_obstacles_are_welded_where_they_rest():
    scene = bench_scene()
    welded = with_obstacles_welded(scene, StationConfig().plant)
    assert welded.target == scene.target
    for before, after in zip(scene.obstacles, welded.obstacles, strict=True):
        p0 = before.X_WO.GetDeterministicValue().translation()
        X = after.X_WO.GetDeterministicValue()
        # Box-on-table point contact sinks a few mm (docs/scenes.md); no sliding.
        assert 0 < p0[2] - X.translation()[2] < 0.012
        np.testing.assert_allclose(X.translation()[:2], p0[:2], atol=1e-3)
        R0 = before.X_WO.GetDeterministicValue().rotation()
        assert X.rotation().InvertAndCompose(R0).ToAngleAxis().angle() < 1e-2


def test_place_keeps_the_held_object_and_the_container_free():
    scene = bench_scene()
    bowl = sp.SceneObject(
        name="bowl",
        shape=sp.Cylinder(radius=0.06, length=0.04),
        X_WO=Transform(RigidTransform([0.45, -0.2, 0.02])),
    )
    # The held object in the air (as a place scene may put it): left out of the
    # settle, so it cannot fall on the obstacles.
    held = dc.replace(scene.target, X_WO=Transform(RigidTransform([0.5, 0.15, 0.4])))
    place = dc.replace(scene, task="place", target=held, container=bowl)
    welded = with_obstacles_welded(place, StationConfig().plant)
    assert welded.target == held and welded.container == bowl
    assert all(o.fixed for o in welded.obstacles)
    left = welded.obstacles[0].X_WO.GetDeterministicValue().translation()
    np.testing.assert_allclose(left[:2], [0.5, 0.15], atol=1e-3)


def test_weld_obstacles_round_trips_through_yaml():
    text = yaml_dump_typed(StationConfig(weld_obstacles=True))
    assert "weld_obstacles: true" in text
    assert yaml_load_typed(schema=StationConfig, data=text).weld_obstacles
    assert not yaml_load_typed(schema=StationConfig, data="{}").weld_obstacles
