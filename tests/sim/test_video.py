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

# The rendering checks (and those of the GL backend's selection): `-m video`. The framing,
# overlay, target and encoder checks below need no OpenGL and run in the fast part.
video = pytest.mark.video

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

# The overlay and the target marker in every video: run --video (render_rollout), replay
# --video (the CLI's _replay_video, from a log) and a report clip; and a bare render.
import types
import sim.cli
from sim.comparison import compare
from sim.log import write_log
from sim.replay import open_log
from sim.report.clips import render_clip
short = {b: run(p, b, duration=0.5) for b in ("mujoco", "analytic")}
render_rollout(tmp / "o_run.mp4", p, short["mujoco"], ghost=short["analytic"])
render_rollout(tmp / "o_bare.mp4", p, short["mujoco"], overlay=False, target=False)
write_log(tmp / "o.mcap", rollouts=short, prepared=p,
          comparison=compare(short["mujoco"], short["analytic"]))
args = types.SimpleNamespace(video=str(tmp / "o_replay.mp4"), camera=None, fps=30.0,
                             speedup=1.0, width=640, height=480)
sim.cli._replay_video(open_log(tmp / "o.mcap"), args,
                      types.SimpleNamespace(frames=lambda done, total: None))
render_clip("inverted-pendulum/hjb", tmp / "o_clip.mp4", duration=0.5)
for key in ("run", "bare", "replay", "clip"):
    f = next(frames_of(tmp / f"o_{key}.mp4")).astype(int)
    out[f"text_{key}"] = int((f[:40, :150].min(axis=2) > 190).sum())  # white glyphs
    g = f[..., 1]
    out[f"green_{key}"] = int(((g > 120) & (g > f[..., 0] + 50) & (g > f[..., 2] + 30)).sum())

# Where a marker at a known world point lands in the image (the projection oracle of the
# framing test, checked against the renderer).
from sim.video import Marker
found = []
for point in ([0.0, 0.0, 3.0], [2.0, 1.0, 0.0], [1.5, -1.0, 1.0], [-0.5, 1.0, 2.0]):
    with FrameRenderer(quad, camera="overview",
                       markers=[Marker(tuple(point), 0.04, rgba=(1, 0, 1, 1))]) as fr:
        img = fr.render(quad.qpos0).astype(int)
    mask = (img[..., 0] > 150) & (img[..., 2] > 150) & (img[..., 1] < 100)
    ys, xs = np.nonzero(mask)
    found.append([float(xs.mean()), float(ys.mean()), int(mask.sum())])
out["magenta"] = found
out["tmp"] = str(tmp)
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
@video
def test_frame_times_cover_the_rollout_at_the_frame_rate():
    t = np.arange(2001) * 1e-3  # 2 s at 1 ms, as the MuJoCo backend records
    at = frame_times(t, fps=30, speedup=1.0)
    assert at.shape == (60,)
    np.testing.assert_allclose(at, np.arange(60) / 30, rtol=0, atol=1e-15)
    # speedup 2: twice the simulated time per frame, half the frames.
    assert frame_times(t, fps=30, speedup=2.0).shape == (30,)
    # A single sample still gives one frame.
    assert frame_times(np.array([0.5]), fps=30).tolist() == [0.5]


@video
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
@video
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


@video
def test_select_gl_backend_after_import_reports_what_mujoco_uses(tmp_path):
    code = (
        "import os, mujoco\n"
        "from sim.video import select_gl_backend\n"
        "print(select_gl_backend(), repr(os.environ.get('MUJOCO_GL', '')))"
    )
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    # Imported without MUJOCO_GL: mujoco uses glfw, and the call sets nothing.
    assert _python(code, env=env, cwd=tmp_path).stdout.split() == ["glfw", "''"]


@video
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
@video
def test_two_second_video_at_30_fps_has_exactly_60_frames_of_the_asked_size(rendered):
    frames, seconds, path = rendered["info"]
    assert frames == round(DURATION * FPS) == 60
    assert seconds == pytest.approx(DURATION, abs=1e-12)
    assert path.endswith("p.mp4")
    assert rendered["decoded_frames"] == 60
    assert rendered["size"] == [640, 480]


@video
def test_consecutive_frames_differ_where_the_pendulum_moves(rendered):
    angle = np.array(rendered["angle"])
    moved = np.abs(np.diff(angle)) > 1e-3  # rad between frames (the overlay is off)
    diffs = np.array(rendered["pair_max_diff"])
    assert moved.sum() >= 55  # it swings up from pi/2 over the whole 2 s
    assert np.all(diffs[moved] > 0)


