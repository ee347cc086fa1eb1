"""The Franka Panda: model file, joint names and limits, frames, and AddPanda.

Kinematics and limits are those of Franka's published documentation (modified DH
parameters, joint position / velocity / acceleration / torque limits), so joint vectors
from other tools mean the same pose here. The model file is ours:
models/panda/panda.urdf (package ``w2s_drake_models``).
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import FixedOffsetFrame, ModelInstanceIndex

from w2s_drake import MODELS_DIR

PANDA_URDF = "package://w2s_drake_models/panda/panda.urdf"

ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
LINKS = tuple(f"panda_link{i}" for i in range(9)) + (
    "panda_hand",
    "panda_leftfinger",
    "panda_rightfinger",
)

# Franka's modified (Craig) DH parameters: (a_{i-1}, d_i, alpha_{i-1}) for joints 1-7
# and the flange (link8), m and rad:
# T_{i-1,i} = RotX(alpha) TransX(a) RotZ(q) TransZ(d).
DH_PARAMETERS = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
    (0.0, 0.107, 0.0),  # flange, fixed
)

# Joint limits from Franka's datasheet, rad, rad/s, rad/s^2, N m.
Q_LOWER = np.array([-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973])
Q_UPPER = np.array([2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973])
V_MAX = np.array([2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100])
A_MAX = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])
TAU_MAX = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])

# Each finger slides 0 to 0.04 m; the two are coupled (mimic), so width = 2 q_finger.
FINGER_MAX = 0.04
# The usual "ready" pose: elbow up, hand pointing down.
Q_HOME = np.array([0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4])

# Frame of the tool centre point, between the fingertips: 0.1034 m along the hand's z.
X_HandTcp = RigidTransform([0.0, 0.0, 0.1034])
# The wrist camera mount on the hand, in the camera convention (+z forward, +x right,
# +y down): beside the hand on its +x side, looking along the fingers (+z of the hand),
# tilted 10 degrees towards the TCP; image "down" points away from the hand.
X_HandCamera = RigidTransform(
    RollPitchYaw(np.deg2rad([10.0, 0.0, -90.0])), [0.055, 0.0, 0.045]
)

# The 8 links whose centres of mass are the affordance model's robot keypoints.
KEYPOINT_LINKS = (
    "panda_link1",
    "panda_link2",
    "panda_link3",
    "panda_link4",
    "panda_link5",
    "panda_link6",
    "panda_link7",
    "panda_hand",
)


@dc.dataclass(frozen=True)
class PandaModel:
    """What AddPanda added to a plant."""

    instance: ModelInstanceIndex
    # Frame names; look frames up with plant.GetFrameByName(name, instance).
    base_frame: str = "panda_link0"
    hand_frame: str = "panda_hand"
    tcp_frame: str = "panda_tcp"
    camera_frame: str = "panda_wrist_camera"


def AddPanda(
    *, plant: MultibodyPlant, X_WB: RigidTransform | None = None, name: str = "panda"
) -> PandaModel:
    """Adds the Panda (arm, hand, fingers) welded to the world at X_WB.

    Also adds the TCP frame (``panda_tcp``) and the wrist camera mount frame
    (``panda_wrist_camera``, camera convention: +z forward, +x right, +y down).
    """
    parser = Parser(plant, name)
    parser.package_map().Add("w2s_drake_models", str(MODELS_DIR))
    (instance,) = parser.AddModels(url=PANDA_URDF)
    plant.WeldFrames(
        plant.world_frame(),
        plant.GetFrameByName("panda_link0", instance),
        X_WB if X_WB is not None else RigidTransform(),
    )
    hand = plant.GetFrameByName("panda_hand", instance)
    plant.AddFrame(FixedOffsetFrame("panda_tcp", hand, X_HandTcp))
    plant.AddFrame(FixedOffsetFrame("panda_wrist_camera", hand, X_HandCamera))
    return PandaModel(instance=instance)


def arm_joint_indices(
    plant: MultibodyPlant, instance: ModelInstanceIndex
) -> np.ndarray:
    """Positions (in the plant's q vector) of panda_joint1..7."""
    return np.array(
        [plant.GetJointByName(n, instance).position_start() for n in ARM_JOINTS]
    )


def dh_forward_kinematics(q: np.ndarray) -> list[np.ndarray]:
    """Independent evaluation of the DH chain: X_0i (4x4) for link1..7 and link8.

    Written by hand (not via Drake) on purpose: tests compare the model file against it.
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (7,):
        raise ValueError(f"q must have 7 joint angles, got shape {q.shape}")
    X = np.eye(4)
    frames = []
    for i, (a, d, alpha) in enumerate(DH_PARAMETERS):
        theta = q[i] if i < 7 else 0.0
        ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
        T = np.array(
            [
                [ct, -st, 0.0, a],
                [st * ca, ct * ca, -sa, -d * sa],
                [st * sa, ct * sa, ca, d * ca],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        X = X @ T
        frames.append(X.copy())
    return frames
