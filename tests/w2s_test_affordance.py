"""Shared by the affordance, optimiser, pipeline and evaluation tests: a tiny
affordance network config (fast, untrained) and scene objects at a position."""

from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.affordance.network import AffordanceNetworkConfig, _sa
from w2s_drake.scenes import spec as sp

SMALL = AffordanceNetworkConfig(
    preset="custom",
    target_sa1=_sa(32, 0.03, 8, [16, 16]),
    target_sa2=_sa(8, 0.08, 8, [16, 32]),
    obstacle_sa1=_sa(32, 0.05, 8, [16, 16]),
    obstacle_sa2=_sa(8, 0.15, 8, [16, 32]),
    hidden=16,
)


def obj(name, shape, p, **kw) -> sp.SceneObject:
    """A scene object with its frame at p (m, world)."""
    return sp.SceneObject(
        name=name, shape=shape, X_WO=Transform(RigidTransform(list(p))), **kw
    )
