"""Bad command-line input is refused before any work: exit 2, one line on stderr naming the
option (``osmc-sim <command>: <option> <value>: <what is expected>``), nothing simulated,
rendered or swept (every backend, the sweep, the renderer and reproduce are replaced by a
function that fails the test if called)."""

from __future__ import annotations

import argparse
import math
import os
import re
import socket
import sys

import numpy as np
import pytest

from sim import arguments
from sim.cli import main
from sim.models import load_model


class Started(AssertionError):
    """Work started although the input was bad."""


@pytest.fixture
def nothing_runs(monkeypatch):
    """Replace every entry point of real work with one that raises Started."""
    import sim.backends.analytic
    import sim.backends.mujoco
    import sim.reproduce
    import sim.robustness
    import sim.runner
    import sim.sweep
    import sim.video

    def started(*_args, **_kwargs):
        raise Started("work started on bad input")

    for module, names in (
        (sim.backends.analytic, ("run", "run_chunks")),
        (sim.backends.mujoco, ("run", "run_chunks")),
        (sim.runner, ("run", "stream", "validate")),
        (sim.robustness, ("sweep",)),
        (sim.sweep, ("run_sweep",)),
        (sim.reproduce, ("reproduce",)),
        (sim.video, ("render_video", "render_rollout")),
    ):
        for name in names:
            if hasattr(module, name):
                monkeypatch.setattr(module, name, started)


def refused(argv: list[str], capsys) -> str:
    """The one stderr line of ``main(argv)``, asserting exit 2 and nothing on stdout."""
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (code, err)
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert out == "", out
    return err.rstrip("\n")


DI = "double-integrator/smc"

# (argv, the command, what the line starts with after "osmc-sim <command>: ", a word of
# what is expected). Each row was a traceback, a hang, an out-of-memory kill, a late
# refusal (after the simulation) or an accepted value before sim/arguments.py.
CASES = [
    (["run", DI, "--duration", "inf"], "--duration 'inf'", "finite"),
    (["run", DI, "--duration", "1e300"], "--duration '1e300'", "100000 s"),
    (["run", DI, "--duration", "0"], "--duration '0'", "> 0"),
    (["run", DI, "--duration", "-1"], "--duration '-1'", "> 0"),
    (["run", DI, "--duration", "x"], "--duration 'x'", "finite"),
    (["run", DI, "--fps", "0"], "--fps '0'", "> 0"),
    (["run", DI, "--fps", "nan"], "--fps 'nan'", "finite"),
    (["run", DI, "--fps", "inf"], "--fps 'inf'", "finite"),
    (["run", DI, "--fps", "1e6"], "--fps '1e6'", "<= 1000"),
    (["run", DI, "--speedup", "0"], "--speedup '0'", "> 0"),
    (["run", DI, "--speedup", "nan"], "--speedup 'nan'", "finite"),
    (["run", DI, "--width", "0"], "--width '0'", ">= 1"),
    (["run", DI, "--height", "-480"], "--height '-480'", ">= 1"),
    (["run", DI, "--width", "64.5"], "--width '64.5'", "whole number"),
    (["run", DI, "--seed", "-1"], "--seed '-1'", ">= 0"),
    (["run", DI, "--seed", "1.5"], "--seed '1.5'", "whole number"),
    (["run", DI, "--threshold", "nan"], "--threshold 'nan'", "finite"),
    (["run", DI, "--threshold", "-1"], "--threshold '-1'", ">= 0"),
    (["run", DI, "--perturb", "mass=1e300"], "--perturb 'mass=1e300'", "KEY=FACTOR"),
    (["run", DI, "--perturb", "mass=nan"], "--perturb 'mass=nan'", "finite"),
    (["run", DI, "--perturb", "mass"], "--perturb 'mass'", "KEY=FACTOR"),
    (["run", DI, "--timestep", "0"], "--timestep '0'", "> 0"),
    (["run", DI, "--control-period", "nan"], "--control-period/--control-dt 'nan'", "finite"),
    (["run", DI, "--control-dt", "-1"], "--control-period/--control-dt '-1'", "> 0"),
    (["run", DI, "--x0", "1,x"], "--x0 '1,x'", "comma-separated finite numbers"),
    (["run", DI, "--x0", "1,inf"], "--x0 '1,inf'", "magnitude <= 1e+06"),
    (["run", DI, "--video", "x.avi"], "--video 'x.avi'", ".mp4"),
    (["run", DI, "--backend", "gpu"], "--backend: invalid choice", "mujoco"),
    (["run"], "the following arguments are required", "scenario"),
    (["run", DI, "--no-such-option"], "unrecognized arguments", "--no-such-option"),
    (["render", DI, "clip.avi"], "out 'clip.avi'", ".gif"),
    (["render", DI, "clip.mp4", "--fps", "0"], "--fps '0'", "> 0"),
    (["replay", "L.mcap", "--video", "L.webm"], "--video 'L.webm'", ".mp4"),
    (["compare", "a.mcap", "b.mcap", "--threshold", "nan"], "--threshold 'nan'", "finite"),
    (["robustness", "--seeds", "-1"], "--seeds '-1'", ">= 1"),
    (["robustness", "--seeds", "0"], "--seeds '0'", ">= 1"),
    (["robustness", "--workers", "0"], "--workers '0'", ">= 1"),
    (["robustness", "--workers", "-3"], "--workers '-3'", ">= 1"),
    (["robustness", "--scenarios", "nosuch/x"], "--scenarios 'nosuch/x'", "sweep scores"),
    (["robustness", "--scenarios", "tora/published"], "--scenarios 'tora/published'", "sweep"),
    (["robustness", "--executor", "threads"], "--executor 'threads'", "dask://HOST:PORT"),
    (["robustness", "--executor", "dask://nohost"], "--executor 'dask://nohost'", "HOST:PORT"),
    (["reproduce", "--executor", "dask://h:0"], "--executor 'dask://h:0'", "HOST:PORT"),
    (["no-such-command"], "command: invalid choice", "run"),
]