@video
def test_rendering_is_deterministic(rendered):
    first = rendered["first_frames"]
    assert len(first) == 2 and first[0] == first[1]
    assert rendered["same_file"]  # the whole mp4, byte for byte


@video
def test_unknown_camera_lists_the_valid_names(rendered):
    msg = rendered["bad_camera"]
    assert msg is not None and "unknown camera 'sidee'" in msg
    assert all(name in msg for name in rendered["cameras"]) and len(rendered["cameras"]) >= 2


@video
def test_too_large_resolution_names_the_offscreen_size_needed(rendered):
    msg = rendered["too_large"]
    w, h = rendered["offscreen"]
    assert msg is not None and f"offscreen buffer {w}x{h}" in msg
    assert f'offwidth="{max(2000, w)}"' in msg and f'offheight="{max(1000, h)}"' in msg


@video
def test_ghost_draws_a_translucent_second_copy(rendered):
    # The ghost at -0.6 rad over the pendulum at 0.3 rad changes pixels, nearly all of them
    # inside the silhouette an opaque rod at -0.6 would cover, and unlike that opaque rod.
    assert rendered["ghost_pixels"] > 100
    assert rendered["ghost_inside_rod"] >= 0.95 * rendered["ghost_pixels"]
    assert rendered["ghost_vs_opaque"] > 5.0


@video
def test_failed_render_leaves_no_file(rendered):
    assert rendered["left_after_failure"] == []


@video
def test_an_ffmpeg_failure_in_the_writer_thread_is_raised_and_leaves_no_file(rendered):
    assert rendered["writer_error"] == "ffmpeg stopped (test)"
    assert rendered["left_after_writer_error"] == []


@video
def test_fast_textures_sample_the_nearest_mipmap_and_change_almost_no_pixel(rendered):
    trilinear, nearest_level = rendered["filters"]
    assert rendered["min_filter_False"] == trilinear  # MuJoCo's own setting
    assert rendered["min_filter_True"] == nearest_level
    worst, above_2, changed = rendered["texture_diff"]
    assert 0 < changed and worst <= 16 and above_2 < 0.01  # on the floor's far checker only


@video
def test_gif_by_extension(rendered):
    frames, decoded = rendered["gif"]
    assert frames == decoded == 15  # 0.5 s at 30 fps


@video
def test_doctor_reports_a_working_backend(backend):
    report = doctor()
    assert report["gl"]["ok"] and report[f"gl.{backend}"]["ok"], report["gl"]
    assert report["import mujoco"]["ok"] and report["ffmpeg"]["ok"]
    assert report["mujoco"]["value"] == "4.0.1"
    for entry in report.values():
        assert set(entry) >= {"ok", "value", "problem", "hint"}
        assert entry["ok"] or entry["problem"]


@video
def test_the_mp4_of_a_run_is_faststart_and_tagged_bt709(rendered):
    kinds = [kind for kind, _, _ in _mp4_boxes(Path(rendered["tmp"]) / "p.mp4")]
    assert kinds.index("moov") < kinds.index("mdat"), kinds  # playable while downloading
    assert "yuv420p(tv, bt709" in _ffmpeg_stream(Path(rendered["tmp"]) / "p.mp4")


@video
def test_every_video_shows_the_overlay_and_the_target(rendered):
    # White glyphs in the top-left corner and green marker pixels: none in a bare render
    # of the same run, many in run --video, replay --video and a report clip.
    assert rendered["text_bare"] == 0 and rendered["green_bare"] == 0
    for key in ("run", "replay", "clip"):
        assert rendered[f"text_{key}"] > 50, (key, rendered[f"text_{key}"])
        assert rendered[f"green_{key}"] > 20, (key, rendered[f"green_{key}"])


@video
def test_projection_oracle_matches_the_renderer(rendered):
    import mujoco

    from sim.models import load_model

    quad = load_model("quadrotor", scene=True)
    cam = mujoco.MjvCamera()
    cam.type, cam.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, quad.camera("overview").id
    data = mujoco.MjData(quad)
    mujoco.mj_fwdPosition(quad, data)
    points = [[0.0, 0.0, 3.0], [2.0, 1.0, 0.0], [1.5, -1.0, 1.0], [-0.5, 1.0, 2.0]]
    ndc, depth = _project(quad, data, cam, np.array(points), mujoco.MjvScene(quad, 10), 640 / 480)
    assert np.all(depth > 0)
    expected = np.column_stack([(ndc[:, 0] + 1) * 320, (1 - ndc[:, 1]) * 240])
    found = np.array([f[:2] for f in rendered["magenta"]])
    assert all(f[2] > 10 for f in rendered["magenta"])  # each marker seen
    # Within 8 px (1.3 % of the width): the lit part of a sphere is off its centre.
    assert np.abs(found - expected).max() < 8.0, (found, expected)


