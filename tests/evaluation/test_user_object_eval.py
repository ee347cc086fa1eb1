"""evaluate_skill on a user's own object: the object reaches every episode of both
policies, is part of the run's identity, and a bad mesh fails before anything runs."""

import pytest
import w2s_test_meshes as tm
from w2s_test_eval import tiny_checkpoint

from w2s_drake.evaluation import skill_evaluation as ev
from w2s_drake.fileio import load_yaml_typed
from w2s_drake.scenes.mesh import MeshError
from w2s_drake.scenes.user_object import UserObject

FN = "w2s_test_eval:synthetic_eval"


def _config(tmp_path, target, **kw):
    return ev.SkillEvalConfig(
        task="grasp",
        checkpoint=tiny_checkpoint(tmp_path / "skill"),
        episodes=3,
        out=str(tmp_path / "eval"),
        episode_fn=FN,
        target_object=target,
        **kw,
    )


def test_every_episode_of_both_policies_gets_the_users_object(tmp_path):
    target = UserObject(path=str(tm.flat_object_obj(tmp_path)), pose="stable")
    config = _config(tmp_path, target)
    items = ev._items(config)
    assert {i.policy_name for i in items} == {"learnt", "oracle"}
    assert all(i.spec.target_object == target for i in items)
    # The same episodes (seeds) for both policies.
    seeds = {
        p: [i.spec.seed for i in items if i.policy_name == p]
        for p in ("learnt", "oracle")
    }
    assert seeds["learnt"] == seeds["oracle"]
    ev.evaluate_skill(config)
    saved = load_yaml_typed(ev.SkillEvalConfig, path=tmp_path / "eval" / ev.CONFIG)
    assert saved.target_object == target
    # Another object in the same directory is another evaluation.
    other = UserObject(path=target.path, pose="file")
    with pytest.raises(ValueError, match="target_object="):
        ev.evaluate_skill(_config(tmp_path, other))


def test_a_bad_user_mesh_fails_before_anything_is_written(tmp_path):
    sheet = tmp_path / "sheet.obj"
    sheet.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    config = _config(tmp_path, UserObject(path=str(sheet)))
    with pytest.raises(MeshError, match="target_object: .*degenerate"):
        ev.evaluate_skill(config)
    assert not (tmp_path / "eval").exists()
    with pytest.raises(ValueError, match="only the place task has a container"):
        _config(tmp_path, None, container_object=UserObject(path=str(sheet)))


@pytest.mark.slow
def test_the_oracle_and_the_shipped_grasp_skill_run_on_a_user_mesh(tmp_path):
    """Real station episodes: a box with an internal face, as downloaded."""
    target = UserObject(path=str(tm.box_with_internal_face(tmp_path)))
    config = ev.SkillEvalConfig(
        task="grasp",
        checkpoint="models/skills/grasp_cpu",
        episodes=1,
        out=str(tmp_path / "eval"),
        target_object=target,
    )
    summary = ev.evaluate_skill(config)
    rows = ev._read_results(tmp_path / "eval" / ev.RESULTS)
    assert {r["policy"] for r in rows} == {"learnt", "oracle"}
    assert all(r["object_source"].startswith("user:box_internal_face@") for r in rows)
    assert summary["oracle"]["succeeded"] == 1
    assert all(r["num_steps"] > 0 for r in rows)