@pytest.mark.parametrize(("argv", "start", "expected"), CASES, ids=[" ".join(c[0]) for c in CASES])
def test_bad_option_is_one_line_naming_it_exit_2_before_any_work(
    argv, start, expected, nothing_runs, capsys
):
    line = refused(argv, capsys)
    prog = "osmc-sim" if argv[0] == "no-such-command" else f"osmc-sim {argv[0]}"
    assert line.startswith(f"{prog}: {start}"), line
    assert expected in line, line


# Refused once the scenario is prepared (its cameras, offscreen buffer, memory), before any
# step is simulated: the double integrator's scene, its named cameras and offscreen buffer.
SCENE = load_model("double_integrator", scene=True)
CAMERAS = ", ".join(SCENE.camera(i).name for i in range(SCENE.ncam))
OFFWIDTH, OFFHEIGHT = int(SCENE.vis.global_.offwidth), int(SCENE.vis.global_.offheight)
WIDE = str(OFFWIDTH + 2)  # even, one pixel pair above the buffer
PREFLIGHT = [
    (["--video", "v.mp4", "--camera", "nosuch"], "--camera 'nosuch'", CAMERAS),
    (["--video", "v.mp4", "--width", "641"], "--width/--height '641x480'", "even"),
    (["--video", "v.mp4", "--width", WIDE], f"--width/--height '{WIDE}x480'", "offwidth"),
    # 20 s * 30 fps / 1e-9 = 6e11 frames (the renderer allocated 224 GiB for them)
    (["--video", "v.mp4", "--speedup", "1e-9"], "--fps/--speedup '30/1e-09'", "100000 frames"),
    # 20 s * 1000 fps / 0.1 = 200,000 frames
    (["--video", "v.gif", "--fps", "1000", "--speedup", "0.1"], "--fps/--speedup", "200000"),
    (["--log", "a.mp4", "--video", "a.mp4"], "--video 'a.mp4'", "--log"),
    (["--set", "duration=1e300"], "--duration 1e+300", "100000 s"),
]