# --------------------------------------------------------------------------- mp4 (no GL)
def _mp4_boxes(path: Path) -> list[tuple[str, int, int]]:
    """(type, offset, size) of the top-level boxes of an ISO-BMFF (mp4) file."""
    data, out, off = path.read_bytes(), [], 0
    while off + 8 <= len(data):
        size = int.from_bytes(data[off : off + 4], "big")
        kind = data[off + 4 : off + 8].decode("latin-1")
        if size == 1:  # a 64-bit size follows the type
            size = int.from_bytes(data[off + 8 : off + 16], "big")
        elif size == 0:  # to the end of the file
            size = len(data) - off
        out.append((kind, off, size))
        off += size
    return out


def _ffmpeg_stream(path: Path) -> str:
    """ffmpeg's one-line description of the video stream (imageio-ffmpeg ships no ffprobe)."""
    import imageio_ffmpeg

    proc = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    return next((ln.strip() for ln in proc.stderr.splitlines() if "Video:" in ln), "")


def test_encoder_writes_faststart_bt709_mp4_that_decodes_to_the_encoded_colours(tmp_path):
    import imageio_ffmpeg

    from sim.video import _Encoder

    frame = np.zeros((64, 64, 3), np.uint8)
    frame[:32], frame[32:] = (200, 60, 40), (30, 160, 220)
    for suffix in (".mp4", ".mkv"):
        path = tmp_path / f"c{suffix}"
        enc = _Encoder(path, width=64, height=64, fps=30.0, codec="h264", preset="superfast", qp=20)
        for _ in range(5):
            enc.write(frame)
        enc.close()
        assert "yuv420p(tv, bt709, progressive)" in _ffmpeg_stream(path), _ffmpeg_stream(path)
        gen = imageio_ffmpeg.read_frames(str(path))
        next(gen)
        decoded = np.frombuffer(next(gen), np.uint8).reshape(64, 64, 3).astype(int)
        # Away from the edge between the colours (4:2:0 chroma): the RGB -> YUV matrix is
        # the BT.709 the stream is tagged with; tagging BT.601 YUV as BT.709 shifted these
        # colours by 12 levels, an untagged stream is read as BT.601 by ffmpeg and as BT.709
        # by most browsers.
        for rows in (slice(4, 28), slice(36, 60)):
            assert np.abs(decoded[rows] - frame[rows].astype(int)).max() <= 4
    kinds = [k for k, _, _ in _mp4_boxes(tmp_path / "c.mp4")]
    assert kinds.index("moov") < kinds.index("mdat"), kinds  # -movflags +faststart


# --------------------------------------------------------------------------- overlay (no GL)
def test_overlay_names_the_scenario_the_time_and_the_states_with_units(tmp_path):
    from sim.comparison import compare
    from sim.log import write_log
    from sim.replay import open_log
    from sim.runner import prepare, run
    from sim.video import log_overlay, rollout_overlay, scenario_units

    p = prepare("inverted-pendulum/hjb")
    rollouts = {b: run(p, b, duration=0.05) for b in ("mujoco", "analytic")}
    expected = ["inverted-pendulum/hjb", "t =   0.000 s", "x1  1.571 rad", "x2  0 rad/s"]
    text = rollout_overlay(rollouts["mujoco"], units=scenario_units(p.scenario, p.case.plant))
    assert text(0.0).splitlines() == expected
    # Without units given, the model's (sim.units.UNITS): the same text.
    assert rollout_overlay(rollouts["mujoco"])(0.0).splitlines() == expected
    log_path = tmp_path / "run.mcap"
    write_log(
        log_path,
        rollouts=rollouts,
        prepared=p,
        comparison=compare(rollouts["mujoco"], rollouts["analytic"]),
    )
    assert log_overlay(open_log(log_path))(0.0).splitlines() == expected
    quad = prepare("quadrotor/published")
    lines = rollout_overlay(run(quad, "mujoco", duration=0.01))(0.0).splitlines()
    assert [ln.split()[0] for ln in lines[2:]] == ["x", "y", "z", "theta", "psi", "phi"]
    assert [ln.split()[-1] for ln in lines[2:]] == ["m", "m", "m", "rad", "rad", "rad"]


