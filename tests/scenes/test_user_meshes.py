"""Meshes as people download them (issue 18): each class made in the test, loaded,
repaired, decomposed, or rejected with the real cause."""

import dataclasses as dc

import numpy as np
import pytest
import trimesh
import w2s_test_meshes as tm

from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import prepare_mesh_file, prepare_mesh_shape
from w2s_drake.scenes.mesh import MeshError, RepairReport, load_mesh
from w2s_drake.scenes.mesh_repair import REMESH_TOLERANCE
from w2s_drake.scenes.scene_file import scene_from_yaml


def _old_cleanup_is_open(path) -> bool:
    """The cleanup the loader did before: merge, drop degenerate faces, fill."""
    mesh = trimesh.load(path, force="mesh", process=False)
    mesh.merge_vertices()
    mesh.update_faces(mesh.nondegenerate_faces())
    mesh.update_faces(mesh.unique_faces())
    trimesh.repair.fill_holes(mesh)
    return not mesh.is_watertight


def test_zero_area_faces_are_repaired_without_opening_the_mesh(tmp_path):
    path = tm.capped_tube_stl(tmp_path, radius=0.03, height=0.1, slivers=4)
    assert _old_cleanup_is_open(path)  # the failure the issue reports
    report = RepairReport()
    mesh = load_mesh(path, report=report)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert not report.remeshed
    assert any("T-junctions" in s for s in report.steps)
    # Exactly the 32-gon prism: nothing moved.
    exact = 0.5 * 32 * 0.03**2 * np.sin(2 * np.pi / 32) * 0.1
    assert mesh.volume == pytest.approx(exact, rel=1e-9)


def test_an_internal_face_is_dropped(tmp_path):
    path = tm.box_with_internal_face(tmp_path, size=(0.08, 0.04, 0.05))
    raw = trimesh.load(path, force="mesh")  # merged: edges of three faces
    assert not raw.is_watertight and _old_cleanup_is_open(path)
    report = RepairReport()
    mesh = load_mesh(path, report=report)
    assert mesh.is_watertight and not report.remeshed
    assert "dropped 2 internal faces" in report.steps
    assert mesh.volume == pytest.approx(0.08 * 0.04 * 0.05, rel=1e-6)


def test_an_open_cup_is_remeshed_into_a_thin_walled_solid(tmp_path):
    path = tm.open_cup_obj(tmp_path, radius=0.033, height=0.1)
    report = RepairReport()
    mesh = load_mesh(path, report=report)
    assert mesh.is_watertight and mesh.is_winding_consistent and report.remeshed
    assert "32 open edges" in report.steps[-1]
    assert 0 < report.deviation <= REMESH_TOLERANCE * 0.1
    # A wall about two pitches thick over the can's area, not a solid cylinder.
    area = 2 * np.pi * 0.033 * 0.1 + np.pi * 0.033**2
    assert 0.5 < mesh.volume / (area * 2 * report.pitch) < 1.5
    assert mesh.extents == pytest.approx([0.066, 0.066, 0.1], abs=4 * report.pitch)
    # Still open at the top: a ray down the middle hits only the bottom.
    hits, _, _ = mesh.ray.intersects_location([[0, 0, 0.2]], [[0, 0, -1]])
    assert hits[:, 2].max() < -0.04


def test_overlapping_shells_are_united_and_separate_parts_reported(tmp_path):
    path = tm.multi_shell_obj(tmp_path, shells=5)
    report = RepairReport()
    mesh = load_mesh(path, report=report)
    assert len(mesh.split(only_watertight=False)) == 1
    assert "united 5 overlapping shells into 1 part(s)" in report.steps
    # The union's volume, not the sum of the five boxes'.
    assert mesh.volume == pytest.approx(0.11 * 0.03 * 0.03, rel=1e-4)
    assert not report.warnings
    apart = [trimesh.creation.box([0.03] * 3), trimesh.creation.box([0.03] * 3)]
    apart[1].apply_translation([0.1, 0, 0])
    two = tmp_path / "two.obj"
    trimesh.util.concatenate(apart).export(two)
    report = RepairReport()
    load_mesh(two, report=report)
    assert report.warnings and report.warnings[0].startswith("2 separate parts")


