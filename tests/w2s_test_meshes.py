"""Small meshes that tests in more than one folder use, written as OBJ files."""

from pathlib import Path

import trimesh


def write_tray_obj(path: Path) -> str:
    """A user's open-top container (0.2 x 0.16 x 0.05 m, walls 7 mm, floor 8 mm) as
    an OBJ file at ``path``; returns the path."""
    outer = trimesh.creation.box([0.2, 0.16, 0.05])
    inner = trimesh.creation.box([0.186, 0.146, 0.05])
    inner.apply_translation([0.0, 0.0, 0.008])
    outer.difference(inner).export(path)
    return str(path)
