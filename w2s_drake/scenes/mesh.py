"""Meshes made fit for simulation: loading, watertight repair or rejection, hashing.

A mesh is fit when it is a single closed (watertight), consistently wound triangle mesh
of positive volume with finite coordinates: then its volume, centre of mass and inertia
are well defined, and its convex decomposition is meaningful.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import trimesh

from w2s_drake.scenes.spec import SceneSpecError

# Smallest extent (m) and volume (m^3) a simulated mesh may have.
MIN_EXTENT = 1e-3
MIN_VOLUME = 1e-8


class MeshError(SceneSpecError):
    """A mesh cannot be made fit for simulation (not watertight, degenerate, ...)."""


def load_mesh(
    path: str | Path, *, scale: float = 1.0, field: str = "mesh"
) -> trimesh.Trimesh:
    """Loads an OBJ (or any format trimesh reads), scales it and makes it watertight.

    Repair merges duplicate vertices, drops degenerate and duplicate faces, fills small
    holes and fixes the winding so normals point outwards.

    Args:
        path: The mesh file.
        scale: Uniform scale applied to the vertex coordinates.
        field: The spec field that names the mesh, used in error messages.

    Raises:
        MeshError: naming ``field`` when the file is unreadable, the mesh is degenerate,
            or it is still not watertight after repair.
    """
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"{field}: mesh file {str(path)!r} does not exist")
    try:
        # No processing on load: repair_mesh merges vertices only if needed.
        mesh = trimesh.load(path, force="mesh", process=False)
    except Exception as e:  # trimesh raises many types for unreadable files.
        raise MeshError(f"{field}: cannot read mesh {str(path)!r}: {e}") from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise MeshError(f"{field}: {str(path)!r} holds no triangles")
    return repair_mesh(mesh.apply_scale(scale), field=field, name=str(path))


def repair_mesh(
    mesh: trimesh.Trimesh, *, field: str = "mesh", name: str = "mesh"
) -> trimesh.Trimesh:
    """Returns a watertight, outward-wound copy of ``mesh`` or raises MeshError.

    Args:
        mesh: The mesh to check and repair.
        field: The spec field, for error messages.
        name: How to call the mesh in error messages (e.g. its path).
    """
    mesh = mesh.copy()
    if not np.isfinite(mesh.vertices).all():
        raise MeshError(f"{field}: {name} has non-finite vertex coordinates")
    if not (mesh.is_watertight and mesh.is_winding_consistent):
        # Only repair what is broken: merging the near-duplicate vertices of a closed
        # CSG result can make it non-manifold.
        mesh.merge_vertices()
        mesh.update_faces(mesh.nondegenerate_faces())
        mesh.update_faces(mesh.unique_faces())
        mesh.remove_unreferenced_vertices()
    if len(mesh.faces) < 4:
        raise MeshError(f"{field}: {name} is degenerate ({len(mesh.faces)} faces)")
    if min(mesh.extents) < MIN_EXTENT:
        raise MeshError(
            f"{field}: {name} is degenerate (flat: extents "
            f"{np.round(mesh.extents, 5)} m)"
        )
    if not mesh.is_watertight:
        trimesh.repair.fill_holes(mesh)
    if not mesh.is_watertight:
        open_edges = len(
            trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
        )
        raise MeshError(
            f"{field}: {name} is not watertight after repair ({open_edges} open "
            "edges); close its holes in a mesh editor"
        )
    trimesh.repair.fix_normals(mesh)
    if not mesh.is_winding_consistent or mesh.volume < MIN_VOLUME:
        raise MeshError(
            f"{field}: {name} is degenerate (volume {mesh.volume:.3g} m^3, "
            f"consistent winding {mesh.is_winding_consistent})"
        )
    return mesh


def mesh_hash(mesh: trimesh.Trimesh) -> str:
    """A content hash of the vertex and face arrays (independent of the file format)."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return h.hexdigest()


def write_obj(mesh: trimesh.Trimesh, path: str | Path) -> None:
    """Writes an OBJ with vertex normals (Drake's renderers shade with them)."""
    text = trimesh.exchange.obj.export_obj(
        mesh, include_normals=True, include_texture=False, digits=12
    )
    Path(path).write_text(text)
