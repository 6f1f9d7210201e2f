"""Any MJCF with hinge/slide joints and motors as a Scenario (sim.generic): the cart-pole
and the acrobot balanced by lqr, smc and osmc-lqr on both backends, the smc surface's
sliding poles, the backends' agreement in the small-angle regime, a log that replays, a
video of a run, and one-line refusals."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from osmc.design.lqr import lqr
from sim import scenarios
from sim.generic import register_mjcf, scenario_for, sliding_surface
from sim.runner import prepare, validate

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(autouse=True)
def _registry_as_it_was():
    """The scenarios these tests register (register_mjcf, the CLI) leave the registry
    afterwards, so that the registry-wide tests of other files see only their own."""
    before = dict(scenarios._REGISTERED)
    yield
    scenarios._REGISTERED.clear()
    scenarios._REGISTERED.update(before)


CARTPOLE = str(ROOT / "models/cartpole/cartpole.xml")  # absolute: any working folder
ACROBOT = str(ROOT / "models/acrobot/acrobot.xml")
DURATION = 5.0


def _closed_loop(prepared) -> tuple[np.ndarray, np.ndarray]:
    """The linear closed loop of the law and its initial state: A - B K and x0 for lqr; for
    smc its boundary-layer form u = -(C A x + (M / epsilon) C x) with CB = 1; for osmc-lqr
    the loop of z = [x; phi] inside the layer, u = -(CB)^-1 (C A x + v + (M / epsilon) s),
    s = C x + phi, phi' = v = k_x . x + k_phi phi, from z0 = [x0; -C x0]."""
    A, B, _ = prepared.case.plant.matrices()
    x0 = np.array(prepared.case.x0)
    law = prepared.case.make_controller().inner  # the law behind the ctrlrange's saturation
    if hasattr(law, "_rows"):
        return A - B @ np.array(law._rows), x0
    C, g = np.array(law.C), law.M / law.epsilon
    if law.surface_rate is None:
        return A - B @ ((C @ A + g * C)[None, :] * law.inv_CB), x0
    kx, kphi = np.array(law.surface_rate.kx), law.surface_rate.kphi
    u_x = -law.inv_CB * (C @ A + kx + g * C)  # u = u_x . x + u_phi phi
    u_phi = -law.inv_CB * (kphi + g)
    top = np.hstack([A + np.outer(B[:, 0], u_x), B * u_phi])
    return np.vstack([top, np.append(kx, kphi)]), np.append(x0, -C @ x0)


def _pole_bound(prepared, t: float) -> float:
    """|x(t)| <= kappa(V) exp(alpha t) |x0| for x' = A_cl x, A_cl = V diag(lambda) V^-1,
    alpha = max Re lambda (the slowest closed-loop pole)."""
    A_cl, x0 = _closed_loop(prepared)
    poles, V = np.linalg.eig(A_cl)
    return float(np.linalg.cond(V) * np.exp(poles.real.max() * t) * np.linalg.norm(x0))


@pytest.mark.parametrize(
    ("path", "controller", "params"),
    [
        pytest.param(CARTPOLE, "lqr", {}, id="cartpole-lqr"),
        pytest.param(CARTPOLE, "smc", {}, id="cartpole-smc"),
        pytest.param(CARTPOLE, "osmc-lqr", {}, id="cartpole-osmc-lqr"),
        pytest.param(ACROBOT, "lqr", {}, id="acrobot-lqr"),
        pytest.param(ACROBOT, "smc", {}, id="acrobot-smc"),
        pytest.param(ACROBOT, "osmc-lqr", {}, id="acrobot-osmc-lqr"),
        # A tenth of the authority (the earlier default M) loses the acrobot's boundary
        # layer on MuJoCo: the residual of the linearisation along the surface outgrows it
        # (sim.generic's docstring), and the arm falls.
        pytest.param(
            ACROBOT,
            "smc",
            {"M": 5.0},
            id="acrobot-smc-M5",
            marks=pytest.mark.xfail(strict=True, reason="M = 5 N m < the 6.7 N m residual"),
        ),
    ],
)
def test_lqr_and_sliding_modes_balance_from_the_default_offset(path, controller, params):
    p = prepare(scenario_for(path, controller=controller), params=params)
    _, rollouts = validate(p, duration=DURATION)
    # Twice the linear loop's bound: room for the nonlinear terms and the reaching phase
    # (measured: final |x| 9.3e-3 or less on the cart-pole, 1.6e-2 on the acrobot's smc,
    # 1.7e-4 on its lqr and 1.5e-4 on its osmc-lqr).
    bound = 2.0 * _pole_bound(p, DURATION)
    ctrl_max = np.abs(p.model.actuator_ctrlrange[0]).max()
    for backend in ("mujoco", "analytic"):
        r = rollouts[backend]
        assert r.status.value == "completed", (backend, r.message)
        assert r.t[-1] == pytest.approx(DURATION)
        assert np.linalg.norm(r.x[-1]) < bound, (backend, np.linalg.norm(r.x[-1]), bound)
        # The law's command (before the saturation at the ctrlrange) inside the range: at
        # these defaults the saturation never acts, and u is the command.
        (u_name,) = r.input_names
        command = r.signal(f"{u_name}_cmd")
        assert np.abs(command).max() <= ctrl_max, (backend, np.abs(command).max(), ctrl_max)
        assert np.array_equal(command, r.u[:, 0])


