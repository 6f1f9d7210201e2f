"""Checks of the command line's input, all made before any work starts.

Two kinds:

- argparse ``type=`` callables (:func:`finite_positive`, :func:`finite_non_negative`,
  :func:`positive_int`, :func:`non_negative_int`, :func:`perturbation`,
  :func:`executor_form`, :func:`video_path`, :func:`writable_folder`): a value that fails
  raises ``argparse.ArgumentTypeError`` with ``'<value>': expected <what>``, and the CLI's
  parser prints it as one line naming the option;
- pre-flight checks of options against what they refer to (the scene's cameras and
  offscreen buffer, the file system, the memory, a Dask scheduler), run after parsing
  and before anything is simulated: :func:`check_run`, :func:`check_video_options`,
  :func:`check_output_paths`, :func:`check_writable_folder`,
  :func:`check_writable_file`, :func:`check_memory`, :func:`check_executor`,
  :func:`check_names`. Each raises :class:`UsageError`.

Every refusal is one line on stderr, ``osmc-sim <command>: <parameter> <value>: <what is
expected>``, and exit code 2 (:func:`refusal` formats it).

The caps, each stated in the option's ``--help``:

- ``DURATION_CAP_S`` = 1e5 s of simulated time (27.8 h; the longest scenario runs 50 s),
  and a run's memory estimate (:func:`run_memory_estimate`) at most the memory available;
- ``MAX_FRAMES`` = 100,000 frames a video (``duration * fps / speedup``; 55 min at
  30 fps), ``FPS_CAP`` = 1000 frames per s, ``SPEEDUP_CAP`` = 1e6, ``PIXELS_CAP`` = 16384
  pixels a side (and at most the scene's offscreen buffer, checked before the run);
- ``SEED_CAP`` = 2**63 - 1 (a seed fits a signed 64-bit integer, so that any reader of
  the log's metadata can hold it), ``SEEDS_CAP`` = 10,000 realisations a case,
  ``WORKERS_CAP`` = 256 processes;
- ``DASK_CONNECT_TIMEOUT_S`` = 5 s to reach a Dask scheduler.
"""

from __future__ import annotations

import argparse
import math
import os
import socket
import tempfile
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "BYTES_PER_KEPT_FLOAT",
    "DASK_CONNECT_TIMEOUT_S",
    "DURATION_CAP_S",
    "FPS_CAP",
    "MAX_FRAMES",
    "PIXELS_CAP",
    "SEEDS_CAP",
    "SEED_CAP",
    "SPEEDUP_CAP",
    "WORKERS_CAP",
    "UsageError",
    "available_memory",
    "check_executor",
    "check_memory",
    "check_names",
    "check_output_paths",
    "check_run",
    "check_video_options",
    "check_writable_file",
    "check_writable_folder",
    "executor_form",
    "finite_non_negative",
    "finite_positive",
    "non_negative_int",
    "one_line",
    "perturbation",
    "positive_int",
    "refusal",
    "run_memory_estimate",
    "video_path",
    "writable_folder",
]

DURATION_CAP_S = 1e5
MAX_FRAMES = 100_000
FPS_CAP = 1000.0
SPEEDUP_CAP = 1e6
PIXELS_CAP = 16384
SEED_CAP = 2**63 - 1
SEEDS_CAP = 10_000
WORKERS_CAP = 256
DASK_CONNECT_TIMEOUT_S = 5.0
BYTES_PER_KEPT_FLOAT = 16
"""Peak memory per float a ``run`` keeps, bytes: the run streams its pieces to the log and
the comparison and keeps of each only t, x, u and d (``sim.runner.lean``; and MuJoCo's
qpos for a video), 8 bytes a float, which the end of the run joins into one array per
backend, a second copy: 2 x 8. Measured as the growth of the peak RSS from a 1 s to a
100 s run over the floats kept (both backends, this build): 7.0 MB for 1.0e6 floats on the
double integrator, 28.9 MB for 4.6e6 on the quadrotor, 6.3-7.0 bytes a float."""


class UsageError(ValueError):
    """A refused input: ``parameter`` (an option or argument name), the ``value`` given and
    what is ``expected``; ``str()`` is ``<parameter> <value>: <expected>``."""

    def __init__(self, parameter: str, value: Any, expected: str) -> None:
        self.parameter, self.value, self.expected = parameter, value, one_line(expected)
        shown = value if isinstance(value, str) and value.startswith("'") else repr(value)
        super().__init__(f"{parameter} {shown}: {self.expected}")


def one_line(text: object) -> str:
    """``text`` with its line breaks (and the runs of blanks around them) as single blanks."""
    return " ".join(str(text).split())


def refusal(command: str, message: object) -> str:
    """The one line a refused command prints: ``osmc-sim <command>: <message>``."""
    return one_line(f"osmc-sim {command}: {message}")


