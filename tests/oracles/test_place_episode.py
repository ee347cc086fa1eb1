"""Container geometry measured for the place oracle and its judge."""

import numpy as np
import pytest

from w2s_drake.oracles.place_episode import container_geometry
from w2s_drake.scenes import library as lib
from w2s_drake.scenes import spec as sp
from w2s_drake.station.outcome import ContainerGeometry, placed_in_container


@pytest.mark.parametrize("index", [0, 5])
def test_a_pans_cavity_is_centred_on_its_dish_not_on_its_bounding_box(index):
    mesh = lib.parse_source(f"pan/{index}/0").mesh()
    geometry = container_geometry(mesh)
    cx, cy = geometry.centre_xy
    # The handle sticks out along +x, so the dish's centre is on the -x side.
    assert cx < -0.03 and abs(cy) < 1e-6
    # Round dish: the footprint is as wide along x as along y, and lies inside it.
    hx, hy = geometry.inner_half_xy
    assert hx == pytest.approx(hy, abs=0.005)
    assert mesh.bounds[0, 0] < cx - hx and cx + hx < mesh.bounds[1, 0]
    assert geometry.floor_z < geometry.rim_z


@pytest.mark.parametrize("category", ["bowl", "square_bin", "basket"])
def test_a_symmetric_containers_cavity_is_centred_on_its_frame(category):
    geometry = container_geometry(lib.parse_source(f"{category}/1/0").mesh())
    np.testing.assert_allclose(geometry.centre_xy, 0.0, atol=1e-9)
    assert min(geometry.inner_half_xy) > 0.03


def test_a_mesh_without_a_cavity_is_refused():
    import trimesh

    with pytest.raises(sp.SceneSpecError, match="cavity"):
        container_geometry(trimesh.creation.box([0.2, 0.2, 0.05]))


def test_the_footprint_is_judged_about_the_cavity_centre():
    pan = ContainerGeometry(
        inner_half_xy=(0.07, 0.07), rim_z=0.02, floor_z=-0.015, centre_xy=(-0.06, 0.0)
    )
    assert placed_in_container(np.array([-0.1, 0.0, 0.0]), -0.01, pan, speed=0.0)[0]
    ok, why = placed_in_container(np.array([0.02, 0.0, 0.0]), -0.01, pan, speed=0.0)
    assert not ok and "footprint" in why
