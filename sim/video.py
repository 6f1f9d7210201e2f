"""Offscreen video of a rollout: headless MuJoCo rendering streamed into an h264 mp4 (or a gif).

The OpenGL backend is chosen by the ``MUJOCO_GL`` environment variable, which MuJoCo reads
once, at the first ``import mujoco`` of the process. :func:`select_gl_backend` therefore has to
run before anything imports mujoco (``sim.runner``, ``sim.models``, the adapters ...): the CLI
calls it first thing, scripts call it before their other imports::

    from sim.video import select_gl_backend

    select_gl_backend()  # before the first `import mujoco`
    from sim.runner import prepare, run

This module imports mujoco only inside its functions, and never mediapy (0.6 s to import).

Conventions:

- frames are sampled at the simulated times ``t_k = t_0 + k * speedup / fps`` for
  ``k = 0 .. n-1`` with ``n = ceil((t_end - t_0) * fps / speedup)`` (at least 1): the video
  covers ``[t_0, t_end)``, a 2 s rollout at 30 fps gives exactly 60 frames; each frame shows
  the recorded sample at or before ``t_k``;
- one ``mujoco.Renderer`` with fast settings: shadows and reflections off (the scene XMLs set
  ``offsamples="0"``) and, where every light is directional, finite planes drawn with at
  most 8x8 grid cells on a private copy of the model (the plane's third size, a rendering
  detail: the floors' 0.1 m grid cost 20 % of the frame; pixels change by at most one level
  apart from a handful at the edges);
- each frame goes to ffmpeg (imageio-ffmpeg's static binary, mediapy.VideoWriter's command
  line: x264 preset ``superfast``, ``qp`` 20, rgb24 in, yuv420p converted by ffmpeg) as soon
  as it is rendered, by a writer thread: the next frame renders while ffmpeg reads the last
  (three frame buffers rotate; no frame list is kept);
- h264 is converted with the BT.709 matrix to limited ("tv") range and tagged so
  (:data:`COLOUR_TAGS`: primaries, transfer, matrix and range), so that players decode the
  colours that were rendered (ffmpeg's default conversion is BT.601, which players read as
  BT.709 when untagged); an ``.mp4``/``.mov`` is written with ``-movflags +faststart``: its
  index (``moov``) precedes the media (``mdat``), so a browser plays it while it downloads;
- textures are sampled from the nearest mipmap level (``GL_LINEAR_MIPMAP_NEAREST``) instead
  of blending two (MuJoCo's trilinear default): with Mesa's software rasteriser a textured
  floor costs 15 % less a frame, and pixels move by at most a few levels;
- the ghost is a second, translucent copy of the moving bodies (MuJoCo's dynamic geom
  category: bodies welded to the world are not repeated), drawn from ``ghost_qpos`` with a
  second ``MjData`` and ``mjv_addGeoms``, each of its geoms' alpha scaled by ``ghost_alpha``;
- the overlay is text (``overlay(t) -> str``, ``t`` the time of the sample shown) in the
  top-left corner on a darkened box: DejaVu Sans Mono (shipped with matplotlib), height / 40
  pixels (12 px at 480), rasterised once per character by Pillow, then composited with numpy
  (about 0.1 ms a frame). Every video carries the same text: the scenario, ``t`` and the
  reduced states with their units (:func:`rollout_overlay` for a run, :func:`log_overlay`
  for a replay or a clip rendered from an MCAP log);
- the target is drawn as markers (:class:`Marker`: translucent green spheres, an arrow for
  a heading) added to the renderer's scene after ``mjv_updateScene`` (``mjv_initGeom`` into
  ``scene.geoms``): no part of the model, so the physics, nq, nv, nu and body names are
  those of the XML. What the target is, each scenario declares (``Scenario.target``: the
  reduced state the scenarios' laws drive to, from their parameter values, set through the
  scenario's adapter): the upright pendulum, the block and the TORA at their equilibrium,
  the quadrotor hovering at (0, 0, z_d) with yaw phi_d, the car at the origin heading +x,
  the lane change's target lane where the manoeuvre ends;
- with no camera named, the free camera (the model's default azimuth, elevation and fovy)
  is aimed at the middle of everything the video shows and backed off until all of it is in
  view: every body, site and moving geom over every frame, the ghost's, and the markers
  (:func:`framing_camera`). The scenes' named cameras are placed to frame each scenario's
  default run and its target too (tests/sim/test_video.py projects every frame through
  each camera), except the cameras that follow a vehicle (the target then leaves them) and
  the rotor-limited quadrotor, which is lost at 6.5 s and leaves every fixed view;
- the file is written as ``<stem>.partial<suffix>`` next to ``path`` and renamed when ffmpeg
  has finished: an interrupted or failed render never leaves a truncated file under ``path``.
"""

from __future__ import annotations

import ctypes.util
import math
import os
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import mujoco

    from osmc.rollout import Rollout

__all__ = [
    "COLOUR_TAGS",
    "GL_PACKAGES",
    "FrameRenderer",
    "Marker",
    "VideoError",
    "VideoInfo",
    "frame_indices",
    "frame_times",
    "framing_camera",
    "gl_backend_in_use",
    "log_overlay",
    "log_target_markers",
    "overlay_box",
    "qpos_from_states",
    "render_rollout",
    "render_video",
    "rollout_overlay",
    "scenario_units",
    "select_gl_backend",
    "state_overlay",
    "target_markers",
]

#: What a Debian/Ubuntu machine needs for each headless backend.
GL_PACKAGES = {
    "egl": "libegl1 libgl1-mesa-dri libopengl0",
    "osmesa": "libosmesa6",
}
SUFFIX_CODECS = {".mp4": "h264", ".mov": "h264", ".mkv": "h264", ".gif": "gif"}
DEFAULT_PRESET = "superfast"  # veryfast: 40 % more encoder CPU, 20 % smaller files
DEFAULT_QP = 20
DEFAULT_GHOST_ALPHA = 0.35
_TIME_TOL = 1e-9  # s: a frame time within this of a sample time shows that sample
OVERLAY_FONT_DIVISOR = 40  # the overlay's font is height / 40 pixels (12 px at 480), >= 10
#: ffmpeg options tagging an h264 stream as BT.709, limited ("tv") range.
COLOUR_TAGS = (
    *("-color_primaries", "bt709", "-color_trc", "bt709"),
    *("-colorspace", "bt709", "-color_range", "tv"),
)


