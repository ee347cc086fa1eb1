"""Mesh repair / rejection and the cached coacd decomposition."""

from __future__ import annotations

import dataclasses as dc
import os
import textwrap

import numpy as np
import pytest
import trimesh

from w2s_drake.scenes.decomposition import (
    DecompositionError,
    prepare_mesh,
    prepare_mesh_file,
)
from w2s_drake.scenes.mesh import MeshError, RepairReport, load_mesh, repair_mesh
from w2s_drake.scenes.mesh_repair import REMESH_TOLERANCE


def test_repair_merges_split_vertices_and_fixes_winding(tmp_path):
    box = trimesh.creation.box([0.04, 0.05, 0.06])
    # Unshare all vertices and flip half the faces: still closed once merged.
    faces = box.faces.copy()
    faces[::2] = faces[::2, ::-1]
    soup = trimesh.Trimesh(
        box.vertices[faces].reshape(-1, 3), np.arange(36).reshape(-1, 3), process=False
    )
    repaired = repair_mesh(soup)
    assert repaired.is_watertight and repaired.is_winding_consistent
    assert repaired.volume == pytest.approx(0.04 * 0.05 * 0.06, rel=1e-6)


def test_open_mesh_is_remeshed_closed_near_its_surface(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.03)
    # Remove the top: a hole too large to fill, an open bowl of zero thickness.
    keep = sphere.triangles_center[:, 2] < 0.01
    path = tmp_path / "open.obj"
    trimesh.Trimesh(sphere.vertices, sphere.faces[keep]).export(path)
    report = RepairReport()
    mesh = load_mesh(path, field="target.shape.path", report=report)
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert report.remeshed and "open edges" in report.steps[-1]
    # Within the stated tolerance, and a thin wall: far less than the solid cap.
    assert 0 < report.deviation <= REMESH_TOLERANCE * 0.06
    assert mesh.volume < 0.3 * 4 / 3 * np.pi * 0.03**3


def test_degenerate_meshes_are_rejected(tmp_path):
    flat = tmp_path / "flat.obj"
    flat.write_text(
        textwrap.dedent(
            """\
            v 0 0 0
            v 0.1 0 0
            v 0 0.1 0
            v 0.1 0.1 0
            f 1 2 3
            f 2 4 3
            """
        )
    )
    with pytest.raises(MeshError, match="degenerate"):
        load_mesh(flat)
    garbage = tmp_path / "garbage.obj"
    garbage.write_text("this is not an obj file\n")
    with pytest.raises(MeshError, match="garbage.obj"):
        load_mesh(garbage)
    with pytest.raises(MeshError, match="does not exist"):
        load_mesh(tmp_path / "missing.obj")


def test_convex_mesh_is_one_piece_without_coacd(tmp_path, decomposition):
    path = tmp_path / "box.obj"
    trimesh.creation.box([0.04, 0.05, 0.06]).export(path)
    prepared = prepare_mesh_file(path, scale=2.0, config=decomposition)
    assert not prepared.decomposed and len(prepared.piece_paths) == 1
    assert prepared.volume == pytest.approx(8 * 0.04 * 0.05 * 0.06, rel=1e-6)
    visual = prepared.visual_path.read_text()
    assert "vn " in visual  # normals for the renderer


def test_decomposition_is_cached_by_content(cup_obj, decomposition, tmp_path):
    first = prepare_mesh_file(cup_obj, config=decomposition)
    assert first.decomposed and len(first.piece_paths) >= 2
    pieces = [trimesh.load(p) for p in first.piece_paths]
    assert all(p.is_convex for p in pieces)
    # The pieces cover the cup: their total volume is at least the cup's.
    assert sum(p.volume for p in pieces) >= 0.98 * first.volume
    # The same mesh under another file name, and loaded in memory, hit the entry.
    copy = tmp_path / "cup_copy.obj"
    copy.write_bytes(open(cup_obj, "rb").read())
    assert prepare_mesh_file(copy, config=decomposition).key == first.key
    again = prepare_mesh(load_mesh(cup_obj), config=decomposition)
    assert again.key == first.key and again.piece_paths == first.piece_paths