# --------------------------------------------------------------------------- targets (no GL)
def test_target_markers_sit_at_each_scenarios_goal():
    import math

    from sim.models import load_model
    from sim.scenarios import load
    from sim.video import target_markers

    def marks(name, **params):
        sc = load(name)
        return target_markers(sc, load_model(sc.model, scene=True), params)

    (tip,) = marks("inverted-pendulum/hjb")  # upright: 0.2 m above the hinge at z = 0.3
    np.testing.assert_allclose(tip.pos, (0.0, 0.0, 0.5), atol=1e-12)
    (block,) = marks("double-integrator/osmc")
    np.testing.assert_allclose(block.pos, (0.0, 0.0, 0.1), atol=1e-12)
    platform, bob = marks("tora/corrected")  # at the spring's rest, the rotor at angle 0
    np.testing.assert_allclose(platform.pos, (0.0, 0.0, 0.1), atol=1e-12)
    np.testing.assert_allclose(bob.pos, (0.0, 0.5, 0.17), atol=1e-12)
    (hover,) = marks("quadrotor/published")  # (0, 0, z_d = 3 m), yaw phi_d = pi/3
    phi_d = load("quadrotor/published").defaults()["phi_d"]
    assert phi_d == pytest.approx(math.pi / 3)
    np.testing.assert_allclose(hover.pos, (0.0, 0.0, 3.0), atol=1e-12)
    np.testing.assert_allclose(hover.direction, (0.2, 0.4 * math.sin(phi_d), 0.0), atol=1e-12)
    np.testing.assert_allclose(marks("quadrotor/published", z_d=2.0)[0].pos, (0, 0, 2), atol=1e-12)
    (car,) = marks("dubins-car/published")  # the rear axle at the origin, heading +x
    np.testing.assert_allclose(car.pos[:2], (0.0, 0.0), atol=1e-12)
    np.testing.assert_allclose(car.direction, (0.8, 0.0, 0.0), atol=1e-6)
    (lane,) = marks("lane-change/min-energy-osmc")  # 3 s at 30 m/s, the lane at y = 5 m
    np.testing.assert_allclose(lane.pos[:2], (90.0, 5.0), atol=1e-9)
    # Every scenario has a target.
    from sim.scenarios import all_scenarios

    assert all(sc.target is not None for sc in all_scenarios())


# --------------------------------------------------------------------------- framing (no GL)
# The image the CLI renders by default (640x480, 4:3); a point counts as framed when its
# normalised device coordinates lie within +-(1 - MARGIN).
WIDTH, HEIGHT, MARGIN = 640, 480, 0.05
# Cameras that follow a vehicle from a fixed offset: they must keep the vehicle in view,
# not the target (behind the car's chase camera at the start, 90 m ahead of the lane
# change's, above the quadrotor's).
CLOSE_UP = {
    ("car", "chase"),
    ("lane_change", "chase"),
    ("lane_change", "overhead"),
    ("quadrotor", "chase"),
}
# Runs whose system leaves every fixed view: the free camera, which frames the whole run,
# still shows them.
LOST = {
    "quadrotor/nonnegative-thrust": "the vehicle is lost at 6.5 s: it has climbed to 21 m "
    "and drifted 11 m, beyond any fixed view that also frames the published flight"
}


def _project(model, data, cam, points, scene, aspect):
    """Normalised device coordinates (N, 2) and depth (N,) of world ``points`` (N, 3) seen
    by ``cam``: MuJoCo's own OpenGL camera (``mjv_updateCamera`` fills ``scene.camera``:
    position, forward and up axes, the frustum at the near plane), with the horizontal
    half-extent the renderer gives it, the vertical one times the aspect ratio."""
    import mujoco

    mujoco.mjv_updateCamera(model, data, cam, scene)
    gl = scene.camera[0]
    forward, up = np.array(gl.forward), np.array(gl.up)
    v = points - np.array(gl.pos)
    depth = v @ forward
    x = (v @ np.cross(forward, up)) / depth * gl.frustum_near
    y = (v @ up) / depth * gl.frustum_near
    half = 0.5 * (gl.frustum_top - gl.frustum_bottom)
    centre_y = 0.5 * (gl.frustum_top + gl.frustum_bottom)
    return np.column_stack(
        [(x - gl.frustum_center) / (aspect * half), (y - centre_y) / half]
    ), depth


