"""Small meshes as people download them, made in the tests (issue 18): STL triangle
soups with zero-area faces, a box with an internal face, an open cup, several shells,
millimetres, a flat object. Each function writes a file and returns its path."""

from pathlib import Path

import numpy as np
import trimesh


def soup(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """The mesh as an STL holds it: every face with its own three vertices."""
    return trimesh.Trimesh(
        mesh.vertices[mesh.faces].reshape(-1, 3),
        np.arange(3 * len(mesh.faces)).reshape(-1, 3),
        process=False,
    )


def with_slivers(mesh: trimesh.Trimesh, count: int) -> trimesh.Trimesh:
    """A closed mesh with ``count`` T-junctions closed by zero-area faces, as some
    exporters write them: one face beside an edge is split at the edge's midpoint and
    a collinear sliver (a, m, c) closes the crack."""
    vertices = [v for v in mesh.vertices]
    faces = [tuple(f) for f in mesh.faces]
    done = set()
    for i in range(len(mesh.faces)):
        if len(done) >= count:
            break
        a, b, c = faces[i]
        if {a, b, c} & done:
            continue
        # Split face (a, b, c) on its edge (a, b) at m.
        m = len(vertices)
        vertices.append((mesh.vertices[a] + mesh.vertices[b]) / 2)
        faces[i] = (a, m, c)
        faces.append((m, b, c))
        faces.append((b, m, a))  # the sliver: zero area, closes the crack
        done |= {a, b, c}
    return trimesh.Trimesh(np.array(vertices), np.array(faces), process=False)


def capped_tube_stl(folder: Path, radius=0.03, height=0.1, slivers=4) -> Path:
    """A closed cylinder (a capped tube) as an STL soup with zero-area faces."""
    tube = trimesh.creation.cylinder(radius=radius, height=height, sections=32)
    path = Path(folder) / "capped_tube.stl"
    soup(with_slivers(tube, slivers)).export(path)
    return path


def box_with_internal_face(folder: Path, size=(0.08, 0.04, 0.05)) -> Path:
    """Two boxes side by side sharing their middle face, kept once: a wall inside the
    solid whose edges each belong to three faces (an STL soup)."""
    sx, sy, sz = np.asarray(size) / 2
    xs, ys, zs = (-sx, 0.0, sx), (-sy, sy), (-sz, sz)
    index = {}
    vertices = []
    for x in xs:
        for y in ys:
            for z in zs:
                index[(x, y, z)] = len(vertices)
                vertices.append((x, y, z))
    left = trimesh.creation.box(bounds=[(-sx, -sy, -sz), (0.0, sy, sz)])
    right = trimesh.creation.box(bounds=[(0.0, -sy, -sz), (sx, sy, sz)])
    faces = []
    for half in (left, right):
        for face in half.faces:
            corners = [tuple(np.round(half.vertices[v], 9)) for v in face]
            faces.append([index[_key(p, index)] for p in corners])
    # The two copies of the middle wall (x = 0): keep one.
    wall = [f for f in faces if all(abs(vertices[v][0]) < 1e-12 for v in f)]
    for f in wall[2:]:
        faces.remove(f)
    mesh = trimesh.Trimesh(np.array(vertices), np.array(faces), process=False)
    path = Path(folder) / "box_internal_face.stl"
    soup(mesh).export(path)
    return path


def _key(p, index):
    for k in index:
        if np.allclose(k, p, atol=1e-9):
            return k
    raise KeyError(p)


def open_cup_obj(folder: Path, radius=0.033, height=0.1) -> Path:
    """A can without a lid: one open surface, no wall thickness (an OBJ)."""
    can = trimesh.creation.cylinder(radius=radius, height=height, sections=32)
    top = can.triangles_center[:, 2] > height / 2 - 1e-9
    mesh = trimesh.Trimesh(can.vertices, can.faces[~top], process=True)
    path = Path(folder) / "open_cup.obj"
    mesh.export(path)
    return path


def multi_shell_obj(folder: Path, shells=5) -> Path:
    """A bar made of ``shells`` overlapping closed boxes (a model built of parts)."""
    parts = []
    for i in range(shells):
        part = trimesh.creation.box([0.03, 0.03, 0.03])
        part.apply_translation([0.02 * i, 0.0, 0.0])
        parts.append(part)
    mesh = trimesh.util.concatenate(parts)
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    path = Path(folder) / "multi_shell.obj"
    mesh.export(path)
    return path


def millimetre_box_obj(folder: Path, size_mm=(50.0, 30.0, 80.0)) -> Path:
    """A box in millimetres (50 x 30 x 80 mm, written as 50 x 30 x 80)."""
    path = Path(folder) / "box_mm.obj"
    trimesh.creation.box(size_mm).export(path)
    return path


def flat_object_obj(folder: Path, size=(0.09, 0.05, 0.025), upright=False) -> Path:
    """A low, flat box (2.5 cm high), or the same box as the file stands it on its
    narrow end (``upright``), so that it tips over unless re-posed."""
    box = trimesh.creation.box(size)
    if upright:
        box.apply_transform(
            trimesh.transformations.rotation_matrix(np.pi / 2, [0, 1, 0])
        )
        box.apply_transform(
            trimesh.transformations.rotation_matrix(np.deg2rad(20), [1, 0, 0])
        )
    path = Path(folder) / ("tilted_flat.obj" if upright else "flat.obj")
    box.export(path)
    return path


def write_tray_obj(path: Path) -> str:
    """A user's open-top container (0.2 x 0.16 x 0.05 m, walls 7 mm, floor 8 mm) as
    an OBJ file at ``path``; returns the path."""
    outer = trimesh.creation.box([0.2, 0.16, 0.05])
    inner = trimesh.creation.box([0.186, 0.146, 0.05])
    inner.apply_translation([0.0, 0.0, 0.008])
    outer.difference(inner).export(path)
    return str(path)
