"""Procedural object categories: graspable objects and containers.

Each category is a function of a numpy Generator returning a watertight trimesh in
metres, "up" along the object's z axis (it rests stably upright). library.py centres,
repairs, names, splits and caches the instances. Graspable objects have at least one
width <= 0.07 m (the Panda opens 0.08 m); containers are open-topped, 0.1-0.3 m wide.
"""

from __future__ import annotations

from collections.abc import Callable

import manifold3d
import numpy as np
import trimesh
from trimesh.creation import box, capsule, cone, cylinder, icosphere, revolve, torus
from trimesh.transformations import rotation_matrix

Generator = np.random.Generator


# ---- building blocks ---------------------------------------------------------------


def _at(mesh: trimesh.Trimesh, x=0.0, y=0.0, z=0.0) -> trimesh.Trimesh:
    return mesh.apply_translation([x, y, z])


def _turn(mesh: trimesh.Trimesh, angle: float, axis) -> trimesh.Trimesh:
    return mesh.apply_transform(rotation_matrix(angle, axis))


def _prism(points_xy, height: float) -> trimesh.Trimesh:
    """A polygon in xy extruded along z (centred), via manifold3d."""
    solid = manifold3d.CrossSection([[tuple(p) for p in points_xy]]).extrude(height)
    out = solid.to_mesh()
    mesh = trimesh.Trimesh(out.vert_properties[:, :3], out.tri_verts)
    return _at(mesh, z=-height / 2)


def _ngon(n: int, radius: float, phase: float = 0.0) -> np.ndarray:
    a = phase + 2 * np.pi * np.arange(n) / n
    return radius * np.stack([np.cos(a), np.sin(a)], axis=1)


def _star(n: int, r_out: float, r_in: float) -> np.ndarray:
    a = np.pi * np.arange(2 * n) / n
    r = np.where(np.arange(2 * n) % 2 == 0, r_out, r_in)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def _lathe(profile_rz, sections: int = 32) -> trimesh.Trimesh:
    """Revolves a (radius, z) profile that starts and ends on the axis about z."""
    return revolve(np.asarray(profile_rz, dtype=float), sections=sections)


def _union(*meshes: trimesh.Trimesh) -> trimesh.Trimesh:
    return trimesh.boolean.union(list(meshes), engine="manifold")


def _minus(a: trimesh.Trimesh, *b: trimesh.Trimesh) -> trimesh.Trimesh:
    return trimesh.boolean.difference([a, *b], engine="manifold")


def _shell_box(x, y, z, wall, bottom) -> trimesh.Trimesh:
    """An open-top box, outer size x, y, z."""
    inner = _at(box([x - 2 * wall, y - 2 * wall, z]), z=bottom)
    return _minus(box([x, y, z]), inner)


def _shell_cylinder(radius, height, wall, bottom, sections=40) -> trimesh.Trimesh:
    outer = cylinder(radius, height, sections=sections)
    inner = _at(cylinder(radius - wall, height, sections=sections), z=bottom)
    return _minus(outer, inner)


def _handle_loop(radius: float, tube: float, x: float) -> trimesh.Trimesh:
    """A torus standing in the xz-plane at x, for mug and pot handles."""
    return _at(_turn(torus(radius, tube, 24, 12), np.pi / 2, [1, 0, 0]), x=x)


# ---- graspable categories ---------------------------------------------------------


def _box(rng: Generator):
    return box(
        [rng.uniform(0.03, 0.065), rng.uniform(0.04, 0.12), rng.uniform(0.04, 0.15)]
    )


def _cube(rng):
    return box([rng.uniform(0.035, 0.065)] * 3)


def _flat_box(rng):
    return box(
        [rng.uniform(0.08, 0.16), rng.uniform(0.06, 0.12), rng.uniform(0.02, 0.045)]
    )


def _cylinder(rng):
    return cylinder(rng.uniform(0.015, 0.034), rng.uniform(0.05, 0.16), sections=32)


