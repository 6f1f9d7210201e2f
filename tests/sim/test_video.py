"""Offscreen video and the environment doctor.

pytest has usually imported mujoco (without MUJOCO_GL) before this module runs, and MuJoCo
reads MUJOCO_GL only at its first import: every rendering check therefore runs once, in one
subprocess started with MUJOCO_GL set to a backend that renders here (EGL first), and writes
its measurements as JSON; the tests below assert on them. Only if no backend renders a frame
on this machine are the rendering tests skipped.
"""

from __future__ import annotations

import ctypes.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim.doctor import doctor, probe_gl_backend
from sim.video import frame_indices, frame_times

pytestmark = pytest.mark.video

ROOT = Path(__file__).resolve().parents[2]
FPS, DURATION = 30, 2.0

_WORKER = r"""
import hashlib, json, sys
from pathlib import Path
import imageio_ffmpeg
import numpy as np
from sim.models import load_model
from sim.runner import prepare, run
from sim.video import FrameRenderer, VideoError, gl_backend_in_use, render_rollout, render_video

out, tmp = {}, Path(sys.argv[1])
out["backend"] = gl_backend_in_use()

def frames_of(path):
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    for raw in gen:
        yield np.frombuffer(raw, np.uint8).reshape(h, w, 3)

p = prepare("inverted-pendulum/hjb")
r = run(p, "mujoco", duration=2.0)
info = render_rollout(tmp / "p.mp4", p, r, camera="side", fps=30, overlay=False)
out["info"] = [info.frames, info.seconds_simulated, str(info.path)]
# The angle each frame shows: the recorded sample at or before k / fps.
idx = np.searchsorted(r.t, np.arange(info.frames) / 30 + 1e-9, side="right") - 1
out["angle"] = r.channels["qpos"][idx, 0].tolist()
diffs, prev, n = [], None, 0
for f in frames_of(tmp / "p.mp4"):
    out["size"] = [f.shape[1], f.shape[0]]
    if prev is not None:
        diffs.append(int(np.abs(f.astype(np.int16) - prev).max()))
    prev, n = f.astype(np.int16), n + 1
out["decoded_frames"], out["pair_max_diff"] = n, diffs
render_rollout(tmp / "p2.mp4", p, r, camera="side", fps=30, overlay=False)
out["same_file"] = (tmp / "p.mp4").read_bytes() == (tmp / "p2.mp4").read_bytes()

scene = load_model("inverted_pendulum", scene=True)
out["cameras"] = [scene.camera(i).name for i in range(scene.ncam)]
out["offscreen"] = [int(scene.vis.global_.offwidth), int(scene.vis.global_.offheight)]
q0 = r.channels["qpos"][0]
firsts = []
for _ in range(2):
    with FrameRenderer(scene, camera="side") as fr:
        firsts.append(hashlib.sha256(fr.render(q0).tobytes()).hexdigest())
out["first_frames"] = firsts

with FrameRenderer(scene, camera="side") as fr:
    plain = fr.render(np.array([0.3])).astype(np.int16)
    ghosted = fr.render(np.array([0.3]), ghost_qpos=np.array([-0.6])).astype(np.int16)
    opaque = fr.render(np.array([-0.6])).astype(np.int16)
ghost_px = np.any(ghosted != plain, axis=2)
moved_px = np.any(opaque != plain, axis=2)  # where a rod at -0.6 differs from the scene
out["ghost_pixels"] = int(ghost_px.sum())
out["ghost_inside_rod"] = int((ghost_px & moved_px).sum())
out["ghost_vs_opaque"] = float(np.abs(ghosted - opaque)[ghost_px & moved_px].mean())

def error_of(**kw):
    args = dict(model=scene, qpos=np.zeros((3, 1)), times=np.arange(3) / 30)
    args.update(kw)
    try:
        render_video(tmp / "e.mp4", **args)
    except VideoError as exc:
        return str(exc)
    return None

out["bad_camera"] = error_of(camera="sidee")
out["too_large"] = error_of(width=2000, height=1000)
def boom(t):
    if t > 0.05:
        raise RuntimeError("overlay failed")
    return "ok"
try:
    render_video(tmp / "boom.mp4", model=scene, qpos=np.zeros((10, 1)),
                 times=np.arange(10) / 30, overlay=boom)
except RuntimeError:
    pass
out["left_after_failure"] = sorted(x.name for x in tmp.iterdir() if x.name.startswith("boom"))
gif = render_video(tmp / "g.gif", model=scene, qpos=r.channels["qpos"][:501], times=r.t[:501],
                   camera="side", width=160, height=120)
out["gif"] = [gif.frames, sum(1 for _ in frames_of(tmp / "g.gif"))]

# ffmpeg failing half way (its 6th frame): the writer thread's error reaches the caller.
import sim.video
write, calls = sim.video._Encoder.write, []
def failing(self, frame):
    calls.append(1)
    if len(calls) == 6:
        raise VideoError("ffmpeg stopped (test)")
    write(self, frame)
sim.video._Encoder.write = failing
try:
    render_video(tmp / "cut.mp4", model=scene, qpos=np.zeros((30, 1)), times=np.arange(30) / 30)
except VideoError as exc:
    out["writer_error"] = str(exc)
sim.video._Encoder.write = write
out["left_after_writer_error"] = sorted(x.name for x in tmp.iterdir() if x.name.startswith("cut"))

# Textures from the nearest mipmap level: set on the GL texture, nearly the same pixels.
from OpenGL import GL
quad = load_model("quadrotor", scene=True)
frames = {}
for fast in (False, True):
    with FrameRenderer(quad, camera="chase", fast_textures=fast) as fr:
        frames[fast] = fr.render(quad.qpos0).astype(np.int16)
        ctx = fr._renderer._mjr_context
        fr._renderer._gl_context.make_current()
        GL.glBindTexture(GL.GL_TEXTURE_2D, int(ctx.texture[0]))
        got = GL.glGetTexParameteriv(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER)
        out[f"min_filter_{fast}"] = int(got)
d = np.abs(frames[True] - frames[False])
out["texture_diff"] = [int(d.max()), float((d > 2).mean()), float((d > 0).mean())]
out["filters"] = [int(GL.GL_LINEAR_MIPMAP_LINEAR), int(GL.GL_LINEAR_MIPMAP_NEAREST)]
print("RESULT " + json.dumps(out))
"""

