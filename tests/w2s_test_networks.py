"""The tiny policy network the tests train and load: a few thousand parameters, so a
training step or a checkpoint round trip takes milliseconds."""

from w2s_drake.learning.pointnet2 import SetAbstractionConfig
from w2s_drake.learning.policy_network import PolicyNetworkConfig

TINY_POLICY = PolicyNetworkConfig(
    preset="custom",
    num_points=32,
    sa1=SetAbstractionConfig(16, 0.02, 8, [8, 8]),
    sa2=SetAbstractionConfig(4, 0.05, 4, [16]),
    global_widths=[32],
    hidden=16,
)
