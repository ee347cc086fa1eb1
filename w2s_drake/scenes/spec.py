"""The scene spec: a typed, YAML round-trippable description of one tabletop scene.

Poses are in the world frame W, whose origin is the robot base (panda_link0) and whose
xy-plane is the table top (the robot stands on the table). Lengths in metres, masses in
kilograms. Shapes are a tagged union (``!Box``, ``!Cylinder``, ``!Sphere``, ``!Mesh``)
so a hand-written YAML with only primitive obstacles loads::

    env_type: 1
    seed: 0
    task: grasp
    target:
      name: target
      shape: !Box {size: [0.05, 0.05, 0.12]}
      X_WO: {translation: [0.55, 0.0, 0.06]}
    obstacles:
    - name: can
      shape: !Cylinder {radius: 0.04, length: 0.15}
      X_WO: {translation: [0.5, 0.2, 0.075], rotation: !Rpy {deg: [0, 0, 30]}}
"""

import dataclasses as dc
import math
from pathlib import Path
from typing import Optional, Union

import yaml
from pydrake.common.schema import Transform
from pydrake.common.yaml import yaml_dump_typed, yaml_load

from w2s_drake.fileio import atomic_write_text, home_as_tilde

TASKS = ("grasp", "place")
ENV_TYPES = (1, 2, 3, 4, 5, 6)


class SceneSpecError(ValueError):
    """A scene spec is malformed, incomplete, or physically impossible."""


@dc.dataclass
class Box:
    """An axis-aligned box in the object frame O, centred at O."""

    size: list[float] = dc.field(default_factory=lambda: [0.05, 0.05, 0.05])  # m


@dc.dataclass
class Cylinder:
    """A cylinder along O's z axis, centred at O."""

    radius: float = 0.03  # m
    length: float = 0.1  # m


@dc.dataclass
class Sphere:
    """A sphere centred at O."""

    radius: float = 0.03  # m


# Length units a mesh file may be in, and their size in metres.
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}


@dc.dataclass
class Mesh:
    """A triangle mesh (OBJ, STL, PLY) in O. Collision uses its convex decomposition.

    ``path`` is absolute or relative to the YAML file that names it. The file's
    coordinates times the units, times ``scale``, times ``scale_xyz`` per axis (if
    given) are metres in O (``mesh_scale``).
    """

    path: str = ""
    # Uniform scale factor.
    scale: float = 1.0
    # Per-axis factors [sx, sy, sz] on top of ``scale``; empty for none.
    scale_xyz: list[float] = dc.field(default_factory=list)
    # The file's length unit: "m", "cm" or "mm".
    units: str = "m"


def mesh_scale(shape: Mesh) -> float | tuple[float, float, float]:
    """The factor from a Mesh file's coordinates to metres in O: one number when
    uniform, else one per axis."""
    factor = UNITS.get(shape.units, 1.0) * shape.scale
    if not shape.scale_xyz or len(set(shape.scale_xyz)) == 1:
        return factor * (shape.scale_xyz[0] if shape.scale_xyz else 1.0)
    return tuple(factor * float(v) for v in shape.scale_xyz)


Shape = Union[Box, Cylinder, Sphere, Mesh]


@dc.dataclass
class SceneObject:
    """One rigid object of the scene."""

    # Unique name; becomes the Drake model instance name.
    name: str = ""
    # Geometry in the object frame O.
    shape: Shape = dc.field(default_factory=Box)
    # Pose of O in the world frame.
    X_WO: Transform = dc.field(default_factory=Transform)
    # Mass in kg (ignored when fixed).
    mass: float = 0.1
    # Welded to the world (structures, the table) instead of a free body.
    fixed: bool = False
    # Visual colour, RGBA in [0, 1].
    rgba: list[float] = dc.field(default_factory=lambda: [0.6, 0.6, 0.6, 1.0])
    # Library provenance ("category/index/seed"), empty for hand-made objects.
    source: str = ""


@dc.dataclass
class Table:
    """The table: a box whose top face is the world xy-plane."""

    # Extents of the table top in x, y, and its thickness, m.
    size: list[float] = dc.field(default_factory=lambda: [1.4, 1.6, 0.05])
    # Centre of the top face in world x, y (the robot base is at the origin).
    center_xy: list[float] = dc.field(default_factory=lambda: [0.45, 0.0])


