"""Station benchmarks: the wrist perception per frame (render + noise + segmentation +
FPS; ``run_perception``) and the simulation speed with a 30 Hz camera-in-the-loop
controller (``run``)."""

import time

import numpy as np
from pydrake.common.schema import Transform
from pydrake.common.value import Value
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from w2s_drake.perception.point_cloud import SegmentedClouds
from w2s_drake.robot import panda
from w2s_drake.scenes import spec as sp
from w2s_drake.station.station import MakeStation, StationConfig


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


def bench_scene() -> sp.SceneSpec:
    """A target and two obstacles in front of the robot's home pose."""

    def box(name, p, size):
        return sp.SceneObject(
            name=name,
            shape=sp.Box(size=size),
            X_WO=Transform(RigidTransform([p[0], p[1], size[2] / 2])),
        )

    return sp.SceneSpec(
        env_type=0,
        target=box("target", (0.5, 0.0), [0.05, 0.05, 0.1]),
        obstacles=[
            box("left", (0.5, 0.15), [0.06, 0.06, 0.15]),
            box("right", (0.6, -0.15), [0.08, 0.05, 0.12]),
        ],
    )


def time_perception_frame(width: int, height: int, frames: int) -> dict[str, float]:
    """Mean ms per frame of rendering (depth + label) and of the perception step."""

    config = StationConfig()
    config.wrist_camera.width, config.wrist_camera.height = width, height
    station = MakeStation(scene=bench_scene(), config=config)
    context = station.diagram.CreateDefaultContext()
    station.set_default_state(context)
    sensor_context = station.wrist_sensor.GetMyContextFromRoot(context)
    perception_context = station.perception.GetMyContextFromRoot(context)
    depth_port = station.wrist_sensor.depth_image_32F_output_port()
    label_port = station.wrist_sensor.label_image_output_port()
    clouds_port = station.perception.GetOutputPort("segmented_clouds")
    clouds_port.Eval(perception_context)  # warm-up
    render, perceive = [], []
    for i in range(frames):
        # A new time invalidates every cached image and cloud: a fresh frame.
        context.SetTime(0.1 + i / 30.0)
        t0 = time.perf_counter()
        depth_port.Eval(sensor_context)
        label_port.Eval(sensor_context)
        t1 = time.perf_counter()
        clouds = clouds_port.Eval(perception_context)
        t2 = time.perf_counter()
        render.append(t1 - t0)
        perceive.append(t2 - t1)
    assert clouds.target_W.raw_count > 0, "the benchmark camera must see the target"
    render_ms, perceive_ms = 1e3 * np.mean(render), 1e3 * np.mean(perceive)
    key = f"{width}x{height}"
    return {
        f"perception_{key}_ms": round(render_ms + perceive_ms, 3),
        f"perception_{key}_render_ms": round(render_ms, 3),
        f"perception_{key}_noise_segment_fps_ms": round(perceive_ms, 3),
    }


def run_perception(quick: bool = False) -> dict[str, float]:
    """Figures: perception_<W>x<H>_ms (target <= 5 ms at 160x120), and its parts."""
    frames = 20 if quick else 200
    out: dict[str, float] = {}
    for width, height in ((160, 120), (320, 240)):
        out.update(time_perception_frame(width, height, frames))
    return out
