"""The BC2 baselines: the hand-over policy's stages, the plan follower, the
demonstrations' run from rollouts, the joint-delta network and its training, the
pipeline's BC2 episode, and the method registry and CLI entries."""

import dataclasses as dc
from pathlib import Path

import numpy as np
import pytest
import torch
from pydrake.math import RigidTransform
from pydrake.trajectories import PiecewisePolynomial
from w2s_test_affordance import obj

from w2s_drake.baselines.bc2_policy import (
    HANDOVER,
    NO_HANDOVER,
    HandoverPolicy,
    PlanFollower,
    handover_step,
)
from w2s_drake.baselines.bc2_training import bc2_preset, train_bc2
from w2s_drake.cli.main import main
from w2s_drake.datasets.demo_run import (
    BC2_EPISODE_FN,
    DemoRunConfig,
    episode_specs,
    parse_rollout_source,
    rollout_starts,
)
from w2s_drake.datasets.rollout_dataset import (
    RolloutDataset,
    RolloutWriter,
    SceneRollouts,
)
from w2s_drake.evaluation.methods import get_method
from w2s_drake.learning import checkpoint as ckpt
from w2s_drake.learning.bc_dataset import ActionNormalisation, joint_deltas
from w2s_drake.learning.bc_training import (
    train_preset,
    train_skill,
    write_initial_checkpoint,
)
from w2s_drake.learning.pointnet2 import SetAbstractionConfig
from w2s_drake.learning.policy_network import PolicyNetwork, PolicyNetworkConfig
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.bc_policy import BCSkillPolicy, check_policy
from w2s_drake.skills.benchmarks import synthetic_approach_episode
from w2s_drake.skills.skill_execution import Observation


class Scripted:
    """A fake policy: its action says which policy acted; its logit passes 0 from
    step ``fire_at`` of its own (the step it is given) on."""

    def __init__(self, name, fire_at):
        self.name, self.fire_at, self.task = name, fire_at, "grasp"

    def initial_memory(self):
        return []

    def act(self, obs, memory):
        logit = 1.0 if obs.step >= self.fire_at else -1.0
        return self.name, logit, [*memory, obs.step]


class GripNow:
    """A fake skill closing the gripper at once."""

    task = "grasp"

    def initial_memory(self):
        return None

    def act(self, obs, memory):
        return RigidTransform(), 1.0, memory


def _obs(step):
    return Observation(np.zeros((0, 3), np.float32), 0, RigidTransform(), step)


def _run(policy, steps):
    memory, out = policy.initial_memory(), []
    for k in range(steps):
        a, logit, memory = policy.act(_obs(k), memory)
        out.append((a, logit, policy.finished(memory)))
        if out[-1][2] or logit > 0:
            break
    return out, memory


def test_the_reach_hands_over_to_a_fresh_skill_counting_from_zero():
    policy = HandoverPolicy(
        reach=Scripted("reach", 3), skill=Scripted("skill", 2), max_reach_steps=10
    )
    out, memory = _run(policy, 20)
    # Steps 0-2 reach (never the gripper), 3 is the hand-over and the skill's step
    # 0, the skill closes the gripper at its own step 2 (episode step 5).
    assert [a for a, _, _ in out] == ["reach"] * 3 + ["skill"] * 3
    assert [logit > 0 for _, logit, _ in out] == [False] * 5 + [True]
    assert handover_step(memory) == 3 and memory.skill_memory == [0, 1, 2]
    assert memory.reach_memory == [0, 1, 2, 3]


def test_no_handover_within_the_limit_ends_the_episode_and_no_skill_ends_at_it():
    never = HandoverPolicy(
        reach=Scripted("reach", 99), skill=Scripted("s", 0), max_reach_steps=4
    )
    out, memory = _run(never, 20)
    assert len(out) == 4 and out[-1][2] == NO_HANDOVER and handover_step(memory) == -1
    alone = HandoverPolicy(reach=Scripted("reach", 2), skill=None)
    out, memory = _run(alone, 20)
    assert len(out) == 3 and out[-1][2] == HANDOVER and handover_step(memory) == 2
    assert out[-1][1] < 0  # the hand-over never closes the gripper
    late = HandoverPolicy(
        reach=Scripted("reach", 0), skill=Scripted("s", 99), skill_max_steps=5
    )
    out, _ = _run(late, 20)
    assert len(out) == 5 and out[-1][2] == "timeout"
    with pytest.raises(ValueError, match="step limits"):
        HandoverPolicy(reach=Scripted("r", 0), max_reach_steps=0)