def _can(rng):
    r, h = rng.uniform(0.026, 0.034), rng.uniform(0.07, 0.13)
    rim = cylinder(r - 0.002, h + 0.006, sections=32)
    return _union(cylinder(r, h, sections=32), rim)


def _bottle(rng):
    r, h, rn = (
        rng.uniform(0.022, 0.034),
        rng.uniform(0.1, 0.17),
        rng.uniform(0.008, 0.013),
    )
    shoulder, neck = h * rng.uniform(0.6, 0.75), h * rng.uniform(0.82, 0.9)
    return _lathe([[0, 0], [r, 0], [r, shoulder], [rn, neck], [rn, h], [0, h]])


def _wine_bottle(rng):
    r, h = rng.uniform(0.026, 0.034), rng.uniform(0.18, 0.24)
    profile = [[0, 0], [r, 0], [r, 0.6 * h], [0.55 * r, 0.75 * h], [0.35 * r, 0.8 * h]]
    return _lathe(profile + [[0.35 * r, h], [0, h]])


def _vase(rng):
    r0, r1, r2 = (
        rng.uniform(0.02, 0.03),
        rng.uniform(0.026, 0.034),
        rng.uniform(0.015, 0.025),
    )
    h = rng.uniform(0.1, 0.18)
    return _lathe(
        [[0, 0], [r0, 0], [r1, 0.35 * h], [r2, 0.8 * h], [1.2 * r2, h], [0, h]]
    )


def _mug(rng):
    r, h = rng.uniform(0.028, 0.034), rng.uniform(0.07, 0.11)
    cup = _shell_cylinder(r, h, 0.004, 0.008)
    handle = _handle_loop(0.6 * h / 2, rng.uniform(0.004, 0.007), r + 0.2 * h)
    return _union(cup, handle)


def _cup(rng):
    r, h = rng.uniform(0.025, 0.034), rng.uniform(0.06, 0.12)
    return _shell_cylinder(r, h, rng.uniform(0.003, 0.005), 0.006)


def _glass(rng):
    r0, r1, h = (
        rng.uniform(0.02, 0.026),
        rng.uniform(0.028, 0.034),
        rng.uniform(0.08, 0.14),
    )
    outer = _lathe([[0, 0], [r0, 0], [r1, h], [0, h]])
    inner = _lathe(
        [[0, 0.008], [r0 - 0.003, 0.008], [r1 - 0.003, h + 0.01], [0, h + 0.01]]
    )
    return _minus(outer, inner)


def _cone(rng):
    return cone(rng.uniform(0.025, 0.034), rng.uniform(0.05, 0.13), sections=32)


def _frustum(rng):
    r0, r1, h = (
        rng.uniform(0.025, 0.034),
        rng.uniform(0.01, 0.022),
        rng.uniform(0.04, 0.1),
    )
    return _lathe([[0, 0], [r0, 0], [r1, h], [0, h]])


def _sphere(rng):
    return icosphere(subdivisions=2, radius=rng.uniform(0.02, 0.034))


def _ellipsoid(rng):
    m = icosphere(subdivisions=2, radius=1.0)
    return m.apply_scale([rng.uniform(0.04, 0.07), rng.uniform(0.02, 0.034), 0.025])


def _capsule(rng):
    # Lying down: its axis along x.
    m = capsule(height=rng.uniform(0.04, 0.1), radius=rng.uniform(0.015, 0.03))
    return _turn(m, np.pi / 2, [0, 1, 0])


def _torus(rng):
    return torus(rng.uniform(0.03, 0.05), rng.uniform(0.008, 0.016), 32, 16)


def _profile(rng, kind: str):
    a, b = rng.uniform(0.06, 0.12), rng.uniform(0.06, 0.12)
    t, depth = rng.uniform(0.015, 0.03), rng.uniform(0.02, 0.045)
    shapes = {
        "L": [(0, 0), (a, 0), (a, t), (t, t), (t, b), (0, b)],
        "T": [(0, 0), (a, 0), (a, t), (a / 2 + t / 2, t), (a / 2 + t / 2, b)]
        + [(a / 2 - t / 2, b), (a / 2 - t / 2, t), (0, t)],
        "U": [(0, 0), (a, 0), (a, b), (a - t, b), (a - t, t), (t, t), (t, b), (0, b)],
    }
    return _prism(shapes[kind], depth)


