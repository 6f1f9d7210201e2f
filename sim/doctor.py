"""The environment doctor: what works here for simulation, video and logs, and what to fix.

``doctor()`` returns one entry per check, ``{name: {"ok", "value", "problem", "hint"}}``:

- ``gl.egl``, ``gl.osmesa``, ``gl.glfw``: a 64x64 frame rendered by ``mujoco.Renderer`` in a
  fresh subprocess with ``MUJOCO_GL`` set to that backend (a failing GL import or a crash in
  the driver cannot take the caller down); ``value`` is the OpenGL renderer string;
- ``gl``: the backend ``sim.video.select_gl_backend()`` picks here, ok when it renders (a
  problem otherwise, naming the backends that do work and the packages to install);
- ``import mujoco``: physics-only import with that selection (``MUJOCO_GL=egl`` without libEGL
  breaks even this);
- ``ffmpeg``: imageio-ffmpeg's binary and its version (mediapy needs ffmpeg < 9);
- ``python``, ``mujoco``, ``dm_control``, ``numpy``, ``scipy``, ``mcap``, ``mediapy``,
  ``imageio-ffmpeg``, ``matplotlib``: installed versions (package metadata, no import),
  checked against the pins of ``pyproject.toml`` where one matters;
- ``writable results/``, ``writable cwd``: whether a file can be created there;
- ``numpy SIMD``: the SIMD levels numpy dispatches to here (``NPY_DISABLE_CPU_FEATURES``
  shown when set), ``BLAS``: the BLAS library, its version and the core type its kernels
  were chosen for (``OPENBLAS_CORETYPE`` shown when set): these decide the last bits of a
  computed number, so two machines differ there (``sim.verify`` states the tolerances);
- ``kernels``: the compiled laws (:mod:`osmc.kernels`) load here, where numba caches them,
  and a compiled run of the pendulum's HJB law equals the same law driven period by period
  from Python, bit for bit;
- ``models``: the MJCF folder in use and that every model in it compiles.

The ``gl.<backend>`` entries carry ``"optional": True``: one working backend is enough (the
``gl`` entry says whether the one chosen here works). ``python -m sim.doctor`` prints the
report and exits 1 when a check that is not optional has a problem.
"""

from __future__ import annotations

import ctypes.util
import json
import os
import platform
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = [
    "BACKENDS",
    "doctor",
    "format_report",
    "probe_gl_backend",
    "simd_levels",
    "widest_simd",
]

REPO_ROOT = Path(__file__).resolve().parent.parent
BACKENDS = ("egl", "osmesa", "glfw")
PROBE_TIMEOUT_S = 60.0

_EGL_PACKAGES = "libegl1 libgl1-mesa-dri libopengl0"
_OSMESA_PACKAGES = "libosmesa6"
_HINTS = {
    "egl": f"install the Debian packages {_EGL_PACKAGES} (Mesa's EGL, software llvmpipe "
    "without a GPU); then MUJOCO_GL=egl",
    "osmesa": f"install the Debian package {_OSMESA_PACKAGES}; then MUJOCO_GL=osmesa",
    "glfw": "glfw needs a display (X11/Wayland, DISPLAY set); headless machines use egl or osmesa",
}

_RENDER_PROBE = r"""
import json, sys
import mujoco
xml = ('<mujoco><worldbody><light pos="0 0 2"/>'
       '<geom type="sphere" size="0.1" rgba="1 0 0 1"/></worldbody></mujoco>')
m = mujoco.MjModel.from_xml_string(xml)
d = mujoco.MjData(m)
mujoco.mj_forward(m, d)
r = mujoco.Renderer(m, 64, 64)
r.update_scene(d)
img = r.render()
info = {"shape": list(img.shape), "red": int((img[..., 0] > 128).sum())}
try:
    from OpenGL import GL
    info["renderer"] = GL.glGetString(GL.GL_RENDERER).decode()
    info["version"] = GL.glGetString(GL.GL_VERSION).decode()
except Exception as exc:
    info["renderer"] = f"(unknown: {type(exc).__name__})"
r.close()
print("PROBE " + json.dumps(info))
"""

