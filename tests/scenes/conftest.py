"""Shared fixtures: a throw-away decomposition cache and a small non-convex mesh."""

from __future__ import annotations

import pytest
import trimesh
from w2s_test_meshes import write_tray_obj

from w2s_drake.scenes.decomposition import DecompositionConfig


@pytest.fixture(scope="session")
def decomposition(tmp_path_factory) -> DecompositionConfig:
    """A tiny coacd budget and a cache shared by the session's tests."""
    cache = tmp_path_factory.mktemp("w2s_cache")
    return DecompositionConfig(
        cache_dir=str(cache),
        max_convex_hull=6,
        mcts_iterations=8,
        mcts_nodes=6,
        resolution=300,
        preprocess_resolution=20,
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


# Library categories whose instances are convex: no coacd, so generation tests are fast.
CONVEX_CATEGORIES = ["box", "cube", "cylinder", "sphere", "cone", "frustum", "pyramid"]


@pytest.fixture(scope="session")
def tray_obj(tmp_path_factory) -> str:
    """A user's open-top container (0.2 x 0.16 x 0.05 m) as an OBJ file."""
    return write_tray_obj(tmp_path_factory.mktemp("meshes") / "tray.obj")


@pytest.fixture(scope="session")
def generator_config(decomposition):
    """Generator settings for tests: convex library objects, the session cache."""
    from w2s_drake.scenes.generator import GeneratorConfig

    return GeneratorConfig(categories=CONVEX_CATEGORIES, decomposition=decomposition)
