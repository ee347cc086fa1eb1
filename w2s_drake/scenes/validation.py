"""Validation of a scene, generated or brought in: overlaps, robot clearance, reach.

``validate_scene`` reports, without raising:
- objects interpenetrating each other or the table (beyond a tolerance);
- objects overlapping the Panda at its home configuration;
- whether the Panda reaches the payload (TCP at the target's centre, or above the
  container) from any direction without touching anything else.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder

from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.decomposition import DecompositionConfig
from w2s_drake.scenes.generator import reach_point
from w2s_drake.scenes.reachability import RobotScene
from w2s_drake.scenes.scene_models import (
    AddScene,
    Interpenetration,
    find_interpenetrations,
)


@dc.dataclass
class ValidationReport:
    """What validate_scene found."""

    interpenetrations: list[Interpenetration]
    robot_overlaps: list[Interpenetration]
    reachable: bool

    @property
    def ok(self) -> bool:
        """True when nothing is wrong."""
        return not self.interpenetrations and not self.robot_overlaps and self.reachable

    def problems(self) -> list[str]:
        """One line per problem."""
        lines = [
            f"{a} and {b} interpenetrate by {1000 * d:.1f} mm"
            for a, b, d in self.interpenetrations
        ]
        lines += [
            f"{a} and {b} overlap with the robot at home by {1000 * d:.1f} mm"
            for a, b, d in self.robot_overlaps
        ]
        if not self.reachable:
            lines.append("the target is unreachable: no collision-free arm pose")
        return lines

    def to_dict(self) -> dict:
        """A JSON-friendly summary."""
        return dict(ok=self.ok, problems=self.problems())


def validate_scene(
    scene: sp.SceneSpec,
    *,
    tolerance: float = 1e-3,
    decomposition: DecompositionConfig | None = None,
    seed: int = 0,
) -> ValidationReport:
    """Checks a scene (see the module docstring).

    Args:
        scene: The scene.
        tolerance: Overlaps up to this depth (m) count as contact.
        decomposition: coacd parameters and cache for Mesh shapes.
        seed: Seed of the random IK starts.
    """
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    AddScene(scene=scene, plant=plant, decomposition=decomposition)
    plant.Finalize()
    diagram = builder.Build()
    context = plant.GetMyContextFromRoot(diagram.CreateDefaultContext())
    overlaps = find_interpenetrations(plant, context, tolerance=tolerance)
    robot = RobotScene(scene, decomposition=decomposition)
    robot_overlaps = robot.robot_interpenetrations(tolerance=tolerance)
    result = robot.reach(
        reach_point(scene, decomposition),
        approach_W=np.array([0.0, 0.0, -1.0]),
        cone=np.pi,
        rng=np.random.default_rng(seed),
        starts=5,
        allow_touching=scene.target.name if scene.task == "grasp" else None,
    )
    return ValidationReport(overlaps, robot_overlaps, result.reachable)
