"""Repairs for meshes as people download them (STL soups, internal faces, holes,
several shells), each step saying what it did.

``repair_steps`` (used by mesh.repair_mesh) tries the exact repairs first, which keep
the surface as it is:

1. merge duplicate vertices (STL files share none);
2. split the face across each zero-area face's long edge at its middle vertex (a
   T-junction closed by a sliver), so dropping the sliver does not open the mesh;
   then drop faces whose corners coincide, and duplicate faces;
3. drop internal faces (walls inside the solid, whose edges three faces share): a
   face is internal when the rest of the surface winds around its centre once, as
   around any point inside (a face on the outside sees half a turn);
4. fill holes of three or four edges;
5. several closed shells that overlap (a model built of parts) are united
   (manifold3d); parts under 1 % of the volume are dropped, and separate parts left
   are reported.

What is still open after them (real holes: a can without a lid, an open handle) is
remeshed (``remesh_closed``): the surface is thickened by ``REMESH_PITCH_FRACTION`` of
its largest extent into a closed solid, the inside of its closed parts filled, and the
level set of that field extracted with manifold3d (a closed manifold by construction);
the closed parts grow by about one pitch, open surfaces become walls about two
pitches thick (thinner ones pinch, which is not a closed manifold). The largest
distance between the original and the repaired surfaces is measured (both ways, on
surface samples) and must be within ``REMESH_TOLERANCE`` of the largest extent.
"""

import math

import manifold3d
import numpy as np
import trimesh
from scipy import ndimage
from scipy.spatial import cKDTree

# Remeshing: grid pitch as a fraction of the largest extent, and the largest accepted
# distance between the original and remeshed surfaces (fraction of that extent).
REMESH_PITCH_FRACTION = 1 / 64
REMESH_TOLERANCE = 0.03
# Parts below this fraction of the whole volume are debris, dropped.
DEBRIS_FRACTION = 0.01


class RepairError(ValueError):
    """A repair step could not make the mesh usable; the message says why."""


def merge_and_clean(mesh: trimesh.Trimesh, steps: list[str]) -> trimesh.Trimesh:
    """Steps 1-2: merged vertices, T-junctions split, collapsed and duplicate faces
    dropped. Appends what it changed to ``steps``."""
    before = len(mesh.vertices)
    mesh.merge_vertices()
    if len(mesh.vertices) < before:
        steps.append(f"merged {before - len(mesh.vertices)} duplicate vertices")
    split = _split_t_junctions(mesh)
    if split:
        steps.append(f"split {split} faces at zero-area slivers (T-junctions)")
    faces = mesh.faces
    collapsed = (
        (faces[:, 0] == faces[:, 1])
        | (faces[:, 1] == faces[:, 2])
        | (faces[:, 0] == faces[:, 2])
    )
    area_floor = 1e-12 * float(np.max(mesh.extents)) ** 2
    zero = collapsed | (mesh.area_faces <= area_floor)
    if zero.any():
        mesh.update_faces(~zero)
        steps.append(f"dropped {int(zero.sum())} zero-area faces")
    unique = mesh.unique_faces()
    if len(unique) < len(mesh.faces):
        steps.append(f"dropped {len(mesh.faces) - len(unique)} duplicate faces")
        mesh.update_faces(unique)
    mesh.remove_unreferenced_vertices()
    return mesh


def _split_t_junctions(mesh: trimesh.Trimesh) -> int:
    """Splits, for each zero-area face with three distinct corners, the neighbour
    across its longest edge at the face's middle corner; drops the zero-area face.
    Returns how many faces were split. Rounds until none is left (or no progress)."""
    vertices = mesh.vertices
    faces = [list(f) for f in mesh.faces]
    scale = float(np.max(mesh.extents)) or 1.0
    total = 0
    for _ in range(16):
        arr = np.asarray(faces, dtype=np.int64)
        tri = vertices[arr]
        area = np.linalg.norm(
            np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1
        )
        distinct = (
            (arr[:, 0] != arr[:, 1])
            & (arr[:, 1] != arr[:, 2])
            & (arr[:, 0] != arr[:, 2])
        )
        slivers = np.flatnonzero(distinct & (area <= 1e-10 * scale**2))
        if len(slivers) == 0:
            break
        edge_faces: dict[tuple[int, int], list[int]] = {}
        for i, f in enumerate(faces):
            for k in range(3):
                key = tuple(sorted((f[k], f[(k + 1) % 3])))
                edge_faces.setdefault(key, []).append(i)
        touched: set[int] = set()
        drop: set[int] = set()
        for s in slivers:
            if s in touched:
                continue
            f = faces[s]
            lengths = [
                np.linalg.norm(vertices[f[k]] - vertices[f[(k + 1) % 3]])
                for k in range(3)
            ]
            k = int(np.argmax(lengths))
            p, q, m = f[k], f[(k + 1) % 3], f[(k + 2) % 3]
            others = [
                j
                for j in edge_faces[tuple(sorted((p, q)))]
                if j != s and j not in touched and j not in drop
            ]
            if not others:
                continue
            j = others[0]
            g = faces[j]
            # g's edge (x, y) in its own order is the sliver's (p, q); r is opposite.
            for e in range(3):
                x, y, r = g[e], g[(e + 1) % 3], g[(e + 2) % 3]
                if {x, y} == {p, q}:
                    break
            faces[j] = [x, m, r]
            faces.append([m, y, r])
            touched |= {s, j, len(faces) - 1}
            drop.add(int(s))
            total += 1
        if not drop:
            break
        faces = [f for i, f in enumerate(faces) if i not in drop]
    if total:
        mesh.faces = np.asarray(faces, dtype=np.int64)
    return total


