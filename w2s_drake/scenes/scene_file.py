"""Reading scene files: YAML text or a file into a validated SceneSpec, with relative
mesh paths resolved and library meshes regenerated from their provenance (spec.py
holds the types and writing; this module sits above the object library it needs)."""

from pathlib import Path

from pydrake.common.yaml import yaml_load_typed

from w2s_drake.scenes.library import parse_source
from w2s_drake.scenes.spec import Mesh, SceneSpec, SceneSpecError


def load_scene(path: str | Path) -> SceneSpec:
    """Loads and validates a scene YAML; relative mesh paths resolve against its dir."""
    path = Path(path)
    if not path.is_file():
        raise SceneSpecError(f"scene file {str(path)!r} does not exist")
    return scene_from_yaml(path.read_text(), base_dir=path.parent)


def scene_from_yaml(text: str, *, base_dir: Path | None = None) -> SceneSpec:
    """Parses and validates scene YAML text; ``~`` in mesh paths is the home directory,
    relative ones resolve against ``base_dir``."""
    try:
        scene = yaml_load_typed(schema=SceneSpec, data=text)
    except RuntimeError as e:  # Drake's yaml reader names the bad key in its message.
        raise SceneSpecError(f"malformed scene YAML: {e}") from None
    for obj in scene.all_objects():
        if isinstance(obj.shape, Mesh):
            # "~/..." as shipped files write it; relative paths from the file's dir.
            path = Path(obj.shape.path).expanduser()
            if base_dir is not None and not path.is_absolute():
                path = (base_dir / path).resolve()
            obj.shape.path = str(path)
    restore_library_meshes(scene)
    scene.validate()
    return scene


def restore_library_meshes(scene: SceneSpec) -> None:
    """Regenerates missing library meshes from their provenance (``source``).

    A scene written on another machine names library meshes in that machine's cache;
    ``source: category/index/seed`` rebuilds the same mesh in the local cache.
    """
    for obj in scene.all_objects():
        missing = isinstance(obj.shape, Mesh) and not Path(obj.shape.path).is_file()
        if missing and obj.source.count("/") == 2:
            obj.shape.path = str(parse_source(obj.source).obj_path())
