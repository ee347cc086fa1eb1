"""The object library: deterministic instances of the procedural categories, split.

Stands in for the seed's ShapeNet objects (40 graspable categories, containers such as
bowls, pans, bins and baskets), which cannot be downloaded here. An instance is fixed
by (category, index, seed): the same triple always gives the same mesh. Splits are by
instance index, the same for every category and seed: ``index % 10`` in 0-6 is
"train", 7 is "val", 8-9 are "test", so test objects are never seen in training.

Instance meshes are written once as OBJ files under ``<cache>/library/`` (the cache
of decomposition.py) and referenced from scene specs by absolute path;
``SceneObject.source`` records ``category/index/seed`` so the file can be
regenerated anywhere.
"""

from __future__ import annotations

import dataclasses as dc
import zlib
from pathlib import Path

import numpy as np
import trimesh
from pydrake.common.schema import Transform

from w2s_drake.fileio import atomic_write
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig, PreparedMesh
from w2s_drake.scenes.mesh import repair_mesh, write_obj
from w2s_drake.scenes.object_categories import CONTAINERS, GRASPABLE

SPLITS = ("train", "val", "test")
KINDS = ("graspable", "container")
# Bump when a category's geometry changes, so cached OBJ files are not reused.
LIBRARY_VERSION = 1
# Density of library objects, kg/m^3 (hollow plastic or wood), and mass bounds, kg.
DENSITY = 400.0
MASS_RANGE = (0.05, 0.8)
# Instances per category the generator draws from (7 train, 1 val, 2 test), so a
# finite library can be decomposed once (``w2s scene --prepare-library``).
INSTANCES_PER_CATEGORY = 10
# Widest a graspable object may be across its narrowest horizontal width, m (the Panda
# opens 0.08 m). Larger instances are scaled down to it.
MAX_GRASP_WIDTH = 0.07
# Categories grasped by a thin part (a handle, a tube, an arm): exempt from the above;
# their thinnest extent is below MAX_GRASP_WIDTH by construction.
PART_GRASPABLE = frozenset(
    {"torus", "cross", "l_profile", "t_profile", "u_profile", "hammer", "mallet"}
    | {"handle_bar", "dumbbell", "screwdriver"}
)


@dc.dataclass(frozen=True)
class LibraryObject:
    """One instance of a library category."""

    category: str
    index: int
    seed: int = 0

    def __post_init__(self):
        if self.category not in GRASPABLE and self.category not in CONTAINERS:
            known = sorted(GRASPABLE) + sorted(CONTAINERS)
            raise sp.SceneSpecError(
                f"category: {self.category!r} is not a library category; known: {known}"
            )
        if self.index < 0:
            raise sp.SceneSpecError(f"index: must be >= 0, got {self.index}")

    @property
    def kind(self) -> str:
        """ "graspable" or "container"."""
        return "graspable" if self.category in GRASPABLE else "container"

    @property
    def split(self) -> str:
        """The split this instance belongs to (see the module docstring)."""
        return split_of(self.index)

    @property
    def source(self) -> str:
        """Provenance for SceneObject.source: ``category/index/seed``."""
        return f"{self.category}/{self.index}/{self.seed}"

    def mesh(self) -> trimesh.Trimesh:
        """The watertight mesh, its bounding box centred on the object frame O, m."""
        # One stream per instance, so instances do not depend on each other.
        crc = zlib.crc32(self.category.encode())
        rng = np.random.default_rng([self.seed, crc, self.index])
        make = GRASPABLE.get(self.category) or CONTAINERS[self.category]
        mesh = repair_mesh(make(rng), field=f"library {self.source}", name=self.source)
        mesh.apply_translation(-mesh.bounds.mean(axis=0))
        if self.kind == "graspable" and self.category not in PART_GRASPABLE:
            width = min_horizontal_width(mesh)
            if width > MAX_GRASP_WIDTH:
                mesh.apply_scale(MAX_GRASP_WIDTH / width)
        return mesh

    def mass(self, mesh: trimesh.Trimesh | None = None) -> float:
        """Mass from the volume at DENSITY, clamped to MASS_RANGE, kg."""
        volume = (mesh if mesh is not None else self.mesh()).volume
        return float(np.clip(DENSITY * volume, *MASS_RANGE))

    def obj_path(self, config: DecompositionConfig | None = None) -> Path:
        """The instance's OBJ file in the cache, written on first use."""
        config = config or DecompositionConfig()
        name = f"v{LIBRARY_VERSION}_{self.category}_{self.index}_{self.seed}.obj"
        path = config.cache_root() / "library" / name
        if not path.is_file():
            mesh = self.mesh()
            atomic_write(path, lambda tmp: write_obj(mesh, tmp))
        return path

    def scene_object(
        self,
        *,
        name: str,
        X_WO: Transform | None = None,
        rgba: list[float] | None = None,
        config: DecompositionConfig | None = None,
    ) -> sp.SceneObject:
        """A SceneObject for this instance (a Mesh shape at its cached OBJ)."""
        mesh = trimesh.load(self.obj_path(config), force="mesh")
        return sp.SceneObject(
            name=name,
            shape=sp.Mesh(path=str(self.obj_path(config))),
            X_WO=X_WO or Transform(),
            mass=self.mass(mesh),
            rgba=list(rgba or [0.6, 0.6, 0.6, 1.0]),
            source=self.source,
        )