def _hull(rng, stretch=(1.0, 1.0, 1.0)):
    points = rng.normal(size=(24, 3)) * np.array(stretch) * 0.022
    return trimesh.convex.convex_hull(points)


def _polygon_prism(n: int):
    def make(rng):
        return _prism(_ngon(n, rng.uniform(0.022, 0.034)), rng.uniform(0.04, 0.14))

    return make


def _star_prism(rng):
    n = int(rng.integers(5, 8))
    return _prism(_star(n, rng.uniform(0.03, 0.04), rng.uniform(0.014, 0.02)), 0.04)


def _cross(rng):
    a, t = rng.uniform(0.07, 0.11), rng.uniform(0.018, 0.03)
    return _union(box([a, t, t]), box([t, a, t]))


def _dumbbell(rng):
    r, length = rng.uniform(0.02, 0.03), rng.uniform(0.1, 0.16)
    bar = _turn(cylinder(0.011, length, sections=16), np.pi / 2, [0, 1, 0])
    end = icosphere(subdivisions=2, radius=r)
    return _union(bar, _at(end.copy(), x=length / 2), _at(end, x=-length / 2))


def _hammer(rng):
    length, head = rng.uniform(0.14, 0.22), rng.uniform(0.07, 0.1)
    handle = _turn(cylinder(0.012, length, sections=16), np.pi / 2, [0, 1, 0])
    return _union(handle, _at(box([0.03, head, 0.03]), x=length / 2))


def _mallet(rng):
    length = rng.uniform(0.14, 0.2)
    handle = _turn(cylinder(0.01, length, sections=16), np.pi / 2, [0, 1, 0])
    head = _turn(cylinder(0.024, 0.09, sections=24), np.pi / 2, [1, 0, 0])
    return _union(handle, _at(head, x=length / 2))


def _tube(rng):
    r, h = rng.uniform(0.02, 0.034), rng.uniform(0.06, 0.15)
    outer = cylinder(r, h, sections=32)
    return _minus(outer, cylinder(r - rng.uniform(0.004, 0.008), h + 0.01, sections=32))


def _pyramid(rng):
    a, h = rng.uniform(0.04, 0.065), rng.uniform(0.04, 0.09)
    points = [
        [-a / 2, -a / 2, 0],
        [a / 2, -a / 2, 0],
        [a / 2, a / 2, 0],
        [-a / 2, a / 2, 0],
    ]
    return trimesh.convex.convex_hull(np.array(points + [[0, 0, h]]))


def _wedge(rng):
    a, b, h = rng.uniform(0.05, 0.1), rng.uniform(0.03, 0.065), rng.uniform(0.03, 0.07)
    return _turn(_prism([(0, 0), (a, 0), (0, h)], b), np.pi / 2, [1, 0, 0])


def _rounded_box(rng):
    half = np.array(
        [rng.uniform(0.015, 0.03), rng.uniform(0.02, 0.05), rng.uniform(0.02, 0.06)]
    )
    r = rng.uniform(0.004, 0.012)
    corners = np.array(np.meshgrid(*[[-1, 1]] * 3)).reshape(3, -1).T * (half - r)
    ball = icosphere(subdivisions=1, radius=r).vertices
    return trimesh.convex.convex_hull((corners[:, None, :] + ball[None]).reshape(-1, 3))


def _pill_bottle(rng):
    r, h = rng.uniform(0.018, 0.028), rng.uniform(0.05, 0.09)
    cap = _at(cylinder(r + 0.003, 0.018, sections=32), z=h / 2)
    return _union(cylinder(r, h, sections=32), cap)


