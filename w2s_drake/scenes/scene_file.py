"""Reading scene files: YAML text or a file into a validated SceneSpec, with relative
mesh paths resolved and library meshes regenerated from their provenance (spec.py
holds the types and writing; this module sits above the object library it needs)."""

from pathlib import Path

from w2s_drake.fileio import load_yaml_typed
from w2s_drake.scenes.library import parse_source
from w2s_drake.scenes.spec import Mesh, SceneSpec, SceneSpecError


def load_scene(path: str | Path) -> SceneSpec:
    """Loads and validates a scene YAML; relative mesh paths resolve against its dir."""
    path = Path(path)
    if not path.is_file():
        raise SceneSpecError(f"scene file {str(path)!r} does not exist")
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as e:
        raise SceneSpecError(f"scene file {str(path)!r}: cannot read ({e})") from None
    return scene_from_yaml(text, base_dir=path.parent, source=str(path))


def scene_from_yaml(
    text: str, *, base_dir: Path | None = None, source: str = ""
) -> SceneSpec:
    """Parses and validates scene YAML text; ``~`` in mesh paths is the home directory,
    relative ones resolve against ``base_dir``.

    Raises:
        SceneSpecError: one line, starting with ``source`` (the file) if given,
            naming the field (or the YAML line) that is wrong.
    """
    where = source or "scene YAML"
    try:
        scene = load_yaml_typed(SceneSpec, text=text, where=where)
    except ValueError as e:  # names the bad key, the field or the line
        raise SceneSpecError(str(e)) from None
    for obj in scene.all_objects():
        if isinstance(obj.shape, Mesh):
            # "~/..." as shipped files write it; relative paths from the file's dir.
            path = Path(obj.shape.path).expanduser()
            if base_dir is not None and not path.is_absolute():
                path = (base_dir / path).resolve()
            obj.shape.path = str(path)
    restore_library_meshes(scene)
    try:
        scene.validate()
        _check_placed(scene)
    except SceneSpecError as e:
        raise SceneSpecError(f"{source}: {e}" if source else str(e)) from None
    return scene


def _check_placed(scene: SceneSpec) -> None:
    """Raises SceneSpecError for a free object at [0, 0, 0], the robot base: the
    pose a file gets when it leaves out X_WO (or the whole target)."""
    fields = [] if scene.target is None else [("target", scene.target)]
    fields += [(f"obstacles[{i}]", o) for i, o in enumerate(scene.obstacles)]
    if scene.container is not None:
        fields.append(("container", scene.container))
    for field, obj in fields:
        if not obj.fixed and all(float(v) == 0 for v in obj.X_WO.translation):
            raise SceneSpecError(
                f"{field}.X_WO: missing (its translation is the robot base, [0, 0, 0])"
            )


def restore_library_meshes(scene: SceneSpec) -> None:
    """Regenerates missing library meshes from their provenance (``source``).

    A scene written on another machine names library meshes in that machine's cache;
    ``source: category/index/seed`` rebuilds the same mesh in the local cache.
    """
    for obj in scene.all_objects():
        missing = isinstance(obj.shape, Mesh) and not Path(obj.shape.path).is_file()
        if missing and obj.source.count("/") == 2:
            obj.shape.path = str(parse_source(obj.source).obj_path())
