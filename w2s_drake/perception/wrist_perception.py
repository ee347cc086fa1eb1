"""The wrist-camera perception LeafSystem: noisy depth + labels -> segmented clouds."""

import dataclasses as dc

import numpy as np
from pydrake.common.value import Value
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I

from w2s_drake.perception.noise import (
    DepthNoiseConfig,
    ExtrinsicNoiseConfig,
    SegmentationNoiseConfig,
    add_depth_noise,
    corrupt_labels,
    sample_extrinsic_error,
)
from w2s_drake.perception.point_cloud import (
    ROLES,
    CameraIntrinsics,
    CloudSizes,
    SegmentedClouds,
    segment_clouds,
)


@dc.dataclass
class PerceptionConfig:
    """Noise models and cloud sizes of the wrist perception."""

    depth_noise: DepthNoiseConfig = dc.field(default_factory=DepthNoiseConfig)
    extrinsic_noise: ExtrinsicNoiseConfig = dc.field(
        default_factory=ExtrinsicNoiseConfig
    )
    segmentation_noise: SegmentationNoiseConfig = dc.field(
        default_factory=SegmentationNoiseConfig
    )
    target_points: int = 512
    obstacle_points: int = 2048
    table_points: int = 256
    # The clouds resampled each frame (point_cloud.ROLES; the target always): a
    # skill's station asks for the target only, the others are then None.
    clouds: list[str] = dc.field(default_factory=lambda: list(ROLES))

    def __post_init__(self):
        if "target" not in self.clouds or not set(self.clouds) <= set(ROLES):
            raise ValueError(
                f"PerceptionConfig.clouds {self.clouds}: the target and only {ROLES}"
            )

    @staticmethod
    def noiseless(**kwargs) -> "PerceptionConfig":
        """All noise switched off."""
        return PerceptionConfig(
            depth_noise=DepthNoiseConfig(enabled=False),
            extrinsic_noise=ExtrinsicNoiseConfig(enabled=False),
            segmentation_noise=SegmentationNoiseConfig(enabled=False),
            **kwargs,
        )

    def sizes(self) -> CloudSizes:
        return CloudSizes(self.target_points, self.obstacle_points, self.table_points)


def perceive(
    *,
    depth: np.ndarray,
    labels: np.ndarray,
    X_WC: RigidTransform,
    X_WE: RigidTransform,
    label_roles: dict[int, str],
    rays_C: np.ndarray,
    config: PerceptionConfig,
    seed: int,
    frame_index: int,
) -> SegmentedClouds:
    """The whole perception step on one frame; deterministic in (seed, frame_index).

    The extrinsic error depends on the seed only (one per episode); depth, label and
    FPS randomness on (seed, frame_index).
    """
    rng_episode = np.random.default_rng([seed, 0x5E5])
    X_CCn = sample_extrinsic_error(rng=rng_episode, config=config.extrinsic_noise)
    rng = np.random.default_rng([seed, 1 + frame_index])
    noisy_depth = add_depth_noise(depth, rng=rng, config=config.depth_noise)
    noisy_labels = corrupt_labels(
        labels,
        rng=rng,
        config=config.segmentation_noise,
        object_labels=np.array(list(label_roles), dtype=labels.dtype),
    )
    return segment_clouds(
        depth=noisy_depth,
        labels=noisy_labels,
        label_roles=label_roles,
        rays_C=rays_C,
        X_WC=X_WC @ X_CCn,
        X_WE=X_WE,
        sizes=config.sizes(),
        rng=rng,
        roles=tuple(config.clouds),
    )


class WristPerception(LeafSystem):
    """Turns the wrist camera's depth and label images into segmented point clouds.

    .. pydrake_system::

        name: WristPerception
        input_ports:
        - depth_image
        - label_image
        - body_poses
        output_ports:
        - segmented_clouds

    ``segmented_clouds`` is a SegmentedClouds (target in W and E, obstacles and table
    in W). The camera pose is that of ``camera_body`` composed with X_BC (the true
    pose, to which the perception adds its extrinsic error), the end-effector pose
    that of ``ee_body`` composed with X_BE. The episode seed is a numeric parameter
    (``set_seed``); the frame index is round(time * rate_hz).
    """

    def __init__(
        self,
        *,
        intrinsics: CameraIntrinsics,
        label_roles: dict[int, str],
        camera_body_index: int,
        X_BC: RigidTransform,
        ee_body_index: int,
        X_BE: RigidTransform,
        config: PerceptionConfig,
        rate_hz: float = 30.0,
    ):
        super().__init__()
        self._label_roles = dict(label_roles)
        self._rays_C = intrinsics.rays_C()
        self._camera_body = int(camera_body_index)
        self._X_BC = X_BC
        self._ee_body = int(ee_body_index)
        self._X_BE = X_BE
        self._config = config
        self._rate_hz = rate_hz
        self._depth_port = self.DeclareAbstractInputPort(
            "depth_image", Value(ImageDepth32F(intrinsics.width, intrinsics.height))
        )
        self._label_port = self.DeclareAbstractInputPort(
            "label_image", Value(ImageLabel16I(intrinsics.width, intrinsics.height))
        )
        self._poses_port = self.DeclareAbstractInputPort(
            "body_poses", Value([RigidTransform()])
        )
        self._seed_index = self.DeclareNumericParameter(BasicVector([0.0]))
        self._clouds_port = self.DeclareAbstractOutputPort(
            "segmented_clouds",
            lambda: Value(SegmentedClouds(*[None] * 4)),
            self._calc_clouds,
        )

    def set_seed(self, context, seed: int) -> None:
        """Sets the episode seed of the noise in this system's context."""
        context.get_mutable_numeric_parameter(self._seed_index).SetAtIndex(0, seed)

    def _calc_clouds(self, context, output) -> None:
        poses = self._poses_port.Eval(context)
        depth = self._depth_port.Eval(context).data[:, :, 0]
        labels = self._label_port.Eval(context).data[:, :, 0]
        seed = int(context.get_numeric_parameter(self._seed_index).GetAtIndex(0))
        clouds = perceive(
            depth=depth,
            labels=labels,
            X_WC=poses[self._camera_body] @ self._X_BC,
            X_WE=poses[self._ee_body] @ self._X_BE,
            label_roles=self._label_roles,
            rays_C=self._rays_C,
            config=self._config,
            seed=seed,
            frame_index=int(round(context.get_time() * self._rate_hz)),
        )
        output.set_value(clouds)