def _jar(rng):
    r, h = rng.uniform(0.028, 0.034), rng.uniform(0.06, 0.1)
    lid = _at(cylinder(r * 0.85, 0.02, sections=32), z=h / 2 + 0.005)
    return _union(cylinder(r, h, sections=32), lid)


def _stacked_blocks(rng):
    a = box([rng.uniform(0.03, 0.06), rng.uniform(0.05, 0.09), rng.uniform(0.03, 0.05)])
    b = box([rng.uniform(0.03, 0.06), rng.uniform(0.04, 0.07), rng.uniform(0.03, 0.05)])
    top = a.extents[2] / 2 + b.extents[2] / 2 - 0.002
    return _union(a, _at(b, y=rng.uniform(-0.015, 0.015), z=top))


def _spray_bottle(rng):
    body = box(
        [rng.uniform(0.035, 0.05), rng.uniform(0.06, 0.09), rng.uniform(0.1, 0.15)]
    )
    top = body.extents[2] / 2
    neck = _at(cylinder(0.012, 0.04, sections=16), z=top + 0.015)
    nozzle = _at(box([0.02, 0.05, 0.02]), y=0.015, z=top + 0.04)
    return _union(body, neck, nozzle)


def _lego_brick(rng):
    nx, ny = int(rng.integers(1, 3)), int(rng.integers(2, 5))
    pitch, h = 0.016, rng.uniform(0.019, 0.03)
    brick = box([nx * pitch * 2, ny * pitch * 2, h])
    studs = [
        _at(
            cylinder(0.006, 0.01, sections=16),
            (i - (nx - 1) / 2) * 2 * pitch,
            (j - (ny - 1) / 2) * 2 * pitch,
            h / 2 + 0.004,
        )
        for i in range(nx)
        for j in range(ny)
    ]
    return _union(brick, *studs)


def _screwdriver(rng):
    grip, shaft = rng.uniform(0.07, 0.1), rng.uniform(0.06, 0.1)
    handle = cylinder(rng.uniform(0.012, 0.018), grip, sections=24)
    tip = _at(cylinder(0.004, shaft, sections=12), z=(grip + shaft) / 2 - 0.005)
    return _turn(_union(handle, tip), np.pi / 2, [0, 1, 0])


def _bolt(rng):
    head = _prism(_ngon(6, rng.uniform(0.014, 0.022)), 0.012)
    length = rng.uniform(0.04, 0.08)
    shaft = _at(cylinder(rng.uniform(0.006, 0.01), length, sections=16), z=-length / 2)
    return _turn(_union(head, shaft), np.pi / 2, [0, 1, 0])


def _gear(rng):
    n = int(rng.integers(8, 14))
    r = rng.uniform(0.028, 0.045)
    body = _prism(_star(n, r, r * 0.82), rng.uniform(0.015, 0.03))
    return _minus(body, cylinder(r * 0.25, 0.1, sections=16))


def _egg(rng):
    r = rng.uniform(0.02, 0.03)
    m = icosphere(subdivisions=3, radius=r)
    v = m.vertices.copy()
    v[:, 2] *= np.where(v[:, 2] > 0, 1.35, 1.0)
    return trimesh.Trimesh(v, m.faces)


def _teardrop(rng):
    r = rng.uniform(0.02, 0.032)
    tip = np.array([[0.0, 0.0, rng.uniform(2.0, 3.0) * r]])
    return trimesh.convex.convex_hull(np.vstack([icosphere(2, r).vertices, tip]))


def _barrel(rng):
    r, h = rng.uniform(0.024, 0.032), rng.uniform(0.06, 0.12)
    return _lathe([[0, 0], [0.8 * r, 0], [r, 0.5 * h], [0.8 * r, h], [0, h]])


def _goblet(rng):
    r, h = rng.uniform(0.026, 0.034), rng.uniform(0.1, 0.15)
    profile = [
        [0, 0],
        [0.9 * r, 0],
        [0.9 * r, 0.008],
        [0.2 * r, 0.02],
        [0.2 * r, 0.5 * h],
    ]
    return _lathe(profile + [[r, 0.65 * h], [r, h], [0, h]])


