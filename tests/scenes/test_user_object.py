"""UserObject: units, scale, resting poses, size warnings, the rested cached file."""

import dataclasses as dc
from typing import Optional

import numpy as np
import pytest
import trimesh
import w2s_test_meshes as tm
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from w2s_drake.scenes.decomposition import prepare_mesh_file, prepare_mesh_shape
from w2s_drake.scenes.mesh import MeshError
from w2s_drake.scenes.user_object import UserObject


def test_a_tilted_file_is_put_on_a_stable_pose(tmp_path, decomposition):
    path = tm.flat_object_obj(tmp_path, size=(0.09, 0.05, 0.025), upright=True)
    rested = UserObject(path=str(path)).prepare(config=decomposition)
    # The file's orientation is not a resting one: the most probable pose, lying
    # flat on its largest face.
    assert "most probable" in rested.pose and rested.stable_poses >= 3
    assert rested.extents[2] == pytest.approx(0.025, abs=1e-6)
    mesh = rested.mesh()
    assert mesh.bounds.mean(axis=0) == pytest.approx([0, 0, 0], abs=1e-9)
    assert mesh.volume == pytest.approx(0.09 * 0.05 * 0.025, rel=1e-6)
    # As the file has it: tilted (20 deg about x), not on a face.
    as_file = UserObject(path=str(path), pose="file").prepare(config=decomposition)
    assert as_file.extents[2] > 0.05
    # A given rotation, and the K-th most probable pose.
    turned = UserObject(path=str(path), pose="-20,0,0").prepare(config=decomposition)
    assert turned.extents[2] == pytest.approx(0.09, abs=1e-6)
    heights = [
        UserObject(path=str(path), pose=f"stable:{k}")
        .prepare(config=decomposition)
        .extents[2]
        for k in range(rested.stable_poses)
    ]
    # Most probable first: flat on either large face, then on a side, then an end.
    assert heights == pytest.approx([0.025, 0.025, 0.05, 0.05, 0.09, 0.09], abs=1e-6)


def test_an_upright_file_keeps_its_orientation(tmp_path, decomposition):
    path = tm.capped_tube_stl(tmp_path, radius=0.03, height=0.1)
    rested = UserObject(path=str(path)).prepare(config=decomposition)
    assert rested.pose.startswith("as the file stands it")
    assert rested.extents == pytest.approx((0.06, 0.06, 0.1), abs=2e-3)
    assert any("T-junctions" in r for r in rested.repairs)


def test_stable_poses_are_drawn_by_the_seed(tmp_path, decomposition):
    path = tm.flat_object_obj(tmp_path, upright=True)
    obj = UserObject(path=str(path), pose="stable")
    heights = {
        round(obj.prepare(seed=s, config=decomposition).extents[2], 4)
        for s in range(12)
    }
    assert heights <= {0.025, 0.05, 0.09} and len(heights) >= 2
    again = [obj.prepare(seed=3, config=decomposition).path for _ in range(2)]
    assert again[0] == again[1]


def test_units_scale_and_size_warnings(tmp_path, decomposition):
    path = tm.millimetre_box_obj(tmp_path, size_mm=(50.0, 30.0, 80.0))
    in_mm = UserObject(path=str(path), units="mm").prepare(config=decomposition)
    assert sorted(in_mm.extents) == pytest.approx([0.03, 0.05, 0.08])
    assert not in_mm.warnings
    as_metres = UserObject(path=str(path)).prepare(config=decomposition)
    assert "implausibly large" in as_metres.warnings[0]
    assert "give its units" in as_metres.warnings[0]
    assert any("cannot be grasped by the Panda hand" in w for w in as_metres.warnings)
    tiny = UserObject(path=str(path), units="mm", scale=[0.1]).prepare(
        config=decomposition
    )
    assert "implausibly small" in tiny.warnings[0]
    squashed = UserObject(path=str(path), units="mm", scale=[1, 1, 0.5], pose="file")
    assert squashed.prepare(config=decomposition).extents[2] == pytest.approx(0.04)


def test_the_rested_file_reuses_the_decomposition(cup_obj, decomposition):
    obj = UserObject(path=cup_obj, pose="90,0,0")
    first = prepare_mesh_shape(obj.shape(), config=decomposition)
    assert first.decomposed
    rested = obj.prepare(config=decomposition)
    again = prepare_mesh_file(rested.path, config=decomposition)
    # The same pieces, turned: no second coacd run (its time is the first's).
    assert again.decomposed and len(again.piece_paths) == len(first.piece_paths)
    assert again.decomposition_s == first.decomposition_s
    hull = trimesh.util.concatenate(
        [trimesh.load(p, force="mesh") for p in again.piece_paths]
    )
    assert hull.bounds[1] - hull.bounds[0] == pytest.approx(rested.extents, abs=2e-3)


def test_bad_options_are_one_line_errors(tmp_path):
    with pytest.raises(MeshError, match="scale: need 1 or 3 positive"):
        UserObject(path="x.obj", scale=[1.0, 2.0])
    with pytest.raises(MeshError, match="units: 'inch'"):
        UserObject(path="x.obj", units="inch")
    with pytest.raises(MeshError, match="pose: 'sideways' is not auto, stable"):
        UserObject(path="x.obj", pose="sideways")
    with pytest.raises(MeshError, match="--target-mesh: mesh file 'x.obj' does not"):
        UserObject(path="x.obj").prepare(field="--target-mesh")
    path = tm.flat_object_obj(tmp_path)
    with pytest.raises(MeshError, match=r"stable:40, but the object has \d+ stable"):
        UserObject(path=str(path), pose="stable:40").prepare()


def test_a_user_object_round_trips_through_yaml_and_hashes():
    @dc.dataclass
    class Holder:
        target: Optional[UserObject] = None  # noqa: UP045 (pydrake yaml)

    obj = UserObject(path="mug.stl", scale=[1.0, 1.0, 2.0], units="mm", pose="stable")
    text = yaml_dump_typed(Holder(target=obj))
    assert yaml_load_typed(schema=Holder, data=text).target == obj
    assert hash(obj) == hash(dc.replace(obj)) and np.isfinite(hash(obj))


def test_a_decomposition_fallback_is_said(cup_obj, tmp_path):
    from w2s_drake.scenes.decomposition import DecompositionConfig

    config = DecompositionConfig(cache_dir=str(tmp_path / "cache"), timeout_s=0.05)
    prepared = UserObject(path=cup_obj).prepare(config=config)
    assert prepared.pieces == 1 and prepared.fallback.startswith("convex hull")
    line = next(x for x in prepared.describe() if x.startswith("collision:"))
    assert "1 convex pieces (convex hull (the mesh fills" in line
    assert "timed out after 0.05 s" in line
