"""Video of a run: a three-quarter view, footfalls under it, the numbers on screen.

The legs in their colours, the feet flashing on contact, ω, gait, time and
speed on screen, and a footfall strip under the picture.

GIF through Pillow, MP4 through imageio-ffmpeg (both in the ``robot`` extra).
Frames are captured during the run; the overlay and the strip are drawn at
the end, when the run's gait (from the feet's contacts) is known.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from ..checks import MissingExtra, refuse, show
from ..model import LEGS, ConfigError

if TYPE_CHECKING:
    from .body import Robot

WIDTH, HEIGHT = 640, 480
"""The video's size (pixels): the picture above, the footfall strip below."""
STRIP = 84
"""The footfall strip's height (pixels)."""
MIN_FRAMES_PER_STRIDE = 12
"""The automatic slow-motion factor makes a stride last at least this many frames."""
CAMERA = {"distance": 1.35, "azimuth": 135.0, "elevation": -22.0}
"""The tracking camera: in front of the robot and to its left, looking down (degrees, m)."""
STRIP_STRIDES = 3.0
"""How many strides the footfall strip shows, up to the frame's time."""


def slow_motion(omega: float, time_scale: float, fps: int) -> int:
    """The smallest whole slow-motion factor at which a stride spans ≥ 12 frames."""
    stride = 2 * math.pi / max(abs(float(omega)), 1e-3) * time_scale  # robot seconds
    return max(1, math.ceil(MIN_FRAMES_PER_STRIDE / (stride * fps)))


