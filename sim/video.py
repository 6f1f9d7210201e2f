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
- textures are sampled from the nearest mipmap level (``GL_LINEAR_MIPMAP_NEAREST``) instead
  of blending two (MuJoCo's trilinear default): with Mesa's software rasteriser a textured
  floor costs 15 % less a frame, and pixels move by at most a few levels;
- the ghost is a second, translucent copy of the moving bodies (MuJoCo's dynamic geom
  category: bodies welded to the world are not repeated), drawn from ``ghost_qpos`` with a
  second ``MjData`` and ``mjv_addGeoms``, each of its geoms' alpha scaled by ``ghost_alpha``;
- the overlay is text (``overlay(t) -> str``, ``t`` the time of the sample shown) in the
  top-left corner on a darkened box: DejaVu Sans Mono (shipped with matplotlib) rasterised
  once per character by Pillow, then composited with numpy (about 0.1 ms a frame);
- the file is written as ``<stem>.partial<suffix>`` next to ``path`` and renamed when ffmpeg
  has finished: an interrupted or failed render never leaves a truncated file under ``path``.
"""

from __future__ import annotations

import ctypes.util
import math
import os
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    import mujoco

    from osmc.rollout import Rollout

__all__ = [
    "GL_PACKAGES",
    "FrameRenderer",
    "VideoError",
    "VideoInfo",
    "frame_indices",
    "frame_times",
    "gl_backend_in_use",
    "qpos_from_states",
    "render_rollout",
    "render_video",
    "rollout_overlay",
    "select_gl_backend",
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
        size = max(10, height // 32)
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

    def __call__(self, frame: np.ndarray, text: str) -> None:
        lines = text.expandtabs(4).splitlines()
        if not lines:
            return
        pad, lh = self._pad, self._line_h
        fh, fw = frame.shape[:2]
        need_w = 2 * pad + self._cell_w * max(len(ln) for ln in lines)
        need_h = 2 * pad + lh * len(lines)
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


# ---------------------------------------------------------------------------- encoding
class _Encoder:
    """ffmpeg (imageio-ffmpeg's static binary) reading raw RGB frames on stdin.

    The command line is mediapy.VideoWriter's (rawvideo rgb24 in; libx264 yuv420p at a fixed
    qp, or gif with a generated palette), run directly: importing mediapy costs 0.6 s, a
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
            cmd += ["-vcodec", "libx264", "-pix_fmt", "yuv420p", "-qp", str(int(qp))]
            cmd += ["-preset", preset]  # the container follows the suffix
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

    ``camera``: a camera name of the model, or ``None`` for MuJoCo's default free camera
    (distance and angles from the model's extent), aimed at the system's centre of mass in
    the first frame rendered and fixed from then on.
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
    ) -> None:
        import mujoco

        self._mj = mujoco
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
    progress: Callable[[int, int], None] | None = None,
    shadows: bool = False,
    reflections: bool = False,
    preset: str = DEFAULT_PRESET,
    qp: int = DEFAULT_QP,
) -> VideoInfo:
    """Render the trajectory ``qpos`` (N, nq) recorded at ``times`` (N,) into ``path``.

    The suffix picks the format: ``.mp4`` (also ``.mov``, ``.mkv``: h264, yuv420p, so width
    and height must be even) or ``.gif``. ``ghost_qpos`` (M, nq) is drawn translucent at
    ``ghost_times`` (M,; default ``times``, M = N). ``overlay(t)`` gives the text shown over
    the frame whose sample time is ``t``; ``progress(done, total)`` is called after each
    frame. Frame sampling, the ghost and the file handling: see the module docstring.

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
    )
    partial = out_path.with_name(f"{out_path.stem}.partial{out_path.suffix}")
    encoder = writer = None
    done = False
    try:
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
def rollout_overlay(
    rollout: Rollout, *, signals: Sequence[str] | None = None, title: str | None = None
) -> Callable[[float], str]:
    """``t -> text``: the title (default: the scenario name), ``t = ... s`` and each signal's
    value at the sample at or before ``t`` (default: the reduced states, at most six)."""
    names = list(rollout.state_names[:6] if signals is None else signals)
    columns = [np.asarray(rollout.signal(n)) for n in names]  # KeyError lists valid names
    t = np.asarray(rollout.t)
    head = title if title is not None else str(rollout.metadata.get("scenario", ""))
    width = max((len(n) for n in names), default=0)

    def text(time_s: float) -> str:
        i = int(frame_indices(t, np.array([time_s]))[0])
        lines = [head] if head else []
        lines.append(f"t = {time_s:7.3f} s")
        for name, col in zip(names, columns, strict=True):
            lines.append(f"{name:<{width}} {col[min(i, col.shape[0] - 1)]: .4g}")
        return "\n".join(lines)

    return text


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
    fps: float = 30.0,
    speedup: float = 1.0,
    **options: Any,
) -> VideoInfo:
    """Render ``rollout`` of ``prepared`` (a :class:`sim.runner.Prepared`) on the scenario's
    scene model (``models/<stem>/scene.xml``: same bodies and joints as the system model).

    qpos comes from ``rollout.channels['qpos']`` (the MuJoCo backend); a rollout without it
    (the analytic backend) and ``ghost`` have their reduced states mapped to qpos by the
    scenario's adapter (``set_state`` on a scratch ``MjData``, then ``data.qpos``).
    ``overlay``: True for the time and the states (:func:`rollout_overlay`), False for none,
    or a callable. ``options`` go to :func:`render_video` (width, height, progress, ...).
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
        text: Callable[[float], str] | None = rollout_overlay(rollout)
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
        **options,
    )