_IMPORT_PROBE = r"""
import json, os, sys
sys.path.insert(0, sys.argv[1])
from sim.video import select_gl_backend
chosen = select_gl_backend()
import mujoco
m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/>'
                                   '<geom size="0.1"/></body></worldbody></mujoco>')
d = mujoco.MjData(m)
mujoco.mj_step(m, d)
print("PROBE " + json.dumps({"chosen": chosen, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "")}))
"""


def _entry(ok: bool, value: str = "", problem: str = "", hint: str = "") -> dict[str, Any]:
    return {"ok": bool(ok), "value": value, "problem": problem, "hint": hint}


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else ""


def _run_probe(code: str, env: dict[str, str], *args: str) -> tuple[dict | None, str]:
    """Run ``code`` in a fresh interpreter; (the PROBE json, "") or (None, why it failed)."""
    try:
        proc = subprocess.run(
            [sys.executable, "-c", code, *args],
            env=env,
            capture_output=True,
            text=True,
            timeout=PROBE_TIMEOUT_S,
            cwd=tempfile.gettempdir(),  # MuJoCo may write MUJOCO_LOG.TXT into the cwd
        )
    except subprocess.TimeoutExpired:
        return None, f"timed out after {PROBE_TIMEOUT_S:.0f} s"
    for line in proc.stdout.splitlines():
        if line.startswith("PROBE "):
            return json.loads(line[len("PROBE ") :]), ""
    why = _last_line(proc.stderr) or _last_line(proc.stdout) or f"exit status {proc.returncode}"
    if proc.returncode < 0:
        why = f"killed by signal {-proc.returncode}: {why}"
    return None, why


def probe_gl_backend(backend: str) -> dict[str, Any]:
    """Render a 64x64 frame with ``MUJOCO_GL=backend`` in a subprocess; a doctor entry."""
    env = dict(os.environ, MUJOCO_GL=backend)
    env.pop("PYOPENGL_PLATFORM", None)  # let mujoco's backend module choose it
    if backend == "egl" and not ctypes.util.find_library("EGL"):
        return _entry(False, problem="libEGL not found", hint=_HINTS["egl"])
    if backend == "osmesa" and not ctypes.util.find_library("OSMesa"):
        return _entry(False, problem="libOSMesa not found", hint=_HINTS["osmesa"])
    info, why = _run_probe(_RENDER_PROBE, env)
    if info is None:
        return _entry(False, problem=why, hint=_HINTS.get(backend, ""))
    if info.get("shape") != [64, 64, 3] or info.get("red", 0) == 0:
        return _entry(
            False,
            value=str(info.get("renderer", "")),
            problem=f"rendered a blank or wrong frame ({info})",
            hint=_HINTS.get(backend, ""),
        )
    return _entry(True, value=f"{info.get('renderer', '')} (OpenGL {info.get('version', '?')})")


def _default_choice() -> str:
    """What select_gl_backend() would choose in a fresh process with this environment."""
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user:
        return user
    if sys.platform.startswith("linux"):
        if ctypes.util.find_library("EGL"):
            return "egl"
        if ctypes.util.find_library("OSMesa"):
            return "osmesa"
    return "glfw"


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _major_minor(version: str) -> tuple[int, int]:
    parts = [int("".join(c for c in p if c.isdigit()) or 0) for p in version.split(".")[:2]]
    parts += [0, 0]
    return parts[0], parts[1]


