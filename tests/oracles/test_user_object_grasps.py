"""Grasps on users' objects: low and flat ones get grasps from above, an object the
hand cannot hold is said to be so and why, and the oracle runs on a user's mesh."""

import json

import numpy as np
import pytest
import trimesh
import w2s_test_meshes as tm

from w2s_drake.oracles import grasp_annotations as ga
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.user_object import UserObject


@pytest.fixture
def decomposition(tmp_path) -> DecompositionConfig:
    """A throw-away cache (these objects are convex: no coacd)."""
    return DecompositionConfig(cache_dir=str(tmp_path / "cache"))


def _from_above(grasps, mesh) -> int:
    z = float(mesh.bounds[0][2])
    return sum(
        ga.usable_on_support(g.pose(), g.width, z, ga.FROM_ABOVE_RISE_DEG)
        for g in grasps
    )


@pytest.mark.parametrize(
    "make", [tm.flat_object_obj, tm.multi_shell_obj], ids=["flat", "multi_shell"]
)
def test_low_objects_get_grasps_from_above(make, tmp_path, decomposition):
    prepared = UserObject(path=str(make(tmp_path))).prepare(config=decomposition)
    mesh, source = prepared.mesh(), prepared.source
    # A plain sampling's best grasps can touch the table or come from the side:
    # some of eight seeds give too few from above. (One seed would not do: the
    # count varies from seed to seed, and the mesh's digest seeds the annotations.)
    plain = [
        ga.sample_antipodal_grasps(
            mesh, rng=np.random.default_rng(seed), config=ga.GraspSamplerConfig()
        )
        for seed in range(8)
    ]
    assert min(_from_above(p, mesh) for p in plain) < ga.MIN_USABLE
    grasps = ga.load_or_sample_grasps(mesh=mesh, source=source, cache_root=tmp_path)
    assert _from_above(grasps, mesh) >= ga.MIN_USABLE
    # Where the first sampling (seeded by the mesh's digest) had too few, the
    # usable-only pass keeps only grasps usable on the support.
    cached = json.loads(ga.grasp_cache_path(tmp_path, source).read_text())
    if cached["usable_pass"]:
        z = float(mesh.bounds[0][2])
        assert all(ga.usable_on_support(g.pose(), g.width, z) for g in grasps)
    assert ga.explain_no_grasp(mesh) == ""


def test_a_thin_walled_cup_is_grasped_across_its_cavity(tmp_path):
    """Walls 3 mm thick: every ray leaves the wall too soon for the hand to pinch,
    so only the pass across the cavity finds grasps (around the whole cup)."""
    outer = trimesh.creation.cylinder(radius=0.033, height=0.1, sections=48)
    inner = trimesh.creation.cylinder(radius=0.030, height=0.1, sections=48)
    cup = outer.difference(inner.apply_translation([0, 0, 0.004]))
    z = float(cup.bounds[0][2])
    plain = ga.sample_antipodal_grasps(
        cup, rng=np.random.default_rng(0), config=ga.GraspSamplerConfig()
    )
    assert _from_above(plain, cup) == 0
    grasps = ga.load_or_sample_grasps(
        mesh=cup, source="user:cup@0", cache_root=tmp_path
    )
    above = [
        g
        for g in grasps
        if ga.usable_on_support(g.pose(), g.width, z, ga.FROM_ABOVE_RISE_DEG)
    ]
    assert len(above) >= ga.MIN_USABLE
    assert all(g.width == pytest.approx(0.066, abs=0.002) for g in above)
    assert ga.explain_no_grasp(cup) == ""
    # Library annotations never take that pass (the demonstrations' grasps).
    library = ga.load_or_sample_grasps(mesh=cup, source="cup/0/0", cache_root=tmp_path)
    assert _from_above(library, cup) == 0


def test_a_box_with_enough_grasps_keeps_its_plain_sampling(tmp_path):
    box = trimesh.creation.box([0.04, 0.05, 0.1])
    first = ga.load_or_sample_grasps(mesh=box, source="tall_box", cache_root=tmp_path)
    plain = ga.sample_antipodal_grasps(
        box,
        rng=np.random.default_rng(list(b"tall_box")),
        config=ga.GraspSamplerConfig(),
    )
    assert first == plain


def test_an_object_too_wide_for_the_hand_is_said_to_be(tmp_path, decomposition):
    path = tm.millimetre_box_obj(tmp_path, size_mm=(150.0, 150.0, 150.0))
    prepared = UserObject(path=str(path), units="mm").prepare(config=decomposition)
    assert any("cannot be grasped by the Panda hand" in w for w in prepared.warnings)
    why = ga.explain_no_grasp(prepared.mesh())
    assert why.startswith("no pair of opposite surfaces the hand can close on")


@pytest.mark.slow
def test_a_very_flat_object_has_no_grasp_and_says_why(tmp_path, decomposition):
    path = tm.flat_object_obj(tmp_path, size=(0.06, 0.05, 0.012))
    mesh = UserObject(path=str(path)).prepare(config=decomposition).mesh()
    why = ga.explain_no_grasp(mesh)
    assert "fingertips into the table" in why and "1.2 cm high" in why


@pytest.mark.slow
def test_the_grasp_oracle_lifts_a_users_flat_object(tmp_path):
    from w2s_drake.datasets.episode import EpisodeSpec
    from w2s_drake.oracles.oracle_episode import run_oracle_episode

    target = UserObject(path=str(tm.flat_object_obj(tmp_path, upright=True)))
    record = run_oracle_episode(
        EpisodeSpec(task="grasp", index=0, seed=1, target_object=target)
    )
    assert record.object_source.startswith("user:tilted_flat@")
    assert record.success and not record.collision, record.failure_reason


@pytest.mark.slow
@pytest.mark.parametrize(
    "make, units",
    [
        (tm.capped_tube_stl, "m"),
        (tm.open_cup_obj, "m"),
        (tm.multi_shell_obj, "m"),
        (tm.millimetre_box_obj, "mm"),
    ],
    ids=["zero_area_faces", "open_cup", "multi_shell", "millimetres"],
)
def test_the_grasp_oracle_lifts_each_mesh_class(make, units, tmp_path):
    from w2s_drake.datasets.episode import EpisodeSpec
    from w2s_drake.oracles.oracle_episode import run_oracle_episode

    path = make(tmp_path)
    target = UserObject(path=str(path), units=units)
    record = run_oracle_episode(
        EpisodeSpec(task="grasp", index=0, seed=1, target_object=target)
    )
    assert record.object_source.startswith(f"user:{path.stem}@")
    assert record.success and not record.collision, record.failure_reason
