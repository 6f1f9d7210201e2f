"""The CLI as a subprocess: exit codes and what it writes."""

from __future__ import annotations

import io
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CLI = (sys.executable, "-m", "sim")


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sim", *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )


@pytest.mark.slow
@pytest.mark.subprocess
def test_published_writes_json_and_markdown(tmp_path):
    proc = _run("published", "--only", "ch2_double_integrator", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    table = json.loads((tmp_path / "published.json").read_text())
    k = {e["key"]: e for e in table["entries"]}
    assert abs(k["eq2.54.k2"]["ours"] - 120.0**0.5) < 1e-9  # closed form sqrt(100 + 2*10)
    assert "| `eq2.54.k1` |" in (tmp_path / "published.md").read_text()


@pytest.mark.subprocess
def test_bad_usage_exits_2():
    assert _run("published", "--only", "nope").returncode == 2
    assert _run("no-such-command").returncode == 2


@pytest.mark.slow
@pytest.mark.subprocess
def test_run_both_backends_json_and_exit_codes():
    proc = _run("run", "tora/published", "--duration", "0.5", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    m, a = out["backends"]["mujoco"], out["backends"]["analytic"]
    assert m["status"] == a["status"] == "completed" and m["t_end"] == 0.5
    # The exact twin: the comparison's largest state difference is rounding.
    assert max(out["comparison"]["signals"][s]["max_abs"] for s in m["final_state"]) < 1e-9
    bad = _run("run", "tora/publishd")
    assert bad.returncode == 2 and "valid scenarios" in bad.stderr
    assert _run("run", "tora/published", "--perturb", "mass=-1").returncode == 2


@pytest.mark.subprocess
def test_run_that_leaves_the_domain_exits_1():
    proc = _run(
        "run", "quadrotor/nonnegative-thrust", "--duration", "7", "--backend", "analytic", "--json"
    )
    assert proc.returncode == 1
    info = json.loads(proc.stdout)["backends"]["analytic"]
    assert info["status"] == "left-domain" and 6.0 < info["t_end"] < 7.0


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.video
def test_run_log_video_then_replay_from_the_log_alone(tmp_path):
    log, video = tmp_path / "run.mcap", tmp_path / "run.mp4"
    proc = _run(
        "run",
        "inverted-pendulum/hjb",
        "--duration",
        "1",
        "--log",
        str(log),
        "--video",
        str(video),
        "--camera",
        "side",
        "--fps",
        "20",
        "--json",
    )
    assert proc.returncode == 0, proc.stderr
    final = json.loads(proc.stdout)["backends"]["mujoco"]["final_state"]
    alone = tmp_path / "elsewhere"
    alone.mkdir()
    (alone / "run.mcap").write_bytes(log.read_bytes())
    rep = subprocess.run(
        [
            sys.executable,
            "-m",
            "sim",
            "replay",
            "run.mcap",
            "--summary",
            "--check",
            "--video",
            "replay.mp4",
            "--camera",
            "side",
            "--fps",
            "20",
            "--json",
        ],
        cwd=alone,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert rep.returncode == 0, rep.stderr
    out = json.loads(rep.stdout)
    assert out["summary"]["backends"]["mujoco"]["final_state"] == final  # exact
    assert out["video"].endswith("(20 frames)")  # duration 1 s x 20 fps
    assert (alone / "replay.mp4").stat().st_size > 0 and video.stat().st_size > 0
    bad = alone / "junk.mcap"
    bad.write_bytes(b"not an mcap file at all")
    refused = subprocess.run(
        [sys.executable, "-m", "sim", "replay", str(bad)],
        cwd=alone,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert refused.returncode == 2 and "junk.mcap" in refused.stderr
    assert "Traceback" not in refused.stderr


# -------------------------------------------------------------------- --set NAME=VALUE


def test_set_changes_the_logged_metadata_and_the_rollout(tmp_path, capsys):
    from dataclasses import replace

    from osmc.controllers.nonlinear_surface import HjbSeriesSurfaceRate, nonlinear_sliding_mode
    from osmc.design.hjb_series import osmc_hjb_series
    from osmc.design.nonlinear_osmc import nonlinear_osmc_problem
    from osmc.published import ch3_inverted_pendulum as ch3
    from sim.cli import main
    from sim.replay import open_log, summary
    from sim.runner import prepare, run

    name, M = "inverted-pendulum/hjb", 8.0
    log = tmp_path / "m8.mcap"
    args = ["run", name, "--duration", "0.5", "--backend", "mujoco", "--json"]
    assert main([*args, "--set", f"M={M}", "--log", str(log)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert main(args) == 0
    default = json.loads(capsys.readouterr().out)
    # The oracle: the same law built directly from the design functions with M = 8.
    p = prepare(name)
    plant = p.case.plant
    problem = nonlinear_osmc_problem(
        plant,
        c=[ch3.C1],
        M=M,
        epsilon=ch3.EPSILON,
        Q=ch3.Q,
        xi_bound=plant.xi_from_torque(ch3.D_BOUND),
    )
    hjb = osmc_hjb_series(problem, ch3.HJB_ORDER)
    law = lambda: nonlinear_sliding_mode(problem, HjbSeriesSurfaceRate(hjb))  # noqa: E731
    direct = run(replace(p, case=replace(p.case, make_controller=law)), "mujoco", duration=0.5)
    final = dict(zip(direct.state_names, direct.x[-1].tolist(), strict=True))
    assert out["backends"]["mujoco"]["final_state"] == final  # bit for bit
    assert default["backends"]["mujoco"]["final_state"] != final
    assert out["parameters"]["M"] == M and default["parameters"]["M"] == ch3.M
    data = open_log(log)
    md = data.metadata["parameters"]
    assert md["M"] == {
        "value": M,
        "default": ch3.M,
        "unit": "",
        "description": md["M"]["description"],
    }
    assert md["epsilon"]["value"] == md["epsilon"]["default"] == ch3.EPSILON
    assert data.metadata["model_metadata"]["parameters"]["M"] == M
    assert summary(data)["parameters"]["M"] == M
    st = data["/mujoco/state"]
    assert [float(st.field(n)[-1]) for n in direct.state_names] == direct.x[-1].tolist()


def test_set_with_an_unknown_name_or_a_bad_value_exits_2_with_one_line(capsys):
    from sim.cli import main

    base = ["run", "inverted-pendulum/hjb", "--duration", "0.1"]
    for extra, expect in (
        (["--set", "Mx=3"], "unknown parameter 'Mx' of scenario inverted-pendulum/hjb; valid "),
        (["--set", "M=abc"], "parameter 'M' of scenario inverted-pendulum/hjb: 'abc' is not a"),
        (["--set", "M"], "--set expects NAME=VALUE, got 'M'"),
    ):
        assert main([*base, *extra]) == 2
        err = capsys.readouterr().err
        assert err.startswith(f"osmc-sim run: {expect}") and err.count("\n") == 1, err
    assert main([*base, "--set", "Mx=3"]) == 2
    assert "x0.x1, x0.x2, duration, control_dt, M, epsilon" in capsys.readouterr().err


def test_list_parameters_shows_names_defaults_and_units(capsys):
    from sim.cli import main

    assert main(["list", "--tag", "chapter3", "--parameters"]) == 0
    out = capsys.readouterr().out
    assert "x0.x1=1.570796327" in out and " rad " in out and "M=5 " in out


# ----------------------------------------------------------------------- progress bar


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_draws_only_on_a_terminal_and_at_most_every_interval(monkeypatch):
    from sim.cli import Progress

    monkeypatch.setenv("TERM", "xterm")  # a capable terminal (capable_terminal)

    quiet = io.StringIO()  # not a terminal
    p = Progress(stream=quiet)
    p.start("x")
    p(0.5)
    p.done()
    assert not p.enabled and quiet.getvalue() == ""
    now = [0.0]
    tty = _Tty()
    bar = Progress(stream=tty, interval=0.1, width=10, clock=lambda: now[0])
    bar.start("mujoco")
    assert tty.getvalue() == "\rmujoco    0.0 s\x1b[K"
    now[0] = 0.05
    bar(0.3)  # within the interval: nothing drawn
    assert tty.getvalue().count("\r") == 1
    now[0] = 0.2
    bar(0.3)  # the time left: 0.2 s x 0.7 / 0.3
    assert tty.getvalue().endswith("\rmujoco [###.......]  30%    0.2 s, ETA 0.5 s\x1b[K")
    now[0] = 1.25
    bar.done()
    assert tty.getvalue().endswith("\rmujoco [##########] 100%    1.2 s\x1b[K\n")
    assert Progress(stream=_Tty(), enabled=False).enabled is False  # --quiet


def test_progress_counts_items_and_estimates_the_time_left(monkeypatch):
    from sim.cli import Progress

    monkeypatch.setenv("TERM", "xterm")
    now = [0.0]
    tty = _Tty()
    bar = Progress(stream=tty, interval=0.1, width=4, clock=lambda: now[0])
    bar.start("robustness")
    now[0] = 20.0
    bar.count(5, 140)  # 20 s for 5 cases: 135 left take 20 x 135 / 5 = 540 s
    assert tty.getvalue().endswith("\rrobustness [....]   4% 5/140   20.0 s, ETA 9 min 00 s\x1b[K")
    now[0] = 80.0
    bar.count(70, 140)
    assert tty.getvalue().endswith("[##..]  50% 70/140   80.0 s, ETA 1 min 20 s\x1b[K")
    now[0] = 160.0
    bar.start("sweeps: pendulum-costs")  # ends the open line at its total, no ETA
    assert "[####] 100% 140/140  160.0 s\x1b[K\n\rsweeps: pendulum-costs" in tty.getvalue()
    now[0] = 161.0
    bar.count(1, 4)
    assert tty.getvalue().endswith("[#...]  25% 1/4    1.0 s, ETA 3.0 s\x1b[K")
    bar.done()
    assert tty.getvalue().endswith("[####] 100% 4/4    1.0 s\x1b[K\n")


def test_robustness_draws_its_cases_and_an_eta_on_a_terminal(tmp_path, monkeypatch):
    from sim.cli import main

    monkeypatch.setenv("TERM", "xterm")
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    argv = ["robustness", "--scenarios", "double-integrator/smc", "--seeds", "1"]
    assert main([*argv, "--workers", "1", "--out", str(tmp_path), "--quiet"]) == 0
    assert tty.getvalue() == ""  # --quiet: nothing drawn
    assert main([*argv, "--workers", "1", "--out", str(tmp_path)]) == 0
    drawn = tty.getvalue()
    # One case per factor (5), each a 20 s MuJoCo run (~0.4 s, above the 0.1 s between
    # redraws): every one drawn as it ends, with the time left until the last.
    assert drawn.startswith("\rrobustness, 5 cases ")
    for k in range(1, 5):
        assert f"% {k}/5 " in drawn.split("\r")[k + 1] and ", ETA " in drawn.split("\r")[k + 1]
    assert " 100% 5/5 " in drawn.split("\r")[-1] and drawn.endswith("\x1b[K\n")


def test_render_prints_only_the_video_it_made(tmp_path, monkeypatch, capsys):
    import sim.video
    from sim.cli import main

    def fake_render(path, prepared, main_rollout, **_):  # the renderer is not under test
        return sim.video.VideoInfo(frames=3, seconds_simulated=0.5, path=Path(path))

    monkeypatch.setattr(sim.video, "render_rollout", fake_render)
    video = tmp_path / "t.gif"
    argv = ["render", "tora/corrected", str(video), "--duration", "0.5", "--fps", "6"]
    assert main(argv) == 0
    assert capsys.readouterr() == (f"wrote {video} (3 frames)\n", "")
    assert main([*argv, "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")
    # A backend that stops early: the video of what ran, and one error line (exit 1).
    diverging = ["render", "inverted-pendulum/hjb", str(video), "--duration", "0.5"]
    assert main([*diverging, "--set", "x0.x2=1e6", "--quiet"]) == 1
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1
    assert err.startswith(
        "osmc-sim render: the backends disagree: mujoco completed at t=0.5 s, "
        "analytic diverged at t=0.001 s (analytic: the state diverged at t=0.001 s"
    )


def test_backends_that_end_differently_are_reconciled_in_one_line(capsys):
    from sim.cli import build_parser, main

    argv = ["run", "inverted-pendulum/hjb", "--duration", "1", "--set", "x0.x2=1e6"]
    assert main([*argv, "--json"]) == 1  # a backend failed: exit 1, as the epilogue says
    out = json.loads(capsys.readouterr().out)
    assert out["backends"]["mujoco"]["status"] == "completed"
    assert out["backends"]["analytic"]["status"] == "diverged"
    reconciled = out["reconciled"]
    assert reconciled["agree"] is False and reconciled["ok"] is False
    head = "the backends disagree: mujoco completed at t=1 s, analytic diverged at t=0.001 s ("
    assert reconciled["line"].startswith(head) and "\n" not in reconciled["line"]
    assert main(argv) == 1
    lines = capsys.readouterr().out.splitlines()
    assert sum(line.startswith(head) for line in lines) == 1
    assert main(["run", "tora/published", "--duration", "0.2", "--json"]) == 0
    agreed = json.loads(capsys.readouterr().out)["reconciled"]
    assert agreed == {
        "agree": True,
        "ok": True,
        "line": "the backends agree: mujoco completed at t=0.2 s, analytic completed at t=0.2 s",
    }
    run_help = next(
        a for a in build_parser()._subparsers._group_actions[0].choices.items() if a[0] == "run"
    )[1].format_help()
    assert "exit codes: 0 every backend completed; 1 a backend stopped early" in run_help
    assert "also when the other completed" in run_help


def test_run_json_has_the_observables_the_overrides_and_the_perturbation(capsys):
    from osmc.published.ch2_double_integrator import costs
    from sim.cli import main
    from sim.runner import prepare, run

    name = "double-integrator/smc"
    argv = ["run", name, "--duration", "0.5", "--seed", "2", "--perturb", "mass=1.3"]
    assert main([*argv, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["overrides"] == {"duration": 0.5, "seed": 2}
    assert out["perturbation"] == {"mass": 1.3}
    # The oracle: the scenario's own cost on each backend's rollout, run directly. The run
    # is streamed in pieces and the summary's rollouts lean (t, x, u): the same steps, the
    # cost summed over the same samples, so equal to the last bits bar the summation order.
    p = prepare(name, perturb={"mass": 1.3}, params={"duration": 0.5})
    for backend in ("mujoco", "analytic"):
        direct = costs(run(p, backend, seed=2, duration=0.5))
        observed = out["backends"][backend]["observables"]
        assert observed["I1"] == pytest.approx(direct["I1"], rel=1e-12)
        assert observed["u_peak"] > 0 and "x1_final" in observed
    assert main(argv) == 0
    text = capsys.readouterr().out.splitlines()
    assert text[:2] == ["overrides: duration=0.5, seed=2", "perturbation: mass=1.3"]
    assert sum(line.strip().startswith("observables: I1=") for line in text) == 2


def test_auto_thresholds_follow_each_signals_scale():
    from dataclasses import replace

    from sim.cli import AUTO_FLOOR, AUTO_RELATIVE, auto_thresholds
    from sim.runner import prepare

    # The pendulum from x(0) = (pi/2, 0) (Table 3.1): x2 starts at rest, so it is measured
    # on x1's scale; u on its first value, u(0) = -18.607 rad/s^2, larger than pi/2.
    p = prepare("inverted-pendulum/hjb")
    thr = auto_thresholds(p)
    assert thr["x1"] == thr["x2"] == pytest.approx(AUTO_RELATIVE * math.pi / 2, rel=1e-15)
    assert thr["u"] == pytest.approx(AUTO_RELATIVE * 18.607, rel=1e-4)
    # The quadrotor from Table 5.3's (2, 1, 0, ...): every state on max |x0| = 2 m.
    q = auto_thresholds(prepare("quadrotor/published"))
    states = prepare("quadrotor/published").case.plant.state_names
    assert {q[n] for n in states} == {AUTO_RELATIVE * 2.0}
    # At the origin the optimal law is still: the state and the input get the floor, the
    # noise xi its first sample's magnitude (seed 0 of Tables 2.2-2.3's noise).
    d = prepare("double-integrator/optimal")
    still = auto_thresholds(replace(d, case=replace(d.case, x0=(0.0, 0.0))))
    assert still["x1"] == still["x2"] == still["u"] == AUTO_FLOOR
    (xi0,) = d.case.make_disturbance(0)(0.0, (0.0, 0.0))
    assert abs(xi0) > AUTO_FLOOR / AUTO_RELATIVE
    assert still["xi"] == AUTO_RELATIVE * abs(xi0)


def test_run_names_the_signal_of_each_time_of_divergence(capsys):
    from sim.cli import AUTO_RELATIVE, main

    argv = ["run", "quadrotor/published", "--duration", "1"]
    assert main([*argv, "--json"]) == 0
    c = json.loads(capsys.readouterr().out)["comparison"]
    assert c["signals"]["x"]["threshold"] == AUTO_RELATIVE * 2.0  # max |x0| = 2 m
    assert c["threshold_rule"].startswith("auto: 0.001 x each signal's scale, at least 1e-06")
    first = c["first_diverged"]
    assert first and all(
        c["signals"][n]["time_to_divergence"] == c["time_to_divergence"] for n in first
    )
    assert c["states_first_diverged"] and c["states_time_to_divergence"] >= c["time_to_divergence"]
    # At the old fixed 1e-6 the rigid body's first difference counts: 0.003 s.
    assert main([*argv, "--threshold", "1e-6", "--json"]) == 0
    fixed = json.loads(capsys.readouterr().out)["comparison"]
    assert {s["threshold"] for s in fixed["signals"].values()} == {1e-6}
    assert fixed["time_to_divergence"] == pytest.approx(0.003, abs=1e-9)
    assert fixed["threshold_rule"] == "1e-06 for every signal"
    assert main(argv) == 0
    lines = capsys.readouterr().out.splitlines()
    ttd = next(line for line in lines if line.startswith("time to divergence "))
    assert ttd.startswith(f"time to divergence {c['time_to_divergence']:g} s ({first[0]}")
    assert f"of the states {c['states_time_to_divergence']:g} s" in ttd
    row = next(line for line in lines if line.split()[:1] == ["x"])
    assert row.split()[1] == "0.002"  # the threshold column


@pytest.mark.subprocess
def test_the_cli_draws_progress_on_a_terminal_stderr_and_not_with_quiet():
    import os
    import pty

    outs = []
    for quiet in ((), ("--quiet",)):
        master, slave = pty.openpty()
        proc = subprocess.run(
            [*CLI, "run", "double-integrator/smc", "--duration", "0.2", "--json", *quiet],
            cwd=ROOT,
            stdout=subprocess.PIPE,
            stderr=slave,
            timeout=600,
            env={**os.environ, "TERM": "xterm"},  # a capable terminal on the pty
        )
        os.close(slave)
        chunks = []
        while True:
            try:
                chunk = os.read(master, 4096)
            except OSError:  # EIO once the terminal's other side is closed and drained
                break
            if not chunk:
                break
            chunks.append(chunk)
        os.close(master)
        assert proc.returncode == 0
        outs.append(b"".join(chunks).decode())
    assert "\rmujoco+analytic double-integrator/smc" in outs[0] and outs[0].endswith("\x1b[K\r\n")
    assert outs[1] == ""


@pytest.mark.slow
@pytest.mark.subprocess
@pytest.mark.video
def test_compare_two_logs_and_render(tmp_path):
    import json
    import math
    import subprocess
    import sys

    def cli(*argv):
        return subprocess.run(
            [sys.executable, "-m", "sim", *argv], capture_output=True, text=True, timeout=300
        )

    a, b = tmp_path / "a.mcap", tmp_path / "b.mcap"
    for path, seed in ((a, "0"), (b, "1")):
        run = cli(
            "run",
            "inverted-pendulum/hjb",
            "--duration",
            "0.3",
            "--seed",
            seed,
            "--log",
            str(path),
            "--quiet",
        )
        assert run.returncode == 0, run.stderr
    same_run = cli("compare", str(a), str(a), "--json")
    assert same_run.returncode == 0  # nothing above the default threshold 0
    same = json.loads(same_run.stdout)
    assert all(
        f["max_abs"] == 0.0 for ch in same["channels"].values() for f in ch["fields"].values()
    )
    other_run = cli("compare", str(a), str(b), "--json")
    assert other_run.returncode == 1  # another realisation: fields differ
    other = json.loads(other_run.stdout)
    assert "/mujoco/disturbance.xi" in other["exceeding"] and other["threshold"] == 0.0
    # Another noise realisation: the disturbances differ, by at most twice their bound.
    d = other["channels"]["/mujoco/disturbance"]["fields"]["xi"]["max_abs"]
    assert 0.0 < d <= 2 * 0.05 / 0.01  # |d| < 0.05 N m, J = 0.01 kg m^2 (Table 3.1)
    assert cli("compare", str(a), str(tmp_path / "missing.mcap")).returncode == 2
    video = tmp_path / "r.gif"
    rendered = cli(
        "render", "tora/corrected", str(video), "--duration", "0.5", "--fps", "6", "--quiet"
    )
    assert rendered.returncode == 0, rendered.stderr
    assert rendered.stdout == rendered.stderr == ""  # --quiet: nothing but errors
    from PIL import Image

    assert Image.open(video).n_frames == math.ceil(0.5 * 6)  # duration x fps


@pytest.mark.slow
@pytest.mark.subprocess
def test_compare_refuses_logs_of_other_scenarios_and_states_its_threshold(tmp_path):
    def cli(*argv):
        return subprocess.run([*CLI, *argv], capture_output=True, text=True, timeout=300)

    pend, tora = tmp_path / "pendulum.mcap", tmp_path / "tora.mcap"
    for name, path in (("inverted-pendulum/hjb", pend), ("tora/published", tora)):
        made = cli("run", name, "--duration", "0.2", "--log", str(path), "--quiet")
        assert made.returncode == 0, made.stderr
    refused = cli("compare", str(pend), str(tora))
    assert refused.returncode == 2
    lines = refused.stderr.strip().splitlines()
    assert len(lines) == 1 and "'inverted-pendulum/hjb'" in lines[0]
    assert "'tora/published'" in lines[0] and "--force" in lines[0]
    # With --force the fields of the same name are compared (the pendulum's hinge against
    # the TORA platform's slide, both qpos[0]): they differ, exit 1.
    forced = cli("compare", str(pend), str(tora), "--force")
    assert forced.returncode == 1 and "/mujoco/qpos_qvel.qpos[0]" in forced.stdout
    same = cli("compare", str(pend), str(pend))
    assert same.returncode == 0
    last = same.stdout.strip().splitlines()[-1]
    assert last.startswith("0 of ") and last.endswith("the threshold 0")
    bad = cli("compare", str(pend), str(pend), "--threshold", "-1")
    assert bad.returncode == 2 and "--threshold '-1': expected a finite number >= 0" in bad.stderr


@pytest.mark.subprocess
def test_run_duration_is_recorded_in_the_logs_metadata(tmp_path):
    # The metadata holds the run made (--duration 0.3), not the scenario's default 20 s
    # (verbatim copies of the typed value: compared exactly).
    from sim.replay import open_log

    log = tmp_path / "d.mcap"
    made = subprocess.run(
        [*CLI, "run", "inverted-pendulum/hjb", "--duration", "0.3", "--log", str(log), "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert made.returncode == 0, made.stderr
    md = open_log(log).metadata
    assert md["case"]["duration"] == 0.3
    assert md["parameters"]["duration"]["value"] == 0.3
    assert md["parameters"]["duration"]["default"] == 20.0
    assert md["model_metadata"]["parameters"]["duration"] == 0.3


def test_list_names_each_scenarios_cameras_and_refuses_an_unknown_tag(capsys):
    from sim.cli import main
    from sim.models import load_model

    assert main(["list", "--tag", "chapter3"]) == 0
    out = capsys.readouterr().out
    m = load_model("inverted_pendulum", scene=True)
    names = ", ".join(m.camera(i).name for i in range(m.ncam))
    assert m.ncam >= 1 and f"    cameras: {names}" in out
    assert main(["list", "--tag", "nosuchtag"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'nosuchtag'" in err[0] and "chapter3" in err[0]


def test_help_shows_every_default(capsys):
    from sim.cli import main

    for command, shown in (
        ("run", ("(default: both)", "(default: auto)", "(default: 30.0)", "(default: 640)")),
        ("robustness", ("(default: ./results)", "(default: 10)")),
        ("compare", ("(default: 0",)),
    ):
        assert main([command, "--help"]) == 0  # argparse's exit 0, returned by main
        text = " ".join(capsys.readouterr().out.split())
        for s in shown:
            assert s in text, (command, s)


def test_progress_draws_only_on_a_capable_terminal(monkeypatch):
    from sim.cli import capable_terminal

    monkeypatch.setenv("TERM", "xterm-256color")
    assert capable_terminal(_Tty()) and not capable_terminal(io.StringIO())
    monkeypatch.setenv("TERM", "dumb")
    assert not capable_terminal(_Tty())
    monkeypatch.delenv("TERM")
    assert not capable_terminal(_Tty())


@pytest.mark.slow
@pytest.mark.subprocess
def test_ctrl_c_stops_every_backend_and_exits_130(tmp_path):
    # SIGINT 3 s into a 300 s run (imports take about 1.5 s): every backend stops, and the
    # command exits 130 within a few seconds.
    import signal
    import time

    from sim.replay import open_log

    log = tmp_path / "x.mcap"
    proc = subprocess.Popen(
        [*CLI, "run", "inverted-pendulum/hjb", "--duration", "300", "--log", str(log), "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(3.0)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert time.monotonic() - sent < 10.0
    assert "Traceback" not in err
    # The backends run in lockstep: both stop, and the log holds what they made.
    ran = {b: s["status"] for b, s in open_log(log).status["backends"].items()}
    assert ran == {"mujoco": "interrupted", "analytic": "interrupted"}


def test_render_names_itself_in_its_messages(capsys):
    from sim.cli import main

    assert main(["render", "nosuch/scenario", "x.mp4"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("osmc-sim render: ") and err.count("\n") == 1, err
