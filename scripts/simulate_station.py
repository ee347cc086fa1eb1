"""Build the station around a hand-made scene, command the arm, and look at the clouds.

Run: ``python scripts/simulate_station.py`` (station settings: diagrams/station.yaml)
"""

from pathlib import Path

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator

import w2s_drake as w2s

SCENARIO = Path(__file__).resolve().parents[1] / "diagrams" / "station.yaml"


def main() -> None:
    # 1. A scene: a box to grasp and a can beside it, on the table (world z = 0).
    scene = w2s.SceneSpec(
        target=w2s.SceneObject(
            name="target",
            shape=w2s.Box(size=[0.05, 0.05, 0.1]),
            X_WO=Transform(RigidTransform([0.5, 0.0, 0.05])),
        ),
        obstacles=[
            w2s.SceneObject(
                name="can",
                shape=w2s.Cylinder(radius=0.035, length=0.12),
                X_WO=Transform(RigidTransform([0.5, 0.15, 0.06])),
            )
        ],
    )

    # 2. The station: plant, PD-controlled arm, gripper, wrist camera, perception,
    # its settings read from a scenario file with Drake's yaml_load_typed.
    station = w2s.build_station(scene, SCENARIO)
    context = station.diagram.CreateDefaultContext()
    station.set_default_state(context)

    # 3. Command a joint configuration a little off the home pose, gripper open.
    q_goal = w2s.Q_HOME + np.array([0.2, 0.1, 0.0, 0.1, 0.0, -0.1, 0.0])
    station.diagram.GetInputPort("panda_q_desired").FixValue(context, q_goal)
    station.diagram.GetInputPort("panda_v_desired").FixValue(context, np.zeros(7))
    station.diagram.GetInputPort("gripper_width_desired").FixValue(context, [0.08])

    # 4. Simulate one second and read the arm state and the segmented clouds.
    Simulator(station.diagram, context).AdvanceTo(1.0)
    q = station.diagram.GetOutputPort("panda_state").Eval(context)[:7]
    clouds = station.diagram.GetOutputPort("segmented_clouds").Eval(context)
    print(f"joint error after 1 s: {np.abs(q - q_goal).max() * 1e3:.2f} mrad")
    print(
        f"wrist camera: {clouds.target_W.raw_count} target, "
        f"{clouds.obstacles_W.raw_count} obstacle, {clouds.table_W.raw_count} table "
        "pixels"
    )
    print(f"target cloud centre in W: {clouds.target_W.points.mean(axis=0).round(3)}")


if __name__ == "__main__":
    main()