# ------------------------------------------------------------------ type= callables
def _typed(name: str, check: Callable[[str], Any]) -> Callable[[str], Any]:
    check.__name__ = name  # argparse names the type in its fallback message
    return check


def _number(text: str, expected: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}") from None


def _limit(value: float) -> str:
    return f"{value:g}"


def finite_positive(cap: float, unit: str = "") -> Callable[[str], float]:
    """An argparse type: a finite number in (0, ``cap``] (``unit`` shown in the message)."""
    expected = f"a finite number > 0 and <= {_limit(cap)}{' ' + unit if unit else ''}"

    def parse(text: str) -> float:
        value = _number(text, expected)
        if not (math.isfinite(value) and 0.0 < value <= cap):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")
        return value

    return _typed("finite_positive", parse)


STATE_CAP = 1e6  # |x0_j| at most: a state beyond it is a typo, not an initial condition


def state_vector(text: str) -> tuple[float, ...]:
    """An argparse type: ``v1,v2,...``, finite numbers of magnitude at most
    :data:`STATE_CAP` (an initial state; its length is checked against the scenario's
    states once the scenario is known)."""
    expected = f"comma-separated finite numbers of magnitude <= {_limit(STATE_CAP)}"
    values = []
    for part in str(text).split(","):
        try:
            value = float(part.strip())
        except ValueError:
            value = math.nan
        if not (math.isfinite(value) and abs(value) <= STATE_CAP):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")
        values.append(value)
    return tuple(values)


def finite_non_negative(cap: float = math.inf) -> Callable[[str], float]:
    """An argparse type: a finite number in [0, ``cap``]."""
    expected = "a finite number >= 0" + (f" and <= {_limit(cap)}" if math.isfinite(cap) else "")

    def parse(text: str) -> float:
        value = _number(text, expected)
        if not (math.isfinite(value) and 0.0 <= value <= cap):
            raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")
        return value

    return _typed("finite_non_negative", parse)


def _integer(text: str, low: int, cap: int, expected: str) -> int:
    try:
        value = int(text.strip())
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}") from None
    if not low <= value <= cap:
        raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")
    return value


def positive_int(cap: int) -> Callable[[str], int]:
    """An argparse type: a whole number in [1, ``cap``] (decimal digits; ``1.5`` refused)."""
    expected = f"a whole number >= 1 and <= {cap}"
    return _typed("positive_int", lambda text: _integer(text, 1, cap, expected))


def non_negative_int(cap: int = SEED_CAP) -> Callable[[str], int]:
    """An argparse type: a whole number in [0, ``cap``] (default cap: ``SEED_CAP``)."""
    expected = f"a whole number >= 0 and <= {'2**63 - 1' if cap == SEED_CAP else cap}"
    return _typed("non_negative_int", lambda text: _integer(text, 0, cap, expected))


def perturbation(text: str) -> str:
    """An argparse type for one ``--perturb`` item: KEY=FACTOR with the factor a finite
    number in :data:`sim.perturb.FACTOR_RANGE` (the key is checked against the model when
    the run is prepared). Returns the text unchanged."""
    from sim.perturb import FACTOR_RANGE, parse_perturbation

    try:
        parse_perturbation([text])
    except ValueError:
        lo, hi = FACTOR_RANGE
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected KEY=FACTOR with a finite FACTOR in [{lo:g}, {hi:g}], e.g. mass=1.3"
        ) from None
    return text


def writable_folder(text: str) -> str:
    """An argparse type: a folder one can write in, or create (:func:`check_writable_folder`;
    argparse applies it to a text default too). Returns the text unchanged."""
    try:
        check_writable_folder("", text)
    except UsageError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc.expected}") from None
    return text


def video_path(text: str) -> str:
    """An argparse type: a video file name with a suffix the renderer knows."""
    suffixes = _video_suffixes()
    if Path(text).suffix.lower() not in suffixes:
        raise argparse.ArgumentTypeError(
            f"{text!r}: expected a video file ending in {', '.join(suffixes)}"
        )
    return text


def _video_suffixes() -> tuple[str, ...]:
    from sim.video import SUFFIX_CODECS

    return tuple(SUFFIX_CODECS)


EXECUTOR_FORMS = "serial, process or dask://HOST:PORT"


def _dask_address(text: str) -> tuple[str, int] | None:
    host, sep, port = text.removeprefix("dask://").rpartition(":")
    if not (text.startswith("dask://") and host and sep and port.isdigit()):
        return None
    if not 0 < int(port) < 65536:
        return None
    return host.strip("[]"), int(port)


