"""A user's own mesh as a scene object: its file, units, scale and resting pose.

``UserObject(path="mug.stl", units="mm")`` describes the object; ``prepare(seed=...)``
reads and repairs the file (mesh.load_mesh, cached by decomposition.py), finds its
stable resting poses (``trimesh.poses.compute_stable_poses``: the faces of its convex
hull it can rest on, with the probability of landing on each when dropped), turns it
onto one, centres its bounding box on the object frame O and writes that mesh once to
``<cache>/user/``. The scene generator, the oracle episodes and the skills then use
that file like a library OBJ: z up, resting on its lowest point, in metres, closed.

Poses (``pose``):

- ``auto`` (default): as the file stands it if that is one of its stable poses (the
  file's down direction within ``FILE_POSE_TOLERANCE_DEG`` of a resting face), else
  the most probable stable pose;
- ``stable``: a stable pose drawn by the seed, by probability;
- ``stable:K``: the K-th most probable stable pose (0 is the most probable);
- ``file``: exactly as the file orients it (it may tip over);
- ``R,P,Y``: roll, pitch, yaw in degrees applied to the file's orientation.
"""

import dataclasses as dc
import hashlib
from pathlib import Path

import numpy as np
import trimesh
from pydrake.common.schema import Transform
from pydrake.math import RollPitchYaw, RotationMatrix

from w2s_drake.fileio import atomic_write
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import (
    DecompositionConfig,
    adopt_decomposition,
    prepare_mesh_shape,
)
from w2s_drake.scenes.library import DENSITY, MASS_RANGE, horizontal_widths
from w2s_drake.scenes.mesh import MeshError, load_mesh, mesh_hash, write_obj

# The Panda hand opens to 8 cm; an object narrower than this everywhere is fine.
HAND_OPENING = 0.08
# Sizes (largest extent, m) outside which an object is implausible for the hand.
PLAUSIBLE_EXTENT = (0.01, 0.5)
# The file's down direction within this angle of a resting face counts as resting.
FILE_POSE_TOLERANCE_DEG = 10.0
# Stable poses less likely than this are ignored.
MIN_POSE_PROBABILITY = 0.01
# Bump when the prepared file changes for the same inputs.
USER_OBJECT_VERSION = 1


@dc.dataclass
class UserObject:
    """A user's mesh file and how to read and put it down. Round-trips through
    YAML; picklable and hashable (an EpisodeSpec carries it)."""

    # The mesh file (OBJ, STL, PLY, ... anything trimesh reads).
    path: str = ""
    # One uniform factor, or three per-axis factors (x, y, z of the file).
    scale: list[float] = dc.field(default_factory=lambda: [1.0])
    # The file's length unit: "m", "cm" or "mm".
    units: str = "m"
    # How it rests on the table (see the module docstring).
    pose: str = "auto"

    def __post_init__(self):
        # The path is checked by validate(): yaml_load_typed builds a default first.
        self.scale = [float(v) for v in np.atleast_1d(self.scale)]
        if len(self.scale) not in (1, 3) or not all(
            np.isfinite(v) and v > 0 for v in self.scale
        ):
            raise MeshError(f"scale: need 1 or 3 positive factors, got {self.scale}")
        if self.units not in sp.UNITS:
            raise MeshError(f"units: {self.units!r} is not one of {list(sp.UNITS)}")
        parse_pose(self.pose)

    def __hash__(self) -> int:
        return hash((self.path, tuple(self.scale), self.units, self.pose))

    def validate(self, field: str = "mesh") -> None:
        """MeshError naming ``field`` unless the file exists (and the rest is valid)."""
        if not self.path:
            raise MeshError(f"{field}: no mesh file given")
        if not Path(self.path).expanduser().is_file():
            raise MeshError(f"{field}: mesh file {self.path!r} does not exist")
        self.__post_init__()

    def shape(self) -> sp.Mesh:
        """The file as a scene Mesh shape (units and scale; no resting pose)."""
        uniform = len(self.scale) == 1
        return sp.Mesh(
            path=str(Path(self.path).expanduser().resolve()),
            scale=self.scale[0] if uniform else 1.0,
            scale_xyz=[] if uniform else list(self.scale),
            units=self.units,
        )

    def prepare(
        self,
        *,
        seed: int = 0,
        config: DecompositionConfig | None = None,
        field: str = "mesh",
    ) -> "PreparedUserObject":
        """Repairs the file, puts it on a resting pose and writes it to the cache.

        Args:
            seed: Draws the stable pose for ``pose="stable"``.
            config: Decomposition settings and cache.
            field: Names the object in error messages (e.g. "--target-mesh").

        Raises:
            MeshError: the file is missing, unreadable or beyond repair, naming
                ``field`` and what to do.
        """
        self.validate(field)
        config = config or DecompositionConfig()
        prepared = prepare_mesh_shape(self.shape(), config=config, field=field)
        mesh = trimesh.load(prepared.visual_path, force="mesh")
        poses = stable_poses(mesh)
        R_FO, chosen = choose_pose(self.pose, poses, seed)
        X_OF = _homogeneous(R_FO.matrix())
        rested = mesh.copy().apply_transform(X_OF)
        X_OF[:3, 3] = -rested.bounds.mean(axis=0)
        rested.apply_translation(X_OF[:3, 3])
        digest = hashlib.sha256(mesh_hash(rested).encode()).hexdigest()[:16]
        path = config.cache_root() / "user" / f"v{USER_OBJECT_VERSION}_{digest}.obj"
        if not path.is_file():
            atomic_write(path, lambda tmp: write_obj(rested, tmp))
        # The rested file's decomposition is the file's, moved: coacd runs once.
        adopt_decomposition(prepared, load_mesh(path), X_OF, config=config)
        stem = Path(self.path).stem.replace(" ", "_") or "mesh"
        return PreparedUserObject(
            path=str(path),
            source=f"user:{stem}@{digest[:12]}",
            mass=float(np.clip(DENSITY * rested.volume, *MASS_RANGE)),
            extents=tuple(float(v) for v in rested.extents),
            pose=chosen,
            stable_poses=len(poses),
            repairs=prepared.repairs,
            warnings=prepared.warnings + tuple(size_warnings(rested, self.units)),
            pieces=len(prepared.piece_paths),
            fallback=prepared.fallback,
        )