class VideoError(Exception):
    """A one-line, user-facing problem (bad camera, size, backend, path): the CLI prints it."""


@dataclass(frozen=True)
class VideoInfo:
    """What :func:`render_video` wrote: ``frames`` frames covering ``seconds_simulated`` of
    simulated time into ``path``; ``timings`` (wall seconds): ``setup`` (renderer and ffmpeg
    start), ``render`` (scene update, rendering, overlay), ``encode`` (writing frames to
    ffmpeg and waiting for it to finish), ``total``."""

    frames: int
    seconds_simulated: float
    path: Path
    timings: Mapping[str, float] = field(default_factory=dict)


# ---------------------------------------------------------------------------- GL backend
def gl_backend_in_use() -> str | None:
    """The backend the already imported mujoco renders with (``"egl"``, ``"osmesa"``,
    ``"glfw"``, ``"disabled"``), or ``None`` when mujoco is not imported yet."""
    if "mujoco" not in sys.modules:
        return None
    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:  # pragma: no cover - layout of other mujoco versions
        return os.environ.get("MUJOCO_GL", "").strip().lower() or "glfw"
    cls = getattr(gl_context, "GLContext", None)
    if cls is None:
        return "disabled"
    module = getattr(cls, "__module__", "") or ""
    name = module.rsplit(".", 1)[-1]
    if name in ("egl", "osmesa", "glfw", "cgl", "wgl"):
        return name
    # A placeholder class: the backend named by MUJOCO_GL failed to import.
    return getattr(gl_context, "_MUJOCO_GL", "") or "glfw"


def select_gl_backend() -> str:
    """Choose MuJoCo's headless OpenGL backend and return the one in effect.

    Must run before the first ``import mujoco`` of the process (MuJoCo reads ``MUJOCO_GL``
    only then). A ``MUJOCO_GL`` the user set is never changed. Otherwise, on Linux:
    ``egl`` where ``ctypes.util.find_library("EGL")`` finds libEGL, else ``osmesa`` where
    libOSMesa exists, else nothing is set (MuJoCo's default, glfw, which needs a display).
    A backend is only chosen where its library exists: ``MUJOCO_GL=egl`` without libEGL makes
    ``import mujoco`` itself fail, even for physics-only code.

    If mujoco is already imported nothing is set; the backend it uses is returned.
    """
    in_use = gl_backend_in_use()
    if in_use is not None:
        return in_use
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user:
        return user
    if sys.platform.startswith("linux"):
        if ctypes.util.find_library("EGL"):
            os.environ["MUJOCO_GL"] = "egl"
            return "egl"
        if ctypes.util.find_library("OSMesa"):
            os.environ["MUJOCO_GL"] = "osmesa"
            return "osmesa"
    return "glfw"


def _backend_hint(backend: str | None) -> str:
    hint = (
        f"headless rendering needs EGL (Debian packages {GL_PACKAGES['egl']}) or OSMesa "
        f"({GL_PACKAGES['osmesa']}, MUJOCO_GL=osmesa)"
    )
    if backend in (None, "", "glfw", "glx", "enable", "enabled", "on", "true", "1"):
        hint += (
            "; MUJOCO_GL was not set to egl/osmesa when mujoco was first imported: set it "
            "in the environment, or call sim.video.select_gl_backend() before importing mujoco"
        )
    return hint + "; `python -m sim.doctor` shows which backend works"


# ---------------------------------------------------------------------------- sampling
def _n_frames(span: float, fps: float, speedup: float) -> int:
    return max(1, math.ceil(span * fps / speedup - 1e-6))


def frame_times(times: np.ndarray, *, fps: float = 30.0, speedup: float = 1.0) -> np.ndarray:
    """The simulated time of every frame: ``t_0 + k * speedup / fps`` over ``[t_0, t_end)``."""
    times = np.asarray(times, dtype=float)
    n = _n_frames(float(times[-1] - times[0]), fps, speedup)
    return times[0] + np.arange(n) * (speedup / fps)