def test_the_plan_follower_sums_to_the_path_and_hands_over_after_settling():
    q0, q1 = np.zeros(7), np.linspace(0.1, 0.7, 7)
    traj = PiecewisePolynomial.FirstOrderHold([0.0, 0.5], np.stack([q0, q1], axis=1))
    follower = PlanFollower(traj, settle_steps=2)
    assert follower.handover_step == 15 + 2
    memory, total, logits = follower.initial_memory(), np.zeros(7), []
    for k in range(follower.handover_step + 1):
        dq, logit, memory = follower.act(_obs(k), memory)
        total += dq
        logits.append(logit)
    np.testing.assert_allclose(total, q1, atol=1e-12)
    assert all(v < 0 for v in logits[:-1]) and logits[-1] > 0
    with pytest.raises(ValueError, match="7x1"):
        PlanFollower(PiecewisePolynomial.FirstOrderHold([0, 1], np.zeros((3, 2))))


def _scene_rollouts(index: int) -> SceneRollouts:
    """Synthetic labels (no simulation): 6 starts, some successful, then 2
    camera-away negatives; for the dataset plumbing only."""
    rng = np.random.default_rng(index)
    K = 8
    away = np.arange(K) >= 6
    success = (rng.random(K) < 0.5) & ~away
    success[index % 6] = True
    return SceneRollouts(
        task="grasp",
        index=index,
        seed=100 + index,
        env_type=3,
        split="train",
        scene_yaml="seed: 0\n",
        object_source="mug/0/0",
        target_W=np.zeros((4, 3), np.float32),
        obstacles_W=np.zeros((4, 3), np.float32),
        q_views=np.zeros((1, 7)),
        q=rng.normal(size=(K, 7)),
        success=success,
        collision=np.zeros(K, bool),
        failure_reason=["" if ok else "dropped" for ok in success],
        steps=np.full(K, 30, np.int32),
        rollout_seed=np.arange(K),
        looking_away=away,
        distance_m=np.ones(K),
        view_angle_rad=np.zeros(K),
        target_pixels=np.full(K, 100, np.int32),
    )


def _rollouts(root: Path, scenes: int, complete: bool = True) -> Path:
    with RolloutWriter(root, task="grasp", config={}) as w:
        for i in range(scenes):
            w.add(_scene_rollouts(i))
        w.finish(complete=complete)
    return root


def test_a_bc2_run_demonstrates_the_rollouts_successful_starts_in_order(tmp_path):
    root = _rollouts(tmp_path / "r", 3)
    pairs = rollout_starts(root, task="grasp")
    expected = [
        (r.index, k)
        for r in RolloutDataset(root)
        for k in range(r.num_rollouts)
        if r.success[k] and not r.looking_away[k]
    ]
    assert pairs == expected and len(pairs) > 1
    config = DemoRunConfig(
        episodes=len(pairs), rollouts=str(root), episode_fn=BC2_EPISODE_FN
    )
    specs = episode_specs(config)
    got = [parse_rollout_source(s.source) for s in specs]
    assert [(s, k) for _, s, k in got] == pairs
    assert all(r == root.resolve() for r, _, _ in got)
    with pytest.raises(ValueError, match="successful starts"):
        episode_specs(
            DemoRunConfig(
                episodes=len(pairs) + 1, rollouts=str(root), episode_fn=BC2_EPISODE_FN
            )
        )
    with pytest.raises(ValueError, match="not the oracle's"):
        DemoRunConfig(rollouts=str(root))
    with pytest.raises(ValueError, match="not grasp|holds grasp"):
        rollout_starts(root, task="place")
    # An unfinished run is used only up to a number of scenes, all recorded.
    partial = _rollouts(tmp_path / "p", 2, complete=False)
    with pytest.raises(ValueError, match="--rollout-scenes"):
        rollout_starts(partial, task="grasp")
    assert rollout_starts(partial, task="grasp", max_scenes=2) == [
        p for p in rollout_starts(root, task="grasp") if p[0] < 2
    ]
    with pytest.raises(ValueError, match="not recorded yet"):
        rollout_starts(partial, task="grasp", max_scenes=3)
    with pytest.raises(ValueError, match="needs rollouts"):
        DemoRunConfig(rollout_scenes=2)


def test_the_cli_refuses_a_bc2_run_without_rollouts(tmp_path, capsys):
    assert main(["demos", "--task", "bc2", "--out", str(tmp_path / "d")]) == 2
    assert "--task bc2 and --rollouts go together" in capsys.readouterr().err


def test_joint_deltas_are_the_next_steps_difference():
    q = np.cumsum(np.random.default_rng(0).normal(size=(5, 7)), axis=0)
    dq = joint_deltas(q)
    np.testing.assert_allclose(dq[:-1], np.diff(q, axis=0), rtol=1e-6)
    assert dq.dtype == np.float32 and not dq[-1].any()


def _demos(n=3, steps=6):
    rng = np.random.default_rng(0)
    return [
        synthetic_approach_episode(rng, steps=steps, points=64, index=i)
        for i in range(n)
    ]