def test_units_and_per_axis_scale(tmp_path, decomposition):
    path = tm.millimetre_box_obj(tmp_path, size_mm=(50.0, 30.0, 80.0))
    shape = sp.Mesh(path=str(path), units="mm", scale_xyz=[1.0, 2.0, 0.5])
    assert sp.mesh_scale(shape) == pytest.approx((0.001, 0.002, 0.0005))
    prepared = prepare_mesh_shape(shape, config=decomposition)
    visual = trimesh.load(prepared.visual_path, force="mesh")
    assert visual.extents == pytest.approx([0.05, 0.06, 0.04])
    assert prepared.volume == pytest.approx(0.05 * 0.06 * 0.04, rel=1e-6)
    # The same file in metres and uniform is another cache entry.
    assert prepare_mesh_file(path, scale=0.001, config=decomposition).key != (
        prepared.key
    )


def test_a_scene_yaml_names_units_and_per_axis_scale(tmp_path):
    path = tm.millimetre_box_obj(tmp_path)
    text = (
        "target:\n  name: target\n"
        f"  shape: !Mesh {{path: {path}, units: mm, scale_xyz: [1, 1, 2]}}\n"
        "  X_WO: {translation: [0.5, 0, 0.08]}\n"
    )
    scene = scene_from_yaml(text)
    assert scene.target.shape.units == "mm"
    assert sp.mesh_scale(scene.target.shape) == pytest.approx((0.001, 0.001, 0.002))
    again = scene_from_yaml(sp.scene_to_yaml(scene))
    assert again.target.shape == scene.target.shape
    for bad, match in (
        ("units: inch", r"target.shape.units: 'inch' is not one of"),
        ("scale_xyz: [1, 2]", r"target.shape.scale_xyz: need 3 positive"),
    ):
        broken = text.replace("units: mm, scale_xyz: [1, 1, 2]", bad)
        with pytest.raises(sp.SceneSpecError, match=match):
            scene_from_yaml(broken)


def test_rejections_name_the_cause_and_what_to_do(tmp_path):
    garbage = tmp_path / "garbage.stl"
    garbage.write_bytes(b"solid x\nfacet nonsense\n")
    with pytest.raises(MeshError, match=r"--target-mesh: .*garbage.stl.* no triangles"):
        load_mesh(garbage, field="--target-mesh")
    sheet = tmp_path / "sheet.obj"
    trimesh.creation.box([0.1, 0.1, 0.02]).export(sheet)
    with pytest.raises(MeshError, match="flat .* give its units"):
        load_mesh(sheet, scale=[1.0, 1.0, 0.001])
    with pytest.raises(MeshError, match="does not exist"):
        load_mesh(tmp_path / "missing.ply")


def test_ply_and_stl_load_like_obj(tmp_path):
    box = trimesh.creation.box([0.04, 0.05, 0.06])
    volumes = []
    for ext in ("obj", "stl", "ply"):
        path = tmp_path / f"box.{ext}"
        box.export(path)
        volumes.append(load_mesh(path).volume)
    assert volumes == pytest.approx([0.04 * 0.05 * 0.06] * 3, rel=1e-6)


@pytest.mark.slow
def test_an_open_cup_decomposes_into_pieces(tmp_path, decomposition):
    path = tm.open_cup_obj(tmp_path)
    prepared = prepare_mesh_file(path, config=dc.replace(decomposition))
    assert prepared.decomposed and len(prepared.piece_paths) >= 2
    assert any("remeshed" in step for step in prepared.repairs)
    # Cached with what the repair did.
    again = prepare_mesh_file(path, config=decomposition)
    assert again.key == prepared.key and again.repairs == prepared.repairs