def executor_form(text: str) -> str:
    """An argparse type: ``serial``, ``process`` or ``dask://HOST:PORT`` (the form only;
    :func:`check_executor` checks that a scheduler answers)."""
    if text in ("serial", "process") or _dask_address(text) is not None:
        return text
    raise argparse.ArgumentTypeError(f"{text!r}: expected {EXECUTOR_FORMS}")


# ------------------------------------------------------------------ pre-flight checks
def check_names(
    parameter: str, names: Sequence[str], valid: Sequence[str], what: str = "one of"
) -> None:
    """Every one of ``names`` in ``valid`` (``expected <what> <the valid ones>``)."""
    for name in names:
        if name not in valid:
            raise UsageError(parameter, name, f"expected {what} {', '.join(valid)}")


def check_executor(
    parameter: str, value: str | None, *, timeout: float = DASK_CONNECT_TIMEOUT_S
) -> None:
    """For ``dask://HOST:PORT``: dask.distributed importable and a TCP connection to the
    address accepted within ``timeout`` seconds (so that an unreachable scheduler is one
    line at once, not a traceback after the sweep's own 30 s connect timeout)."""
    if value is None or not value.startswith("dask://"):
        return
    address = _dask_address(value)
    if address is None:
        raise UsageError(parameter, value, f"expected {EXECUTOR_FORMS}")
    try:
        import dask.distributed  # noqa: F401
    except ImportError:
        raise UsageError(
            parameter,
            value,
            "needs dask.distributed, an optional dependency: pip install -e '.[dask]'",
        ) from None
    try:
        socket.create_connection(address, timeout=timeout).close()
    except OSError as exc:
        why = "timed out" if isinstance(exc, TimeoutError) else exc.strerror or str(exc)
        raise UsageError(
            parameter,
            value,
            f"no Dask scheduler reachable at {address[0]}:{address[1]} within {timeout:g} s "
            f"({why})",
        ) from None


def _nearest_existing(path: Path) -> Path:
    path = Path(os.path.abspath(path))
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _probe(folder: Path) -> str | None:
    """Why a file cannot be created in the existing ``folder``, or None when it can (a
    temporary file is created and removed: permission bits alone say nothing to root, or
    of a read-only mount)."""
    if not folder.is_dir():
        return f"{folder} is not a folder"
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        return f"cannot write in {folder} ({exc.strerror or exc})"
    return None


