"""The place scene check's held-grasp search (place_scene_check.HeldGraspSearch):
its outcome must not depend on what earlier checks cached."""

import numpy as np
import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RotationMatrix

from w2s_drake.oracles import grasp_validation as gv
from w2s_drake.oracles import place_scene_check as psc
from w2s_drake.oracles.scene_grasps import SceneCheckConfig
from w2s_drake.scenes import spec as sp

# The fake validator's valid held grasps (by key), and the grasps with no start at
# any release orientation.
VALID = {3}
NO_START = {2}
# Release candidates (held grasp key, orientation index) in their order: grasps 0
# and 1 come back at a second orientation, after grasp 2.
ORDER = [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (3, 0), (3, 1), (4, 0)]


@pytest.fixture
def validated(monkeypatch):
    """The held grasps (keys, by their width) validated in the fake station."""
    calls = []

    def fake(scene, X_WG, *, width, closed_loop=True, decomposition=None):
        key = round(width * 100)
        calls.append(key)
        return (key in VALID, "" if key in VALID else "dropped")

    monkeypatch.setattr(gv, "validate_grasp_in_station", fake)
    return calls


def _held_scene(x=0.3):
    target = sp.SceneObject(
        name="target",
        shape=sp.Box(size=[0.04, 0.04, 0.08]),
        X_WO=Transform(RigidTransform([x, 0.42, 0.04])),
    )
    return sp.SceneSpec(env_type=0, seed=4, task="grasp", target=target)


def _search(cache_root, scene, max_validations=4):
    """(start searches in order, what the search yielded (key, start)), the start
    search a fake that draws from an rng, as place_start does."""
    rng = np.random.default_rng(0)
    held = {
        k: psc.HeldObject(
            k, RigidTransform([0, 0, 0.01 * k]), 0.01 * k, np.zeros((0, 3))
        )
        for k in range(5)
    }
    rotations = [RotationMatrix(), RotationMatrix.MakeZRotation(1.0)]
    searches = []

    def find_start(grip, R_WE):
        searches.append((grip.key, R_WE is rotations[1]))
        draw = rng.uniform()  # a skipped search would shift the later draws
        return (None if grip.key in NO_START else draw), True

    search = psc.HeldGraspSearch(
        find_start=find_start,
        held_scene=scene,
        widths=[0.01 * k for k in range(5)],
        cache=gv.GraspValidityCache(cache_root, "x/0/0", scene=scene),
        check=SceneCheckConfig(max_validations=max_validations),
    )
    candidates = ((0.0, held[k], rotations[r]) for k, r in ORDER)
    found = [(grip.key, start) for grip, start in search.valid_starts(candidates)]
    return searches, found, search.with_start


def test_a_warm_cache_changes_nothing_but_the_validations(tmp_path, validated):
    cold = _search(tmp_path / "a", _held_scene())
    searches, found, with_start = cold
    # Grasps 0 and 1 found invalid are not searched again at their second
    # orientation; 2 has no start; 3 is yielded at both orientations; the budget
    # of 4 examined (0, 1, 3 twice) ends the search before grasp 4.
    assert searches == [(0, False), (1, False), (2, False), (3, False), (3, True)]
    assert [key for key, _ in found] == [3, 3] and with_start == 4
    assert validated == [0, 1, 3]
    # A check that validated less (budget 1: grasp 0 only) leaves its verdict
    # cached; a later check examines the same, draws the same and yields the same.
    _search(tmp_path / "b", _held_scene(), max_validations=1)
    validated.clear()
    assert _search(tmp_path / "b", _held_scene()) == cold
    assert validated == [1, 3]
    # With every verdict cached, still the same, and nothing validated.
    validated.clear()
    assert _search(tmp_path / "b", _held_scene()) == cold and validated == []


def test_the_budget_counts_cached_verdicts(tmp_path, validated):
    _search(tmp_path, _held_scene())
    validated.clear()
    # Budget 2, all cached: grasps 0 and 1 examined, the search ends there.
    searches, found, _ = _search(tmp_path, _held_scene(), max_validations=2)
    assert searches == [(0, False), (1, False)] and found == [] and validated == []


def test_two_scenes_share_no_verdict(tmp_path, validated):
    _search(tmp_path, _held_scene(0.3))
    validated.clear()
    # The held object elsewhere: its own verdicts, all validated afresh.
    _search(tmp_path, _held_scene(0.35))
    assert validated == [0, 1, 3]
    here = gv.GraspValidityCache(tmp_path, "x/0/0", scene=_held_scene(0.3))
    there = gv.GraspValidityCache(tmp_path, "x/0/0", scene=_held_scene(0.35))
    assert here.path != there.path
    assert gv.GraspValidityCache(tmp_path, "x/0/0").get(0) is None