def test_coacd_timeout_is_a_clear_error_or_always_ends(cup_obj, tmp_path):
    config = dc.replace(_fresh(tmp_path), timeout_s=0.05, fallback=False)
    with pytest.raises(DecompositionError, match="timed out after 0.05 s.*--decomp"):
        prepare_mesh_file(cup_obj, config=config)
    # With the fallback: the cup fills little of its hull, so the coarser settings
    # (same time, they time out too), then the hull, said so.
    hull = prepare_mesh_file(cup_obj, config=dc.replace(config, fallback=True))
    assert hull.fallback.startswith("convex hull (the mesh fills")
    assert "timed out after 0.05 s" in hull.fallback and len(hull.piece_paths) == 1
    # Provisional (test_decomposition_timeouts.py), and reused by this process for
    # that timeout (no coacd run: instant, the same entry) ...
    assert hull.provisional
    again = prepare_mesh_file(cup_obj, config=dc.replace(config, fallback=True))
    assert (
        again.fallback == hull.fallback
        and again.decomposition_s == hull.decomposition_s
    )
    # ... not for a caller that refuses fallbacks, nor for a longer timeout.
    with pytest.raises(DecompositionError, match="timed out"):
        prepare_mesh_file(cup_obj, config=config)
    prepared = prepare_mesh_file(cup_obj, config=dc.replace(config, timeout_s=120))
    assert prepared.decomposed and not prepared.fallback
    assert len(prepared.piece_paths) >= 2


def test_a_nearly_convex_mesh_is_its_hull_after_a_timeout(tmp_path):
    # A box with a shallow dent: 97 % of its hull, and not convex.
    box = trimesh.creation.box([0.06, 0.06, 0.06])
    dent = trimesh.creation.box([0.02, 0.02, 0.01])
    dent.apply_translation([0.0, 0.0, 0.03])
    path = tmp_path / "dented.obj"
    box.difference(dent).export(path)
    config = dc.replace(_fresh(tmp_path), timeout_s=0.05)
    prepared = prepare_mesh_file(path, config=config)
    assert prepared.fallback.startswith("convex hull (the mesh fills 9")
    assert len(prepared.piece_paths) == 1


def test_coacd_crash_is_a_clear_error_without_fallback(cup_obj, tmp_path, monkeypatch):
    # A worker that aborts the way coacd can (SIGABRT), on the worker's import path.
    (tmp_path / "crashing_worker.py").write_text("import os\nos.abort()\n")
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    config = dc.replace(
        _fresh(tmp_path), worker_module="crashing_worker", fallback=False
    )
    with pytest.raises(DecompositionError, match="killed by SIGABRT"):
        prepare_mesh_file(cup_obj, config=config)
    # Retried once with another seed, then remembered: the next call fails at once.
    (tmp_path / "crashing_worker.py").write_text("raise SystemExit(0)\n")
    with pytest.raises(DecompositionError, match="SIGABRT.*twice"):
        prepare_mesh_file(cup_obj, config=config)


def test_a_mesh_coacd_crashes_on_falls_back_and_says_so(cup_obj, tmp_path, monkeypatch):
    import trimesh

    (tmp_path / "crashing_worker.py").write_text("import os\nos.abort()\n")
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    config = dc.replace(_fresh(tmp_path), worker_module="crashing_worker")
    # Every coacd setting crashes: the convex hull, recorded as such and cached.
    prepared = prepare_mesh_file(cup_obj, config=config)
    assert prepared.fallback.startswith("convex hull (the mesh fills")
    assert "after: coacd was killed by" in prepared.fallback
    assert "SIGABRT" in prepared.fallback and len(prepared.piece_paths) == 1
    hull = trimesh.load(prepared.piece_paths[0], force="mesh")
    cup = trimesh.load(cup_obj, force="mesh")
    assert hull.volume == pytest.approx(cup.convex_hull.volume, rel=1e-3)
    assert prepare_mesh_file(cup_obj, config=config).fallback == prepared.fallback


def test_the_first_fallback_that_works_is_used(cup_obj, tmp_path, monkeypatch):
    """coacd crashes with the configured settings (twice) but not with forced
    manifold preprocessing, the first fallback: that decomposition is kept."""
    (tmp_path / "picky_worker.py").write_text(
        "import json, os, sys\n"
        "from w2s_drake.scenes.coacd_worker import main\n"
        "if json.loads(sys.argv[3]).get('preprocess_mode') != 'on':\n"
        "    os.abort()\n"
        "sys.exit(main(sys.argv[1:]))\n"
    )
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}:{os.environ.get('PYTHONPATH', '')}")
    config = dc.replace(
        _fresh(tmp_path), worker_module="picky_worker", max_convex_hull=4
    )
    prepared = prepare_mesh_file(cup_obj, config=config)
    assert prepared.fallback.startswith("coacd forced manifold preprocessing")
    assert prepared.decomposed and len(prepared.piece_paths) >= 2


def _fresh(tmp_path):
    from w2s_drake.scenes.decomposition import DecompositionConfig

    return DecompositionConfig(cache_dir=str(tmp_path / "cache"))