@pytest.mark.parametrize("path", [CARTPOLE, ACROBOT])
def test_the_smc_surface_has_the_sliding_poles_it_was_designed_for(path):
    # sliding_surface prescribes the sliding poles eig(A11 - A12 K) of the regular form;
    # checked here on the law itself, by the equivalent-control closed loop
    # (I - B (CB)^-1 C) A: C is a left eigenvector of it for 0 (s stays 0), and its other
    # n - 1 eigenvalues are the motion on s = 0. Optimality, by another route: the LQR of
    # x' Q x + r u^2 tends to the optimal sliding mode as r -> 0 (cheap control): its n - 1
    # finite poles to the sliding poles, K / (K B) to C (errors of order sqrt(r)).
    p = prepare(scenario_for(path, controller="smc"))
    A, B, _ = p.case.plant.matrices()
    n = A.shape[0]
    surface = sliding_surface(A, B, np.eye(n))
    C = np.array(p.case.make_controller().inner.C)
    assert C == pytest.approx(surface.C, rel=1e-15, abs=0.0)
    assert C @ B[:, 0] == pytest.approx(1.0, rel=1e-12)
    T = surface.T
    assert T @ T.T == pytest.approx(np.eye(n), abs=1e-15)
    assert (T @ B)[:-1, 0] == pytest.approx(np.zeros(n - 1), abs=1e-14 * np.abs(B).max())
    assert np.all(surface.poles.real < 0.0)

    A_eq = (np.eye(n) - np.outer(B[:, 0], C) / (C @ B[:, 0])) @ A
    assert np.abs(C @ A_eq).max() < 1e-12 * np.abs(C).max() * np.abs(A).max()
    lam = np.linalg.eigvals(A_eq)
    zero = int(np.argmin(np.abs(lam)))
    assert abs(lam[zero]) < 1e-10 * np.abs(A).max()
    sliding = np.sort_complex(np.delete(lam, zero))
    assert sliding == pytest.approx(np.sort_complex(surface.poles), abs=1e-10)

    cheap = lqr(A, B, np.eye(n), 1e-8 * np.eye(1))
    finite = np.sort_complex(cheap.E[np.argsort(np.abs(cheap.E))][: n - 1])
    assert finite == pytest.approx(np.sort_complex(surface.poles), abs=1e-3)
    c_cheap = cheap.K[0] / (cheap.K[0] @ B[:, 0])
    assert np.abs(c_cheap - C).max() < 1e-3 * np.abs(C).max()
    print(f"{path}: sliding poles {np.round(np.sort_complex(surface.poles), 4)}")


def _early_difference(path: str, controller: str, scale: float, window: float):
    sc = scenario_for(path, controller=controller)
    x0 = {n: scale * v for n, v in sc.defaults().items() if n.startswith("x0.")}
    _, r = validate(prepare(sc, params=x0), duration=window)
    diff = np.abs(r["mujoco"].x - r["analytic"].x).max()
    return diff, diff / np.abs(r["analytic"].x).max()