@pytest.mark.parametrize(
    ("extra", "start", "expected"), PREFLIGHT, ids=[" ".join(c[0]) for c in PREFLIGHT]
)
def test_run_options_checked_against_the_scene_before_simulating(
    extra, start, expected, nothing_runs, capsys, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    line = refused(["run", DI, *extra], capsys)
    assert line.startswith(f"osmc-sim run: {start}"), line
    assert expected in line, line


def test_render_checks_its_camera_before_simulating(nothing_runs, capsys, tmp_path):
    line = refused(["render", DI, str(tmp_path / "c.mp4"), "--camera", "chase"], capsys)
    assert line.startswith("osmc-sim render: --camera 'chase'") and CAMERAS in line


def test_a_run_that_would_not_fit_in_memory_is_refused(nothing_runs, capsys, monkeypatch):
    # The double integrator's 20 s on both backends keeps 200,000 floats (see
    # test_memory_estimate_counts_the_kept_floats): 3.2 MB against 1 MB available.
    monkeypatch.setattr(arguments, "available_memory", lambda: 10**6)
    line = refused(["run", DI], capsys)
    assert line.startswith("osmc-sim run: --duration 20.0: expected at most 6.25 s"), line


def test_memory_estimate_counts_the_kept_floats():
    from sim.runner import prepare

    prepared = prepare(DI)  # 1 ms period and timestep; nq = 1
    # Per control period and backend: t, x1, x2, u and d = 5 floats; with a video MuJoCo's
    # qpos per physics step too.
    periods = steps = 20_000
    per_float = arguments.BYTES_PER_KEPT_FLOAT
    both = ("mujoco", "analytic")
    estimate = arguments.run_memory_estimate(prepared, 20.0, both)
    assert estimate == pytest.approx(2 * periods * 5 * per_float, rel=1e-12)
    video = arguments.run_memory_estimate(prepared, 20.0, both, video=True)
    assert video == pytest.approx((2 * periods * 5 + steps * 1) * per_float, rel=1e-12)
    analytic = arguments.run_memory_estimate(prepared, 20.0, ("analytic",), video=True)
    assert analytic == pytest.approx(periods * 5 * per_float, rel=1e-12)


def test_a_failed_design_names_the_parameter_set_in_one_line(nothing_runs, capsys):
    # M = 1e300 overflows the pendulum's surface weights (a NumPy RuntimeWarning) and the
    # Riccati step then finds the pair not stabilizable; the line names M and its value.
    line = refused(["run", "inverted-pendulum/hjb", "--set", "M=1e300"], capsys)
    assert line.startswith("osmc-sim run: parameter M=1e+300 of scenario inverted-pendulum/hjb")
    assert "the design failed" in line and "RuntimeWarning" not in line


def test_output_path_equal_to_another_output_through_a_link(nothing_runs, capsys, tmp_path):
    log = tmp_path / "run.mcap"
    log.write_bytes(b"")
    (tmp_path / "link.gif").symlink_to(log)
    line = refused(["run", DI, "--log", str(log), "--video", str(tmp_path / "link.gif")], capsys)
    assert line.startswith(f"osmc-sim run: --video '{tmp_path / 'link.gif'}'") and "--log" in line
    os.link(log, tmp_path / "hard.mp4")  # a hard link: only os.path.samefile sees it
    line = refused(["run", DI, "--log", str(log), "--video", str(tmp_path / "hard.mp4")], capsys)
    assert "--log" in line


def test_replay_outputs_may_not_overwrite_the_log(nothing_runs, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "L.gif").write_bytes(b"not read")
    line = refused(["replay", "L.gif", "--video", "L.gif"], capsys)
    assert line == (
        "osmc-sim replay: --video 'L.gif': expected another file than the input log (it "
        "would be overwritten)"
    )
    # --plot without --out writes <log stem>.png in the current folder: the log itself here.
    (tmp_path / "L.png").write_bytes(b"not read")
    line = refused(["replay", "L.png", "--plot", "/mujoco/state", "x1"], capsys)
    assert line.startswith("osmc-sim replay: --plot 'L.png': expected another file than the input")
    line = refused(["replay", "L.gif", "--plot", "/mujoco/state", "x1", "--out", "./L.gif"], capsys)
    assert line.startswith("osmc-sim replay: --out 'L.gif'")  # the path as pathlib reads it
    assert (tmp_path / "L.gif").read_bytes() == b"not read"


def test_unwritable_output_folder_is_refused_before_the_sweep(nothing_runs, capsys, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    line = refused(["robustness", "--out", str(blocker / "sub")], capsys)
    assert line.startswith(f"osmc-sim robustness: --out '{blocker / 'sub'}': expected a writable")
    line = refused(["robustness", "--out", str(blocker)], capsys)
    assert line.endswith("expected a folder, it is a file")
    line = refused(["run", DI, "--log", str(blocker / "x.mcap")], capsys)
    assert line.startswith("osmc-sim run: --log") and "is not a folder" in line


@pytest.mark.skipif(
    sys.platform == "win32" or os.geteuid() == 0,
    reason="permission bits do not stop root (the probe writes a file, as the sweep would)",
)
def test_read_only_output_folder_is_refused(nothing_runs, capsys, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        line = refused(["robustness", "--out", str(folder)], capsys)
    finally:
        folder.chmod(0o700)
    assert line.startswith(f"osmc-sim robustness: --out '{folder}': expected a writable folder")


def test_unreachable_dask_scheduler_is_one_line_at_once(nothing_runs, capsys, monkeypatch):
    pytest.importorskip("dask.distributed")
    # A closed port: the connection is refused at once.
    line = refused(["robustness", "--executor", "dask://127.0.0.1:1"], capsys)
    assert line.startswith("osmc-sim robustness: --executor 'dask://127.0.0.1:1': no Dask")
    # A scheduler that never answers: the connect timeout (5 s) is what the line reports.
    seen = {}

    def silent(address, timeout):
        seen["timeout"] = timeout
        raise TimeoutError("timed out")

    monkeypatch.setattr(socket, "create_connection", silent)
    line = refused(["reproduce", "--executor", "dask://10.0.0.1:8786"], capsys)
    assert line == (
        "osmc-sim reproduce: --executor 'dask://10.0.0.1:8786': no Dask scheduler reachable "
        "at 10.0.0.1:8786 within 5 s (timed out)"
    )
    assert seen["timeout"] == arguments.DASK_CONNECT_TIMEOUT_S == 5.0


def test_good_input_passes_the_checks_and_runs(capsys):
    # The same checks let a short, valid run through (0.05 s of the analytic backend).
    code = main(["run", DI, "--duration", "0.05", "--backend", "analytic", "--seed", "0"])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "t_end=0.05 s" in out


def test_good_video_options_pass_the_preflight(tmp_path):
    from sim.runner import prepare

    args = argparse.Namespace(
        command="run",
        backend="both",
        duration=None,
        log=str(tmp_path / "r.mcap"),
        video=str(tmp_path / "r.mp4"),
        camera=SCENE.camera(SCENE.ncam - 1).name,
        fps=30.0,
        speedup=0.2,  # 20 s * 30 / 0.2 = 3000 frames
        width=OFFWIDTH,  # the scene's offscreen buffer, exactly
        height=OFFHEIGHT,
    )
    arguments.check_run(args, prepare(DI))  # no exception
    scene = SCENE
    args.fps, args.speedup = 1000.0, 0.2  # 20 s -> exactly 100,000 frames: the cap itself
    arguments.check_video_options(args, scene, duration=20.0)
    args.speedup = 0.19999  # one frame more
    with pytest.raises(arguments.UsageError, match="at most 100000 frames"):
        arguments.check_video_options(args, scene, duration=20.0)


@pytest.mark.parametrize(
    ("make", "good", "bad"),
    [
        (lambda: arguments.finite_positive(10.0), ["10", "1e-300", " 3 "], ["10.000001", "0"]),
        (lambda: arguments.finite_non_negative(), ["0", "1e300"], ["-0.1", "inf", "nan", ""]),
        (lambda: arguments.positive_int(5), ["1", "5", " 2"], ["0", "6", "1.0", "1e3"]),
        (lambda: arguments.non_negative_int(), ["0", str(2**63 - 1)], ["-1", str(2**63)]),
        (lambda: arguments.executor_form, ["serial", "process", "dask://h:8786"], ["dask://h"]),
        (lambda: arguments.perturbation, ["mass=1e6", "mass=1e-6"], ["mass=1.0000001e6", "m"]),
    ],
)
def test_type_callables_accept_their_range_and_refuse_outside_it(make, good, bad):
    check = make()
    for text in good:
        check(text)
    for text in bad:
        with pytest.raises(argparse.ArgumentTypeError, match="expected"):
            check(text)


def test_refusal_and_warning_lines_are_single_lines(capsys):
    from sim.cli import _warning_line

    err = arguments.UsageError("--fps", 0.0, "expected\n  a number > 0")
    assert arguments.refusal("run", err) == "osmc-sim run: --fps 0.0: expected a number > 0"
    _warning_line("run")(
        RuntimeWarning("overflow encountered\nin square"), RuntimeWarning, "/x/c.py", 84
    )
    assert capsys.readouterr().err == (
        "osmc-sim run: warning: overflow encountered in square (c.py:84)\n"
    )


# The Python API behind --perturb (sim.perturb): the same range, TypeError for a non-number.
def test_perturbation_factors_are_finite_and_in_the_stated_range():
    from sim.models import load_model
    from sim.perturb import FACTOR_RANGE, parse_perturbation, perturb_model

    model = load_model("inverted_pendulum")
    lo, hi = FACTOR_RANGE
    assert (lo, hi) == (1e-6, 1e6)
    b = model.body("pole").id
    for factor in (lo, hi):  # the ends of the range are accepted
        assert perturb_model(model, {"mass": factor}).body_mass[b] == pytest.approx(
            factor * model.body_mass[b], rel=1e-15
        )
    for factor in (math.nan, math.inf, 1e300, hi * (1 + 1e-12), lo * (1 - 1e-12), 0.0, -1.0):
        with pytest.raises(
            ValueError, match=re.escape(f"perturbation mass={factor!r} is not physical")
        ):
            perturb_model(model, {"mass": factor})
        with pytest.raises(ValueError, match="not physical"):
            parse_perturbation([f"mass={factor!r}"])
    for factor in (True, "1.3", None, np.array([1.3])):
        with pytest.raises(TypeError, match="the factor must be a number"):
            perturb_model(model, {"mass": factor})
