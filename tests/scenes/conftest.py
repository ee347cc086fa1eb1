"""Shared fixtures: a throw-away decomposition cache and a small non-convex mesh."""

from __future__ import annotations

import pytest
import trimesh

from w2s_drake.scenes.decomposition import DecompositionConfig


@pytest.fixture(scope="session")
def decomposition(tmp_path_factory) -> DecompositionConfig:
    """A tiny coacd budget and a cache shared by the session's tests."""
    cache = tmp_path_factory.mktemp("w2s_cache")
    return DecompositionConfig(
        cache_dir=str(cache), max_convex_hull=6, mcts_iterations=20, resolution=500
    )


@pytest.fixture(scope="session")
def cup_obj(tmp_path_factory) -> str:
    """A non-convex open cup (r 3.5 cm, h 8 cm) as an OBJ file."""
    outer = trimesh.creation.cylinder(radius=0.035, height=0.08, sections=24)
    inner = trimesh.creation.cylinder(radius=0.029, height=0.08, sections=24)
    inner.apply_translation([0.0, 0.0, 0.008])
    path = tmp_path_factory.mktemp("meshes") / "cup.obj"
    outer.difference(inner).export(path)
    return str(path)