@pytest.mark.parametrize("path", [CARTPOLE, ACROBOT])
def test_mujoco_matches_the_linearisation_to_third_order_early_in_the_run(path):
    # The analytic backend runs x' = A x + B u; MuJoCo the full dynamics. Both models are
    # symmetric about the upright (f(-x, -u) = -f(x, u)), so the residual of the
    # linearisation has no second-order term: it is of third order in the state, and the
    # largest difference over the first 0.1 s shrinks by about 10^3 when the offset shrinks
    # by 10 (300 to 3000 allowed: the sampled control and the fifth-order terms bend the
    # exponent a little); relative to the largest |x| there it is below 1 % at a tenth of
    # the default offset (0.01 rad).
    # Measured: cart-pole 1.31e-3 -> 1.31e-6 (relative 4e-5), acrobot 0.528 -> 6.6e-4
    # (relative 1e-3; the acrobot's lqr spins the links at up to 6.5 rad/s from 0.1 rad).
    window = 0.1
    big, _ = _early_difference(path, "lqr", 1.0, window)
    small, relative = _early_difference(path, "lqr", 0.1, window)
    print(
        f"{path}: max |x_mujoco - x_linear| over {window} s: {big:.3g} at the default "
        f"offset, {small:.3g} at a tenth of it (relative {relative:.2g})"
    )
    assert relative < 0.01
    assert 300.0 < big / small < 3000.0


def test_osmc_lqr_applies_the_lqr_law_inside_the_boundary_layer():
    # phi(0) = -C x(0) puts the run on s = 0, where the OSMC's u is -K_lqr x identically
    # (osmc.design.osmc_lqr): on the linear model the two runs agree to rounding.
    runs = {}
    for controller in ("lqr", "osmc-lqr"):
        _, r = validate(prepare(scenario_for(CARTPOLE, controller=controller)), duration=2.0)
        runs[controller] = r["analytic"]
    scale = np.abs(runs["lqr"].x).max()
    assert np.abs(runs["lqr"].x - runs["osmc-lqr"].x).max() < 1e-9 * scale


def test_the_adapter_round_trips_the_state():
    import mujoco

    sc = scenario_for(ACROBOT)
    p = prepare(sc)
    adapter = sc.adapter(p.model, nominal=p.nominal)
    data = mujoco.MjData(p.model)
    x = [0.3, -0.2, 1.5, -2.5]
    adapter.set_state(data, x)
    assert adapter.state(data) == pytest.approx(x, abs=1e-15)
    rows = np.array([adapter.state_from(data.qpos.tolist(), data.qvel.tolist())])
    assert adapter.states_from(data.qpos[None, :], data.qvel[None, :]) == pytest.approx(rows)
    adapter.writer(data)([7.0], [])
    assert data.ctrl[0] == 7.0


def test_a_registered_mjcf_scenario_logs_and_replays(tmp_path):
    from sim.log import LogWriter
    from sim.replay import open_log, replay_check

    sc = register_mjcf(CARTPOLE, "smc")
    try:
        assert scenarios.load("mjcf/cartpole-smc") is sc
        p = prepare("mjcf/cartpole-smc")
        path = tmp_path / "cartpole.mcap"
        with LogWriter(path, prepared=p, seed=0) as w:
            comparison, _ = validate(p, duration=1.0, on_piece=w.write_piece)
            w.write_comparison(comparison)
        log = open_log(path)
        assert log.metadata["scenario"] == "mjcf/cartpole-smc"
        check = replay_check(log)
        assert check["ok"], check
        assert check["checks"]["reduced_state"]["equal"]  # through the generic adapter
    finally:
        scenarios._REGISTERED.pop("mjcf/cartpole-smc", None)


_PENDULUM = """
    <body name="{name}" pos="{x} 0 1">
      <joint name="{name}_hinge" type="hinge" axis="0 1 0"/>
      <inertial pos="0 0 0.5" mass="1" diaginertia="0.1 0.1 0.001"/>
    </body>"""

_TWINS = f"""<mujoco model="twins">
  <option timestep="0.001" integrator="RK4"/>
  <worldbody>{_PENDULUM.format(name="left", x=0)}{_PENDULUM.format(name="right", x=1)}
  </worldbody>
  <tendon><fixed name="both"><joint joint="left_hinge" coef="1"/>
    <joint joint="right_hinge" coef="1"/></fixed></tendon>
  <actuator><motor name="shared" tendon="both" ctrlrange="-10 10"/></actuator>
</mujoco>"""

_BALL = """<mujoco model="ball">
  <worldbody><body name="b" pos="0 0 1"><joint name="socket" type="ball"/>
    <geom type="sphere" size="0.1" mass="1"/></body></worldbody>
  <actuator><motor name="m" joint="socket" gear="1 0 0"/></actuator>
</mujoco>"""

