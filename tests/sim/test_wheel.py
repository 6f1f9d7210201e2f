"""The wheel as a new user gets it: built from the sources, installed into a fresh venv
outside the checkout and run from a folder that is not the repository.

A checkout hides what a wheel lacks (the models are found beside ``sim/``, outputs land in
the repository), so the installed copy must not see the checkout at all: the new venv gets
the already-installed dependencies through a ``.pth`` file naming this venv's
site-packages as a plain path, which adds that folder to ``sys.path`` without running the
``.pth`` files in it (the editable install of ``osmc`` among them).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import mujoco
import pytest

pytestmark = [pytest.mark.slow, pytest.mark.subprocess]

ROOT = Path(__file__).resolve().parents[2]
# What `pip wheel .` reads; copied, so the build writes no build/ or egg-info into the checkout.
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "osmc", "sim", "models")
_CACHES = shutil.ignore_patterns("__pycache__", "*.pyc", ".*")


def _run(cmd: list[str], cwd: Path, env: dict[str, str], timeout: float = 120):
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"{cmd} exited {proc.returncode}:\n{proc.stdout}\n{proc.stderr}"
    return proc


def _files(folder: Path) -> set[str]:
    """Every file under ``folder``, relative; bytecode and numba caches are not outputs."""
    return {
        str(p.relative_to(folder))
        for p in folder.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts
    }


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(wheel, new venv's python, its site-packages, the environment to run it in)."""
    try:
        import setuptools  # noqa: F401  (the build backend, used without build isolation)
    except ImportError:
        pytest.fail(f"setuptools is not importable by {sys.executable}: pip install -e '.[dev]'")
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    src.mkdir()
    for name in SOURCES:
        path = ROOT / name
        if path.is_dir():
            shutil.copytree(path, src / name, ignore=_CACHES)
        else:
            shutil.copy2(path, src / name)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "OSMC_MODELS_DIR")}
    dist = tmp / "dist"
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check"]
    _run([*pip, "wheel", str(src), "--no-deps", "--no-build-isolation", "-w", str(dist)], tmp, env)
    (wheel,) = dist.glob("osmc-*.whl")

    venv = tmp / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], tmp, env)
    python = venv / "bin" / "python"
    # pip run as the new interpreter (--python): the console script's shebang names it. This
    # happens before the .pth below exists, so pip sees no osmc already installed.
    _run(
        [*pip, "--python", str(python), "install", "--no-deps", "--no-index", str(wheel)], tmp, env
    )
    purelib = Path(
        _run(
            [str(python), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"], tmp, env
        ).stdout.strip()
    )
    deps = dict.fromkeys(sysconfig.get_path(k) for k in ("purelib", "platlib"))
    (purelib / "_osmc_test_dependencies.pth").write_text("".join(f"{d}\n" for d in deps))
    return wheel, python, purelib, env


def test_the_wheel_holds_every_module_the_models_and_the_license(installed):
    wheel = installed[0]
    names = set(zipfile.ZipFile(wheel).namelist())
    for package in ("osmc", "sim"):
        for path in (ROOT / package).rglob("*.py"):
            if "__pycache__" not in path.parts:
                assert path.relative_to(ROOT).as_posix() in names, f"{wheel.name} lacks {path}"
    models = _files(ROOT / "models")
    assert any(m.endswith(".xml") for m in models)
    for rel in models:
        if not Path(rel).name.startswith("."):
            assert f"sim/mjcf/{Path(rel).as_posix()}" in names, f"{wheel.name} lacks models/{rel}"
    version = wheel.name.split("-")[1]
    license_ = f"osmc-{version}.dist-info/licenses/LICENSE"
    assert license_ in names, f"{wheel.name} has no {license_}"
    assert zipfile.ZipFile(wheel).read(license_) == (ROOT / "LICENSE").read_bytes()


def test_the_installed_cli_runs_logs_and_replays_outside_the_checkout(installed, tmp_path):
    wheel, python, purelib, env = installed
    version = wheel.name.split("-")[1]
    venv = python.parent.parent
    cli = str(python.parent / "osmc-sim")
    assert Path(cli).read_text().splitlines()[0] == f"#!{python}"
    before = _files(venv)
    work = tmp_path / "work"
    work.mkdir()

    probe = _run(
        [
            str(python),
            "-c",
            "import sim, sim.models as m; print(sim.__file__); print(m.MODELS_DIR); "
            "print(m.checkout_root())",
        ],
        work,
        env,
    ).stdout.splitlines()
    assert probe == [str(purelib / "sim" / "__init__.py"), str(purelib / "sim" / "mjcf"), "None"]

    line = f"osmc {version} (git unknown) mujoco {mujoco.__version__}"
    assert _run([cli, "--version"], work, env).stdout == line + "\n"
    assert _run([str(python), "-m", "sim", "--version"], work, env).stdout == line + "\n"

    from sim.scenarios import all_scenarios

    listed = _run([cli, "list"], work, env).stdout.split()
    assert {sc.name for sc in all_scenarios()} <= set(listed)

    _run(
        [cli, "run", "inverted-pendulum/hjb", "--duration", "0.5", "--log", "x.mcap", "--quiet"],
        work,
        env,
    )
    assert (work / "x.mcap").stat().st_size > 0
    _run([cli, "replay", "x.mcap", "--check", "--quiet"], work, env)
    # The default --out is ./results of the working folder, not a folder beside the package.
    _run([cli, "published", "--only", "ch2_double_integrator", "--quiet"], work, env)
    assert sorted(_files(work)) == ["results/published.json", "results/published.md", "x.mcap"]
    assert _files(venv) == before, "the commands wrote into the venv"