def frame_indices(times: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Index of the recorded sample at or before each time in ``at`` (the first sample for
    times before it, the last for times after the end)."""
    times = np.asarray(times, dtype=float)
    idx = np.searchsorted(times, np.asarray(at, dtype=float) + _TIME_TOL, side="right") - 1
    return np.clip(idx, 0, times.shape[0] - 1)


# ---------------------------------------------------------------------------- overlay text
def _mono_font_path() -> str | None:
    """DejaVu Sans Mono from matplotlib's data (found without importing matplotlib)."""
    import importlib.util

    spec = importlib.util.find_spec("matplotlib")
    for folder in (spec.submodule_search_locations or []) if spec else []:
        path = Path(folder) / "mpl-data" / "fonts" / "ttf" / "DejaVuSansMono.ttf"
        if path.is_file():
            return str(path)
    return None


class _TextDrawer:
    """White monospace text on a darkened box in the top-left corner of a frame.

    Each character is rasterised once by Pillow into an alpha mask (a glyph cache), each
    distinct line once into a row of masks; a frame then costs a few numpy operations per
    line (the text is composited with ``max``, exact for white text on the dark box). The
    box only grows, so it does not flicker as the numbers change width."""

    _MAX_LINES_CACHED = 4096

    def __init__(self, height: int) -> None:
        try:
            from PIL import Image, ImageDraw, ImageFont
        except ImportError as exc:  # pragma: no cover - Pillow comes with matplotlib
            raise VideoError(
                "the video overlay needs Pillow (pip install pillow); pass overlay=None"
            ) from exc
        size = max(10, height // OVERLAY_FONT_DIVISOR)
        path = _mono_font_path()
        font = ImageFont.truetype(path, size) if path else ImageFont.load_default(size=size)
        ascent, descent = font.getmetrics()
        self._cell_w = max(1, round(font.getlength("M")))
        self._line_h = ascent + descent + max(1, size // 6)
        self._pad = max(2, size // 3)
        self._font, self._image, self._draw = font, Image, ImageDraw
        self._glyphs: dict[str, np.ndarray] = {}
        self._lines: dict[str, np.ndarray] = {}
        self._box = (0, 0)

    def _glyph(self, ch: str) -> np.ndarray:
        mask = self._glyphs.get(ch)
        if mask is None:
            img = self._image.new("L", (self._cell_w, self._line_h), 0)
            self._draw.Draw(img).text((0, 0), ch, font=self._font, fill=255)
            mask = self._glyphs[ch] = np.asarray(img)
        return mask

    def _line(self, text: str) -> np.ndarray:
        mask = self._lines.get(text)
        if mask is None:
            if len(self._lines) >= self._MAX_LINES_CACHED:
                self._lines.clear()
            glyphs = [self._glyph(ch) for ch in text] or [self._glyph(" ")]
            mask = self._lines[text] = np.concatenate(glyphs, axis=1)[..., None]
        return mask

    def box_size(self, text: str) -> tuple[int, int]:
        """(height, width) in pixels of the box ``text`` needs (0, 0 for no text)."""
        lines = text.expandtabs(4).splitlines()
        if not lines:
            return 0, 0
        width = 2 * self._pad + self._cell_w * max(len(ln) for ln in lines)
        return 2 * self._pad + self._line_h * len(lines), width

    def __call__(self, frame: np.ndarray, text: str) -> None:
        lines = text.expandtabs(4).splitlines()
        if not lines:
            return
        pad, lh = self._pad, self._line_h
        fh, fw = frame.shape[:2]
        need_h, need_w = self.box_size(text)
        box_h, box_w = max(self._box[0], need_h), max(self._box[1], need_w)
        self._box = (box_h, box_w)
        box = frame[: min(fh, box_h), : min(fw, box_w)]
        box //= 3  # darken in place
        for row, line in enumerate(lines):
            y = pad + row * lh
            if y >= fh:
                break
            mask = self._line(line)
            h, w = min(lh, fh - y), min(mask.shape[1], fw - pad)
            if w <= 0:
                break
            region = frame[y : y + h, pad : pad + w]
            np.maximum(region, mask[:h, :w], out=region)


def overlay_box(texts: Iterable[str], height: int) -> tuple[int, int]:
    """(height, width) in pixels of the darkened top-left box the overlay draws over a frame
    ``height`` pixels tall once it has shown every text of ``texts`` (the box only grows)."""
    drawer = _TextDrawer(height)
    sizes = [drawer.box_size(text) for text in texts] or [(0, 0)]
    return max(h for h, _ in sizes), max(w for _, w in sizes)


# ---------------------------------------------------------------------------- encoding
class _Encoder:
    """ffmpeg (imageio-ffmpeg's static binary) reading raw RGB frames on stdin.

    The command line is mediapy.VideoWriter's (rawvideo rgb24 in; libx264 yuv420p at a fixed
    qp, or gif with a generated palette) with the BT.709 conversion and tags and, for mp4
    and mov, ``+faststart`` (module docstring), run directly: importing mediapy costs 0.6 s, a
    tenth of the time a whole 10 s video takes here. ffmpeg's messages go to a temporary file
    (a pipe nobody reads could fill and block it)."""

    def __init__(
        self, path: Path, *, width: int, height: int, fps: float, codec: str, preset: str, qp: int
    ) -> None:
        import subprocess
        import tempfile

        import imageio_ffmpeg

        self.path = path
        cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-nostdin", "-v", "error", "-f", "rawvideo"]
        cmd += ["-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", f"{fps}", "-i", "-", "-an"]
        if codec == "gif":
            cmd += ["-vf", "split[s0][s1];[s0]palettegen[p];[s1][p]paletteuse", "-f", "gif"]
        else:
            # RGB -> limited-range BT.709 YUV (swscale's default matrix is BT.601), tagged
            # as such in the stream, so that players decode the colours that were encoded.
            cmd += ["-vf", "scale=out_color_matrix=bt709:out_range=tv"]
            cmd += ["-vcodec", "libx264", "-pix_fmt", "yuv420p", "-qp", str(int(qp))]
            cmd += ["-preset", preset, *COLOUR_TAGS]  # the container follows the suffix
            if path.suffix.lower() in (".mp4", ".mov"):
                cmd += ["-movflags", "+faststart"]  # the index (moov) before the media (mdat)
        cmd += ["-y", str(path)]
        self._log = tempfile.TemporaryFile()
        try:
            self._proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=self._log)
        except OSError as exc:
            self._log.close()
            raise VideoError(f"{path}: cannot start ffmpeg ({cmd[0]}): {exc}") from exc

    def _message(self) -> str:
        self._log.seek(0)
        text = self._log.read().decode(errors="replace").strip()
        return " | ".join(text.splitlines()[-3:]) or f"exit status {self._proc.returncode}"

    def write(self, frame: np.ndarray) -> None:
        try:
            self._proc.stdin.write(memoryview(frame).cast("B"))
        except (BrokenPipeError, OSError) as exc:
            self._proc.wait()
            raise VideoError(f"{self.path}: ffmpeg stopped: {self._message()}") from exc

    def close(self) -> None:
        """Finish the file; raises VideoError when ffmpeg fails."""
        try:
            self._proc.stdin.close()
        except OSError:
            pass
        rc = self._proc.wait()
        try:
            if rc != 0:
                raise VideoError(f"{self.path}: ffmpeg failed: {self._message()}")
        finally:
            self._log.close()

    def kill(self) -> None:
        if self._proc.poll() is None:
            self._proc.kill()

    def abort(self) -> None:
        """Stop ffmpeg without finishing the file."""
        self._proc.kill()
        try:
            self._proc.stdin.close()
        except OSError:
            pass
        self._proc.wait()
        self._log.close()


class _PipeWriter:
    """Frames written to an :class:`_Encoder` by a thread, so that the next frame renders
    while ffmpeg reads the last one (the pipe write releases the GIL; ffmpeg encodes in its
    own process). ``buffers`` frames rotate: :meth:`frame` hands out the next free one,
    :meth:`submit` queues it; an ffmpeg failure is raised by the next call."""

    def __init__(self, encoder: _Encoder, shape: tuple[int, ...], *, buffers: int = 3) -> None:
        import queue
        import threading

        self._encoder = encoder
        self._frames = [np.empty(shape, dtype=np.uint8) for _ in range(buffers)]
        self._free: queue.Queue[int] = queue.Queue()
        for i in range(buffers):
            self._free.put(i)
        self._todo: queue.Queue[int | None] = queue.Queue()
        self._error: BaseException | None = None
        self.waited = 0.0  # s the renderer waited for a free buffer (ffmpeg behind)
        self._thread = threading.Thread(target=self._run, name="osmc-video-writer", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while (i := self._todo.get()) is not None:
            if self._error is None:
                try:
                    self._encoder.write(self._frames[i])
                except BaseException as exc:  # handed to the rendering thread
                    self._error = exc
            self._free.put(i)

    def _check(self) -> None:
        if self._error is not None:
            raise self._error

    def frame(self) -> tuple[int, np.ndarray]:
        self._check()
        t0 = time.perf_counter()
        i = self._free.get()
        self.waited += time.perf_counter() - t0
        return i, self._frames[i]

    def submit(self, i: int) -> None:
        self._check()
        self._todo.put(i)

    def finish(self) -> None:
        """Wait for every queued frame to be written (raises ffmpeg's error, if any)."""
        self.finish_quietly()
        self._check()

    def finish_quietly(self) -> None:
        if self._thread.is_alive():
            self._todo.put(None)
            self._thread.join()


# ---------------------------------------------------------------------------- targets
TARGET_RGBA = (0.15, 0.9, 0.3, 0.55)
"""Translucent green: the colour of the target markers."""


@dataclass(frozen=True)
class Marker:
    """A visual-only mark added to the rendered scene after ``mjv_updateScene``: no part of
    the model (its physics, nq, nv, nu and body names are untouched). A sphere of ``radius``
    m at ``pos`` (world frame, m) and, where ``direction`` is given, an arrow from ``pos`` to
    ``pos + direction`` (m)."""

    pos: tuple[float, float, float]
    radius: float
    direction: tuple[float, float, float] | None = None
    rgba: tuple[float, float, float, float] = TARGET_RGBA


def _point(model: mujoco.MjModel, data: mujoco.MjData, name: str) -> tuple[Any, Any]:
    """World position and orientation (3x3) of the site or body ``name``."""
    import mujoco

    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, name)
    if site >= 0:
        return data.site_xpos[site], data.site_xmat[site].reshape(3, 3)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    if body >= 0:
        return data.xpos[body], data.xmat[body].reshape(3, 3)
    raise KeyError(f"{name!r} is neither a site nor a body of the model")


def target_markers(
    scenario: Any, model: mujoco.MjModel, params: Mapping[str, float] | None = None
) -> tuple[Marker, ...]:
    """The markers of ``scenario``'s target (its ``target``, a :class:`sim.scenario.Target`;
    none for a scenario without one) on ``model``, with the parameter values ``params`` (missing
    names: the scenario's defaults). The target state is set on a scratch MjData by the
    scenario's adapter and only the kinematics are computed: nothing of ``model`` changes."""
    import mujoco

    target = getattr(scenario, "target", None)
    if target is None:
        return ()
    values = {**scenario.defaults(), **(params or {})}
    data = mujoco.MjData(model)
    scenario.adapter(model).set_state(data, [float(v) for v in target.state(values)])
    mujoco.mj_kinematics(model, data)
    markers = []
    for i, name in enumerate(target.points):
        pos, mat = _point(model, data, name)
        direction = None
        if i == 0 and target.heading > 0:
            direction = tuple(float(v) for v in target.heading * mat[:, 0])
        markers.append(Marker(tuple(float(v) for v in pos), target.radius, direction))
    return tuple(markers)


def log_target_markers(log: Any, model: mujoco.MjModel) -> tuple[Marker, ...]:
    """:func:`target_markers` of the scenario an MCAP log records, with the parameter values
    of its metadata; none where the scenario is not in this version's registry."""
    from sim.scenarios import load

    try:
        scenario = load(str(log.metadata.get("scenario", "")))
    except KeyError:
        return ()
    recorded = log.metadata.get("parameters") or {}
    params = {
        str(k): float(v["value"])
        for k, v in recorded.items()
        if isinstance(v, Mapping) and isinstance(v.get("value"), int | float)
    }
    return target_markers(scenario, model, params)


# ---------------------------------------------------------------------------- framing
def framing_camera(
    model: mujoco.MjModel,
    qpos: np.ndarray,
    *,
    markers: Sequence[Marker] = (),
    width: int = 640,
    height: int = 480,
    margin: float = 1.15,
) -> mujoco.MjvCamera:
    """MuJoCo's free camera, at the model's default azimuth, elevation and fovy, aimed at
    the centre of everything the frames show and backed off until all of it fits.

    "Everything": over the rows of ``qpos`` (N, nq), every body's and site's position and
    every geom of a moving body padded by its bounding radius, and each marker (padded by
    its radius, its arrow's tip included). The sphere around that box, seen from the
    camera's distance, fills at most ``1 / margin`` of the sine of the narrower half view
    angle (vertical ``fovy / 2``, or the horizontal one for a frame taller than wide)."""
    import mujoco

    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    mujoco.mjv_defaultFreeCamera(model, cam)
    data = mujoco.MjData(model)
    moving = model.body_weldid[model.geom_bodyid] != 0  # geoms of bodies with a joint
    pad = model.geom_rbound[moving][:, None]
    lows, highs = [], []
    for q in np.atleast_2d(np.asarray(qpos, dtype=float)):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        points = np.concatenate([data.xpos[1:], data.site_xpos])
        geoms = data.geom_xpos[moving]
        lows += [points.min(axis=0, initial=np.inf), (geoms - pad).min(axis=0, initial=np.inf)]
        highs += [points.max(axis=0, initial=-np.inf), (geoms + pad).max(axis=0, initial=-np.inf)]
    for m in markers:
        ends = [np.asarray(m.pos)]
        if m.direction is not None:
            ends.append(np.asarray(m.pos) + np.asarray(m.direction))
        lows += [e - m.radius for e in ends]
        highs += [e + m.radius for e in ends]
    lo, hi = np.min(lows, axis=0, initial=np.inf), np.max(highs, axis=0, initial=-np.inf)
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        return cam  # nothing to frame (no frame, no body but the world): MuJoCo's default
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-3 * float(model.stat.extent))
    half = 0.5 * math.radians(float(model.vis.global_.fovy))
    half = min(half, math.atan(math.tan(half) * width / height))
    cam.lookat[:] = 0.5 * (lo + hi)
    cam.distance = margin * radius / math.sin(half)
    return cam


# ---------------------------------------------------------------------------- rendering
def _camera_names(model: mujoco.MjModel) -> list[str]:
    return [model.camera(i).name for i in range(model.ncam)]


def _check_size(model: mujoco.MjModel, width: int, height: int) -> None:
    for name, value in (("width", width), ("height", height)):
        if not isinstance(value, int | np.integer) or value <= 0:
            raise VideoError(f"{name} must be a positive integer, got {value!r}")
    offw, offh = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
    if width > offw or height > offh:
        raise VideoError(
            f"{width}x{height} is larger than the model's offscreen buffer {offw}x{offh}; "
            f'the scene XML needs <visual><global offwidth="{max(width, offw)}" '
            f'offheight="{max(height, offh)}"/></visual>'
        )


def _coarse_plane_copy(model: mujoco.MjModel) -> mujoco.MjModel:
    """``model``, or a copy whose finite planes have at most 8x8 render grid cells when every
    light is directional (the lighting of a flat plane then does not depend on the grid)."""
    import mujoco

    planes = np.flatnonzero(model.geom_type == int(mujoco.mjtGeom.mjGEOM_PLANE))
    directional = int(mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    if planes.size == 0 or not np.all(model.light_type == directional):
        return model
    size = model.geom_size[planes]
    finite = (size[:, 0] > 0) & (size[:, 1] > 0)
    coarse = np.maximum(size[:, 2], size[:, :2].max(axis=1) / 4.0)
    change = finite & (coarse > size[:, 2])
    if not np.any(change):
        return model
    copy = model.__copy__()
    copy.geom_size[planes[change], 2] = coarse[change]
    return copy


def _nearest_mipmap_level(renderer: Any) -> bool:
    """Sample the renderer's 2D textures from the nearest mipmap level (bilinear within it)
    instead of MuJoCo's trilinear blend; False where that cannot be set (the renderer then
    keeps MuJoCo's filtering)."""
    try:
        import mujoco
        from OpenGL import GL

        context = renderer._mjr_context  # mujoco.Renderer's MjrContext and GL context
        gl = renderer._gl_context
        if context is None or gl is None:
            return False
        gl.make_current()
        kinds = np.asarray(context.textureType)[: context.ntexture]
        for tex, kind in zip(np.asarray(context.texture)[: context.ntexture], kinds, strict=True):
            if int(kind) == int(mujoco.mjtTexture.mjTEXTURE_2D):
                GL.glBindTexture(GL.GL_TEXTURE_2D, int(tex))
                GL.glTexParameteri(
                    GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_LINEAR_MIPMAP_NEAREST
                )
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
        return True
    except Exception:  # an optional speed-up: never a reason to fail a render
        return False


class FrameRenderer:
    """One headless renderer for ``model``: :meth:`render` draws one qpos (plus an optional
    translucent ghost qpos and text) into an RGB uint8 array of shape (height, width, 3).

    ``camera``: a camera name of the model, or ``None`` for MuJoCo's free camera: framed
    on a whole trajectory by :meth:`frame_run` (:func:`framing_camera`), else MuJoCo's
    default distance and angles aimed at the system's centre of mass in the first frame
    rendered and fixed from then on. ``markers`` (:class:`Marker`) are drawn into every
    frame (translucent geoms added to the scene, not to the model).
    Fast settings by default: ``shadows`` and ``reflections`` off, ``coarse_planes`` and
    ``fast_textures`` (see the module docstring; ``model`` itself is never modified). Use
    as a context manager or call :meth:`close` (it frees the OpenGL context).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        *,
        camera: str | None = None,
        width: int = 640,
        height: int = 480,
        ghost_alpha: float = DEFAULT_GHOST_ALPHA,
        shadows: bool = False,
        reflections: bool = False,
        coarse_planes: bool = True,
        fast_textures: bool = True,
        markers: Sequence[Marker] = (),
    ) -> None:
        import mujoco

        self._mj = mujoco
        self.markers = tuple(markers)
        _check_size(model, width, height)
        if coarse_planes:
            model = _coarse_plane_copy(model)
        if not 0.0 < ghost_alpha <= 1.0:
            raise VideoError(f"ghost_alpha must be in (0, 1], got {ghost_alpha!r}")
        cam = mujoco.MjvCamera()
        if camera is None:
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            mujoco.mjv_defaultFreeCamera(model, cam)
        else:
            cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, str(camera))
            if cam_id < 0:
                names = _camera_names(model)
                valid = ", ".join(names) if names else "none (the model defines no camera)"
                raise VideoError(
                    f"unknown camera {camera!r}; valid cameras: {valid} "
                    "(or no camera for the free camera)"
                )
            cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            cam.fixedcamid = cam_id
        self.model, self.width, self.height, self.camera = model, width, height, camera
        self._cam = cam
        self._aim = camera is None
        self._opt = mujoco.MjvOption()
        self._pert = mujoco.MjvPerturb()
        self._alpha = float(ghost_alpha)
        self._flags = {
            mujoco.mjtRndFlag.mjRND_SHADOW: int(bool(shadows)),
            mujoco.mjtRndFlag.mjRND_REFLECTION: int(bool(reflections)),
        }
        self._data = mujoco.MjData(model)
        self._ghost = mujoco.MjData(model)
        self._text: _TextDrawer | None = None
        try:
            self._renderer = mujoco.Renderer(model, height, width)
        except Exception as exc:
            backend = gl_backend_in_use()
            first = (str(exc).splitlines() or [""])[0]
            raise VideoError(
                f"no working OpenGL backend (MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}, "
                f"mujoco uses {backend}): {type(exc).__name__}: {first}; "
                f"{_backend_hint(backend)}"
            ) from exc
        if fast_textures:
            _nearest_mipmap_level(self._renderer)

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, *_: Any) -> None:
        self.close()

    def close(self) -> None:
        renderer = getattr(self, "_renderer", None)
        if renderer is not None:
            renderer.close()
            self._renderer = None

    def frame_run(self, qpos: np.ndarray) -> None:
        """Aim the free camera (``camera=None``) so that every row of ``qpos`` (N, nq) and the
        markers stay in view (:func:`framing_camera`); a named camera is left as it is."""
        if self.camera is None:
            self._cam = framing_camera(
                self.model, qpos, markers=self.markers, width=self.width, height=self.height
            )
            self._aim = False

    def _add_markers(self, scene: mujoco.MjvScene) -> None:
        mj = self._mj
        eye = np.eye(3).ravel()
        for m in self.markers:
            rgba = np.asarray(m.rgba, dtype=np.float32)
            pos = np.asarray(m.pos, dtype=float)
            if scene.ngeom >= scene.maxgeom:
                return
            g = scene.geoms[scene.ngeom]
            mj.mjv_initGeom(g, mj.mjtGeom.mjGEOM_SPHERE, np.full(3, m.radius), pos, eye, rgba)
            g.category = int(mj.mjtCatBit.mjCAT_DECOR)
            g.transparent = int(m.rgba[3] < 1.0)
            scene.ngeom += 1
            if m.direction is not None and scene.ngeom < scene.maxgeom:
                g = scene.geoms[scene.ngeom]
                mj.mjv_initGeom(g, mj.mjtGeom.mjGEOM_ARROW, np.zeros(3), pos, eye, rgba)
                mj.mjv_connector(
                    g, mj.mjtGeom.mjGEOM_ARROW, 0.5 * m.radius, pos, pos + np.asarray(m.direction)
                )
                g.category = int(mj.mjtCatBit.mjCAT_DECOR)
                g.transparent = int(m.rgba[3] < 1.0)
                scene.ngeom += 1

    def _pose(self, data: mujoco.MjData, qpos: np.ndarray, t: float) -> None:
        data.qpos[:] = qpos
        data.time = t
        self._mj.mj_fwdPosition(self.model, data)  # kinematics, COM (tracking cameras), lights

    def render(
        self,
        qpos: np.ndarray,
        *,
        ghost_qpos: np.ndarray | None = None,
        text: str | None = None,
        t: float = 0.0,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """The frame for ``qpos`` (nq,), with the ghost drawn from ``ghost_qpos`` and
        ``text`` in the corner; written into ``out`` (height, width, 3) uint8 if given."""
        mj = self._mj
        if self._renderer is None:
            raise VideoError("FrameRenderer.render called after close()")
        self._pose(self._data, qpos, t)
        if self._aim:  # the free camera looks at the system's COM in the first frame
            self._cam.lookat[:] = self._data.subtree_com[0]
            self._aim = False
        r = self._renderer
        r.update_scene(self._data, camera=self._cam, scene_option=self._opt)
        scene = r.scene
        if ghost_qpos is not None:
            self._pose(self._ghost, ghost_qpos, t)
            first = scene.ngeom
            mj.mjv_addGeoms(
                self.model, self._ghost, self._opt, self._pert, mj.mjtCatBit.mjCAT_DYNAMIC, scene
            )
            for j in range(first, scene.ngeom):
                g = scene.geoms[j]
                g.rgba[3] *= self._alpha
                g.transparent = 1
                g.castshadow = 0
        self._add_markers(scene)
        for flag, value in self._flags.items():
            scene.flags[flag] = value
        frame = r.render(out=out)
        if text:
            if self._text is None:
                self._text = _TextDrawer(self.height)
            self._text(frame, text)
        return frame


def _check_trajectory(what: str, qpos: Any, times: Any, nq: int) -> tuple[np.ndarray, np.ndarray]:
    q = np.asarray(qpos, dtype=float)
    t = np.asarray(times, dtype=float)
    if q.ndim != 2 or q.shape[1] != nq:
        raise VideoError(f"{what}qpos must have shape (N, {nq}) for this model, got {q.shape}")
    if t.ndim != 1 or t.shape[0] != q.shape[0] or t.shape[0] < 1:
        raise VideoError(
            f"{what}times must have shape ({q.shape[0]},) like {what}qpos, got {t.shape}"
        )
    if not np.all(np.isfinite(t)) or (t.shape[0] > 1 and not np.all(np.diff(t) > 0)):
        raise VideoError(f"{what}times must be finite and strictly increasing")
    return q, t


def render_video(
    path: str | os.PathLike,
    *,
    model: mujoco.MjModel,
    qpos: np.ndarray,
    times: np.ndarray,
    camera: str | None = None,
    width: int = 640,
    height: int = 480,
    fps: float = 30.0,
    speedup: float = 1.0,
    ghost_qpos: np.ndarray | None = None,
    ghost_times: np.ndarray | None = None,
    ghost_alpha: float = DEFAULT_GHOST_ALPHA,
    overlay: Callable[[float], str] | None = None,
    markers: Sequence[Marker] = (),
    progress: Callable[[int, int], None] | None = None,
    shadows: bool = False,
    reflections: bool = False,
    preset: str = DEFAULT_PRESET,
    qp: int = DEFAULT_QP,
) -> VideoInfo:
    """Render the trajectory ``qpos`` (N, nq) recorded at ``times`` (N,) into ``path``.

    The suffix picks the format: ``.mp4`` (also ``.mov``, ``.mkv``: h264, yuv420p BT.709,
    so width and height must be even) or ``.gif``. ``ghost_qpos`` (M, nq) is drawn
    translucent at ``ghost_times`` (M,; default ``times``, M = N). ``overlay(t)`` gives the
    text shown over the frame whose sample time is ``t``; ``markers`` are drawn into every
    frame (:func:`target_markers`); ``progress(done, total)`` is called after each frame.
    ``camera=None``: the free camera framed on every frame's qpos, the ghost's and the
    markers (:func:`framing_camera`). Frame sampling, the ghost, the encoding and the file
    handling: see the module docstring.

    Raises:
        VideoError: bad shapes or options, an unknown camera (the valid names listed), a
            size above the model's offscreen buffer (the offwidth/offheight needed named),
            no working OpenGL backend (the packages named), an ffmpeg failure.
    """
    t_start = time.perf_counter()
    out_path = Path(path)
    codec = SUFFIX_CODECS.get(out_path.suffix.lower())
    if codec is None:
        raise VideoError(
            f"{out_path}: unsupported video suffix {out_path.suffix!r}; "
            f"valid: {', '.join(SUFFIX_CODECS)}"
        )
    if not (math.isfinite(fps) and fps > 0):
        raise VideoError(f"fps must be > 0, got {fps!r}")
    if not (math.isfinite(speedup) and speedup > 0):
        raise VideoError(f"speedup must be > 0, got {speedup!r}")
    if codec == "h264" and (width % 2 or height % 2):
        raise VideoError(f"h264 needs an even width and height, got {width}x{height}")
    q, t = _check_trajectory("", qpos, times, model.nq)
    ghost_q = None
    if ghost_qpos is not None:
        ghost_q, ghost_t = _check_trajectory(
            "ghost_", ghost_qpos, t if ghost_times is None else ghost_times, model.nq
        )
    if not np.all(np.isfinite(q)):
        bad = int(np.argmax(~np.all(np.isfinite(q), axis=1)))
        raise VideoError(f"qpos is not finite from sample {bad} (t={t[bad]:.6g} s)")

    at = frame_times(t, fps=fps, speedup=speedup)
    idx = frame_indices(t, at)
    gidx = frame_indices(ghost_t, at) if ghost_q is not None else None
    n = at.shape[0]

    timings = {"setup": 0.0, "render": 0.0, "encode": 0.0}
    renderer = FrameRenderer(
        model,
        camera=camera,
        width=width,
        height=height,
        ghost_alpha=ghost_alpha,
        shadows=shadows,
        reflections=reflections,
        markers=markers,
    )
    partial = out_path.with_name(f"{out_path.stem}.partial{out_path.suffix}")
    encoder = writer = None
    done = False
    try:
        if camera is None:
            shown = [q[np.unique(idx)]]
            if ghost_q is not None:
                shown.append(ghost_q[np.unique(gidx)])
            renderer.frame_run(np.concatenate(shown))
        out_path.parent.mkdir(parents=True, exist_ok=True)
        encoder = _Encoder(
            partial, width=width, height=height, fps=fps, codec=codec, preset=preset, qp=qp
        )
        writer = _PipeWriter(encoder, (height, width, 3))
        t_loop = time.perf_counter()
        timings["setup"] = t_loop - t_start
        for k in range(n):
            i = int(idx[k])
            slot, frame = writer.frame()
            t0 = time.perf_counter()
            renderer.render(
                q[i],
                ghost_qpos=None if ghost_q is None else ghost_q[int(gidx[k])],
                text=None if overlay is None else overlay(float(t[i])),
                t=float(t[i]),
                out=frame,
            )
            timings["render"] += time.perf_counter() - t0
            writer.submit(slot)
            if progress is not None:
                progress(k + 1, n)
        t_close = time.perf_counter()
        writer.finish()
        waited, writer = writer.waited, None
        encoder.close()
        encoder = None
        # Waiting for ffmpeg: for a free frame buffer, then for the last frames and the end.
        timings["encode"] = waited + time.perf_counter() - t_close
        os.replace(partial, out_path)
        done = True
    except OSError as exc:
        raise VideoError(f"{out_path}: {exc.strerror or exc}") from exc
    finally:
        renderer.close()
        if writer is not None:  # failed or interrupted: stop ffmpeg, so that a write returns
            if encoder is not None:
                encoder.kill()
            writer.finish_quietly()
        if encoder is not None:
            encoder.abort()
        if not done:
            partial.unlink(missing_ok=True)
    timings["total"] = time.perf_counter() - t_start
    return VideoInfo(
        frames=n,
        seconds_simulated=n * speedup / fps,
        path=out_path,
        timings=timings,
    )


# ---------------------------------------------------------------------------- rollouts
def state_overlay(
    times: np.ndarray,
    signals: Mapping[str, np.ndarray],
    *,
    title: str = "",
    units: Mapping[str, str] | None = None,
) -> Callable[[float], str]:
    """``t -> text``: ``title``, ``t = ... s`` and each signal's value at the sample at or
    before ``t``, followed by its unit (``units[name]``; none where it has no entry or
    ``"-"``, a dimensionless quantity). ``signals`` maps a name to its samples at ``times``
    (a signal shorter than ``times``, an input, shows its last sample after its end)."""
    t = np.asarray(times, dtype=float)
    names = list(signals)
    columns = [np.asarray(signals[n], dtype=float) for n in names]
    units = units or {}
    suffix = [f" {units[n]}" if units.get(n, "-") not in ("", "-") else "" for n in names]
    width = max((len(n) for n in names), default=0)

    def text(time_s: float) -> str:
        i = int(frame_indices(t, np.array([time_s]))[0])
        lines = [title] if title else []
        lines.append(f"t = {time_s:7.3f} s")
        for name, col, unit in zip(names, columns, suffix, strict=True):
            lines.append(f"{name:<{width}} {col[min(i, col.shape[0] - 1)]: .4g}{unit}")
        return "\n".join(lines)

    return text


def scenario_units(scenario: Any, plant: Any = None) -> dict[str, str]:
    """The unit of each signal of a scenario, by name: the scenario's own ``units``, else
    its reduced plant's, else :func:`sim.units.units` of its model stem (the precedence
    the MCAP log writer uses for its ``units`` metadata)."""
    from sim.units import units

    return dict(
        getattr(scenario, "units", None)
        or getattr(plant, "units", None)
        or units(getattr(scenario, "model", ""))
    )


def rollout_overlay(
    rollout: Rollout,
    *,
    signals: Sequence[str] | None = None,
    title: str | None = None,
    units: Mapping[str, str] | None = None,
) -> Callable[[float], str]:
    """``t -> text``: the title (default: the scenario name), ``t = ... s`` and each signal's
    value at the sample at or before ``t`` with its unit (default: the reduced states, at
    most six; ``units`` default: :func:`sim.units.units` of the rollout's model)."""
    from sim.units import units as model_units

    names = list(rollout.state_names[:6] if signals is None else signals)
    columns = {n: np.asarray(rollout.signal(n)) for n in names}  # KeyError lists valid names
    head = title if title is not None else str(rollout.metadata.get("scenario", ""))
    if units is None:
        units = model_units(str(rollout.metadata.get("model", "")))
    return state_overlay(np.asarray(rollout.t), columns, title=head, units=units)


def log_overlay(log: Any, *, backend: str = "mujoco") -> Callable[[float], str]:
    """``t -> text`` for a video rendered from an MCAP log (:func:`sim.replay.open_log`):
    the scenario name, ``t`` and the first six reduced states of ``/<backend>/state``, with
    the units of the log's ``units`` metadata (else each field's schema unit)."""
    channel = log[f"/{backend}/state"]
    names = channel.fields()[:6]
    from sim.log import REDUCED_UNITS

    recorded = log.metadata.get("units")
    units = {}
    for n in names:
        unit = recorded.get(n) if isinstance(recorded, Mapping) else None
        unit = str(unit) if unit is not None else channel.unit(n)
        units[n] = "" if unit == REDUCED_UNITS else unit
    return state_overlay(
        channel.t,
        {n: channel.field(n) for n in names},
        title=str(log.metadata.get("scenario", "")),
        units=units,
    )


def qpos_from_states(adapter: Any, model: mujoco.MjModel, states: np.ndarray) -> np.ndarray:
    """qpos (N, nq) of reduced states (N, n) through the adapter's ``set_state`` (the ghost of
    a reduced-model rollout)."""
    import mujoco

    data = mujoco.MjData(model)
    out = np.empty((states.shape[0], model.nq))
    for row, x in enumerate(states):
        adapter.set_state(data, x.tolist())
        out[row] = data.qpos
    return out


def render_rollout(
    path: str | os.PathLike,
    prepared: Any,
    rollout: Rollout,
    *,
    ghost: Rollout | None = None,
    camera: str | None = None,
    overlay: Callable[[float], str] | bool = True,
    target: bool = True,
    fps: float = 30.0,
    speedup: float = 1.0,
    **options: Any,
) -> VideoInfo:
    """Render ``rollout`` of ``prepared`` (a :class:`sim.runner.Prepared`) on the scenario's
    scene model (``models/<stem>/scene.xml``: same bodies and joints as the system model).

    qpos comes from ``rollout.channels['qpos']`` (the MuJoCo backend); a rollout without it
    (the analytic backend) and ``ghost`` have their reduced states mapped to qpos by the
    scenario's adapter (``set_state`` on a scratch ``MjData``, then ``data.qpos``).
    ``overlay``: True for the scenario, the time and the states with their units
    (:func:`rollout_overlay`, units of :func:`scenario_units`), False for none, or a
    callable. ``target``: draw the scenario's target (:func:`target_markers`, with the
    parameter values ``prepared`` was built with). ``options`` go to :func:`render_video`
    (width, height, progress, ...).
    """
    from sim.models import load_model, model_path

    stem = prepared.scenario.model
    scene = load_model(stem, scene=True)
    system = prepared.model
    if scene.nq != system.nq:
        raise VideoError(
            f"{model_path(stem, scene=True)}: the scene has nq={scene.nq} but the system model "
            f"has nq={system.nq}; the scene must add no joints"
        )
    at = frame_times(rollout.t, fps=fps, speedup=speedup)
    adapter = None

    def mapped(r: Rollout) -> tuple[np.ndarray, np.ndarray]:
        nonlocal adapter
        if adapter is None:
            adapter = prepared.scenario.adapter(system)
        # Only the samples the frames show, and the last one (it fixes the span).
        rows = np.unique(np.append(frame_indices(r.t, at), len(r.t) - 1))
        return qpos_from_states(adapter, system, np.asarray(r.x)[rows]), np.asarray(r.t)[rows]

    if "qpos" in rollout.channels:
        qpos, times = np.asarray(rollout.channels["qpos"]), np.asarray(rollout.t)
    else:
        qpos, times = mapped(rollout)
    ghost_qpos = ghost_times = None
    if ghost is not None:
        ghost_qpos, ghost_times = mapped(ghost)
    if overlay is True:
        units = scenario_units(prepared.scenario, prepared.case.plant)
        text: Callable[[float], str] | None = rollout_overlay(rollout, units=units)
    elif overlay is False:
        text = None
    else:
        text = overlay
    return render_video(
        path,
        model=scene,
        qpos=qpos,
        times=times,
        camera=camera,
        fps=fps,
        speedup=speedup,
        ghost_qpos=ghost_qpos,
        ghost_times=ghost_times,
        overlay=text,
        markers=target_markers(prepared.scenario, scene, prepared.params) if target else (),
        **options,
    )
