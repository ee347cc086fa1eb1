"""Meshes made fit for simulation: loading, repair or rejection, hashing.

A mesh is fit when it is a closed (watertight), consistently wound triangle mesh of
positive volume with finite coordinates: then its volume, centre of mass and inertia
are well defined, and its convex decomposition is meaningful. ``repair_mesh`` makes
what people download fit (mesh_repair.py says how), and says what it did in a
``RepairReport``.
"""

from __future__ import annotations

import dataclasses as dc
import hashlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import trimesh

from w2s_drake.scenes import mesh_repair
from w2s_drake.scenes.spec import SceneSpecError

# Smallest extent (m) and volume (m^3) a simulated mesh may have.
MIN_EXTENT = 1e-3
MIN_VOLUME = 1e-8
# Formats read (trimesh reads them all; these are the ones tested).
FORMATS = (".obj", ".stl", ".ply", ".off", ".glb", ".gltf")


class MeshError(SceneSpecError):
    """A mesh cannot be made fit for simulation (unreadable, degenerate, ...)."""


@dc.dataclass
class RepairReport:
    """What repair_mesh did to a mesh."""

    # One phrase per repair that changed something, in order.
    steps: list[str] = dc.field(default_factory=list)
    # Things the user should know that were not repaired (separate parts, ...).
    warnings: list[str] = dc.field(default_factory=list)
    # Whether the surface was remeshed (not only cleaned), its grid pitch and the
    # largest distance between the original and repaired surfaces, m.
    remeshed: bool = False
    pitch: float = 0.0
    deviation: float = 0.0


def load_mesh(
    path: str | Path,
    *,
    scale: float | Sequence[float] = 1.0,
    field: str = "mesh",
    report: RepairReport | None = None,
) -> trimesh.Trimesh:
    """Loads an OBJ, STL, PLY (any format trimesh reads), scales it and repairs it.

    Args:
        path: The mesh file.
        scale: A uniform factor, or one per axis [sx, sy, sz] (units included).
        field: The spec field that names the mesh, used in error messages.
        report: Filled with what the repair did, if given.

    Raises:
        MeshError: naming ``field`` when the file is unreadable, the mesh is
            degenerate, or no repair makes it fit (the message says which and what
            to do).
    """
    path = Path(path)
    if not path.is_file():
        raise MeshError(f"{field}: mesh file {str(path)!r} does not exist")
    try:
        # No processing on load: repair_mesh merges vertices only if needed.
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as e:  # trimesh raises many types for unreadable files.
        raise MeshError(
            f"{field}: cannot read mesh {str(path)!r} ({one_line(e)}); "
            f"export it as one of {', '.join(FORMATS)}"
        ) from None
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError(f"{field}: {str(path)!r} holds no triangles")
    factors = np.broadcast_to(np.asarray(scale, dtype=float), (3,))
    loaded.vertices = np.asarray(loaded.vertices, dtype=float) * factors
    return repair_mesh(loaded, field=field, name=str(path), report=report)


def one_line(e: BaseException) -> str:
    """An exception's message on one line, at most 160 characters."""
    text = " ".join(str(e).split()) or type(e).__name__
    return text if len(text) <= 160 else text[:157] + "..."


def repair_mesh(
    mesh: trimesh.Trimesh,
    *,
    field: str = "mesh",
    name: str = "mesh",
    report: RepairReport | None = None,
) -> trimesh.Trimesh:
    """Returns a watertight, outward-wound copy of ``mesh`` or raises MeshError.

    A closed, consistently wound mesh is returned as it is (only overlapping
    shells are united); otherwise duplicate vertices are merged, zero-area,
    duplicate and internal faces dropped without opening the mesh, small holes
    filled, and what is still open remeshed into a closed solid near the surface
    (mesh_repair.py).

    Args:
        mesh: The mesh to check and repair.
        field: The spec field, for error messages.
        name: How to call the mesh in error messages (e.g. its path).
        report: Filled with what was done, if given.
    """
    report = report if report is not None else RepairReport()
    mesh = mesh.copy()
    if not np.isfinite(mesh.vertices).all():
        raise MeshError(f"{field}: {name} has non-finite vertex coordinates")
    if len(mesh.faces) < 4:
        raise MeshError(f"{field}: {name} is degenerate ({len(mesh.faces)} faces)")
    if min(mesh.extents) < MIN_EXTENT:
        raise MeshError(
            f"{field}: {name} is flat (extents {np.round(mesh.extents, 5)} m): a "
            "solid needs thickness; if the file is not in metres, give its units"
        )
    if not (mesh.is_watertight and mesh.is_winding_consistent):
        # Only repair what is broken: merging the near-duplicate vertices of a closed
        # CSG result can make it non-manifold.
        mesh = _repair_surface(mesh, report)
    if len(mesh.faces) >= 4 and mesh.is_watertight:
        trimesh.repair.fix_normals(mesh)
        mesh = mesh_repair.unite_shells(mesh, report.steps, report.warnings)
    if not (mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0):
        open_edges = len(
            trimesh.grouping.group_rows(mesh.edges_sorted, require_count=1)
        )
        why = (
            f"{open_edges} open edges"
            if open_edges
            else "edges shared by more than two faces"
            if not mesh.is_watertight
            else "inconsistent face winding"
        )
        try:
            mesh, pitch, deviation = mesh_repair.remesh_closed(mesh)
        except mesh_repair.RepairError as e:
            raise MeshError(
                f"{field}: {name} is not closed ({why}) and remeshing failed: {e}; "
                "close it in a mesh editor (e.g. Blender's 3D-Print toolbox)"
            ) from None
        report.remeshed, report.pitch, report.deviation = True, pitch, deviation
        report.steps.append(
            f"remeshed into a closed solid ({why}; {pitch * 1000:.1f} mm grid, "
            f"surface within {deviation * 1000:.1f} mm)"
        )
    if mesh.volume < MIN_VOLUME:
        raise MeshError(
            f"{field}: {name} is degenerate (volume {mesh.volume:.3g} m^3); if the "
            "file is not in metres, give its units"
        )
    return mesh


def _repair_surface(mesh: trimesh.Trimesh, report: RepairReport) -> trimesh.Trimesh:
    """The exact repairs: first the cleanup the library's meshes were always made
    with (kept where it closes the mesh, so their content hashes and decompositions
    stay), else mesh_repair's, which does not open meshes with zero-area faces."""
    simple = mesh.copy()
    simple.merge_vertices()
    simple.update_faces(simple.nondegenerate_faces())
    simple.update_faces(simple.unique_faces())
    simple.remove_unreferenced_vertices()
    if not simple.is_watertight:
        trimesh.repair.fill_holes(simple)
    if simple.is_watertight:
        if len(simple.faces) != len(mesh.faces) or len(simple.vertices) != len(
            mesh.vertices
        ):
            report.steps.append(
                f"merged vertices and dropped degenerate faces ({len(mesh.vertices)}"
                f" -> {len(simple.vertices)} vertices, {len(mesh.faces)} -> "
                f"{len(simple.faces)} faces)"
            )
        return simple
    mesh = mesh_repair.merge_and_clean(mesh, report.steps)
    if not mesh.is_watertight:
        mesh = mesh_repair.drop_internal_faces(mesh, report.steps)
    if not mesh.is_watertight:
        before = len(mesh.faces)
        trimesh.repair.fill_holes(mesh)
        if len(mesh.faces) > before and mesh.is_watertight:
            report.steps.append(
                f"filled small holes ({len(mesh.faces) - before} faces)"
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