def check_writable_folder(parameter: str, path: str | os.PathLike) -> None:
    """``path`` is a folder one can write in, or can be created as one (its nearest
    existing ancestor is a folder one can write in)."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(parameter, str(path), "expected a folder, it is a file")
    problem = _probe(_nearest_existing(path))
    if problem:
        raise UsageError(parameter, str(path), f"expected a writable folder: {problem}")


def check_writable_file(parameter: str, path: str | os.PathLike) -> None:
    """``path`` can be written: not a folder, and its folder writable or creatable."""
    path = Path(path)
    if path.is_dir():
        raise UsageError(parameter, str(path), "expected a file name, it is a folder")
    problem = _probe(_nearest_existing(path.parent))
    if problem:
        raise UsageError(parameter, str(path), f"expected a writable file: {problem}")


def _same_file(a: str | os.PathLike, b: str | os.PathLike) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)  # hard links, bind mounts
    except OSError:  # one of them does not exist yet
        return False


def check_output_paths(
    inputs: Mapping[str, str | os.PathLike | None], outputs: Mapping[str, str | os.PathLike | None]
) -> None:
    """No output path (``{parameter: path}``, None for one not asked for) is an input's
    path or another output's (resolved: ``os.path.realpath``, and ``os.path.samefile``
    where both exist), so that no output overwrites an input or another output."""
    given_in = [(k, v) for k, v in inputs.items() if v is not None]
    given_out = [(k, v) for k, v in outputs.items() if v is not None]
    for i, (name, path) in enumerate(given_out):
        for other, other_path in given_in:
            if _same_file(path, other_path):
                raise UsageError(
                    name,
                    str(path),
                    f"expected another file than the input {other} (it would be overwritten)",
                )
        for other, other_path in given_out[:i]:
            if _same_file(path, other_path):
                raise UsageError(
                    name,
                    str(path),
                    f"expected another file than {other} (both outputs would write it)",
                )


def check_video_options(
    args: argparse.Namespace, scene_model: Any, *, duration: float, parameter: str = "--video"
) -> None:
    """The video options of ``args`` (camera, fps, speedup, width, height and the video
    path ``args.video``) against the scene that will render them: the camera among the
    scene's named cameras, the size within its offscreen buffer (and even for h264), at
    most ``MAX_FRAMES`` frames for ``duration`` simulated seconds."""
    from sim.video import SUFFIX_CODECS, VideoError, _camera_names, _check_size

    for name, value, cap in (
        ("--fps", args.fps, FPS_CAP),
        ("--speedup", args.speedup, SPEEDUP_CAP),
    ):
        if not (isinstance(value, int | float) and math.isfinite(value) and 0 < value <= cap):
            raise UsageError(name, value, f"expected a finite number > 0 and <= {cap:g}")
    if args.camera is not None:
        cameras = _camera_names(scene_model)
        if args.camera not in cameras:
            valid = ", ".join(cameras) or "none"
            raise UsageError(
                "--camera",
                args.camera,
                f"expected a named camera of the scene: {valid} (or no --camera for the free "
                "camera)",
            )
    size = f"{args.width}x{args.height}"
    try:
        _check_size(scene_model, args.width, args.height)
    except VideoError as exc:
        raise UsageError(
            "--width/--height", size, f"expected a size the scene renders: {exc}"
        ) from None
    codec = SUFFIX_CODECS.get(Path(args.video).suffix.lower()) if args.video else None
    if args.video and codec is None:
        raise UsageError(
            parameter, args.video, f"expected a video file ending in {', '.join(SUFFIX_CODECS)}"
        )
    if codec == "h264" and (args.width % 2 or args.height % 2):
        raise UsageError(
            "--width/--height", size, "expected an even width and height (h264, yuv420p)"
        )
    frames = math.ceil(duration * args.fps / args.speedup - 1e-6)
    if frames > MAX_FRAMES:
        raise UsageError(
            "--fps/--speedup",
            f"{args.fps:g}/{args.speedup:g}",
            f"expected at most {MAX_FRAMES} frames (duration * fps / speedup), got {frames} "
            f"for {duration:g} s",
        )


def available_memory() -> int:
    """Bytes of memory a new allocation can get: Linux's MemAvailable (free memory plus
    what the page cache can give back), else the free physical pages (``sysconf``)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def run_memory_estimate(
    prepared: Any, duration: float, backends: Sequence[str], *, video: bool = False
) -> int:
    """Bytes a ``run`` of ``prepared`` for ``duration`` s on ``backends`` keeps:
    ``BYTES_PER_KEPT_FLOAT`` times the floats kept, which are, per control period and
    backend, the time, the state, the input and the disturbance, and with ``video`` MuJoCo's
    qpos per physics step. (The piece being made, ``sim.runner.CHUNK_SECONDS`` of
    everything, does not grow with the duration.)"""
    case, model = prepared.case, prepared.model
    plant = case.plant
    periods = duration / case.control_dt
    floats = 0.0
    for backend in backends:
        floats += periods * (1 + plant.n_states + plant.n_inputs + plant.n_disturbances)
        if backend == "mujoco" and video:
            floats += duration / model.opt.timestep * model.nq
    return int(floats * BYTES_PER_KEPT_FLOAT)


def check_memory(
    prepared: Any,
    duration: float,
    backends: Sequence[str],
    *,
    video: bool = False,
    available: int | None = None,
) -> None:
    """``duration`` within ``DURATION_CAP_S`` and the run's memory estimate within
    ``available`` bytes (default: :func:`available_memory` now; see
    :func:`run_memory_estimate`)."""
    if not (math.isfinite(duration) and 0.0 < duration <= DURATION_CAP_S):
        raise UsageError(
            "--duration", duration, f"expected a finite number > 0 and <= {DURATION_CAP_S:g} s"
        )
    need = run_memory_estimate(prepared, duration, backends, video=video)
    have = available_memory() if available is None else available
    if need > have:
        per_s = need / duration
        raise UsageError(
            "--duration",
            duration,
            f"expected at most {have / per_s:.6g} s: the run would keep about "
            f"{need / 2**30:.3g} GiB ({per_s / 2**20:.3g} MiB per simulated s on "
            f"{'+'.join(backends)}), {have / 2**30:.3g} GiB of memory are available",
        )


def check_run(args: argparse.Namespace, prepared: Any) -> None:
    """Everything of a ``run`` (or ``render``) that can be checked once the scenario is
    prepared and before it is simulated: its duration and memory, the video options
    against the scenario's scene, the outputs' paths (writable, none the same as another)."""
    from sim.models import load_model

    backends = ("mujoco", "analytic") if args.backend == "both" else (args.backend,)
    duration = prepared.case.duration if args.duration is None else args.duration
    check_memory(prepared, duration, backends, video=bool(args.video))
    video_option = "out" if args.command == "render" else "--video"
    outputs = {"--log": args.log, video_option: args.video}
    check_output_paths({}, outputs)
    for name, path in outputs.items():
        if path is not None:
            check_writable_file(name, path)
    if args.video:
        scene = load_model(prepared.scenario.model, scene=True)
        check_video_options(args, scene, duration=duration, parameter=video_option)
