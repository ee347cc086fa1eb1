"""Offscreen videos: a LeafSystem that records a camera's RGB frames, then an MP4."""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np
from pydrake.common.value import Value
from pydrake.systems.framework import LeafSystem
from pydrake.systems.sensors import ImageRgba8U

from w2s_drake.fileio import atomic_write


class VideoRecorder(LeafSystem):
    """Grabs the RGB image on its input at ``fps`` during a simulation.

    .. pydrake_system::

        name: VideoRecorder
        input_ports:
        - rgb_image

    Frames are kept on the system (a sink for one simulation, like Drake's own
    VideoWriter, which needs OpenCV; this one writes through imageio-ffmpeg's bundled
    ffmpeg). ``save`` writes them as H.264 MP4 atomically.
    """

    def __init__(self, *, width: int, height: int, fps: float = 30.0):
        super().__init__()
        self._fps = fps
        self._frames: list[np.ndarray] = []
        self._image_port = self.DeclareAbstractInputPort(
            "rgb_image", Value(ImageRgba8U(width, height))
        )
        self.DeclarePeriodicPublishEvent(1.0 / fps, 0.0, self._grab)

    def _grab(self, context) -> None:
        image = self._image_port.Eval(context)
        self._frames.append(np.array(image.data[:, :, :3], copy=True))

    def clear(self) -> None:
        """Forgets the frames grabbed so far (a new episode begins)."""
        self._frames = []

    @property
    def num_frames(self) -> int:
        return len(self._frames)

    def frame(self, i: int) -> np.ndarray:
        """The i-th frame, (H, W, 3) uint8."""
        return self._frames[i]

    def save(self, path: str | Path) -> Path:
        """Writes the frames to an H.264 MP4 atomically."""
        path = Path(path)
        if path.suffix != ".mp4":
            raise ValueError(f"video path must end in .mp4, got {str(path)!r}")
        if not self._frames:
            raise RuntimeError("VideoRecorder.save: no frames were recorded")

        def write(tmp: Path) -> None:
            with imageio.get_writer(
                tmp, format="FFMPEG", fps=self._fps, macro_block_size=8
            ) as writer:
                for frame in self._frames:
                    writer.append_data(frame)

        atomic_write(path, write)
        return path
