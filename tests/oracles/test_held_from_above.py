"""Whether a held object can be held from above, cached per library object
(oracles/held_from_above.py), and the place check's lazy release candidates."""

import itertools

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.oracles import held_from_above as hfa
from w2s_drake.oracles import place_scene_check as psc
from w2s_drake.oracles.episode_setup import target_mesh
from w2s_drake.oracles.grasp_annotations import load_or_sample_grasps
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.skills.start_pose import START_ELEVATION

# A convex library instance (no coacd) and a box no hand can close on.
SOURCE = "box/0/0"


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("W2S_DRAKE_CACHE", str(tmp_path))
    return tmp_path


def _small_decomposition(root) -> DecompositionConfig:
    """A tiny coacd budget (the tray), the test's cache."""
    return DecompositionConfig(
        cache_dir=str(root),
        max_convex_hull=6,
        mcts_iterations=8,
        mcts_nodes=6,
        resolution=300,
        preprocess_resolution=20,
    )


def _box_scene(size, yaw=0.7):
    held = sp.SceneObject(
        name="target",
        shape=sp.Box(size=list(size)),
        X_WO=Transform(
            RigidTransform(RotationMatrix.MakeZRotation(yaw), [0.3, 0.42, size[2] / 2])
        ),
        mass=0.15,
    )
    return sp.SceneSpec(env_type=1, seed=4, task="place", target=held)


@pytest.mark.parametrize("size", [(0.04, 0.04, 0.08), (0.09, 0.09, 0.09)])
def test_the_object_test_agrees_with_the_check_at_any_yaw(cache, size):
    scene = _box_scene(size)
    decomposition = _small_decomposition(cache)
    held, source, _ = psc.held_objects(scene, decomposition)
    mesh = target_mesh(scene.target, decomposition)
    grasps = load_or_sample_grasps(mesh=mesh, source=source, cache_root=cache)
    assert hfa.grasps_from_above(grasps, mesh) == sorted({h.key for h in held})
    # The narrow box has grasps from above, the wide one none.
    assert bool(held) == (size[0] < 0.08)


def test_a_miss_is_computed_and_stored_then_a_hit_reads_it(cache, monkeypatch):
    table = hfa.HeldFromAboveCache(cache)
    assert table.get(SOURCE) is None
    value = table.has_grasp_from_above(SOURCE)
    assert isinstance(value, bool)
    assert hfa.HeldFromAboveCache(cache).get(SOURCE) is value

    def no_sampling(**_):
        raise AssertionError("a cache hit must not load the annotations")

    monkeypatch.setattr(hfa, "load_or_sample_grasps", no_sampling)
    assert hfa.HeldFromAboveCache(cache).has_grasp_from_above(SOURCE) is value
    obj = sp.SceneObject(name="target", shape=sp.Sphere(radius=0.03), source=SOURCE)
    assert hfa.held_object_ok(obj) is value
    # A user's object or a primitive is left to the check.
    assert hfa.held_object_ok(sp.SceneObject(name="t", shape=sp.Sphere(radius=0.1)))


def test_a_corrupt_file_or_entry_is_recomputed(cache):
    table = hfa.HeldFromAboveCache(cache)
    value = table.has_grasp_from_above(SOURCE)
    table.path.write_text("{not json")
    assert hfa.HeldFromAboveCache(cache).get(SOURCE) is None
    assert hfa.HeldFromAboveCache(cache).has_grasp_from_above(SOURCE) is value
    table.path.write_text(f'{{"{SOURCE}": "yes", "other/1/0": true}}')
    fresh = hfa.HeldFromAboveCache(cache)
    assert fresh.get(SOURCE) is None and fresh.get("other/1/0") is True
    assert fresh.has_grasp_from_above(SOURCE) is value
    # The rewrite keeps the other entries.
    assert hfa.HeldFromAboveCache(cache).get("other/1/0") is True


def _eager_release_candidates(points, place, held_objects):
    """The check's step 2-3 as written before it was made lazy: every orientation
    checked, then the survivors sorted by cost."""
    p_WK = place.X_WK.translation()
    lo = np.rad2deg(START_ELEVATION[0])
    out = []
    for held, e, a, r in itertools.product(
        held_objects, psc.RELEASE_ELEVATIONS, psc.RELEASE_AZIMUTHS, psc.RELEASE_ROLLS
    ):
        R_WE = psc.release_rotation(p_WK, e, a, r)
        if not psc.release_clear(points, place.waypoints(R_WE, held), held):
            continue
        out.append((np.deg2rad(max(0.0, lo - e)) + abs(a) / 2 + abs(r) / 4, held, R_WE))
    out.sort(key=lambda c: c[0])
    return out


class _FakePlace:
    """A container at X_WK whose 'waypoints' are the hand's orientation itself, for
    a fake release_clear that blocks some orientations by a fixed rule."""

    X_WK = RigidTransform([0.5, 0.1, 0.03])

    def waypoints(self, R_WE, held):
        return R_WE


def _blocks_some(points, R_WE, held) -> bool:
    """Clear for about half the orientations, deterministically."""
    return int(1e6 * abs(R_WE.matrix()[0, 0] + held.width)) % 2 == 0


def test_lazy_release_candidates_are_the_eager_ones_in_the_same_order(monkeypatch):
    calls = []

    def release_clear(points, waypoints, held):
        calls.append(1)
        return _blocks_some(points, waypoints, held)

    monkeypatch.setattr(psc, "release_clear", release_clear)
    held = [
        psc.HeldObject(key, RigidTransform(), width, np.zeros((1, 3)))
        for key, width in ((3, 0.03), (5, 0.05))
    ]
    eager = _eager_release_candidates(None, _FakePlace(), held)
    total = len(calls)
    assert 0 < len(eager) < total == 90 * len(held), "should block some, not all"
    calls.clear()
    lazy = psc.release_candidates(None, _FakePlace(), held)
    first = next(lazy)
    # The first candidate costs only the orientations checked up to it ...
    assert len(calls) < total
    # ... and the whole sequence is the eager one, in the same order.
    rest = list(lazy)
    assert len(calls) == total
    for (c0, h0, R0), (c1, h1, R1) in zip(eager, [first, *rest], strict=True):
        assert c0 == c1 and h0 is h1
        assert np.array_equal(R0.matrix(), R1.matrix())


def test_the_place_check_hooks_carry_the_condition():
    from w2s_drake.oracles.oracle_episode import scene_oracle

    assert psc.place_oracle_completes.held_object_ok is hfa.held_object_ok
    assert scene_oracle("place").held_object_ok is hfa.held_object_ok
    assert not hasattr(scene_oracle("grasp"), "held_object_ok")