@dc.dataclass
class SceneSpec:
    """A whole scene: table, target, obstacles, structure parts, container."""

    # Environment type 1-6 (DESIGN §4); 0 marks an open demonstration scene.
    env_type: int = 1
    # The seed the scene was generated from.
    seed: int = 0
    # "grasp" or "place".
    task: str = "grasp"
    # The table the robot stands on; null for none (a scene from another tool
    # that models its own support, or free space).
    table: Optional[Table] = dc.field(default_factory=Table)  # noqa: UP045
    # The object to grasp (grasp task) or the held object (place task); null for a
    # planning-only scene (obstacles alone), which skills and oracles refuse.
    target: Optional[SceneObject] = dc.field(  # noqa: UP045
        default_factory=lambda: SceneObject(name="target", rgba=[0.2, 0.8, 0.2, 1.0])
    )
    # Free or fixed clutter.
    obstacles: list[SceneObject] = dc.field(default_factory=list)
    # Fixed structure parts (walls, shelves, cubbies).
    structure: list[SceneObject] = dc.field(default_factory=list)
    # The container for the place task.
    container: Optional[SceneObject] = None  # noqa: UP045 (pydrake yaml needs it)

    def all_objects(self) -> list[SceneObject]:
        """Target, obstacles, structure and container, in that order."""
        objects = [*self.obstacles, *self.structure]
        if self.target is not None:
            objects.insert(0, self.target)
        if self.container is not None:
            objects.append(self.container)
        return objects

    def validate(self) -> None:
        """Raises SceneSpecError naming the first bad field."""
        if self.env_type not in (0, *ENV_TYPES):
            raise SceneSpecError(
                f"env_type: {self.env_type!r} is not one of 0 (open) or {ENV_TYPES}"
            )
        if self.task not in TASKS:
            raise SceneSpecError(f"task: {self.task!r} is not one of {TASKS}")
        if self.table is not None:
            size = self.table.size
            if len(size) != 3 or not all(_positive(v) for v in size):
                raise SceneSpecError(
                    f"table.size: need 3 positive finite values, got {size}"
                )
            if len(self.table.center_xy) != 2:
                raise SceneSpecError(
                    f"table.center_xy: need 2 values, got {self.table.center_xy}"
                )
        if self.task == "place" and self.container is None:
            raise SceneSpecError("container: the place task needs a container")
        if self.task == "place" and self.target is None:
            raise SceneSpecError("target: the place task needs the held object")
        names = set()
        fields = [] if self.target is None else [("target", self.target)]
        fields += [(f"obstacles[{i}]", o) for i, o in enumerate(self.obstacles)]
        fields += [(f"structure[{i}]", o) for i, o in enumerate(self.structure)]
        if self.container is not None:
            fields.append(("container", self.container))
        for field, obj in fields:
            _validate_object(field, obj)
            if obj.name == "table":
                raise SceneSpecError(f"{field}.name: 'table' is reserved for the table")
            if obj.name in names:
                raise SceneSpecError(f"{field}.name: {obj.name!r} is used twice")
            names.add(obj.name)

    def require_target(self, purpose: str) -> SceneObject:
        """The target; SceneSpecError naming ``purpose`` when the scene has none."""
        if self.target is None:
            raise SceneSpecError(
                f"target: {purpose} needs a target object, and this scene has none "
                "(target: null, a planning-only scene)"
            )
        return self.target