_POSITION = """<mujoco model="servo">
  <worldbody><body name="b" pos="0 0 1"><joint name="hinge" type="hinge" axis="0 1 0"/>
    <geom type="capsule" fromto="0 0 0 0 0 0.5" size="0.02" mass="1"/></body></worldbody>
  <actuator><position name="servo" joint="hinge" kp="10"/></actuator>
</mujoco>"""


@pytest.mark.parametrize(
    ("xml", "controller", "keyframe", "match"),
    [
        (_TWINS, "lqr", None, r"not controllable \(rank 2 of 4\).*left_hinge.*right_hinge"),
        (_BALL, "lqr", None, r"hinge and slide joints only; not: 'socket' \(ball\)"),
        (_POSITION, "lqr", None, r"motor actuators only.*'servo'"),
        (None, "lqr", "nope", r"unknown keyframe 'nope'; valid keyframes: upright, offset"),
        (None, "lqr", "offset", r"keyframe 'offset'\) is not an equilibrium"),
        (None, "pid", None, r"unknown controller 'pid'; valid: lqr, smc, osmc-lqr"),
    ],
)
def test_refusals_are_one_line_value_errors(tmp_path, xml, controller, keyframe, match):
    path = CARTPOLE
    if xml is not None:
        path = tmp_path / "model.xml"
        path.write_text(xml)
    with pytest.raises(ValueError, match=match) as err:
        scenario_for(str(path), controller=controller, keyframe=keyframe)
    assert "\n" not in str(err.value)


def test_a_sliding_mode_law_on_two_inputs_is_refused(tmp_path):
    xml = _TWINS.replace(
        '<motor name="shared" tendon="both" ctrlrange="-10 10"/>',
        '<motor name="l" joint="left_hinge"/><motor name="r" joint="right_hinge"/>',
    )
    path = tmp_path / "two.xml"
    path.write_text(xml)
    assert scenario_for(str(path), controller="lqr").name == "mjcf/two-lqr"
    with pytest.raises(ValueError, match=r"smc is a single-input law; the model has 2 actuators"):
        scenario_for(str(path), controller="smc")


