"""Episodes: what a worker is asked to run (EpisodeSpec) and what it returns
(EpisodeRecord). Both are picklable, so any executor backend can carry them.

Steps are at the skill rate (30 Hz). At step t the robot's end-effector (TCP) frame is
E_t with pose X_WE[t]; the action is the relative transform to the next step's frame,
a_t = X_WE[t]^-1 X_WE[t+1] (= X_EtEt+1), plus the gripper label g_t, which is 1 only
at the step where the skill closes (grasp) or opens (place) the gripper and ends.
"""

import dataclasses as dc
from typing import TYPE_CHECKING, Optional

import numpy as np

if TYPE_CHECKING:  # not at run time: `w2s --help` and the workers stay light
    from w2s_drake.scenes.user_object import UserObject

TASKS = ("grasp", "place")
# Approach bands of demonstrations: the hand's approach (its +z at the grasp, or
# held from the place start to the release) from straight down, [lo, hi) degrees
# (up to 10 degrees above horizontal: scene_grasps.MAX_APPROACH_RISE).
# oracles/approach_bands.py, oracles/place_episode.py.
APPROACH_BANDS = {
    "top": (0.0, 30.0),
    "oblique": (30.0, 60.0),
    "horizontal": (60.0, 100.0),
}


@dc.dataclass(frozen=True)
class EpisodeSpec:
    """Everything needed to (re)generate one episode, deterministically."""

    # "grasp" or "place".
    task: str
    # Index of the episode in its run (the dataset key is demo_<index>).
    index: int
    # Seed of everything random in the episode (scene, start pose, sensor noise).
    seed: int
    # Object split the episode's objects come from: "train", "val" or "test".
    split: str = "train"
    # A user's own object instead of a library one: the target (grasp) or the held
    # object (place), and the container (place); None draws from the library.
    target_object: "Optional[UserObject]" = None  # noqa: UP037, UP045
    container_object: "Optional[UserObject]" = None  # noqa: UP037, UP045
    # Approach band (APPROACH_BANDS); "" for the open episodes' own choice
    # (grasps from above ranked from a nominal pose above the object; place
    # starts from START_ELEVATION).
    approach_band: str = ""
    # A BC2 demonstration's start: "ROLLOUT_DIR|scene|rollout", the rollout
    # dataset, scene index and rollout index of the successful start the episode
    # reaches (datasets/demo_run.rollout_source); "" for every other episode.
    source: str = ""

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"task {self.task!r} is not one of {TASKS}")
        if self.split not in ("train", "val", "test"):
            raise ValueError(f"split {self.split!r} is not train, val or test")
        if self.index < 0:
            raise ValueError(f"index must be >= 0, got {self.index}")
        if self.container_object is not None and self.task != "place":
            raise ValueError("container_object: only the place task has a container")
        if self.approach_band and self.approach_band not in APPROACH_BANDS:
            raise ValueError(
                f"approach_band {self.approach_band!r} is not one of "
                f"{', '.join(APPROACH_BANDS)} (or empty)"
            )


@dc.dataclass
class EpisodeRecord:
    """One rolled-out episode. Arrays have T steps on their first axis."""

    spec: EpisodeSpec
    # The scene the episode ran in, as scene-spec YAML (regenerates it exactly).
    scene_yaml: str
    # Library provenance of the target / held object ("category/index/seed").
    object_source: str
    success: bool
    collision: bool
    # Empty on success; otherwise why (e.g. "dropped", "collision: panda_hand/table").
    failure_reason: str
    # (T, N, 3) float32: segmented, noisy target cloud in E_t.
    target_cloud_E: np.ndarray
    # (T,) int32: target pixels seen before resampling (0: nothing seen).
    target_raw_count: np.ndarray
    # (T, 4, 4) float64: X_WE at each step.
    X_WE: np.ndarray
    # (T, 4, 4) float64: a_t = X_WE[t]^-1 X_WE[t+1] (identity at the last step).
    actions: np.ndarray
    # (T,) uint8: gripper label.
    gripper: np.ndarray
    # (T, 7) float64: arm joint angles.
    q: np.ndarray
    # Wall-clock seconds per stage ("build", "rollout", ...).
    timings: dict[str, float] = dc.field(default_factory=dict)

    @property
    def num_steps(self) -> int:
        return int(self.X_WE.shape[0])

    def validate(self) -> None:
        """Raises ValueError if the arrays disagree in length or shape."""
        T = self.num_steps
        shapes = {
            "target_cloud_E": (T, None, 3),
            "target_raw_count": (T,),
            "X_WE": (T, 4, 4),
            "actions": (T, 4, 4),
            "gripper": (T,),
            "q": (T, 7),
        }
        for name, want in shapes.items():
            got = getattr(self, name).shape
            if len(got) != len(want) or any(
                w is not None and g != w for g, w in zip(got, want, strict=True)
            ):
                raise ValueError(f"EpisodeRecord.{name} has shape {got}, want {want}")


def relative_actions(X_WE: np.ndarray) -> np.ndarray:
    """a_t = X_WE[t]^-1 X_WE[t+1] for (T, 4, 4) poses; identity at the last step."""
    X_WE = np.asarray(X_WE, dtype=float)
    actions = np.tile(np.eye(4), (len(X_WE), 1, 1))
    if len(X_WE) > 1:
        R_t = X_WE[:-1, :3, :3]
        R_inv = np.transpose(R_t, (0, 2, 1))
        actions[:-1, :3, :3] = R_inv @ X_WE[1:, :3, :3]
        dp = X_WE[1:, :3, 3] - X_WE[:-1, :3, 3]
        actions[:-1, :3, 3] = np.einsum("tij,tj->ti", R_inv, dp)
    return actions