def _ring_stack(rng):
    n, r = int(rng.integers(2, 4)), rng.uniform(0.022, 0.032)
    rings = [_at(torus(r, 0.009, 24, 12), z=0.016 * i) for i in range(n)]
    return _union(*rings, cylinder(r - 0.004, 0.016 * (n - 1) + 0.01, sections=24))


def _handle_bar(rng):
    length, w = rng.uniform(0.1, 0.16), rng.uniform(0.04, 0.06)
    bar = box([length, 0.018, 0.018])
    post = box([0.018, 0.018, w])
    a, b = (
        _at(post.copy(), x=-length / 2 + 0.009, z=-w / 2),
        _at(post, x=length / 2 - 0.009, z=-w / 2),
    )
    return _union(bar, a, b)


GRASPABLE: dict[str, Callable[[Generator], trimesh.Trimesh]] = {
    "box": _box,
    "cube": _cube,
    "flat_box": _flat_box,
    "cylinder": _cylinder,
    "can": _can,
    "bottle": _bottle,
    "wine_bottle": _wine_bottle,
    "vase": _vase,
    "mug": _mug,
    "cup": _cup,
    "glass": _glass,
    "cone": _cone,
    "frustum": _frustum,
    "sphere": _sphere,
    "ellipsoid": _ellipsoid,
    "capsule": _capsule,
    "torus": _torus,
    "l_profile": lambda rng: _profile(rng, "L"),
    "t_profile": lambda rng: _profile(rng, "T"),
    "u_profile": lambda rng: _profile(rng, "U"),
    "convex_hull": _hull,
    "long_hull": lambda rng: _hull(rng, (2.2, 0.8, 0.8)),
    "flat_hull": lambda rng: _hull(rng, (1.4, 1.2, 0.5)),
    "tri_prism": _polygon_prism(3),
    "pentagon_prism": _polygon_prism(5),
    "hex_prism": _polygon_prism(6),
    "oct_prism": _polygon_prism(8),
    "star_prism": _star_prism,
    "cross": _cross,
    "dumbbell": _dumbbell,
    "hammer": _hammer,
    "mallet": _mallet,
    "tube": _tube,
    "pyramid": _pyramid,
    "wedge": _wedge,
    "rounded_box": _rounded_box,
    "pill_bottle": _pill_bottle,
    "jar": _jar,
    "stacked_blocks": _stacked_blocks,
    "spray_bottle": _spray_bottle,
    "lego_brick": _lego_brick,
    "screwdriver": _screwdriver,
    "bolt": _bolt,
    "gear": _gear,
    "egg": _egg,
    "teardrop": _teardrop,
    "barrel": _barrel,
    "goblet": _goblet,
    "ring_stack": _ring_stack,
    "handle_bar": _handle_bar,
}


# ---- containers ---------------------------------------------------------------------


def _bowl(rng, depth=(0.5, 0.7)):
    r = rng.uniform(0.07, 0.12)
    h = r * rng.uniform(*depth)
    outer = icosphere(subdivisions=3, radius=1.0).apply_scale([r, r, h])
    inner = icosphere(subdivisions=3, radius=1.0).apply_scale(
        [r - 0.006, r - 0.006, h - 0.006]
    )
    cut = _at(box([3 * r, 3 * r, 2 * h]), z=h)
    bowl = _minus(outer, inner, cut)
    foot = _at(cylinder(0.5 * r, 0.012, sections=32), z=-h + 0.004)
    return _union(bowl, foot)


def _pan(rng):
    r, h = rng.uniform(0.08, 0.12), rng.uniform(0.035, 0.06)
    dish = _shell_cylinder(r, h, 0.005, 0.006, sections=48)
    length = rng.uniform(0.1, 0.15)
    handle = _at(box([length, 0.025, 0.012]), x=r + length / 2 - 0.003, z=h / 2 - 0.008)
    return _union(dish, handle)