class VideoWriter:
    """Frames of the last ``seconds`` of video (``seconds / slow`` of robot time)."""

    def __init__(
        self, robot: Robot, path: Any, fps: int, seconds: float, slow: int | None = None
    ) -> None:
        from ..plot import LEG_COLORS

        self.robot, self.path, self.fps, self.seconds = robot, str(path), fps, seconds
        if not self.path.endswith((".gif", ".mp4")):
            raise refuse("video", self.path, "a path ending in .gif or .mp4")
        import os
        from pathlib import Path

        folder = Path(self.path).parent
        if not folder.is_dir() or not os.access(folder, os.W_OK):
            raise refuse("video", self.path, "a file in an existing folder you can write")
        if slow is not None and not (isinstance(slow, int) and 1 <= slow <= 100):
            raise refuse("slow_motion", slow, "a whole number from 1 to 100 (None: automatic)")
        self.slow = slow or slow_motion(robot.controller.omega, robot.time_scale, fps)
        self.frames: list[np.ndarray] = []
        self.times: list[float] = []
        self.renderer: Any = None
        self.next_t = 0.0
        m = robot.model
        self._colors = [np.array([*LEG_COLORS[leg], 1.0]) for leg in LEGS]
        for i, leg in enumerate(LEGS):
            for part in ("thigh", "shin"):
                body = m.body(f"{part}_{leg}").id
                for g in range(m.ngeom):
                    if m.geom_bodyid[g] == body:
                        m.geom_rgba[g] = self._colors[i]
        for name, shade in (
            ("pelvis", 0.62),
            ("girdle_H", 0.62),
            ("chest", 0.78),
            ("girdle_F", 0.78),
        ):
            # The trunk in greys (the hind half darker): the colours are the legs'.
            m.geom_rgba[m.geom(name).id] = (shade, shade, shade, 1.0)
        self._feet = [m.geom(f"foot_{leg}").id for leg in LEGS]
        self._camera: Any = None

    def robot_seconds(self) -> float:
        """The robot time the video covers (s)."""
        return self.seconds / self.slow

    def frame(self, t: float, t_end: float, contact: np.ndarray | None = None) -> None:
        """Render a frame if ``t`` is inside the filmed end of the run and one is due."""
        r = self.robot
        start = t_end - r.controller.model_time(self.robot_seconds())
        if t < start or t < self.next_t:
            return
        if self.renderer is None:
            self._open()
        self.next_t = max(t, start) + r.controller.model_time(1.0 / (self.fps * self.slow))
        m = r.model
        for i, g in enumerate(self._feet):
            # A foot flashes white on contact, dark in the air.
            on = contact is not None and bool(contact[i])
            m.geom_rgba[g] = (1.0, 1.0, 1.0, 1.0) if on else (0.12, 0.12, 0.12, 1.0)
        self.renderer.update_scene(r.data, camera=self._camera)
        self.frames.append(self.renderer.render().copy())
        self.times.append(t)

    def _open(self) -> None:
        r = self.robot
        mj = r.mj
        try:
            self.renderer = mj.Renderer(r.model, HEIGHT - STRIP, WIDTH)
        except Exception as exc:
            raise MissingExtra(
                f"offscreen rendering is not available ({show(str(exc))}): apt-get install "
                "libegl1 libegl-mesa0 and set MUJOCO_GL=egl (or osmesa), or leave out --video"
            ) from None
        cam = mj.MjvCamera()
        cam.type = mj.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = r.pelvis
        cam.distance, cam.azimuth, cam.elevation = (
            CAMERA["distance"],
            CAMERA["azimuth"],
            CAMERA["elevation"],
        )
        self._camera = cam

    def close(
        self,
        trace_t: np.ndarray | None = None,
        contact: np.ndarray | None = None,
        x: np.ndarray | None = None,
        omega: np.ndarray | None = None,
        gait: str = "",
    ) -> None:
        """Draw the overlay and the footfall strip, free the renderer and write the file.

        ``trace_t``, ``contact``, ``x``, ``omega``: the run's traces (model
        time, the debounced contacts, the trunk's position, ω); ``gait``: its
        label from the contacts.
        """
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        frames = self.frames
        if trace_t is not None and contact is not None and x is not None and omega is not None:
            frames = [
                self._compose(f, t, trace_t, contact, x, omega, gait)
                for f, t in zip(self.frames, self.times, strict=True)
            ]
        write_video(frames, self.path, self.fps)

    def _compose(
        self,
        picture: np.ndarray,
        t: float,
        trace_t: np.ndarray,
        contact: np.ndarray,
        x: np.ndarray,
        omega: np.ndarray,
        gait: str,
    ) -> np.ndarray:
        from PIL import Image, ImageDraw

        r = self.robot
        k = min(int(np.searchsorted(trace_t, t)), len(trace_t) - 1)
        w = float(omega[k])
        stride = 2 * math.pi / max(abs(w), 1e-3)
        k0 = int(np.searchsorted(trace_t, t - stride))
        span = r.seconds(float(trace_t[k] - trace_t[k0]))
        speed = float(x[k] - x[k0]) / span if span > 0 else 0.0
        img = Image.new("RGB", (WIDTH, HEIGHT), (255, 255, 255))
        img.paste(Image.fromarray(picture), (0, 0))
        draw = ImageDraw.Draw(img)
        font = _font()
        text = (
            f"ω = {w:.2f}   gait (contacts): {gait}   t = {t:.1f} ({r.seconds(t):.2f} s)   "
            f"speed {speed:.2f} m/s   ×{self.slow} slow"
        )
        draw.rectangle((0, 0, WIDTH, 22), fill=(255, 255, 255))
        draw.text((6, 3), text, fill=(0, 0, 0), font=font)
        self._strip(draw, font, t, trace_t, contact, stride)
        return np.asarray(img)

    def _strip(
        self,
        draw: Any,
        font: Any,
        t: float,
        trace_t: np.ndarray,
        contact: np.ndarray,
        stride: float,
    ) -> None:
        """Footfalls of the last strides up to ``t``: a row a leg, its colour in stance."""
        top, left, right = HEIGHT - STRIP + 4, 34, WIDTH - 6
        row = (STRIP - 8) / 4
        t0 = t - STRIP_STRIDES * stride
        cols = right - left
        ts = t0 + (np.arange(cols) + 0.5) * (t - t0) / cols
        idx = np.clip(np.searchsorted(trace_t, ts), 0, len(trace_t) - 1)
        valid = ts >= trace_t[0]
        for i, leg in enumerate(LEGS):
            y0 = top + i * row
            draw.text((4, y0 + 2), leg, fill=(0, 0, 0), font=font)
            color = tuple(int(255 * float(c)) for c in self._colors[i][:3])
            on = contact[idx, i] & valid
            for c in np.flatnonzero(on):
                draw.line((left + c, y0 + 2, left + c, y0 + row - 2), fill=color)
            draw.rectangle((left, y0 + 1, right, y0 + row - 1), outline=(180, 180, 180))
        draw.line((right, top, right, HEIGHT - 4), fill=(0, 0, 0), width=2)


def _font() -> Any:
    """Matplotlib's DejaVu Sans (it has ω and ×), 15 px; Pillow's own font where it is missing."""
    from matplotlib import font_manager
    from PIL import ImageFont

    try:
        return ImageFont.truetype(font_manager.findfont("DejaVu Sans"), 15)
    except OSError:
        return ImageFont.load_default(size=15)


def write_video(frames: list[np.ndarray], path: str, fps: int) -> None:
    """Write frames as a GIF (Pillow) or an MP4 (imageio with ffmpeg); aside, then renamed.

    A failed write leaves no partial file under ``path``.
    """
    from ..files import atomic

    if not frames:
        raise ConfigError("video: no frames (the run was shorter than one frame)")
    with atomic(path) as tmp:
        if path.endswith(".gif"):
            from PIL import Image

            imgs = [Image.fromarray(f) for f in frames]
            imgs[0].save(
                tmp,
                format="GIF",
                save_all=True,
                append_images=imgs[1:],
                duration=int(1000 / fps),
                loop=0,
            )
        else:
            try:
                import imageio.v2 as iio
            except ImportError:
                raise MissingExtra(
                    "writing .mp4 needs imageio with ffmpeg: pip install 'gaitmodes[robot]' "
                    "(or write a .gif)"
                ) from None
            iio.mimwrite(
                tmp,
                list(frames),
                fps=fps,
                format="FFMPEG",
                codec="libx264",
                macro_block_size=16,
            )
