"""Whether a library object can be held from above: the place check's first step
(place_scene_check, ``no grasp of the held object from above``) decided per object
once, from its grasp annotations alone, and cached on disk.

The place check holds the object at an annotated grasp within HELD_GRASP_TILT of
straight down in its upright resting pose, with the fingertips 4 mm clear of the
table (episode_setup.world_grasps). The object rests upright (a yaw about z, its
lowest point on the table), and a yaw changes neither the approach's vertical
component nor the fingertips' height, so whether such a grasp exists is a property
of the object: ``has_grasp_from_above`` tests it at the object's ideal rest (yaw 0,
bottom on the table). The generator asks it when it draws a held object
(``held_object_ok``, the place check's hook), so that an object the check would
reject is redrawn at once instead of costing a whole scene attempt. It is a
necessary condition only, up to the few degrees a settled object may tilt or sink:
the place check itself still decides every scene.

The verdicts are cached per cache folder in one JSON file whose name carries the
annotations' version and a hash of what the verdict depends on (the sampler's
config, the tilt, the tip clearance), so a change of any of them starts afresh. An
unreadable file or entry is recomputed and written again.
"""

import dataclasses as dc
import hashlib
import json
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform

from w2s_drake.fileio import atomic_write_json
from w2s_drake.oracles.episode_setup import world_grasps
from w2s_drake.oracles.grasp_annotations import (
    ANNOTATION_VERSION,
    GraspSamplerConfig,
    load_or_sample_grasps,
)
from w2s_drake.oracles.place_episode import HELD_GRASP_TILT
from w2s_drake.scenes import library as lib
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig

# What the verdict depends on besides the annotations' version (hashed into the
# cache file's name). TIP_Z: world_grasps' least fingertip height, m.
TIP_Z = 0.004


def _key() -> str:
    inputs = {
        "sampler": dc.asdict(GraspSamplerConfig()),
        "tilt_rad": float(HELD_GRASP_TILT),
        "tip_z": TIP_Z,
    }
    digest = hashlib.sha256(json.dumps(inputs, sort_keys=True).encode())
    return digest.hexdigest()[:12]


def grasps_from_above(grasps, mesh) -> list[int]:
    """Indices of the annotated ``grasps`` of ``mesh`` (in O, z up) that the place
    check would hold it by, resting upright at yaw 0 on the table (z = 0)."""
    X_WO = RigidTransform([0.0, 0.0, -float(mesh.bounds[0][2])])
    return sorted(
        {
            index
            for index, X_WG in world_grasps(grasps, X_WO)
            if X_WG.rotation().col(2)[2] <= -np.cos(HELD_GRASP_TILT)
        }
    )


class HeldFromAboveCache:
    """{library source: whether it has a grasp from above} in the cache folder."""

    def __init__(self, cache_root: Path):
        self.cache_root = Path(cache_root)
        name = f"v{ANNOTATION_VERSION}_held_from_above_{_key()}.json"
        self.path = self.cache_root / "grasps" / name
        self._data = self._read()

    def _read(self) -> dict:
        try:
            data = json.loads(self.path.read_text())
        except (OSError, ValueError):
            return {}  # missing or unreadable: recomputed entry by entry
        return data if isinstance(data, dict) else {}

    def get(self, source: str) -> bool | None:
        """The cached verdict, None if missing or not a bool (corrupt)."""
        value = self._data.get(source)
        return value if isinstance(value, bool) else None

    def put(self, source: str, value: bool) -> None:
        # Re-read and merge, so parallel workers lose nothing.
        self._data = {**self._read(), **self._data, source: bool(value)}
        atomic_write_json(self.path, self._data)

    def has_grasp_from_above(self, source: str) -> bool:
        """Whether library object ``source`` (``category/index/seed``) has a grasp
        the place check can hold it by; computed (annotations sampled if they are
        not cached yet) and stored on a miss."""
        known = self.get(source)
        if known is not None:
            return known
        mesh = lib.parse_source(source).mesh()
        grasps = load_or_sample_grasps(
            mesh=mesh, source=source, cache_root=self.cache_root
        )
        value = bool(grasps_from_above(grasps, mesh))
        self.put(source, value)
        return value


def held_object_ok(
    obj: sp.SceneObject, decomposition: DecompositionConfig | None = None
) -> bool:
    """The place check's hook for the generator: False only for a library object
    that has no grasp from above (the check would reject it at its first step);
    True for anything else (a user's mesh, a primitive: the check decides)."""
    if not obj.source or obj.source.count("/") != 2:
        return True
    root = (decomposition or DecompositionConfig()).cache_root()
    return HeldFromAboveCache(root).has_grasp_from_above(obj.source)