def _pot(rng):
    r, h = rng.uniform(0.07, 0.11), rng.uniform(0.07, 0.12)
    body = _shell_cylinder(r, h, 0.005, 0.006, sections=48)
    lug = box([0.03, 0.04, 0.012])
    a = _at(lug.copy(), x=r + 0.012, z=h / 2 - 0.015)
    return _union(body, a, _at(lug, x=-r - 0.012, z=h / 2 - 0.015))


def _round_bin(rng):
    r, h = rng.uniform(0.07, 0.11), rng.uniform(0.1, 0.16)
    return _shell_cylinder(r, h, 0.005, 0.008, sections=48)


def _square_bin(rng):
    a, h = rng.uniform(0.14, 0.22), rng.uniform(0.1, 0.16)
    return _shell_box(a, a * rng.uniform(0.8, 1.0), h, 0.006, 0.008)


def _basket(rng):
    x, y, h = rng.uniform(0.16, 0.26), rng.uniform(0.12, 0.2), rng.uniform(0.07, 0.12)
    shell = _shell_box(x, y, h, 0.006, 0.008)
    # Rows of slots through the long walls, below the rim.
    n = int(x / 0.04)
    slots = [
        _at(box([0.018, y + 0.02, 0.4 * h]), (i - (n - 1) / 2) * 0.04, 0, 0.05 * h)
        for i in range(n)
    ]
    return _minus(shell, *slots)


def _open_box(rng):
    x, y, h = rng.uniform(0.16, 0.28), rng.uniform(0.14, 0.24), rng.uniform(0.06, 0.12)
    return _shell_box(x, y, h, 0.008, 0.008)


def _tray(rng):
    x, y, h = rng.uniform(0.18, 0.3), rng.uniform(0.14, 0.22), rng.uniform(0.025, 0.04)
    return _shell_box(x, y, h, 0.008, 0.006)


def _hex_bin(rng):
    r, h = rng.uniform(0.08, 0.12), rng.uniform(0.08, 0.14)
    outer = _prism(_ngon(6, r), h)
    inner = _at(_prism(_ngon(6, r - 0.007), h), z=0.008)
    return _minus(outer, inner)


def _tapered_bin(rng):
    r0, r1, h = (
        rng.uniform(0.06, 0.08),
        rng.uniform(0.09, 0.12),
        rng.uniform(0.08, 0.14),
    )
    outer = _lathe([[0, 0], [r0, 0], [r1, h], [0, h]], sections=48)
    inner = _lathe(
        [[0, 0.008], [r0 - 0.006, 0.008], [r1 - 0.006, h + 0.01], [0, h + 0.01]], 48
    )
    return _minus(outer, inner)


def _plate(rng):
    r = rng.uniform(0.09, 0.13)
    outer = _lathe([[0, 0], [0.6 * r, 0], [r, 0.03], [0, 0.03]], sections=48)
    inner = _lathe(
        [[0, 0.006], [0.6 * r - 0.004, 0.006], [r - 0.006, 0.04], [0, 0.04]], 48
    )
    return _minus(outer, inner)


def _crate(rng):
    x, y, h = rng.uniform(0.18, 0.26), rng.uniform(0.14, 0.2), rng.uniform(0.08, 0.12)
    shell = _shell_box(x, y, h, 0.01, 0.01)
    # Hand holes in the short walls.
    hole = _at(box([x + 0.02, 0.05, 0.025]), z=h / 2 - 0.03)
    return _minus(shell, hole)


CONTAINERS: dict[str, Callable[[Generator], trimesh.Trimesh]] = {
    "bowl": _bowl,
    "deep_bowl": lambda rng: _bowl(rng, (0.75, 0.95)),
    "pan": _pan,
    "pot": _pot,
    "round_bin": _round_bin,
    "square_bin": _square_bin,
    "basket": _basket,
    "open_box": _open_box,
    "tray": _tray,
    "hex_bin": _hex_bin,
    "tapered_bin": _tapered_bin,
    "plate": _plate,
    "crate": _crate,
}