def _validate_object(field: str, obj: SceneObject) -> None:
    if not obj.name or not obj.name.replace("_", "").isalnum():
        raise SceneSpecError(
            f"{field}.name: {obj.name!r} must be non-empty [A-Za-z0-9_]"
        )
    shape = obj.shape
    if isinstance(shape, Box):
        if len(shape.size) != 3 or not all(_positive(v) for v in shape.size):
            raise SceneSpecError(
                f"{field}.shape.size: need 3 positive finite values, got {shape.size}"
            )
    elif isinstance(shape, (Cylinder, Sphere)):
        dims = [shape.radius] + ([shape.length] if isinstance(shape, Cylinder) else [])
        if min(dims) <= 0 or not all(math.isfinite(d) for d in dims):
            raise SceneSpecError(
                f"{field}.shape: dimensions must be positive, got {shape}"
            )
    elif isinstance(shape, Mesh):
        if not shape.path:
            raise SceneSpecError(
                f"{field}.shape.path: a Mesh needs a path to a mesh file"
            )
        if not Path(shape.path).is_file():
            raise SceneSpecError(
                f"{field}.shape.path: mesh file {shape.path!r} does not exist"
            )
        if not _positive(shape.scale):
            raise SceneSpecError(
                f"{field}.shape.scale: must be positive and finite, got {shape.scale}"
            )
        if shape.scale_xyz and (
            len(shape.scale_xyz) != 3 or not all(_positive(v) for v in shape.scale_xyz)
        ):
            raise SceneSpecError(
                f"{field}.shape.scale_xyz: need 3 positive finite factors, got "
                f"{shape.scale_xyz}"
            )
        if shape.units not in UNITS:
            raise SceneSpecError(
                f"{field}.shape.units: {shape.units!r} is not one of {list(UNITS)}"
            )
    if not math.isfinite(obj.mass):
        raise SceneSpecError(f"{field}.mass: must be finite, got {obj.mass}")
    if not obj.fixed and not obj.mass > 0:
        raise SceneSpecError(
            f"{field}.mass: a free body needs a positive mass, got {obj.mass}"
        )
    if len(obj.rgba) != 4 or not all(0 <= v <= 1 for v in obj.rgba):
        raise SceneSpecError(f"{field}.rgba: need 4 values in [0, 1], got {obj.rgba}")
    p = obj.X_WO.translation
    try:
        finite = len(p) == 3 and all(math.isfinite(float(v)) for v in p)
    except (TypeError, ValueError):
        finite = False
    if not finite:
        raise SceneSpecError(f"{field}.X_WO.translation: need 3 finite values, got {p}")
    try:
        X_WO = obj.X_WO.GetDeterministicValue().GetAsMatrix4()
    except RuntimeError as e:  # NaN angles, or a random (non-deterministic) pose
        raise SceneSpecError(
            f"{field}.X_WO.rotation: not a finite fixed rotation ({e})"
        ) from None
    if not all(math.isfinite(v) for v in X_WO.flat):
        raise SceneSpecError(f"{field}.X_WO.rotation: not finite")


def _positive(value: float) -> bool:
    """True for a finite number > 0 (False for NaN and infinity)."""
    return math.isfinite(value) and value > 0


def scene_to_yaml(scene: SceneSpec) -> str:
    """Serialises a scene to YAML text (scene_file.scene_from_yaml reads it back).

    Every shape carries its tag (``!Box`` too: Drake's writer leaves the first type
    of a union untagged, which its reader takes as a Box, but a reader of the file
    should not have to know that), and an absent table or target is written as
    ``null``. Mesh paths under the home directory are written from ``~``.
    """
    tree = yaml_load(data=yaml_dump_typed(scene), private=True)
    # Drake's writer leaves out None; a missing table or target would read back as
    # the default one, so they are written as null (in the fields' order).
    tree = {
        f.name: tree.get(f.name)
        for f in dc.fields(SceneSpec)
        if f.name in tree or f.name in ("table", "target")
    }
    objects = [tree.get("target"), tree.get("container")]
    objects += tree.get("obstacles") or []
    objects += tree.get("structure") or []
    for obj in objects:
        if obj is not None and "_tag" not in obj["shape"]:
            obj["shape"]["_tag"] = "!Box"
        if obj is not None and obj["shape"]["_tag"] == "!Mesh":
            # Written as before they existed when unused: metres, no per-axis scale.
            if not obj["shape"].get("scale_xyz"):
                obj["shape"].pop("scale_xyz", None)
            if obj["shape"].get("units") == "m":
                obj["shape"].pop("units", None)
            # From ~ (scene_from_yaml expands it): a scene recorded in a dataset
            # names no machine's home and reads back on another, where library
            # meshes missing from the cache are rebuilt from their source.
            obj["shape"]["path"] = home_as_tilde(obj["shape"]["path"])
    return yaml.dump(
        tree, Dumper=_TaggedDumper, sort_keys=False, default_flow_style=None
    )


class _TaggedDumper(yaml.SafeDumper):
    """Writes yaml_load(private=True)'s dicts back, each "_tag" as the map's tag."""


def _represent_tagged(dumper: yaml.SafeDumper, data: dict):
    data = dict(data)
    tag = data.pop("_tag", None)
    if tag is None:
        return dumper.represent_dict(data)
    return dumper.represent_mapping(tag, data)


_TaggedDumper.add_representer(dict, _represent_tagged)


def save_scene(scene: SceneSpec, path: str | Path) -> None:
    """Writes a scene YAML atomically."""
    atomic_write_text(Path(path), scene_to_yaml(scene))
