"""A hand-made place scene and its held object for the place rollout and pipeline
tests: a 4 x 4 x 8 cm box held 2 cm past the TCP, a flat 20 x 20 cm plate as the
container, a can beside it (no oracle check: the held grasp is given); and a tiny
place skill. For tests only, never for a reported figure."""

import dataclasses as dc
from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.learning.bc_training import train_preset, train_skill
from w2s_drake.oracles.oracle_start import HeldInHand
from w2s_drake.scenes import spec as sp
from w2s_drake.skills.benchmarks import synthetic_approach_episode
from w2s_drake.skills.start_sampler import StartDomain
from w2s_drake.station.outcome import ContainerGeometry

HELD_WIDTH = 0.042


def _object(name, shape, p, **kw):
    return sp.SceneObject(
        name=name, shape=shape, X_WO=Transform(RigidTransform(p)), **kw
    )


def place_scene(env_type: int = 1, seed: int = 0) -> sp.SceneSpec:
    return sp.SceneSpec(
        env_type=env_type,
        seed=seed,
        task="place",
        target=_object(
            "target", sp.Box(size=[0.04, 0.04, 0.08]), [0.3, 0.42, 0.04], mass=0.15
        ),
        container=_object(
            "container", sp.Box(size=[0.2, 0.2, 0.02]), [0.55, 0.0, 0.01], fixed=True
        ),
        obstacles=[
            _object("can", sp.Cylinder(radius=0.04, length=0.15), [0.5, 0.2, 0.075])
        ],
    )


def held_box() -> HeldInHand:
    """The box between the fingers, 2 cm past the TCP (along its approach axis)."""
    corners = np.array(
        [[x, y, z] for x in (-0.02, 0.02) for y in (-0.02, 0.02) for z in (-0.04, 0.04)]
    )
    return HeldInHand(
        width=HELD_WIDTH,
        points_O=corners,
        geometry=ContainerGeometry(
            inner_half_xy=(0.09, 0.09), rim_z=0.01, floor_z=0.01
        ),
        X_EO=RigidTransform([0.0, 0.0, 0.02]),
    )


def tiny_place_skill(root: Path) -> Path:
    """A 1-epoch place checkpoint on synthetic episodes (relabelled as place), with
    a start domain about the container."""
    rng = np.random.default_rng(0)
    records = [synthetic_approach_episode(rng, steps=6, index=i) for i in range(3)]
    records = [dc.replace(r, spec=dc.replace(r.spec, task="place")) for r in records]
    config = train_preset("cpu", epochs=1, val_fraction=0.0, task="place")
    train_skill(config, root, records=records, progress=False)
    StartDomain(
        task="place",
        distance_m=[0.2, 0.4],
        view_angle_rad=0.3,
        elevation_rad=[0.6, 1.4],
        source="test",
    ).save(root / "start_domain.json")
    return root