def drop_internal_faces(mesh: trimesh.Trimesh, steps: list[str]) -> trimesh.Trimesh:
    """Step 3: drops faces on an edge shared by more than two faces whose centre the
    rest of the surface winds around once (inside the solid); needs consistently
    wound faces, as exporters write them."""
    edges = mesh.edges_sorted
    groups = trimesh.grouping.group_rows(edges, require_count=None)
    counts = np.zeros(len(edges), dtype=int)
    for g in groups:
        counts[g] = len(g)
    shared = counts.reshape(-1, 3).max(axis=1) > 2
    if not shared.any():
        return mesh
    candidates = np.flatnonzero(shared)
    w = winding_numbers(mesh, mesh.triangles_center[candidates])
    internal = candidates[np.abs(w) > 0.8]
    if len(internal):
        keep = np.ones(len(mesh.faces), dtype=bool)
        keep[internal] = False
        mesh.update_faces(keep)
        mesh.remove_unreferenced_vertices()
        steps.append(f"dropped {len(internal)} internal faces")
    return mesh


def winding_numbers(mesh: trimesh.Trimesh, points: np.ndarray) -> np.ndarray:
    """The generalised winding number of the mesh's faces around each point (1
    inside a closed, outward-wound surface, 0 outside, 1/2 on it)."""
    tri = mesh.triangles
    out = np.zeros(len(points))
    for start in range(0, len(points), 256):
        p = points[start : start + 256]
        a, b, c = (tri[None, :, k] - p[:, None] for k in range(3))
        la, lb, lc = (np.linalg.norm(v, axis=2) for v in (a, b, c))
        det = np.einsum("ijk,ijk->ij", a, np.cross(b, c))
        dot = lambda u, v: np.einsum("ijk,ijk->ij", u, v)  # noqa: E731
        den = la * lb * lc + dot(a, b) * lc + dot(b, c) * la + dot(c, a) * lb
        # A point on a face's plane (its own face, coplanar ones) gets nothing from
        # it: the principal value on the surface.
        coplanar = np.abs(det) <= 1e-12 * (la * lb * lc + 1e-300)
        angle = np.where(coplanar, 0.0, np.arctan2(det, den))
        out[start : start + 256] = angle.sum(axis=1) / (2 * np.pi)
    return out


def unite_shells(mesh: trimesh.Trimesh, steps: list[str], warnings: list[str]):
    """Step 5: closed shells that overlap united, debris dropped; separate parts left
    are reported in ``warnings``. Returns the mesh, unchanged unless shells overlap
    (or a part is debris), so closed library meshes keep their bytes."""
    shells = mesh.split(only_watertight=False)
    if len(shells) <= 1 or not all(s.is_watertight for s in shells):
        return mesh
    # Inward-wound shells are cavities (a void inside a solid), not parts.
    solids = [s for s in shells if s.volume > 0]
    total = sum(s.volume for s in solids)
    try:
        union = manifold3d.Manifold.batch_boolean(
            [_to_manifold(s) for s in solids], manifold3d.OpType.Add
        )
    except RepairError:
        return mesh
    overlapping = union.volume() < (1 - 1e-3) * total
    parts = [_from_manifold(p) for p in union.decompose()] if overlapping else solids
    total = sum(p.volume for p in parts)
    kept = [p for p in parts if p.volume >= DEBRIS_FRACTION * total]
    if len(kept) > 1:
        warnings.append(
            f"{len(kept)} separate parts that do not touch: simulated as one rigid "
            "body (grasps may land on any part); split the file if they are "
            "different objects"
        )
    if not overlapping and len(kept) == len(parts):
        return mesh
    if overlapping:
        steps.append(
            f"united {len(solids)} overlapping shells into {len(parts)} part(s)"
        )
    if len(kept) < len(parts):
        steps.append(
            f"dropped {len(parts) - len(kept)} parts under {DEBRIS_FRACTION:.0%} "
            "of the volume"
        )
    cavities = [] if overlapping else [s for s in shells if s.volume <= 0]
    return trimesh.util.concatenate(kept + cavities)


def _to_manifold(mesh: trimesh.Trimesh) -> "manifold3d.Manifold":
    m = manifold3d.Manifold(
        manifold3d.Mesh(
            vert_properties=np.asarray(mesh.vertices, dtype=np.float32),
            tri_verts=np.asarray(mesh.faces, dtype=np.uint32),
        )
    )
    if m.status() != manifold3d.Error.NoError:
        raise RepairError(f"manifold3d refused a shell ({m.status().name})")
    return m