@dc.dataclass(frozen=True)
class PreparedUserObject:
    """A user object ready for scenes: the rested, repaired mesh in the cache."""

    # The rested mesh (OBJ, metres, bounding box centred on O, z up).
    path: str
    # Provenance for records and caches: "user:<file stem>@<content hash>".
    source: str
    # Mass at the library's density, clamped to its range, kg.
    mass: float
    # Extents of the rested mesh along O's x, y, z, m.
    extents: tuple[float, float, float]
    # Which pose it rests on, in words.
    pose: str
    # How many stable poses it has.
    stable_poses: int
    # What the repair did to the file, and what the user should know.
    repairs: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    # Convex pieces it collides as, and what replaced coacd's decomposition if it
    # crashed or timed out (decomposition.py), else empty.
    pieces: int = 1
    fallback: str = ""

    def mesh(self) -> trimesh.Trimesh:
        """The rested mesh in O."""
        return trimesh.load(self.path, force="mesh")

    def scene_object(
        self,
        *,
        name: str,
        X_WO: Transform | None = None,
        rgba: list[float] | None = None,
        config: DecompositionConfig | None = None,
    ) -> sp.SceneObject:
        """A SceneObject for this object (as LibraryObject.scene_object)."""
        return sp.SceneObject(
            name=name,
            shape=sp.Mesh(path=self.path),
            X_WO=X_WO or Transform(),
            mass=self.mass,
            rgba=list(rgba or [0.6, 0.6, 0.6, 1.0]),
            source="user",
        )

    def describe(self) -> list[str]:
        """Lines for the user: size, pose, repairs, warnings."""
        size = " x ".join(f"{v * 100:.1f}" for v in self.extents)
        lines = [f"{size} cm, {self.mass:.3f} kg, resting {self.pose}"]
        lines += [f"repair: {step}" for step in self.repairs]
        lines.append(
            f"collision: {self.pieces} convex pieces"
            + (f" ({self.fallback})" if self.fallback else "")
        )
        lines += [f"warning: {w}" for w in self.warnings]
        return lines


