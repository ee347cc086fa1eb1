"""Perception benchmarks: wrist render + noise + segmentation + FPS per frame."""

import time

import numpy as np
from pydrake.common.schema import Transform
from pydrake.math import RigidTransform

from w2s_drake.scenes import spec as sp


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
    from w2s_drake.diagrams import MakeStation, StationConfig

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


def run(quick: bool = False) -> dict[str, float]:
    """Figures: perception_<W>x<H>_ms (target <= 5 ms at 160x120), and its parts."""
    frames = 20 if quick else 200
    out: dict[str, float] = {}
    for width, height in ((160, 120), (320, 240)):
        out.update(time_perception_frame(width, height, frames))
    return out