def _from_manifold(m: "manifold3d.Manifold") -> trimesh.Trimesh:
    out = m.to_mesh()
    return trimesh.Trimesh(
        np.asarray(out.vert_properties[:, :3], dtype=np.float64),
        np.asarray(out.tri_verts, dtype=np.int64),
    )


def remesh_closed(mesh: trimesh.Trimesh) -> tuple[trimesh.Trimesh, float, float]:
    """A closed manifold mesh near ``mesh``'s surface (see the module docstring).

    Returns:
        (mesh, pitch, deviation): the remeshed mesh, the grid pitch (m) and the
        largest distance between the two surfaces (m).

    Raises:
        RepairError: the result is empty or farther than REMESH_TOLERANCE.
    """
    extent = float(np.max(mesh.extents))
    h = extent * REMESH_PITCH_FRACTION
    lo = mesh.bounds[0] - 3 * h
    shape = np.ceil((mesh.bounds[1] + 3 * h - lo) / h).astype(int) + 1
    axes = [lo[k] + h * np.arange(shape[k]) for k in range(3)]
    nodes = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
    samples = _surface_samples(mesh, h / 4)
    # Far nodes only need "far": a bounded query is much faster.
    d = cKDTree(samples).query(nodes, distance_upper_bound=3 * h)[0]
    d = np.minimum(d, 3 * h).reshape(shape)
    # Nodes within 0.6 pitch of the surface form a band that no grid path crosses;
    # what it encloses is inside.
    band = d < 0.6 * h
    inside = ndimage.binary_fill_holes(band) & ~band
    thickness = h
    field = np.where(inside, d + thickness, thickness - d)
    solid = manifold3d.Manifold.level_set(
        _trilinear(field, lo, h),
        [*lo, *(lo + h * (shape - 1))],
        h,
        0.0,
    )
    if solid.is_empty():
        raise RepairError("remeshing gave an empty solid")
    solid = solid.simplify(h / 8)
    out = _from_manifold(solid)
    parts = out.split(only_watertight=False)
    total = sum(abs(p.volume) for p in parts)
    kept = [p for p in parts if abs(p.volume) >= DEBRIS_FRACTION * total]
    if len(kept) < len(parts):
        out = trimesh.util.concatenate(kept)
    trimesh.repair.fix_normals(out)
    deviation = surface_deviation(mesh, out, h / 4)
    if deviation > REMESH_TOLERANCE * extent:
        raise RepairError(
            f"remeshing moved the surface by {deviation * 1000:.1f} mm, more than "
            f"{REMESH_TOLERANCE:.0%} of its {extent * 1000:.0f} mm extent"
        )
    return out, h, deviation


def surface_deviation(a: trimesh.Trimesh, b: trimesh.Trimesh, spacing: float) -> float:
    """The largest distance from a sample of either surface to the other's samples
    (a symmetric Hausdorff distance, up to the sample spacing), m."""
    sa, sb = _surface_samples(a, spacing), _surface_samples(b, spacing)
    return float(max(cKDTree(sb).query(sa)[0].max(), cKDTree(sa).query(sb)[0].max()))


def _surface_samples(mesh: trimesh.Trimesh, spacing: float) -> np.ndarray:
    """Points on the surface about ``spacing`` apart (deterministic), vertices too."""
    count = int(np.clip(mesh.area / spacing**2, 2000, 200_000))
    points, _ = trimesh.sample.sample_surface(mesh, count, seed=0)
    return np.vstack([points, mesh.vertices])


def _trilinear(grid: np.ndarray, lo: np.ndarray, h: float):
    """f(x, y, z): the grid's values interpolated trilinearly (manifold3d calls it
    point by point, so it is plain Python on nested lists). Points must lie in the
    grid's box; the last layer of nodes is repeated so the top face needs no
    clamping."""
    g = np.pad(grid, ((0, 1), (0, 1), (0, 1)), mode="edge").tolist()
    x0, y0, z0 = (float(v) for v in lo)
    inv = 1.0 / h
    floor = math.floor

    def f(x: float, y: float, z: float) -> float:
        u, v, w = (x - x0) * inv, (y - y0) * inv, (z - z0) * inv
        i, j, k = floor(u), floor(v), floor(w)
        a, b, c = u - i, v - j, w - k
        g0, g1 = g[i], g[i + 1]
        r00, r01, r10, r11 = g0[j], g0[j + 1], g1[j], g1[j + 1]
        c00 = r00[k] + (r10[k] - r00[k]) * a
        c01 = r00[k + 1] + (r10[k + 1] - r00[k + 1]) * a
        c10 = r01[k] + (r11[k] - r01[k]) * a
        c11 = r01[k + 1] + (r11[k + 1] - r01[k + 1]) * a
        c0 = c00 + (c10 - c00) * b
        return c0 + (c01 + (c11 - c01) * b - c0) * c

    return f
