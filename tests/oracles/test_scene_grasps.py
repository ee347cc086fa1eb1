"""Grasps and starts for the oracle check of constrained scenes (shelves, cubbies)."""

import numpy as np
import pytest
import trimesh
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from w2s_drake.oracles import scene_grasps as sg
from w2s_drake.oracles.grasp_annotations import (
    GraspSamplerConfig,
    sample_antipodal_grasps,
)
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.structures import BOARD, _cubby

# A 4 x 4 x 10 cm box standing upright.
SIZE = [0.04, 0.04, 0.1]


@pytest.fixture(scope="module")
def box_grasps():
    box = trimesh.creation.box(SIZE)
    config = GraspSamplerConfig(candidates=400)
    return box, sample_antipodal_grasps(
        box, rng=np.random.default_rng(0), config=config
    )


def _target(p_W, yaw=0.0):
    return sp.SceneObject(
        name="target",
        shape=sp.Box(size=list(SIZE)),
        X_WO=Transform(RigidTransform(RotationMatrix.MakeZRotation(yaw), p_W)),
        mass=0.2,
    )


def _cubby_scene(yaw=0.3):
    """A cubby 0.55 m ahead, opening towards the robot, the box in its middle,
    turned as the cubby."""
    X_WS = RigidTransform(RollPitchYaw(0, 0, yaw), [0.55, 0.1, 0.0])
    rng = np.random.default_rng(3)
    site = _cubby(rng, X_WS, r=0.03, h=0.1, dense=False)
    support_z = site.payload_region.z
    target = _target(X_WS @ np.array([0.0, 0.0, support_z + SIZE[2] / 2]), yaw)
    return sp.SceneSpec(env_type=6, task="grasp", target=target, structure=site.parts)


def test_box_surface_points_cover_every_face_densely():
    points = sg._box_surface([0.2, 0.1, 0.02], spacing=0.008)
    half = np.array([0.1, 0.05, 0.01])
    # On the surface: one coordinate at its extreme, the others inside.
    on_face = np.isclose(np.abs(points), half).any(axis=1)
    assert on_face.all() and (np.abs(points) <= half + 1e-12).all()
    # No 2 x 1.8 cm finger cross-section fits between points of the large faces.
    top = points[np.isclose(points[:, 2], 0.01)]
    grid = np.stack(np.meshgrid(np.linspace(-0.09, 0.09, 40), [0.0]), -1).reshape(-1, 2)
    nearest = np.min(np.linalg.norm(top[None, :, :2] - grid[:, None], axis=2), axis=1)
    assert nearest.max() < 0.008


def test_the_hand_is_blocked_by_a_board_in_its_way_and_clear_without_it():
    # The hand points down (+z of G = -z of W), the TCP 5 cm above a board's top.
    X_WG = RigidTransform(RotationMatrix.MakeXRotation(np.pi), [0.5, 0.0, 0.15])
    board = sp.SceneObject(
        name="board",
        shape=sp.Box(size=[0.3, 0.3, BOARD]),
        X_WO=Transform(RigidTransform([0.5, 0.0, 0.09])),
        fixed=True,
    )
    points = sg.object_surface_points(board)
    assert sg.hand_clear(points, X_WG)
    # 6 cm lower the fingertips (9 mm past the TCP) are inside the board.
    X_low = RigidTransform(X_WG.rotation(), [0.5, 0.0, 0.09])
    assert not sg.hand_clear(points, X_low)
    # A board behind the hand blocks the sweep back along the approach only.
    X_under = RigidTransform(X_WG.rotation(), [0.5, 0.0, 0.09 - 0.15])
    assert sg.hand_clear(points, X_under, sweep=0.0)
    assert not sg.hand_clear(points, X_under, sweep=0.2)


