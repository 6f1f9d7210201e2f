"""The CLI, as a subprocess, on every scenario's short variant with both backends, a log and
a video; then replay from the log alone."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from sim.replay import model_from_log, open_log, replay_check, summary
from sim.scenarios import all_scenarios
from tests.sim.test_log import published, schema_errors

ROOT = Path(__file__).resolve().parents[2]
FPS = 10  # frames per simulated second (kept low: software rendering)


@pytest.mark.parametrize("sc", all_scenarios(), ids=lambda s: s.name)
def test_run_log_video_and_replay_every_scenario(sc, tmp_path):
    log, video = tmp_path / "run.mcap", tmp_path / "run.mp4"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sim",
            "run",
            sc.name,
            "--backend",
            "both",
            "--duration",
            str(sc.short_duration),
            "--log",
            str(log),
            "--video",
            str(video),
            "--fps",
            str(FPS),
            "--json",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    final = json.loads(proc.stdout)["backends"]["mujoco"]["final_state"]
    data = open_log(log)
    assert data.complete and not data.warnings
    for name, channel in data.channels.items():
        assert channel.schema, name  # every channel has a schema
    tf, scene = data["/mujoco/tf"], data["/scene"]
    assert all(schema_errors(m, published("FrameTransforms")) == [] for m in tf.messages)
    assert schema_errors(scene.messages[0], published("SceneUpdate")) == []
    assert data.metadata["scenario"] == sc.name and data.attachments
    # From the log alone: the model compiles from the attachment, the logged states replay
    # bit for bit, and the summary's final state is the run's.
    assert model_from_log(data).nq > 0
    checks = replay_check(data)["checks"]
    assert checks["state_roundtrip"]["equal"], checks
    assert summary(data)["backends"]["mujoco"]["final_state"] == final
    frames = math.ceil(sc.short_duration * FPS - 1e-9)
    rendered = subprocess.run(
        [
            sys.executable,
            "-m",
            "sim",
            "replay",
            str(log),
            "--video",
            str(tmp_path / "r.mp4"),
            "--fps",
            str(FPS),
            "--json",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert rendered.returncode == 0, rendered.stderr
    assert json.loads(rendered.stdout)["video"].endswith(f"({frames} frames)")