_NO_GL = r"""
import sys
import numpy as np
from sim.models import load_model
from sim.video import VideoError, render_video
m = load_model("inverted_pendulum", scene=True)
try:
    render_video(sys.argv[1], model=m, qpos=np.zeros((3, 1)), times=np.arange(3.0))
except VideoError as exc:
    print("ERROR " + str(exc))
else:
    print("RENDERED")
"""


def _python(code: str, *args: str, env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess:
    env = {**env, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        env=env,
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module")
def backend() -> str:
    probes = {b: probe_gl_backend(b) for b in ("egl", "osmesa")}
    for name, probe in probes.items():
        if probe["ok"]:
            return name
    why = "; ".join(f"{b}: {p['problem']}" for b, p in probes.items())
    pytest.skip(f"no OpenGL backend renders on this machine ({why})")


@pytest.fixture(scope="module")
def rendered(backend, tmp_path_factory) -> dict:
    tmp = tmp_path_factory.mktemp("video")
    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    proc = _python(_WORKER, str(tmp), env={**env, "MUJOCO_GL": backend}, cwd=tmp)
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    assert proc.returncode == 0 and lines, proc.stderr[-3000:]
    return json.loads(lines[-1][len("RESULT ") :])


# --------------------------------------------------------------------------- sampling (no GL)
def test_frame_times_cover_the_rollout_at_the_frame_rate():
    t = np.arange(2001) * 1e-3  # 2 s at 1 ms, as the MuJoCo backend records
    at = frame_times(t, fps=30, speedup=1.0)
    assert at.shape == (60,)
    np.testing.assert_allclose(at, np.arange(60) / 30, rtol=0, atol=1e-15)
    # speedup 2: twice the simulated time per frame, half the frames.
    assert frame_times(t, fps=30, speedup=2.0).shape == (30,)
    # A single sample still gives one frame.
    assert frame_times(np.array([0.5]), fps=30).tolist() == [0.5]


def test_each_frame_shows_the_sample_at_or_before_its_time():
    t = np.arange(2001) * 1e-3
    idx = frame_indices(t, np.arange(60) / 30)
    assert np.all(t[idx] <= np.arange(60) / 30 + 1e-12)
    assert np.all(t[np.minimum(idx + 1, 2000)] > np.arange(60) / 30)
    # k / 30 s with k = 3 is 0.1 s exactly: the 0.1 s sample, not the one before it.
    assert idx[3] == 100
    # Uneven samples, and times outside the record.
    assert frame_indices(np.array([0.0, 0.25, 1.0]), np.array([-1, 0.3, 0.999, 5])).tolist() == [
        0,
        1,
        1,
        2,
    ]


# --------------------------------------------------------------------------- GL selection
def test_select_gl_backend_chooses_egl_where_libegl_exists_and_keeps_the_users_choice(tmp_path):
    code = (
        "import os, sys\n"
        "from sim.video import select_gl_backend\n"
        "print(select_gl_backend(), os.environ.get('MUJOCO_GL', ''), 'mujoco' in sys.modules)"
    )
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    chosen = _python(code, env=env, cwd=tmp_path).stdout.split()
    expect = "egl" if ctypes.util.find_library("EGL") else None
    if expect is None and ctypes.util.find_library("OSMesa"):
        expect = "osmesa"
    if expect is None:
        assert chosen == ["glfw", "False"]  # nothing set, MuJoCo's default
    else:
        assert chosen == [expect, expect, "False"]  # set, and mujoco not imported by it
    kept = _python(code, env={**env, "MUJOCO_GL": "osmesa"}, cwd=tmp_path).stdout.split()
    assert kept == ["osmesa", "osmesa", "False"]


def test_select_gl_backend_after_import_reports_what_mujoco_uses(tmp_path):
    code = (
        "import os, mujoco\n"
        "from sim.video import select_gl_backend\n"
        "print(select_gl_backend(), repr(os.environ.get('MUJOCO_GL', '')))"
    )
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    # Imported without MUJOCO_GL: mujoco uses glfw, and the call sets nothing.
    assert _python(code, env=env, cwd=tmp_path).stdout.split() == ["glfw", "''"]


def test_no_working_backend_is_a_one_line_error_naming_the_packages(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = _python(_NO_GL, str(tmp_path / "x.mp4"), env={**env, "MUJOCO_GL": "glfw"}, cwd=tmp_path)
    out = proc.stdout.strip()
    if out == "RENDERED":
        pytest.skip("glfw renders here without a display")
    assert out.startswith("ERROR no working OpenGL backend"), proc.stderr[-2000:]
    assert "\n" not in out
    assert "libegl1 libgl1-mesa-dri libopengl0" in out and "libosmesa6" in out
    assert not (tmp_path / "x.mp4").exists()


# --------------------------------------------------------------------------- rendering
def test_two_second_video_at_30_fps_has_exactly_60_frames_of_the_asked_size(rendered):
    frames, seconds, path = rendered["info"]
    assert frames == round(DURATION * FPS) == 60
    assert seconds == pytest.approx(DURATION, abs=1e-12)
    assert path.endswith("p.mp4")
    assert rendered["decoded_frames"] == 60
    assert rendered["size"] == [640, 480]


def test_consecutive_frames_differ_where_the_pendulum_moves(rendered):
    angle = np.array(rendered["angle"])
    moved = np.abs(np.diff(angle)) > 1e-3  # rad between frames (the overlay is off)
    diffs = np.array(rendered["pair_max_diff"])
    assert moved.sum() >= 55  # it swings up from pi/2 over the whole 2 s
    assert np.all(diffs[moved] > 0)


def test_rendering_is_deterministic(rendered):
    first = rendered["first_frames"]
    assert len(first) == 2 and first[0] == first[1]
    assert rendered["same_file"]  # the whole mp4, byte for byte


def test_unknown_camera_lists_the_valid_names(rendered):
    msg = rendered["bad_camera"]
    assert msg is not None and "unknown camera 'sidee'" in msg
    assert all(name in msg for name in rendered["cameras"]) and len(rendered["cameras"]) >= 2


def test_too_large_resolution_names_the_offscreen_size_needed(rendered):
    msg = rendered["too_large"]
    w, h = rendered["offscreen"]
    assert msg is not None and f"offscreen buffer {w}x{h}" in msg
    assert f'offwidth="{max(2000, w)}"' in msg and f'offheight="{max(1000, h)}"' in msg


def test_ghost_draws_a_translucent_second_copy(rendered):
    # The ghost at -0.6 rad over the pendulum at 0.3 rad changes pixels, nearly all of them
    # inside the silhouette an opaque rod at -0.6 would cover, and unlike that opaque rod.
    assert rendered["ghost_pixels"] > 100
    assert rendered["ghost_inside_rod"] >= 0.95 * rendered["ghost_pixels"]
    assert rendered["ghost_vs_opaque"] > 5.0


def test_failed_render_leaves_no_file(rendered):
    assert rendered["left_after_failure"] == []


def test_an_ffmpeg_failure_in_the_writer_thread_is_raised_and_leaves_no_file(rendered):
    assert rendered["writer_error"] == "ffmpeg stopped (test)"
    assert rendered["left_after_writer_error"] == []


def test_fast_textures_sample_the_nearest_mipmap_and_change_almost_no_pixel(rendered):
    trilinear, nearest_level = rendered["filters"]
    assert rendered["min_filter_False"] == trilinear  # MuJoCo's own setting
    assert rendered["min_filter_True"] == nearest_level
    worst, above_2, changed = rendered["texture_diff"]
    assert 0 < changed and worst <= 16 and above_2 < 0.01  # on the floor's far checker only


def test_gif_by_extension(rendered):
    frames, decoded = rendered["gif"]
    assert frames == decoded == 15  # 0.5 s at 30 fps


def test_doctor_reports_a_working_backend(backend):
    report = doctor()
    assert report["gl"]["ok"] and report[f"gl.{backend}"]["ok"], report["gl"]
    assert report["import mujoco"]["ok"] and report["ffmpeg"]["ok"]
    assert report["mujoco"]["value"] == "4.0.1"
    for entry in report.values():
        assert set(entry) >= {"ok", "value", "problem", "hint"}
        assert entry["ok"] or entry["problem"]