def test_cubby_grasps_come_through_the_open_side_and_open_ones_from_above(box_grasps):
    mesh, grasps = box_grasps
    target_points = sg.target_surface_points(mesh)
    scene = _cubby_scene()
    X_WO = scene.target.X_WO.GetDeterministicValue()
    points = sg.scene_surface_points(scene)
    inside = sg.scene_grasp_candidates(
        grasps, X_WO, points, target_points, pregrasp=0.08
    )
    assert inside, "a 4 cm box in a roomy cubby must have a way in"
    x_S = scene.structure[0].X_WO.GetDeterministicValue().rotation().matrix()[:, 0]
    for grasp in inside:
        z = grasp.X_WG.rotation().matrix()[:, 2]
        # Never up from below, never from behind through the back wall.
        assert z[2] <= np.sin(sg.MAX_APPROACH_RISE) and z @ x_S > -0.5
    # Some come in through the open side (-x of the cubby's frame S) with a start
    # pose behind them that clears the cubby all the way in.
    rng = np.random.default_rng(0)
    p_WT = X_WO.translation()
    assert any(
        g.X_WG.rotation().matrix()[:, 2] @ x_S > 0.8
        and next(
            sg.scene_start_poses(rng, g.X_WG, points, p_WT, pregrasp=0.08, tries=40),
            None,
        )
        is not None
        for g in inside
    )
    # The same box alone on the table: top-down grasps are among the candidates.
    open_scene = sp.SceneSpec(task="grasp", target=_target([0.55, 0.1, 0.05]))
    X_WO = open_scene.target.X_WO.GetDeterministicValue()
    open_points = sg.scene_surface_points(open_scene)
    above = sg.scene_grasp_candidates(
        grasps, X_WO, open_points, target_points, pregrasp=0.08
    )
    assert len(above) > len(inside)
    assert min(g.X_WG.rotation().matrix()[:, 2][2] for g in above) < -0.95
    # Keys name the annotation, the turn about its contact line, the ordering.
    keys = [g.key for g in above]
    assert len(set(keys)) == len(keys)
    assert any(k.endswith("f") for k in keys) and any("+15" in k for k in keys)


def test_scene_grasp_cost_prefers_approaches_away_from_the_robot():
    p_WCom = np.array([0.55, 0.0, 0.1])
    X_WNominal = RigidTransform(
        RotationMatrix.MakeXRotation(np.pi), p_WCom + [0, 0, 0.3]
    )
    # Horizontal approaches at the centre of mass: away from the base (+x) and
    # towards it (-x), the fingers' axis horizontal in both.
    R_away = RotationMatrix(np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0.0]]))
    R_back = RotationMatrix.MakeZRotation(np.pi) @ R_away
    away = sg.scene_grasp_cost(
        RigidTransform(R_away, p_WCom), p_WCom=p_WCom, X_WNominal=X_WNominal
    )
    back = sg.scene_grasp_cost(
        RigidTransform(R_back, p_WCom), p_WCom=p_WCom, X_WNominal=X_WNominal
    )
    # Same distance from the centre of mass and travel; the turn from the nominal
    # pose differs by this much; the rest is the 2 for facing the robot.
    R_n = X_WNominal.rotation().inverse()
    turn = [(R_n @ R).ToAngleAxis().angle() for R in (R_away, R_back)]
    assert back - away == pytest.approx(2.0 + turn[1] - turn[0], abs=1e-6)
    assert back > away


def test_support_scene_keeps_what_the_target_stands_on(box_grasps):
    scene = _cubby_scene()
    support = sg.support_scene(scene)
    names = [p.name for p in support.structure]
    has_bottom = any(p.name == "cubby_bottom" for p in scene.structure)
    assert names == (["cubby_bottom"] if has_bottom else [])
    assert support.target == scene.target and not support.obstacles


def test_scene_points_clear_of_is_a_distance_test():
    points = sg.ScenePoints(np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]))
    assert points.clear_of(np.array([[0.05, 0.0, 0.0]]), margin=0.04)
    assert not points.clear_of(np.array([[0.05, 0.0, 0.0], [0.1, 0.0, 0.03]]), 0.04)
    assert sg.ScenePoints(np.zeros((0, 3))).clear_of(np.zeros((2, 3)), 1.0)
