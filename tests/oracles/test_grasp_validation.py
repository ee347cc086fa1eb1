"""The grasp-validation verdict cache and its budget (oracles/grasp_validation.py):
an episode's outcome must not depend on what earlier runs cached."""

import pytest
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.oracles import grasp_validation as gv
from w2s_drake.scenes import spec as sp

# The fake validator's valid grasps: the first 5 candidates are invalid.
VALID = {5, 6}


@pytest.fixture
def validated(monkeypatch):
    """The candidate indices validated in the (fake, deterministic) station."""
    calls = []

    def fake(scene, X_WG, *, width, closed_loop=True, decomposition=None):
        calls.append(X_WG)
        return (X_WG in VALID, "" if X_WG in VALID else "dropped")

    monkeypatch.setattr(gv, "validate_grasp_in_station", fake)
    return calls


def _scene(x=0.5):
    target = sp.SceneObject(
        name="target",
        shape=sp.Box(size=[0.05, 0.05, 0.05]),
        X_WO=Transform(RigidTransform([x, 0.1, 0.025])),
    )
    return sp.SceneSpec(task="grasp", target=target)


def _search(cache, max_validations, pulled):
    """iter_valid_grasps over 8 candidates (index, X_WG := index); ``pulled``
    collects the candidates the search drew from its input."""

    def candidates():
        for i in range(8):
            pulled.append(i)
            yield i, i

    return list(
        gv.iter_valid_grasps(
            candidates(),
            scene=_scene(),
            widths=[0.05] * 8,
            cache=cache,
            max_validations=max_validations,
        )
    )


def test_a_warm_cache_changes_nothing_but_the_validations(tmp_path, validated):
    # Cold: the 6 first candidates drawn and validated, the 6th yielded.
    cold_pulled = []
    cold = _search(gv.GraspValidityCache(tmp_path / "a", "x/0/0"), 6, cold_pulled)
    assert cold == [(5, 5)] and validated == cold_pulled == [0, 1, 2, 3, 4, 5]
    # A run of budget 4 (which found none) leaves the 4 first verdicts cached; the
    # next run of budget 6 examines the same candidates and yields the same ones,
    # validating only the two not cached.
    _search(gv.GraspValidityCache(tmp_path / "b", "x/0/0"), 4, [])
    validated.clear()
    warm_pulled = []
    warm = _search(gv.GraspValidityCache(tmp_path / "b", "x/0/0"), 6, warm_pulled)
    assert warm == cold and warm_pulled == cold_pulled
    assert validated == [4, 5]


def test_the_budget_counts_cached_verdicts(tmp_path, validated):
    cache = gv.GraspValidityCache(tmp_path, "x/0/0")
    cache.put(0, False, "dropped")
    cache.put(1, False, "dropped")
    pulled = []
    assert _search(cache, 2, pulled) == []
    # Two candidates examined (both cached): nothing validated, the third not drawn.
    assert validated == [] and pulled == [0, 1]


def test_verdicts_are_shared_only_within_a_scene(tmp_path):
    here = gv.GraspValidityCache(tmp_path, "x/0/0", scene=_scene(0.5))
    here.put(3, False, "unreachable")
    # The same scene (another instance of it) shares the verdict, even read back
    # from the file; another pose of the object, or the per-object cache, does not.
    assert gv.GraspValidityCache(tmp_path, "x/0/0", scene=_scene(0.5)).get(3) == (
        False,
        "unreachable",
    )
    assert gv.GraspValidityCache(tmp_path, "x/0/0", scene=_scene(0.6)).get(3) is None
    assert gv.GraspValidityCache(tmp_path, "x/0/0").get(3) is None
    assert gv.GraspValidityCache(tmp_path, "y/0/0", scene=_scene(0.5)).get(3) is None
