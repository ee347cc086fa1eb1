"""The object library: categories, determinism, graspable sizes and the split."""

from __future__ import annotations

import numpy as np
import pytest

from w2s_drake.scenes import library as lib
from w2s_drake.scenes.mesh import load_mesh, write_obj
from w2s_drake.scenes.spec import SceneSpecError


def test_enough_categories():
    assert len(lib.categories("graspable")) >= 40
    assert len(lib.categories("container")) >= 10


@pytest.mark.parametrize("category", lib.categories("graspable"))
def test_graspable_instances_are_watertight_and_graspable(category):
    for index in (0, 7, 8):
        mesh = lib.LibraryObject(category, index, seed=3).mesh()
        assert mesh.is_watertight and mesh.volume > 0
        np.testing.assert_allclose(mesh.bounds.mean(axis=0), 0.0, atol=1e-6)
        if category in lib.PART_GRASPABLE:
            assert min(mesh.extents) <= lib.MAX_GRASP_WIDTH
        else:
            assert lib.min_horizontal_width(mesh) <= lib.MAX_GRASP_WIDTH + 1e-9
        assert max(mesh.extents) < 0.3


@pytest.mark.parametrize("kind", lib.KINDS)
def test_instances_survive_the_obj_round_trip(kind, tmp_path):
    """Written to OBJ and read back, every instance is still closed (same volume)."""
    for category in lib.categories(kind):
        for index in (0, 9):
            mesh = lib.LibraryObject(category, index).mesh()
            write_obj(mesh, tmp_path / "m.obj")
            again = load_mesh(tmp_path / "m.obj")
            assert again.volume == pytest.approx(mesh.volume, rel=1e-6), category


@pytest.mark.parametrize("category", lib.categories("container"))
def test_containers_are_open_topped(category):
    obj = lib.LibraryObject(category, 1, seed=0)
    mesh = obj.mesh()
    assert mesh.is_watertight and obj.kind == "container"
    assert 0.1 <= max(mesh.extents[:2]) <= 0.35
    # No lid: the upward faces at rim height are a thin rim, not a cover, and the
    # cavity makes the solid much smaller than its convex hull.
    top = mesh.bounds[1, 2]
    at_rim = (mesh.triangles[:, :, 2].min(axis=1) > top - 1e-3) & (
        mesh.face_normals[:, 2] > 0.9
    )
    opening = np.prod(mesh.extents[:2])
    assert mesh.area_faces[at_rim].sum() < 0.4 * opening
    assert mesh.volume < 0.6 * mesh.convex_hull.volume


def test_instances_are_deterministic_and_distinct():
    a = lib.LibraryObject("mug", 4, seed=1).mesh()
    b = lib.LibraryObject("mug", 4, seed=1).mesh()
    np.testing.assert_array_equal(a.vertices, b.vertices)
    other_index = lib.LibraryObject("mug", 5, seed=1).mesh()
    other_seed = lib.LibraryObject("mug", 4, seed=2).mesh()
    assert not np.allclose(a.extents, other_index.extents)
    assert not np.allclose(a.extents, other_seed.extents)


def test_split_is_by_instance_and_disjoint():
    train = lib.instances("graspable", "train", 120)
    test = lib.instances("graspable", "test", 60)
    assert {o.split for o in train} == {"train"} and {o.split for o in test} == {"test"}
    assert not {o.source for o in train} & {o.source for o in test}
    assert len({o.category for o in train}) == len(lib.categories("graspable"))
    assert lib.instances("graspable", "train", 10) == train[:10]
    rng = np.random.default_rng(0)
    picks = [lib.sample_object(rng, kind="container", split="val") for _ in range(20)]
    assert all(p.split == "val" and p.kind == "container" for p in picks)


def test_scene_object_and_source_round_trip(tmp_path):
    from w2s_drake.scenes.decomposition import DecompositionConfig

    config = DecompositionConfig(cache_dir=str(tmp_path))
    obj = lib.LibraryObject("bottle", 2, seed=5)
    scene_obj = obj.scene_object(name="b", config=config)
    assert scene_obj.source == "bottle/2/5"
    assert lib.parse_source(scene_obj.source) == obj
    assert 0.05 <= scene_obj.mass <= 0.8
    assert scene_obj.shape.path.startswith(str(tmp_path))


def test_bad_library_requests():
    with pytest.raises(SceneSpecError, match="category: 'spaceship'"):
        lib.LibraryObject("spaceship", 0)
    with pytest.raises(SceneSpecError, match="split"):
        lib.instances("graspable", "holdout", 3)
    with pytest.raises(SceneSpecError, match="source"):
        lib.parse_source("mug-3")


def test_prepare_library_warms_the_cache(tmp_path):
    from w2s_drake.scenes.decomposition import DecompositionConfig

    decomposition = DecompositionConfig(cache_dir=str(tmp_path))
    prepared = lib.prepare_library(
        split="test", config=decomposition, only=["cone", "cube"]
    )
    assert len(prepared) == 4  # two categories, test indices 8 and 9
    assert set(prepared) == {f"{c}/{i}/0" for c in ("cone", "cube") for i in (8, 9)}
    assert not any(m.fallback for m in prepared.values())
    paths = sorted((decomposition.cache_root() / "library").glob("v1_cone_*"))
    assert [p.name for p in paths] == ["v1_cone_8_0.obj", "v1_cone_9_0.obj"]
