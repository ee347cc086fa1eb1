"""Station benchmarks: simulation speed with a 30 Hz camera-in-the-loop controller."""

import time

import numpy as np
from pydrake.common.value import Value
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from w2s_drake.perception.point_cloud import SegmentedClouds
from w2s_drake.robot import panda


class CloudConsumingController(LeafSystem):
    """A stand-in for a learnt skill's timing: every 1/rate s it reads the segmented
    clouds (which renders and perceives a wrist frame) and commands a slow joint
    motion around ``q0``.

    .. pydrake_system::

        name: CloudConsumingController
        input_ports:
        - segmented_clouds
        output_ports:
        - q_desired
        - v_desired
    """

    def __init__(self, *, q0: np.ndarray, rate_hz: float = 30.0):
        super().__init__()
        self._q0 = np.asarray(q0, float)
        self._clouds_port = self.DeclareAbstractInputPort(
            "segmented_clouds", Value(SegmentedClouds(*[None] * 4))
        )
        self._q = self.DeclareDiscreteState(self._q0)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate_hz, 0.0, self._update)
        self.DeclareStateOutputPort("q_desired", self._q)
        self.DeclareVectorOutputPort("v_desired", BasicVector(7), self._calc_v)
        self.frames = 0

    def _update(self, context, state) -> None:
        clouds = self._clouds_port.Eval(context)
        self.frames += 1
        t = context.get_time()
        offset = (
            0.15 * np.sin(2 * np.pi * 0.25 * t) * np.array([1, 0.5, 1, 0.5, 1, 1, 1])
        )
        if clouds.target_W.empty:
            offset *= 0.0  # nothing seen: hold still (never happens in the benchmark)
        state.get_mutable_vector(self._q).SetFromVector(self._q0 + offset)

    def _calc_v(self, context, output) -> None:
        output.SetFromVector(np.zeros(7))


def station_real_time_factor(*, time_step: float, sim_seconds: float) -> float:
    """Simulated / wall seconds of the station with the 30 Hz camera controller."""
    from w2s_drake.diagrams import MakeStation, StationConfig
    from w2s_drake.perception.benchmarks import bench_scene

    config = StationConfig()
    config.plant.time_step = time_step
    station = MakeStation(scene=bench_scene(), config=config)
    builder = DiagramBuilder()
    plant_station = builder.AddSystem(station.diagram)
    controller = builder.AddSystem(CloudConsumingController(q0=panda.Q_HOME))
    builder.Connect(
        plant_station.GetOutputPort("segmented_clouds"),
        controller.GetInputPort("segmented_clouds"),
    )
    builder.Connect(
        controller.GetOutputPort("q_desired"),
        plant_station.GetInputPort("panda_q_desired"),
    )
    builder.Connect(
        controller.GetOutputPort("v_desired"),
        plant_station.GetInputPort("panda_v_desired"),
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    station.set_default_state(context)
    plant_station.GetInputPort("gripper_width_desired").FixValue(
        plant_station.GetMyMutableContextFromRoot(context), [0.08]
    )
    simulator = Simulator(diagram, context)
    simulator.AdvanceTo(0.2)  # warm-up
    start = time.perf_counter()
    simulator.AdvanceTo(0.2 + sim_seconds)
    return sim_seconds / (time.perf_counter() - start)


def run(quick: bool = False) -> dict[str, float]:
    """station_camera_real_time_factor (target >= 5 on one core) at the default
    plant time step."""
    from w2s_drake.diagrams import StationConfig

    seconds = 1.0 if quick else 4.0
    default_dt = StationConfig().plant.time_step
    return {
        "station_camera_real_time_factor": round(
            station_real_time_factor(time_step=default_dt, sim_seconds=seconds), 2
        ),
        "station_camera_real_time_factor_dt1ms": round(
            station_real_time_factor(time_step=1e-3, sim_seconds=seconds), 2
        ),
        "station_time_step_s": default_dt,
    }
