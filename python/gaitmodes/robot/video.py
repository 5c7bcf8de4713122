"""Video of a run from an offscreen camera: GIF (Pillow) or MP4 (imageio-ffmpeg)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..checks import MissingExtra, refuse, show
from ..model import ConfigError

if TYPE_CHECKING:
    from .body import Robot


class VideoWriter:
    """Frames of the last ``seconds`` of robot time from the side camera."""

    def __init__(self, robot: Robot, path: Any, fps: int, seconds: float) -> None:
        self.robot, self.path, self.fps, self.seconds = robot, str(path), fps, seconds
        if not self.path.endswith((".gif", ".mp4")):
            raise refuse("video", self.path, "a path ending in .gif or .mp4")
        self.frames: list[np.ndarray] = []
        self.renderer: Any = None
        self.next_t = 0.0

    def frame(self, t: float, t_end: float) -> None:
        """Render a frame if ``t`` is inside the filmed end of the run and one is due."""
        r = self.robot
        start = t_end - r.controller.model_time(self.seconds)
        if t < start or t < self.next_t:
            return
        if self.renderer is None:
            try:
                self.renderer = r.mj.Renderer(r.model, 240, 320)
            except Exception as exc:
                raise MissingExtra(
                    f"offscreen rendering is not available ({show(str(exc))}): apt-get install "
                    "libegl1 libegl-mesa0 and set MUJOCO_GL=egl (or osmesa), or leave out --video"
                ) from None
        self.next_t = max(t, start) + r.controller.model_time(1.0 / self.fps)
        self.renderer.update_scene(r.data, camera="side")
        self.frames.append(self.renderer.render().copy())

    def close(self) -> None:
        """Free the renderer and write the file."""
        if self.renderer is not None:
            self.renderer.close()
        write_video(self.frames, self.path, self.fps)


def write_video(frames: list[np.ndarray], path: str, fps: int) -> None:
    """Write frames as a GIF (Pillow) or an MP4 (imageio with ffmpeg)."""
    if path.endswith(".gif"):
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        if not imgs:
            raise ConfigError("video: no frames (the run was shorter than one frame)")
        imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
        return
    try:
        import imageio.v3 as iio  # type: ignore[import-not-found]
    except ImportError:
        raise MissingExtra(
            "writing .mp4 needs imageio with ffmpeg: pip install imageio imageio-ffmpeg "
            "(or write a .gif)"
        ) from None
    iio.imwrite(path, np.stack(frames), fps=fps)