# A network small enough for a training test to take seconds.
TINY = PolicyNetworkConfig(
    preset="custom",
    num_points=32,
    sa1=SetAbstractionConfig(16, 0.03, 8, [8, 8]),
    sa2=SetAbstractionConfig(8, 0.08, 8, [8, 16]),
    global_widths=[16, 32],
    hidden=16,
)


def _tiny(config, action):
    return dc.replace(config, network=dc.replace(TINY, action=action))


def test_the_joint_network_and_a_bc2_checkpoint_act_in_joint_space(tmp_path):
    config = _tiny(bc2_preset("cpu", "bc2-joint", epochs=2, lr=1e-2), "joint")
    config.val_fraction = 0.0
    net = PolicyNetwork(config.network)
    assert not hasattr(net, "translation_head") and net.joint_head.out_features == 7
    metrics = train_skill(config, tmp_path / "j", records=_demos(), progress=False)
    history = metrics["history"]
    assert "train_joint_mrad" in history[0] and "train_pose_mm" not in history[0]
    assert history[-1]["train_loss"] < history[0]["train_loss"]
    policy = check_policy(tmp_path / "j", task="grasp", role="bc2", action="joint")
    dq, logit, _ = policy.act(_obs(0), policy.initial_memory())
    assert isinstance(dq, np.ndarray) and dq.shape == (7,) and np.isfinite(logit)
    with pytest.raises(ckpt.CheckpointError, match="not skill"):
        check_policy(tmp_path / "j", task="grasp")
    with pytest.raises(ckpt.CheckpointError, match="not ee"):
        check_policy(tmp_path / "j", task="grasp", role="bc2", action="ee")
    # A skill is not a BC2 policy either.
    write_initial_checkpoint(
        _tiny(train_preset("cpu"), "ee"), tmp_path / "s", ActionNormalisation()
    )
    with pytest.raises(ckpt.CheckpointError, match="not bc2"):
        check_policy(tmp_path / "s", task="grasp", role="bc2")
    with pytest.raises(ValueError, match="end-effector"):
        train_preset("cpu", network=config.network)


def test_train_bc2_refuses_demos_that_are_not_bc2(tmp_path):
    from w2s_drake.datasets.demo_dataset import DemoWriter

    with DemoWriter(tmp_path / "d", task="grasp", shard_size=5, config={}) as w:
        w.add(_demos(1)[0])
        w.flush(complete=True)
    config = bc2_preset("cpu", "bc2-ee", data=[str(tmp_path / "d")], epochs=1)
    with pytest.raises(ValueError, match="not BC2 demonstrations"):
        train_bc2(config, tmp_path / "out", progress=False)
    with pytest.raises(ValueError, match="unknown BC2 method"):
        bc2_preset("cpu", "bc2-x")


def test_the_registry_and_the_cli_know_both_bc2_methods():
    from w2s_drake.cli.evaluate import METHOD_NAMES

    assert get_method("bc2-ee").needs_bc2 == "ee"
    assert get_method("bc2-joint").needs_bc2 == "joint"
    assert not get_method("naive").needs_bc2
    assert {"bc2-ee", "bc2-joint"} <= set(METHOD_NAMES)


# ------------------------------------------------------------ in the station


def _clutter():
    return sp.SceneSpec(
        env_type=2,
        task="grasp",
        target=obj("target", sp.Box(size=[0.05, 0.05, 0.06]), [0.55, 0, 0.03]),
        obstacles=[
            obj("can", sp.Cylinder(radius=0.04, length=0.15), [0.5, 0.18, 0.075]),
            obj("block", sp.Box(size=[0.06, 0.06, 0.2]), [0.62, -0.15, 0.1]),
        ],
    )


def _start(scene):
    from w2s_drake.skills.start_sampler import StartDomain, StartSampler

    domain = StartDomain(
        task="grasp", distance_m=[0.15, 0.3], view_angle_rad=0.25, source="test"
    )
    sampler = StartSampler(scene=scene, domain=domain)
    starts, _ = sampler.sample(np.random.default_rng(0), 1)
    return starts[0].q


@pytest.mark.slow
def test_a_bc2_demo_reaches_a_start_and_labels_the_handover(tmp_path):
    from w2s_drake.baselines.bc2_demos import REACHED_RAD, record_bc2_demo
    from w2s_drake.datasets.episode import EpisodeSpec

    scene = _clutter()
    q_start = _start(scene)
    record = record_bc2_demo(
        spec=EpisodeSpec(task="grasp", index=0, seed=1),
        scene=scene,
        q_start=q_start,
        object_source="box",
    )
    assert record.success and not record.collision, record.failure_reason
    record.validate()
    assert record.gripper[-1] == 1 and record.gripper[:-1].sum() == 0
    np.testing.assert_allclose(record.actions[-1], np.eye(4))
    assert np.abs(record.q[-1] - q_start).max() < REACHED_RAD
    # The wrist camera saw the target on the way (the skill's observation).
    assert record.target_raw_count.max() > 0
    # The commanded EE deltas compose to about the motion the arm made.
    X = np.eye(4)
    for a in record.actions[:-1]:
        X = X @ a
    p_moved = np.linalg.inv(record.X_WE[0]) @ record.X_WE[-1]
    assert np.linalg.norm(X[:3, 3] - p_moved[:3, 3]) < 0.02