# (distribution, import name for the entry, a check returning a problem or "")
_PACKAGES: tuple[tuple[str, str, Any], ...] = (
    ("mujoco", "mujoco", lambda v: "" if v == "4.0.1" else f"pinned 4.0.1, found {v}"),
    ("dm-control", "dm_control", lambda v: ""),
    ("numpy", "numpy", lambda v: "" if _major_minor(v)[0] == 2 else f"needs numpy 2.x, found {v}"),
    ("scipy", "scipy", lambda v: ""),
    ("mcap", "mcap", lambda v: "" if _major_minor(v) >= (1, 6) else f"needs >= 1.6, found {v}"),
    ("mediapy", "mediapy", lambda v: ""),
    (
        "imageio-ffmpeg",
        "imageio-ffmpeg",
        lambda v: (
            ""
            if (0, 6) <= _major_minor(v) < (0, 8)
            else f"needs >=0.6,<0.8 (0.8 ships ffmpeg 9, which breaks mediapy), found {v}"
        ),
    ),
    ("matplotlib", "matplotlib", lambda v: ""),
)


def _check_packages() -> dict[str, dict[str, Any]]:
    out = {}
    py = platform.python_version()
    py_ok = sys.version_info[:2] == (3, 11)
    out["python"] = _entry(
        py_ok,
        value=f"{py} ({sys.executable})",
        problem="" if py_ok else f"the project supports Python 3.11, found {py}",
        hint="" if py_ok else "python3.11 -m venv .venv && .venv/bin/pip install -e '.[dev]'",
    )
    for dist, name, check in _PACKAGES:
        v = _version(dist)
        if v is None:
            out[name] = _entry(
                False, problem="not installed", hint=".venv/bin/pip install -e '.[dev]'"
            )
            continue
        problem = check(v)
        out[name] = _entry(
            not problem,
            value=v,
            problem=problem,
            hint=".venv/bin/pip install -e '.[dev]' (installs the pinned versions)"
            if problem
            else "",
        )
    return out