def test_the_cli_runs_a_model_file_logs_it_and_another_process_replays_it(tmp_path, capsys):
    """``python -m sim run models/cartpole/cartpole.xml --controller smc --log``: balanced
    on both backends; the log replays bit for bit in a fresh process, where the scenario is
    not registered (the adapter is rebuilt from the log's metadata and attachments)."""
    import json
    import subprocess
    import sys

    from sim.cli import main

    log = tmp_path / "cp.mcap"
    argv = ["run", str(CARTPOLE), "--controller", "smc", "--duration", "5", "--quiet"]
    assert main([*argv, "--log", str(log), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for b in ("mujoco", "analytic"):
        final = np.array(list(out["backends"][b]["final_state"].values()))
        assert out["backends"][b]["status"] == "completed" and np.abs(final).max() < 0.286
    check = subprocess.run(
        [sys.executable, "-m", "sim", "replay", str(log), "--check"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert check.returncode == 0, check.stderr
    assert "every control period stepped again" in check.stdout and "DIFFERENT" not in check.stdout
    # A design by name needs a model file; on a built-in scenario it is refused in one line.
    assert main(["run", "inverted-pendulum/hjb", "--controller", "lqr"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "give path/to/model.xml" in err


# The state in the model's joint order (qpos, then qvel): 0.1 rad on the cart-pole's
# hinge (its second joint, after the slide) and on the acrobot's shoulder.
_X0 = {CARTPOLE: "0,0.1,0,0", ACROBOT: "0.1,0,0,0"}


@pytest.mark.subprocess
@pytest.mark.parametrize("controller", ["lqr", "smc", "osmc-lqr"])
@pytest.mark.parametrize("path", [CARTPOLE, ACROBOT], ids=["cartpole", "acrobot"])
def test_the_cli_balances_a_model_file_from_x0_and_its_log_replays(tmp_path, path, controller):
    """``python -m sim run <model>.xml --controller C --x0 ... --duration 10 --backend both
    --log x.mcap``: both backends end within twice the linear loop's bound of upright (the
    rule of the balance test above) and ``replay x.mcap --check`` passes in a fresh process."""
    import json
    import subprocess
    import sys

    log = tmp_path / "x.mcap"
    cli = [sys.executable, "-m", "sim"]
    argv = ["run", str(path), "--controller", controller, "--x0", _X0[path], "--duration", "10"]
    ran = subprocess.run(
        [*cli, *argv, "--backend", "both", "--log", str(log), "--json", "--quiet"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert ran.returncode == 0, ran.stderr
    out = json.loads(ran.stdout)
    x0 = [float(v) for v in _X0[path].split(",")]
    sc = scenario_for(path, controller=controller)
    names = [n for n in sc.parameters if n.startswith("x0.")]
    p = prepare(sc, params=dict(zip(names, x0, strict=True)))
    assert list(p.case.x0) == x0
    bound = 2.0 * _pole_bound(p, 10.0)
    for b in ("mujoco", "analytic"):
        final = np.array(list(out["backends"][b]["final_state"].values()))
        assert out["backends"][b]["status"] == "completed"
        assert np.linalg.norm(final) < bound, (b, np.linalg.norm(final), bound)
    check = subprocess.run(
        [*cli, "replay", str(log), "--check"], capture_output=True, text=True, timeout=300
    )
    assert check.returncode == 0, check.stderr
    # An initial state of the wrong length is refused in one line, before any run.
    bad = subprocess.run([*cli, *argv[:4], "--x0", "0.1,0"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1
    assert "--x0: 2 values for the 4 states" in bad.stderr


@pytest.fixture(scope="module")
def gl_backend() -> str:
    """A MUJOCO_GL value that renders here (EGL first, as tests/sim/test_video.py); the
    video test is skipped where none does."""
    from sim.doctor import probe_gl_backend

    probes = {b: probe_gl_backend(b) for b in ("egl", "osmesa")}
    for name, probe in probes.items():
        if probe["ok"]:
            return name
    why = "; ".join(f"{b}: {p['problem']}" for b, p in probes.items())
    pytest.skip(f"no OpenGL backend renders on this machine ({why})")


# A blank frame: an empty world rendered at the video's size (black, std 0 measured with
# EGL); the model scenes' frames measure a std of 33 to 35 (the floor, the sky, the model).
_BLANK_FRAME = """
import sys
import mujoco
import numpy as np
from sim.video import FrameRenderer
w, h = int(sys.argv[1]), int(sys.argv[2])
xml = f'<mujoco><visual><global offwidth="{w}" offheight="{h}"/></visual><worldbody/></mujoco>'
with FrameRenderer(mujoco.MjModel.from_xml_string(xml), width=w, height=h) as fr:
    print(float(fr.render(np.zeros(0)).std()))
"""


@pytest.mark.video
@pytest.mark.subprocess
@pytest.mark.parametrize("path", [CARTPOLE, ACROBOT], ids=["cartpole", "acrobot"])
def test_a_model_file_run_renders_a_video(tmp_path, gl_backend, path):
    """``python -m sim run <model.xml> --controller osmc-lqr --duration 2 --video out.mp4``
    writes an MP4 of duration x fps frames at the default 640 x 480, none of them blank,
    showing the model move."""
    import os
    import subprocess
    import sys

    import imageio_ffmpeg

    env = {k: v for k, v in os.environ.items() if k != "PYOPENGL_PLATFORM"}
    env.update(MUJOCO_GL=gl_backend, PYTHONPATH=str(ROOT))
    out = tmp_path / "out.mp4"
    argv = ["run", path, "--controller", "osmc-lqr", "--duration", "2", "--video", str(out)]
    proc = subprocess.run(
        [sys.executable, "-m", "sim", *argv, "--quiet"],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert out.is_file()
    assert out.read_bytes()[4:8] == b"ftyp"  # an ISO base media (MP4) file
    width, height, fps = 640, 480, 30  # the CLI's defaults
    blank = subprocess.run(
        [sys.executable, "-c", _BLANK_FRAME, str(width), str(height)],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert blank.returncode == 0, blank.stderr[-3000:]
    blank_std = float(blank.stdout.split()[-1])

    reader = imageio_ffmpeg.read_frames(str(out))
    meta = next(reader)
    assert meta["codec"] == "h264" and tuple(meta["size"]) == (width, height)
    frames = [np.frombuffer(raw, np.uint8).reshape(height, width, 3) for raw in reader]
    assert len(frames) == 2 * fps
    stds = [float(f.std()) for f in frames]
    assert min(stds) > blank_std + 10.0, (min(stds), blank_std)
    # The model moves: between the first and the last frame thousands of pixels change
    # (measured 5600 on the cart-pole, 2400 on the acrobot).
    changed = np.abs(frames[-1].astype(np.int16) - frames[0]).max(axis=2) > 30
    assert changed.sum() > 500, changed.sum()