def test_a_bc2_episode_without_a_handover_fails_in_the_reach():
    from w2s_drake.pipeline import PipelineConfig, run_pipeline_episode

    config = PipelineConfig(chooser="bc2-joint", bc2_max_steps=5)
    reach = Scripted("unused", 99)
    reach.act = lambda obs, memory: (np.zeros(7), -1.0, memory)
    skill = Scripted("skill", 0)
    result = run_pipeline_episode(
        scene=_clutter(), config=config, policy=skill, bc2=reach
    )
    assert not result.success and result.stage == "reach"
    assert result.failure_reason == NO_HANDOVER and result.reach_steps == -1


def test_bc2_policy_loads_both_heads_through_bcskillpolicy(tmp_path):
    config = _tiny(bc2_preset("cpu", "bc2-ee", epochs=1, val_fraction=0.0), "ee")
    train_skill(config, tmp_path / "e", records=_demos(2, 4), progress=False)
    policy = BCSkillPolicy(tmp_path / "e")
    a, _, _ = policy.act(_obs(0), policy.initial_memory())
    assert isinstance(a, RigidTransform) and policy.role == "bc2"
    assert torch.isfinite(torch.as_tensor(a.GetAsMatrix4())).all()


@pytest.mark.slow
def test_rollouts_to_demos_to_a_trained_policy_to_an_evaluated_episode(tmp_path):
    """The whole chain at toy size: a rollout dataset with one successful start,
    its BC2 demonstration run (resumed: nothing run twice), a BC2-EE policy trained
    on it, and a bc2-ee episode of the pipeline with that policy."""
    from w2s_drake.datasets.demo_dataset import DemoDataset
    from w2s_drake.datasets.demo_run import run_demos
    from w2s_drake.pipeline import PipelineConfig, run_pipeline_episode

    scene = _clutter()
    record = _scene_rollouts(0)
    record.scene_yaml = sp.scene_to_yaml(scene)
    record.q[:] = _start(scene)
    record.success[:] = np.arange(8) == 0
    with RolloutWriter(tmp_path / "r", task="grasp", config={}) as w:
        w.add(record)
        w.finish(complete=True)
    config = DemoRunConfig(
        episodes=1,
        rollouts=str(tmp_path / "r"),
        episode_fn=BC2_EPISODE_FN,
        out=str(tmp_path / "d"),
    )
    summary = run_demos(config)
    assert summary["succeeded"] == 1, summary
    assert run_demos(config)["ran"] == 0
    demo = next(iter(DemoDataset(tmp_path / "d")))
    assert parse_rollout_source(demo.spec.source)[1:] == (0, 0)
    assert demo.gripper[-1] == 1
    train = _tiny(
        bc2_preset("cpu", "bc2-ee", data=[config.out], epochs=1, val_fraction=0.0),
        "ee",
    )
    train_bc2(train, tmp_path / "bc2", progress=False)
    policy = check_policy(tmp_path / "bc2", task="grasp", role="bc2", action="ee")
    result = run_pipeline_episode(
        scene=scene,
        config=PipelineConfig(chooser="bc2-ee", bc2_max_steps=10),
        policy=GripNow(),
        bc2=policy,
    )
    # An untrained policy: whatever it does is an outcome with a stage.
    assert result.stage in ("", "reach", "skill")
    assert result.success == (result.stage == "") and result.sim_s > 0
    assert (result.reach_steps >= 0) == (result.q_start is not None)


def test_joint_deltas_are_applied_within_the_velocity_and_position_limits():
    from w2s_drake.robot import panda
    from w2s_drake.skills.skill_execution import TcpDiffIk
    from w2s_drake.station.station import MakeRobotDiagram

    robot, model = MakeRobotDiagram(scene=None)
    ik = TcpDiffIk(plant=robot.plant(), model=model, dt=1 / 30, velocity_scale=0.5)
    q = np.array(panda.Q_HOME, float)
    small = np.full(7, 1e-3)
    np.testing.assert_allclose(ik.joint_velocities(q, small), small * 30)
    v = ik.joint_velocities(q, np.full(7, 1.0))
    np.testing.assert_allclose(v, 0.5 * np.asarray(panda.V_MAX))
    at_limit = np.array(panda.Q_UPPER, float)
    assert np.all(ik.joint_velocities(at_limit, small) <= 1e-12)