def _check_ffmpeg() -> dict[str, Any]:
    hint = ".venv/bin/pip install 'imageio-ffmpeg>=0.6,<0.8' (ships a static ffmpeg)"
    try:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()
    except Exception as exc:
        return _entry(False, problem=f"{type(exc).__name__}: {exc}", hint=hint)
    try:
        proc = subprocess.run([exe, "-version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return _entry(False, value=exe, problem=f"{exe} does not run: {exc}", hint=hint)
    first = proc.stdout.splitlines()[0] if proc.stdout else ""
    if proc.returncode != 0 or not first:
        return _entry(False, value=exe, problem=f"{exe} -version failed", hint=hint)
    # "ffmpeg version 7.0.2-static https://..." -> 7
    words = first.split()
    version = words[2] if len(words) > 2 else "?"
    major = version.split(".")[0]
    if major.isdigit() and int(major) >= 9:
        return _entry(
            False,
            value=f"{exe}: ffmpeg {version}",
            problem="ffmpeg 9 removed -vsync, mediapy.read_video fails",
            hint=hint,
        )
    codecs = subprocess.run(
        [exe, "-hide_banner", "-encoders"], capture_output=True, text=True, timeout=30
    ).stdout
    if "libx264" not in codecs:
        return _entry(
            False, value=f"{exe}: ffmpeg {version}", problem="no libx264 encoder", hint=hint
        )
    return _entry(True, value=f"{exe}: ffmpeg {version}")


def _check_writable(label: str, folder: Path) -> dict[str, Any]:
    target = folder
    while not target.exists() and target != target.parent:
        target = target.parent  # a missing folder is created by whoever writes into it
    try:
        with tempfile.NamedTemporaryFile(dir=target, prefix=".doctor-"):
            pass
    except OSError as exc:
        return _entry(
            False,
            value=str(folder),
            problem=f"cannot create a file in {target}: {exc.strerror or exc}",
            hint=f"pass --out to a writable folder, or fix the permissions of {target}",
        )
    note = "" if target == folder else f" (does not exist yet; {target} is writable)"
    return _entry(True, value=f"{folder}{note}")


def simd_levels() -> dict[str, list[str]]:
    """numpy's SIMD levels here: ``baseline`` (compiled in), ``found`` and ``not_found``
    (of the dispatch targets), as ``numpy.show_runtime`` prints them."""
    from numpy._core import _multiarray_umath as umath

    features = umath.__cpu_features__
    dispatch = list(umath.__cpu_dispatch__)
    return {
        "baseline": list(umath.__cpu_baseline__),
        "found": [f for f in dispatch if features.get(f)],
        "not_found": [f for f in dispatch if not features.get(f)],
    }


def widest_simd() -> str | None:
    """The widest SIMD level numpy dispatches to on this machine (the last found dispatch
    target, e.g. ``X86_V3`` with AVX2, ``X86_V4`` or ``AVX512_ICL`` with AVX-512), None when
    it runs its baseline only: what CI switches off with ``NPY_DISABLE_CPU_FEATURES``."""
    found = simd_levels()["found"]
    return found[-1] if found else None


def _check_numerics() -> dict[str, dict[str, Any]]:
    out = {}
    levels = simd_levels()
    disabled = os.environ.get("NPY_DISABLE_CPU_FEATURES", "")
    out["numpy SIMD"] = _entry(
        True,
        value=f"baseline {' '.join(levels['baseline']) or '-'}; dispatch "
        f"{' '.join(levels['found']) or 'none'}"
        + (f"; NPY_DISABLE_CPU_FEATURES={disabled!r}" if disabled else ""),
    )
    try:
        from threadpoolctl import threadpool_info

        blas = [i for i in threadpool_info() if i.get("user_api") == "blas"]
    except Exception as exc:  # a broken threadpoolctl must not break the doctor
        blas, why = [], f"{type(exc).__name__}: {exc}"
    else:
        why = "threadpoolctl finds no BLAS library loaded by numpy"
    core = os.environ.get("OPENBLAS_CORETYPE", "")
    pinned = f"; OPENBLAS_CORETYPE={core!r}" if core else ""
    if blas:
        b = blas[0]
        out["BLAS"] = _entry(
            True,
            value=f"{b.get('internal_api')} {b.get('version')}, core "
            f"{b.get('architecture', '?')}, {b.get('num_threads')} threads{pinned}",
        )
    else:
        out["BLAS"] = _entry(True, value=f"unknown ({why}){pinned}")
    out["kernels"] = _kernels_entry()
    return out


def _check_models() -> dict[str, Any]:
    try:
        from sim.models import load_model, model_stems, models_dir

        folder = models_dir()
        stems = model_stems()
        for stem in stems:
            load_model(stem)
            load_model(stem, scene=True)
    except Exception as exc:
        return _entry(
            False,
            problem=f"{type(exc).__name__}: {exc}",
            hint="reinstall the package (the models ship inside it), or point "
            "OSMC_MODELS_DIR at a models/ folder",
        )
    if not stems:
        return _entry(False, value=str(folder), problem="no <stem>/<stem>.xml in the folder")
    return _entry(True, value=f"{folder}: {', '.join(stems)} (each compiles, with its scene)")


def doctor() -> dict[str, dict[str, Any]]:
    """Probe the environment (see the module docstring); never raises for a broken one."""
    report: dict[str, dict[str, Any]] = {}
    env = dict(os.environ)
    with ThreadPoolExecutor(max_workers=len(BACKENDS) + 1) as pool:
        gl_futures = {b: pool.submit(probe_gl_backend, b) for b in BACKENDS}
        import_future = pool.submit(_run_probe, _IMPORT_PROBE, env, str(REPO_ROOT))
        report.update(_check_packages())
        report["ffmpeg"] = _check_ffmpeg()
        # ./results: where the commands write by default (relative to cwd, as --out is).
        report["writable results/"] = _check_writable("results", Path.cwd() / "results")
        report["writable cwd"] = _check_writable("cwd", Path.cwd())
        report.update(_check_numerics())
        report["models"] = _check_models()
        gl = {b: f.result() for b, f in gl_futures.items()}
        imported, why = import_future.result()
    for b in BACKENDS:
        report[f"gl.{b}"] = {**gl[b], "optional": True}  # one working backend is enough
    choice = _default_choice()
    working = [b for b in BACKENDS if gl[b]["ok"]]
    if choice in gl and gl[choice]["ok"]:
        report["gl"] = _entry(True, value=choice)
    elif working:
        report["gl"] = _entry(
            False,
            value=choice,
            problem=f"MUJOCO_GL={choice} does not render here; {', '.join(working)} does",
            hint=f"export MUJOCO_GL={working[0]}",
        )
    else:
        report["gl"] = _entry(
            False,
            value=choice,
            problem="no OpenGL backend renders: videos cannot be made (simulation still works)",
            hint=f"install {_EGL_PACKAGES} (EGL) or {_OSMESA_PACKAGES} (OSMesa, MUJOCO_GL=osmesa)",
        )
    if imported is None:
        report["import mujoco"] = _entry(
            False,
            value=f"MUJOCO_GL={choice}",
            problem=why,
            hint="unset MUJOCO_GL (a backend whose library is missing breaks the import), "
            "then reinstall: .venv/bin/pip install -e '.[dev]'",
        )
    else:
        report["import mujoco"] = _entry(
            True, value=f"MUJOCO_GL={imported['MUJOCO_GL'] or '(unset)'}"
        )
    return report


def format_report(report: dict[str, dict[str, Any]]) -> str:
    """One line per check (``ok``, ``PROBLEM``, or ``no`` for an optional check that failed),
    the hint indented under each problem."""
    width = max(len(k) for k in report)
    lines = []
    for name, e in report.items():
        status = "ok     " if e["ok"] else ("no     " if e.get("optional") else "PROBLEM")
        text = e["value"] if e["ok"] else "; ".join(x for x in (e["problem"], e["value"]) if x)
        lines.append(f"{status} {name:<{width}}  {text}")
        if not e["ok"] and e["hint"] and not e.get("optional"):
            lines.append(f"        {'':<{width}}  hint: {e['hint']}")
    return "\n".join(lines)


def main() -> int:
    report = doctor()
    print(format_report(report))
    return 0 if all(e["ok"] or e.get("optional") for e in report.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())


class _Interpreted:
    """A compiled law seen as a law written in Python (its kernel hidden): the backends
    then call it once a period from Python."""

    def __init__(self, law) -> None:
        self.law = law
        self.input_names, self.diagnostic_names = law.input_names, law.diagnostic_names
        self.control_dt = law.control_dt

    def reset(self, x0, t0=0.0) -> None:
        self.law.reset(x0, t0)

    def __call__(self, t, x):
        return self.law(t, x)

    def compiled(self):
        return None


def _kernels_entry() -> dict:
    try:
        import numba
        import numpy as np

        from osmc.published import ch3_inverted_pendulum as ch3
        from osmc.simulate import simulate

        plant = ch3.plant()
        runs = [
            simulate(plant, c, (1.0, 0.0), duration=0.2, control_dt=1e-3, method="rk4")
            for c in (ch3.controller("hjb"), _Interpreted(ch3.controller("hjb")))
        ]
        equal = all(np.array_equal(getattr(runs[0], k), getattr(runs[1], k)) for k in ("x", "u"))
        cache = numba.config.CACHE_DIR or "beside the sources, else the user cache folder"
    except Exception as exc:
        return _entry(
            False,
            problem=f"the compiled laws do not run: {type(exc).__name__}: {exc}",
            hint="reinstall: .venv/bin/pip install -e '.[dev]' (numba is a dependency)",
        )
    return _entry(
        equal,
        value=f"numba {numba.__version__}, cache: {cache}; compiled run equals the interpreted one"
        if equal
        else "",
        problem="" if equal else "a compiled run differs from the same law run from Python",
        hint="" if equal else "report this machine (CPU, numba and LLVM versions)",
    )