_RUNS: dict[str, tuple] = {}


MAX_SECONDS = 20.0  # s of a default run checked: the 50 s quadrotor flight hovers on its
# target from 15 s (within 4 cm of z_d after 20 s); every other default run is 20 s or less.


def _default_run(name: str):
    """The frames' qpos of ``name``'s default run on the MuJoCo backend (its first
    MAX_SECONDS; to where it stops, for a run that leaves the model's domain) at 30 fps, and
    the overlay box of its video."""
    if name not in _RUNS:
        from osmc.rollout import RolloutError
        from sim.runner import prepare, run
        from sim.video import overlay_box, rollout_overlay, scenario_units

        p = prepare(name)
        try:
            r = run(p, "mujoco", duration=min(p.case.duration, MAX_SECONDS))
        except RolloutError as err:
            r = err.rollout
        t = np.asarray(r.t)
        rows = np.unique(frame_indices(t, frame_times(t, fps=30.0)))
        text = rollout_overlay(r, units=scenario_units(p.scenario, p.case.plant))
        box = overlay_box((text(float(t[i])) for i in rows), HEIGHT)
        _RUNS.clear()  # one scenario at a time: the cases of a scenario run in a row
        _RUNS[name] = (p, np.asarray(r.channels["qpos"])[rows], box)
    return _RUNS[name]


def _framing_cases():
    from sim.models import load_model
    from sim.scenarios import load, names

    cameras: dict[str, list[str]] = {}
    for name in names():
        stem = load(name).model
        if stem not in cameras:
            scene = load_model(stem, scene=True)
            cameras[stem] = [scene.camera(i).name for i in range(scene.ncam)]
        for camera in [None, *cameras[stem]]:
            fixed = camera is not None and (stem, camera) not in CLOSE_UP
            marks = (
                [pytest.mark.xfail(strict=True, reason=LOST[name])]
                if fixed and name in LOST
                else []
            )
            yield pytest.param(name, camera, marks=marks, id=f"{name}-{camera or 'free'}")


@pytest.mark.slow  # every scenario's default run (up to 20 s) on the MuJoCo backend
@pytest.mark.parametrize(("name", "camera"), list(_framing_cases()))
def test_camera_frames_the_bodies_and_the_target_over_the_default_run(name, camera):
    """Every body's and site's position, at every frame of the scenario's default run, and
    the target marker (its centre and its arrow's tip) project inside the image, the
    target also outside the overlay's box; for ``camera=None`` through the free camera the
    video would use (:func:`sim.video.framing_camera`)."""
    import mujoco

    from sim.models import load_model
    from sim.video import framing_camera, target_markers

    p, frames, (box_h, box_w) = _default_run(name)
    model = load_model(p.scenario.model, scene=True)
    markers = target_markers(p.scenario, model, p.params)
    target = np.array(
        [m.pos for m in markers] + [np.add(m.pos, m.direction) for m in markers if m.direction]
    )
    if camera is None:
        cam = framing_camera(model, frames, markers=markers, width=WIDTH, height=HEIGHT)
    else:
        cam = mujoco.MjvCamera()
        cam.type, cam.fixedcamid = mujoco.mjtCamera.mjCAMERA_FIXED, model.camera(camera).id
    check_target = (p.scenario.model, camera) not in CLOSE_UP
    data, scene = mujoco.MjData(model), mujoco.MjvScene(model, 10)
    box_x, box_y = -1 + 2 * box_w / WIDTH, 1 - 2 * box_h / HEIGHT  # the box's NDC corner
    limit = 1.0 - MARGIN
    for q in frames:
        data.qpos[:] = q
        mujoco.mj_fwdPosition(model, data)  # as the renderer: tracking cameras follow
        points = np.concatenate([data.xpos[1:], data.site_xpos])
        ndc, depth = _project(model, data, cam, points, scene, WIDTH / HEIGHT)
        assert np.all(depth > 0) and np.abs(ndc).max() <= limit, (q, np.abs(ndc).max())
        if check_target:
            ndc, depth = _project(model, data, cam, target, scene, WIDTH / HEIGHT)
            assert np.all(depth > 0) and np.abs(ndc).max() <= limit, (q, ndc)
            under = (ndc[:, 0] < box_x) & (ndc[:, 1] > box_y)
            assert not under.any(), ("the target is under the overlay", q, ndc)
