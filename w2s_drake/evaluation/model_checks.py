"""The method evaluation's model checks (``check_models``): every checkpoint the
run's methods need is loaded here, before anything is dispatched or written, and
the weights' digests a resumed run or a replay compares are taken. A missing,
broken or other-task checkpoint is a one-line ValueError naming it and how to make
one, never a traceback from a worker.

Per task: the skill (grasp: models/skills/grasp_cpu; place:
models/skills/place_cpu, both shipped) with its start domain; the affordance model
of the methods that score starts (grasp: models/affordance/grasp_cpu, shipped;
place: models/affordance/place_cpu, not shipped yet), and any ablation's own
checkpoint, each of the run's task; the baselines' CVAE and policies (grasp only:
methods.check_task refuses them for place before this runs).
"""

import dataclasses as dc
import hashlib
from pathlib import Path

from w2s_drake import shipped_path
from w2s_drake.evaluation.methods import get_method
from w2s_drake.pipeline import POLICY_CHECKPOINTS

# The digests of the weights a run evaluates besides the skill's (EvaluationConfig).
MODEL_DIGESTS = (
    "affordance_weights_sha256",
    "cvae_weights_sha256",
    "bc2_ee_weights_sha256",
    "bc2_joint_weights_sha256",
    "bc_ee_weights_sha256",
    "bc_joint_weights_sha256",
)
# The policy checkpoints' roles (POLICY_CHECKPOINTS) as the messages name them.
ROLE_NAMES = {"bc2": "BC2", "e2e": "end-to-end"}


def sha256_file(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _check_skill(where: str, task: str) -> Path:
    """The skill checkpoint at ``where``, checked as a ``task`` skill with a start
    domain of ``task``."""
    from w2s_drake.learning import checkpoint as ckpt
    from w2s_drake.skills.bc_policy import check_policy
    from w2s_drake.skills.start_sampler import StartDomain

    skill = Path(shipped_path(where))
    if not (skill / ckpt.CONFIG).is_file():
        raise ValueError(
            f"no skill checkpoint at {where} (train one: w2s train-skill --task {task})"
        )
    check_policy(skill, task=task)
    domain = StartDomain.load(skill)
    if domain.task != task:
        raise ValueError(
            f"{where}: its start_domain.json is for {domain.task}, not {task}"
        )
    return skill


def _check_affordance(config, run_path: str) -> str:
    """Checks the affordance checkpoint of every method that scores starts (the
    run's, or an ablation's own) as a model of the run's task; returns the digest
    of the run's checkpoint ("" where no method uses it)."""
    from w2s_drake.affordance.affordance_model import AffordanceModel
    from w2s_drake.learning import checkpoint as ckpt

    users: dict[str, list[str]] = {}
    for name in config.methods:
        method = get_method(name)
        if method.needs_affordance:
            where = method.affordance if method.affordance is not None else run_path
            users.setdefault(where, []).append(name)
    digest = ""
    task = config.task
    for where, names in users.items():
        path = Path(shipped_path(where))
        methods = ", ".join(names)
        if not (path / ckpt.CONFIG).is_file():
            shipped = "none is shipped yet: " if task != "grasp" else ""
            raise ValueError(
                f"no {task} affordance model at {where} for {methods} ({shipped}"
                f"train one: w2s train-affordance --task {task}; or --methods naive)"
            )
        model = AffordanceModel(path)
        if model.task not in (None, task):
            raise ValueError(
                f"{where}: is a {model.task} affordance model, not {task} "
                f"(for {methods}; train one: w2s train-affordance --task {task})"
            )
        if where == run_path:
            digest = sha256_file(path / ckpt.BEST_WEIGHTS)
    return digest


def check_models(config):
    """Loads the skill and every model the methods of ``config`` (an
    EvaluationConfig) need, here, before anything is dispatched or written.
    Returns the config with its checkpoint paths found from any working directory
    (w2s_drake.shipped_path), the weights' digests and the skill's gripper offset
    resolved.

    Raises:
        ValueError: (CheckpointError) a checkpoint is missing, broken or of the
            other task.
    """
    from w2s_drake.learning import checkpoint as ckpt
    from w2s_drake.skills.bc_policy import check_policy

    given = config.pipeline
    task = config.task
    skill = _check_skill(given.skill, task)
    offset = given.gripper_logit_offset
    if offset is None:
        offset = ckpt.gripper_logit_offset(skill)
    pipeline = dc.replace(given.with_shipped_paths(), gripper_logit_offset=offset)
    affordance_sha = _check_affordance(config, given.affordance)
    cvae_sha = ""
    if any(get_method(m).needs_cvae for m in config.methods):
        from w2s_drake.baselines.cvae_model import CVAEModel

        path = Path(pipeline.cvae)
        if not (path / ckpt.CONFIG).is_file():
            raise ValueError(
                f"no CVAE at {given.cvae} for cvae (train one: w2s train-baseline "
                "--method cvae)"
            )
        model = CVAEModel(path)
        if model.task not in (None, task):
            raise ValueError(f"{given.cvae}: is a {model.task} CVAE, not {task}")
        cvae_sha = sha256_file(path / ckpt.BEST_WEIGHTS)
    policy_sha = {}
    for chooser, (field, role, action) in POLICY_CHECKPOINTS.items():
        if not any(get_method(m).chooser == chooser for m in config.methods):
            continue
        where = getattr(given, field)
        path = Path(getattr(pipeline, field))
        if not (path / ckpt.CONFIG).is_file():
            raise ValueError(
                f"no {ROLE_NAMES[role]} policy at {where} for {chooser} (train "
                f"one: w2s train-baseline --method {chooser})"
            )
        check_policy(path, task=task, role=role, action=action)
        policy_sha[f"{field}_weights_sha256"] = sha256_file(path / ckpt.BEST_WEIGHTS)
    return dc.replace(
        config,
        pipeline=pipeline,
        skill_weights_sha256=sha256_file(skill / ckpt.BEST_WEIGHTS),
        affordance_weights_sha256=affordance_sha,
        cvae_weights_sha256=cvae_sha,
        **policy_sha,
    )
