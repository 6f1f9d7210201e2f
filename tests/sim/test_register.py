"""A system of one's own joins the registry with no other file changed: a scenario module
named in ``OSMC_SCENARIOS`` (here a PD law on a copy of the pendulum's MJCF, kept in a
temporary folder), and from then on the CLI, a log, its replay, the registry-wide tests,
the studies, the report's clips, the unit table and the videos' target markers cover it
(what they need, the scenario declares); a law of one's own runs on a built-in scenario
through ``controller=``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from osmc.controllers.base import Controller
from sim import scenarios
from sim.models import load_model, model_path
from sim.runner import prepare, run, validate

ROOT = Path(__file__).resolve().parents[2]
NAME = "my-pendulum/pd"

PLUGIN = '''
"""A PD law on a copy of the inverted pendulum: a system the repository does not know."""
from pathlib import Path

from osmc.controllers.base import Controller
from sim.adapters.inverted_pendulum import InvertedPendulumAdapter
from sim.scenario import (
    Case,
    Ladder,
    Parameter,
    Scenario,
    Target,
    TimestepStudy,
    initial_state,
    state_parameters,
)


class PD(Controller):
    input_names = ("u",)

    def __init__(self, kp, kd):
        self.kp, self.kd = kp, kd

    def reset(self, x0, t0=0.0):
        pass

    def __call__(self, t, x):
        return (-self.kp * x[0] - self.kd * x[1],), ()


def build(plant, p):
    return Case(
        plant=plant,
        make_controller=lambda: PD(p["kp"], p["kd"]),
        x0=initial_state(p, ("x1", "x2")),
        duration=p["duration"],
        control_dt=p["control_dt"],
        analytic_method="rk4",
    )


SCENARIOS = (
    Scenario(
        name="my-pendulum/pd",
        description="a PD law on a pendulum of one's own",
        tags=("my-pendulum",),
        model=str(Path(__file__).with_name("pendulum.xml")),
        adapter=InvertedPendulumAdapter,
        build=build,
        parameters={
            **state_parameters(("x1", "x2"), (0.5, 0.0), ("rad", "rad/s")),
            "duration": Parameter(2.0, "s", "simulated time"),
            "control_dt": Parameter(1e-3, "s", "control period"),
            "kp": Parameter(60.0, "1/s^2", "proportional gain"),
            "kd": Parameter(12.0, "1/s", "derivative gain"),
        },
        exact_twin=True,
        units={"x1": "rad", "x2": "rad/s", "u": "rad/s^2", "xi": "rad/s^2"},
        target=Target(lambda p: (0.0, 0.0), ("tip",), 0.018),
        clip="side",
        ladder=Ladder(),
        timestep=TimestepStudy(horizon=0.5, quick_horizon=0.2, note="a PD law"),
    ),
)
'''


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    """The plugin module and its model (the pendulum's MJCF and scene, copied and renamed)."""
    src = model_path("inverted_pendulum").parent
    shutil.copy(src / "inverted_pendulum.xml", tmp_path / "pendulum.xml")
    scene = (src / "scene.xml").read_text().replace("inverted_pendulum.xml", "pendulum.xml")
    (tmp_path / "scene.xml").write_text(scene)
    (tmp_path / "my_pendulum.py").write_text(textwrap.dedent(PLUGIN))
    monkeypatch.setenv(scenarios.PLUGINS_ENV, str(tmp_path / "my_pendulum.py"))
    yield tmp_path
    scenarios._REGISTERED.pop(NAME, None)
    scenarios._PLUGINS_READ.discard(str(tmp_path / "my_pendulum.py"))


def test_a_plugin_scenario_runs_logs_and_replays_like_a_built_in_one(plugin, capsys):
    from sim.cli import main
    from sim.replay import open_log, replay_check

    assert NAME in scenarios.names() and NAME in scenarios.names("my-pendulum")
    p = prepare(NAME)
    assert model_path(p.scenario.model, scene=True) == plugin / "scene.xml"
    log = plugin / "pd.mcap"
    assert main(["run", NAME, "--log", str(log), "--json", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert '"scenario": "my-pendulum/pd"' in out
    data = open_log(log)
    assert data.metadata["scenario"] == NAME
    assert sorted(data.attachments) == ["pendulum.xml", "scene.xml"]
    assert replay_check(data)["ok"]
    # The PD law balances the pendulum from 0.5 rad. Oracle: the linearised closed loop,
    # x1'' = 10 x1 - 10 x1' - 60 x1 - 12 x1' (poles -2.57 and -19.4), x(2 s) = expm(2 A) x0
    # = (3.35e-3, -8.62e-3); sin x1 < x1 makes the true loop a little stiffer: within 5 %.
    r = run(p, "mujoco")
    a_cl = np.array([[0.0, 1.0], [-50.0, -22.0]])
    assert r.x[-1] == pytest.approx(scipy.linalg.expm(2.0 * a_cl) @ [0.5, 0.0], rel=0.05)


def test_a_plugin_declares_its_place_in_the_studies_clips_units_and_videos(plugin):
    from sim.report.clips import clip_scenarios
    from sim.study import ladder, timestep
    from sim.units import units
    from sim.video import target_markers

    sc = scenarios.load(NAME)
    assert ladder.systems()["my-pendulum"] == NAME
    result = ladder.ladder("my-pendulum", quick=True)
    rows = {row["rung"]: row for row in result["systems"]["my-pendulum"]["rungs"]}
    assert list(rows) == ["reduced", "rigid", "limits", "contact", "mismatch"]
    assert rows["contact"]["skipped"].startswith("no contact")
    # An exact twin: MuJoCo without limits equals the reduced model to rounding.
    assert rows["rigid"]["vs_reduced"]["max"] < 1e-9
    assert timestep.systems()["my-pendulum"].scenario == NAME
    study = timestep.study_system("my-pendulum", quick=True, integrators=("RK4",))
    assert study["scenario"] == NAME and len(study["runs"]["RK4"]) == 3
    assert clip_scenarios()[NAME] == "side"
    assert units(sc.model)["x2"] == "rad/s"
    # The target: the tip upright, 0.2 m above the hinge at z = 0.3 (the copied MJCF).
    (tip,) = target_markers(sc, load_model(sc.model, scene=True))
    np.testing.assert_allclose(tip.pos, (0.0, 0.0, 0.5), atol=1e-12)


def test_a_plugin_replacing_a_built_in_is_what_load_returns_and_reproduce_sees_neither(
    plugin, tmp_path, monkeypatch
):
    """A plugin may replace a built-in scenario (it registers with ``replace``): ``load``
    returns the plugin's from its first call. ``reproduce`` regenerates the dissertation's
    results from this package's scenarios alone (``only_builtin``)."""
    mod = tmp_path / "replace_tora.py"
    mod.write_text(
        "import dataclasses\n"
        "from sim.scenarios.tora import SCENARIOS as BUILT_IN\n"
        "SCENARIOS = tuple(dataclasses.replace(s, description='mine') for s in BUILT_IN\n"
        "                  if s.name == 'tora/published')\n"
    )
    specs = os.pathsep.join([str(plugin / "my_pendulum.py"), str(mod)])
    monkeypatch.setenv(scenarios.PLUGINS_ENV, specs)
    try:
        assert scenarios.load("tora/published").description == "mine"
        with scenarios.only_builtin():
            assert scenarios.load("tora/published").description != "mine"
            assert NAME not in scenarios.names()
            with pytest.raises(KeyError, match="valid built-in scenarios"):
                scenarios.load(NAME)
        assert NAME in scenarios.names()
    finally:
        scenarios._REGISTERED.pop("tora/published", None)
        scenarios._PLUGINS_READ.discard(str(mod))


def test_a_taken_or_malformed_name_is_refused():
    sc = prepare("inverted-pendulum/hjb").scenario
    with pytest.raises(ValueError, match="registered already"):
        scenarios.register(sc)
    with pytest.raises(ValueError, match="<system>/<variant>"):
        scenarios.register(type(sc)(**{**sc.__dict__, "name": "no-slash"}))
    with pytest.raises(TypeError, match="Scenario objects"):
        scenarios.register("inverted-pendulum/x")


@pytest.mark.slow
@pytest.mark.subprocess
def test_other_processes_and_the_registry_wide_tests_find_the_plugin(plugin):
    env = {**os.environ, scenarios.PLUGINS_ENV: str(plugin / "my_pendulum.py")}
    log = plugin / "sub.mcap"
    cli = [sys.executable, "-m", "sim"]
    ran = subprocess.run([*cli, "run", NAME, "--log", str(log), "--quiet"], env=env, cwd=ROOT)
    assert ran.returncode == 0
    check = subprocess.run(
        [*cli, "replay", str(log), "--check"], env=env, cwd=ROOT, capture_output=True, text=True
    )
    assert check.returncode == 0, check.stderr
    listed = subprocess.run(
        [*cli, "list"], env=env, cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert NAME in listed.stdout
    # The registry-wide tests, collected with the plugin in the registry.
    tests = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "-q",
            "-p",
            "no:cacheprovider",
            "-k",
            "my-pendulum",
            "tests/sim/test_scenarios.py",
            "tests/sim/test_streaming.py",
        ],
        env=env,
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert tests.returncode == 0, tests.stdout[-3000:]
    assert " passed" in tests.stdout and "my-pendulum" not in tests.stdout.split("passed")[-1]


@pytest.mark.subprocess
def test_an_installed_packages_entry_point_registers_its_scenarios(plugin):
    """A distribution that names its scenario module in the ``osmc.scenarios`` entry-point
    group (here a dist-info folder on the path, as pip would install it) is found by every
    process, with no environment variable."""
    site = plugin / "site"
    (site / "my_pendulum_pkg-1.0.dist-info").mkdir(parents=True)
    info = site / "my_pendulum_pkg-1.0.dist-info"
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: my-pendulum-pkg\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[osmc.scenarios]\nmine = my_pendulum_ep\n")
    module = (plugin / "my_pendulum.py").read_text()
    # The module's model path is beside the module: keep the model where the copy points.
    module = module.replace(
        'Path(__file__).with_name("pendulum.xml")', repr(str(plugin / "pendulum.xml"))
    )
    (site / "my_pendulum_ep.py").write_text(module)
    env = {k: v for k, v in os.environ.items() if k != scenarios.PLUGINS_ENV}
    env["PYTHONPATH"] = os.pathsep.join([str(site), str(ROOT)])
    listed = subprocess.run(
        [sys.executable, "-m", "sim", "list"], env=env, cwd=ROOT, capture_output=True, text=True
    )
    assert listed.returncode == 0, listed.stderr
    assert NAME in listed.stdout


class PD(Controller):
    """u = -kp x1 - kd x2 on the pendulum's angle (rad) and rate (rad/s)."""

    input_names = ("u",)

    def __init__(self, kp: float = 60.0, kd: float = 12.0) -> None:
        self.kp, self.kd = kp, kd

    def reset(self, x0, t0=0.0):
        pass

    def __call__(self, t, x):
        return (-self.kp * x[0] - self.kd * x[1],), ()


def test_an_own_controller_runs_on_a_built_in_scenario_and_both_backends_agree():
    comparison, rollouts = validate("inverted-pendulum/hjb", controller=PD(), duration=5.0)
    assert {r.status.value for r in rollouts.values()} == {"completed"}
    # An exact twin: the two backends agree to rounding under any law.
    assert comparison["x1"].max_abs < 1e-12
    assert abs(rollouts["mujoco"].x[-1, 0]) < 0.01  # balanced, up to the noise
    p = prepare("inverted-pendulum/hjb", controller=PD)  # a factory works too
    assert p.model_metadata["controller"].endswith("test_register.PD")


def test_an_own_controller_is_checked_before_any_run():
    class TwoInputs(PD):
        input_names = ("u", "v")

    with pytest.raises(ValueError, match="takes 1"):
        prepare("inverted-pendulum/hjb", controller=TwoInputs())
    with pytest.raises(TypeError, match=r"not an osmc\.controllers\.base\.Controller"):
        prepare("inverted-pendulum/hjb", controller=lambda: "pd")
    with pytest.raises(TypeError, match="Controller or a function"):
        prepare("inverted-pendulum/hjb", controller=42)


def test_the_cli_runs_a_controller_from_a_file_and_refuses_a_bad_spec(tmp_path, capsys):
    from sim.cli import main
    from sim.replay import open_log

    laws = tmp_path / "laws.py"
    laws.write_text(
        "from osmc.controllers.base import Controller\n\n"
        "class PD(Controller):\n"
        "    input_names = ('u',)\n"
        "    def reset(self, x0, t0=0.0):\n        pass\n"
        "    def __call__(self, t, x):\n        return (-60.0 * x[0] - 12.0 * x[1],), ()\n\n"
        "def not_a_law():\n    return 3\n\n"
        "def broken():\n    raise RuntimeError('no gains')\n"
    )
    (tmp_path / "raises.py").write_text("raise RuntimeError('boom')\n")
    log = tmp_path / "pd.mcap"
    argv = ["run", "inverted-pendulum/hjb", "--duration", "2", "--quiet", "--json"]
    assert main([*argv, "--controller", f"{laws}:PD", "--log", str(log)]) == 0
    out = capsys.readouterr().out
    assert '"status": "completed"' in out
    md = open_log(log).metadata
    assert md["model_metadata"]["controller"].endswith(".PD")
    assert md["controller"]["type"] == "PD"
    for spec, says in (
        (f"{laws}:missing", "has no callable 'missing'"),
        (f"{laws}:not_a_law", "returned int"),
        ("nosuchmodule_xyz:PD", "cannot import"),
        (f"{tmp_path / 'raises.py'}:PD", "RuntimeError: boom"),
        (f"{laws}:broken", "raised RuntimeError: no gains"),
        ("no-colon", "expected module:factory"),
    ):
        assert main([*argv, "--controller", spec]) == 2, spec
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and says in err, (spec, err)
