"""The oracles prepare meshes with the caller's DecompositionConfig (its cache, coacd
settings, timeout and fallback), not a default one of their own; the banded episodes
take a user's object. An object too wide for the hand makes each path end fast, after
its mesh was prepared."""

import pytest
import w2s_test_meshes as tm

from w2s_drake.datasets.episode import EpisodeSpec
from w2s_drake.oracles.episode_setup import EpisodeSetupError, RolloutConfig
from w2s_drake.oracles.oracle_episode import run_oracle_episode, scene_oracle
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.user_object import UserObject


@pytest.fixture
def caches(tmp_path, monkeypatch):
    """(the caller's cache, the environment's default cache)."""
    mine, default = tmp_path / "mine", tmp_path / "default"
    monkeypatch.setenv("W2S_DRAKE_CACHE", str(default))
    return mine, default


def _wide_box(tmp_path) -> UserObject:
    path = tm.millimetre_box_obj(tmp_path, size_mm=(150.0, 150.0, 150.0))
    return UserObject(path=str(path), units="mm")


def _config(cache) -> RolloutConfig:
    return RolloutConfig(
        decomposition=DecompositionConfig(cache_dir=str(cache)), max_object_tries=2
    )


@pytest.mark.parametrize("band", ["", "top", "horizontal"])
def test_a_grasp_episode_prepares_the_users_object_in_the_callers_cache(
    band, tmp_path, caches
):
    mine, default = caches
    spec = EpisodeSpec(
        task="grasp",
        index=0,
        seed=0,
        target_object=_wide_box(tmp_path),
        approach_band=band,
    )
    # The user's object itself (not a library one drawn instead) has no grasp:
    # the setup says so at once, for the open and the banded episodes alike.
    expected = f"no grasp in the {band} band" if band else "no grasp from above"
    with pytest.raises(EpisodeSetupError, match=rf"^user:box_mm@\w+: {expected}"):
        run_oracle_episode(spec, _config(mine))
    assert any((mine / "meshes").iterdir()) and any((mine / "grasps").iterdir())
    assert not default.exists()


def test_a_banded_place_episode_holds_the_users_object(tmp_path, caches):
    mine, default = caches
    spec = EpisodeSpec(
        task="place",
        index=0,
        seed=0,
        target_object=_wide_box(tmp_path),
        approach_band="top",
    )
    with pytest.raises(EpisodeSetupError, match="no held object with a validated"):
        run_oracle_episode(spec, _config(mine))
    assert any((mine / "grasps").iterdir()) and not default.exists()


def test_the_scene_oracle_checks_with_the_given_decomposition(tmp_path, caches):
    from w2s_drake.scenes import spec as sp

    mine, default = caches
    prepared = _wide_box(tmp_path).prepare(
        config=DecompositionConfig(cache_dir=str(mine))
    )
    target = prepared.scene_object(name="target")
    scene = sp.SceneSpec(task="grasp", target=target)
    verdict = scene_oracle("grasp", _config(mine))(scene)
    assert not verdict and "no grasp" in verdict.reason
    assert any((mine / "grasps").iterdir()) and not default.exists()