def parse_pose(pose: str) -> tuple[str, object]:
    """("auto" | "stable" | "file", None), ("stable", K) or ("rpy", degrees);
    MeshError for anything else."""
    if pose in ("auto", "stable", "file"):
        return pose, None
    if pose.startswith("stable:"):
        try:
            k = int(pose.split(":", 1)[1])
        except ValueError:
            k = -1
        if k < 0:
            raise MeshError(f"pose: {pose!r}: stable:K needs an index K >= 0")
        return "stable", k
    try:
        rpy = [float(v) for v in pose.split(",")]
    except ValueError:
        rpy = []
    if len(rpy) != 3 or not all(np.isfinite(rpy)):
        raise MeshError(
            f"pose: {pose!r} is not auto, stable, stable:K, file or R,P,Y degrees"
        )
    return "rpy", rpy


def stable_poses(mesh: trimesh.Trimesh) -> list[tuple[np.ndarray, float]]:
    """(down direction in the mesh's frame, probability) of each stable resting
    pose, most probable first (probabilities under MIN_POSE_PROBABILITY left out)."""
    transforms, probabilities = trimesh.poses.compute_stable_poses(mesh)
    out = []
    for T, p in zip(transforms, probabilities, strict=True):
        if p < MIN_POSE_PROBABILITY:
            continue
        # T rests the mesh on z = 0: the mesh's down direction is T^-1 (-z).
        down = T[:3, :3].T @ np.array([0.0, 0.0, -1.0])
        out.append((down / np.linalg.norm(down), float(p)))
    return sorted(out, key=lambda x: -x[1])


def choose_pose(
    pose: str, poses: list[tuple[np.ndarray, float]], seed: int
) -> tuple[RotationMatrix, str]:
    """R_OF, the rotation from the file's frame to the rested object's, and the
    pose in words."""
    kind, arg = parse_pose(pose)
    if kind == "file" or (not poses and kind != "rpy"):
        return RotationMatrix(), "as the file orients it"
    if kind == "rpy":
        return RotationMatrix(RollPitchYaw(np.deg2rad(arg))), f"rotated by {pose} deg"
    if kind == "auto":
        z = np.array([0.0, 0.0, -1.0])
        angles = [np.degrees(np.arccos(np.clip(d @ z, -1, 1))) for d, _ in poses]
        k = int(np.argmin(angles))
        if angles[k] <= FILE_POSE_TOLERANCE_DEG:
            return _down_to_z(
                poses[k][0]
            ), f"as the file stands it (p {poses[k][1]:.2f})"
        return _down_to_z(poses[0][0]), (
            f"on its most probable stable pose (p {poses[0][1]:.2f}; the file's "
            "own orientation is not stable)"
        )
    if arg is None:
        p = np.array([q for _, q in poses])
        k = int(
            np.random.default_rng([seed, 0x5AB1E]).choice(len(poses), p=p / p.sum())
        )
    else:
        k = int(arg)
        if k >= len(poses):
            raise MeshError(
                f"pose: stable:{k}, but the object has {len(poses)} stable poses "
                f"(0-{len(poses) - 1})"
            )
    return _down_to_z(
        poses[k][0]
    ), f"on stable pose {k} of {len(poses)} (p {poses[k][1]:.2f})"


def _down_to_z(down: np.ndarray) -> RotationMatrix:
    """The smallest rotation that turns ``down`` to -z."""
    return RotationMatrix(
        trimesh.geometry.align_vectors(down, [0.0, 0.0, -1.0])[:3, :3]
    )


def _homogeneous(R: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    return T


def size_warnings(mesh: trimesh.Trimesh, units: str = "m") -> list[str]:
    """Warnings for an object implausibly large or small for the Panda hand, or too
    wide to be grasped across any direction."""
    extent = float(np.max(mesh.extents))
    out = []
    if extent > PLAUSIBLE_EXTENT[1]:
        hint = "" if units != "m" else "; if the file is in mm or cm, give its units"
        out.append(f"{extent:.2f} m across: implausibly large for the Panda hand{hint}")
    elif extent < PLAUSIBLE_EXTENT[0]:
        hint = "; if the file is in metres, give a larger scale" if units == "m" else ""
        out.append(
            f"{extent * 1000:.1f} mm across: implausibly small for the Panda hand"
            + (hint or "; check its units and scale")
        )
    # Hull width over all directions: the hand must close across some direction.
    narrowest = min(horizontal_widths(mesh.vertices)[0], float(np.min(mesh.extents)))
    if narrowest > HAND_OPENING:
        out.append(
            f"cannot be grasped by the Panda hand: {narrowest * 100:.1f} cm at its "
            f"narrowest, more than the hand's {HAND_OPENING * 100:.0f} cm opening"
        )
    return out