def horizontal_widths(points: np.ndarray, steps: int = 90) -> tuple[float, float]:
    """The narrowest and widest widths of the points' xy-projection over directions, m.

    Args:
        points: (N, 3) points, e.g. mesh vertices.
        steps: How many directions in [0, pi) to try.
    """
    angles = np.linspace(0.0, np.pi, steps, endpoint=False)
    directions = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    projected = np.asarray(points)[:, :2] @ directions.T
    widths = projected.max(axis=0) - projected.min(axis=0)
    return float(widths.min()), float(widths.max())


def min_horizontal_width(mesh: trimesh.Trimesh) -> float:
    """The narrowest width of the mesh's xy-projection over directions, m."""
    return horizontal_widths(mesh.vertices)[0]


def split_of(index: int) -> str:
    """ "train" for index % 10 in 0-6, "val" for 7, "test" for 8-9."""
    r = index % 10
    return "train" if r < 7 else ("val" if r == 7 else "test")


def categories(kind: str) -> list[str]:
    """The category names of one kind, sorted."""
    if kind not in KINDS:
        raise sp.SceneSpecError(f"kind: {kind!r} is not one of {KINDS}")
    return sorted(GRASPABLE if kind == "graspable" else CONTAINERS)


def sample_object(
    rng: np.random.Generator,
    *,
    kind: str,
    split: str = "train",
    seed: int = 0,
    max_index: int = INSTANCES_PER_CATEGORY,
    only: list[str] | None = None,
) -> LibraryObject:
    """A random instance of ``kind`` in ``split``: uniform category, then index.

    Indices are drawn below ``max_index`` (a multiple of 10).

    Args:
        rng: The random source.
        kind: "graspable" or "container".
        split: "train", "val" or "test".
        seed: The library seed of the instance.
        max_index: Indices are drawn below this.
        only: Restrict to these categories (those of other kinds are ignored).
    """
    if split not in SPLITS:
        raise sp.SceneSpecError(f"split: {split!r} is not one of {SPLITS}")
    names = categories(kind)
    if only:
        unknown = sorted(set(only) - set(GRASPABLE) - set(CONTAINERS))
        if unknown:
            raise sp.SceneSpecError(f"categories: unknown {unknown}")
        names = [n for n in names if n in only] or names
    category = names[int(rng.integers(len(names)))]
    allowed = {"train": range(7), "val": range(7, 8), "test": range(8, 10)}[split]
    decade = int(rng.integers(max(1, max_index // 10)))
    index = 10 * decade + int(rng.choice(list(allowed)))
    return LibraryObject(category=category, index=index, seed=seed)


def instances(kind: str, split: str, count: int, seed: int = 0) -> list[LibraryObject]:
    """``count`` instances of ``kind`` in ``split``, cycling through the categories.

    Deterministic: the same arguments always give the same list, and a longer list
    starts with the shorter one.
    """
    if split not in SPLITS:
        raise sp.SceneSpecError(f"split: {split!r} is not one of {SPLITS}")
    names = categories(kind)
    indices = [
        i for i in range(10 * (count // len(names) + 1) + 10) if split_of(i) == split
    ]
    out = []
    for k in range(count):
        round_, c = divmod(k, len(names))
        out.append(LibraryObject(names[c], indices[round_], seed))
    return out


def parse_source(source: str) -> LibraryObject:
    """The LibraryObject of a ``category/index/seed`` provenance string."""
    try:
        category, index, seed = source.split("/")
        return LibraryObject(category, int(index), int(seed))
    except ValueError:
        raise sp.SceneSpecError(
            f"source: {source!r} is not 'category/index/seed'"
        ) from None


def prepare_library(
    *,
    split: str = "train",
    kinds: tuple[str, ...] = KINDS,
    config: DecompositionConfig | None = None,
    seed: int = 0,
    only: list[str] | None = None,
) -> dict[str, PreparedMesh]:
    """Writes and decomposes every instance the generator may draw from ``split``.

    An instance coacd crashes on gets a fallback decomposition (decomposition.py:
    FALLBACKS, else its convex hull), which its PreparedMesh.fallback names.

    Args:
        split: "train", "val" or "test".
        kinds: Which kinds to prepare.
        config: coacd parameters and cache.
        seed: The library seed.
        only: Restrict to these categories.

    Returns:
        The prepared meshes by instance source (``category/index/seed``).
    """
    from tqdm import tqdm

    from w2s_drake.scenes.decomposition import prepare_mesh_file

    if split not in SPLITS:
        raise sp.SceneSpecError(f"split: {split!r} is not one of {SPLITS}")
    todo = [
        LibraryObject(category, index, seed)
        for kind in kinds
        for category in categories(kind)
        if not only or category in only
        for index in range(INSTANCES_PER_CATEGORY)
        if split_of(index) == split
    ]
    prepared = {}
    for obj in tqdm(todo, desc=f"library {split}", unit="mesh"):
        prepared[obj.source] = prepare_mesh_file(
            obj.obj_path(config), config=config, field=obj.source
        )
    return prepared
