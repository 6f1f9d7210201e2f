"""Short clips of the MuJoCo twins, rendered from their MCAP logs.

A clip is made the way a user would make one: run the scenario on both backends, write the
MCAP log (:func:`sim.log.write_log`), then render from the log alone: the MuJoCo qpos of
``/mujoco/qpos_qvel`` on the scene compiled from the log's attachment, with the reduced
model's ``/analytic/state`` mapped to qpos by the scenario's adapter and drawn as the
translucent ghost. Like ``run --video``, every clip shows the overlay (scenario, t, the
logged MuJoCo states with the log's units: :func:`sim.video.log_overlay`) and the
scenario's target marker (:func:`sim.video.log_target_markers`), and its camera frames both
the motion and the target. The log itself is not kept (logs are large; ``python -m sim run
SCENARIO --log`` makes one).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from osmc.rollout import Rollout
from sim.comparison import compare

__all__ = ["clip_scenarios", "render_clip"]


def clip_scenarios() -> dict[str, str]:
    """The scenarios that have a clip in the report (each declares ``Scenario.clip``: one
    per physical system, the one whose behaviour the README discusses) and the scene camera
    that frames its motion and its target (tests/sim/test_video.py checks it)."""
    from sim.scenarios import all_scenarios

    return {sc.name: sc.clip for sc in all_scenarios() if sc.clip is not None}


def render_clip(
    name: str,
    out_path: str | Path,
    *,
    rollouts: dict[str, Rollout] | None = None,
    duration: float | None = None,
    fps: float = 20.0,
    width: int = 480,
    height: int = 360,
    camera: str | None = "",
) -> dict:
    """Log ``name`` (both backends, ``duration`` s or the scenario's) to a temporary MCAP
    file and render the clip from that log to ``out_path`` (``.mp4`` or ``.gif``); returns
    the clip's path, frame count, size in bytes and the log's size. ``camera`` defaults to
    the scenario's ``clip`` camera (None: MuJoCo's free camera)."""
    from sim.log import write_log
    from sim.replay import model_from_log, open_log
    from sim.runner import prepare, run
    from sim.scenarios import load
    from sim.video import log_overlay, log_target_markers, qpos_from_states, render_video

    if camera == "":
        camera = load(name).clip
    prepared = prepare(name)
    span = prepared.case.duration if duration is None else float(duration)
    if rollouts is None:
        rollouts = {b: _run(run, prepared, b, span) for b in ("mujoco", "analytic")}
    with tempfile.TemporaryDirectory() as tmp:
        log_path = Path(tmp) / "run.mcap"
        write_log(
            log_path,
            rollouts=rollouts,
            prepared=prepared,
            comparison=compare(rollouts["mujoco"], rollouts["analytic"]),
        )
        log_bytes = log_path.stat().st_size
        log = open_log(log_path)
        scene = model_from_log(log)
        qpos_channel = log["/mujoco/qpos_qvel"]
        qpos = np.column_stack([qpos_channel.field(f"qpos[{i}]") for i in range(scene.nq)])
        state = log["/analytic/state"]
        states = np.column_stack([state.field(n) for n in rollouts["analytic"].state_names])
        ghost = qpos_from_states(load(name).adapter(scene), scene, states)
        info = render_video(
            out_path,
            model=scene,
            qpos=qpos,
            times=qpos_channel.t,
            ghost_qpos=ghost,
            ghost_times=state.t,
            camera=camera,
            fps=fps,
            width=width,
            height=height,
            overlay=log_overlay(log),
            markers=log_target_markers(log, scene),
        )
    path = Path(info.path)
    return {
        "path": str(path),
        "frames": int(info.frames),
        "bytes": path.stat().st_size,
        "log_bytes": log_bytes,
        "duration": span,
    }


def _run(run, prepared, backend: str, duration: float) -> Rollout:
    from osmc.rollout import RolloutError

    try:
        return run(prepared, backend, duration=duration)
    except RolloutError as err:
        return err.rollout
