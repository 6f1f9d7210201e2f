"""The CLI as a subprocess: exit codes and what it writes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "sim", *args], cwd=ROOT, capture_output=True, text=True, timeout=600
    )


def test_published_writes_json_and_markdown(tmp_path):
    proc = _run("published", "--only", "ch2_double_integrator", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    table = json.loads((tmp_path / "published.json").read_text())
    k = {e["key"]: e for e in table["entries"]}
    assert abs(k["eq2.54.k2"]["ours"] - 120.0**0.5) < 1e-9  # closed form sqrt(100 + 2*10)
    assert "| `eq2.54.k1` |" in (tmp_path / "published.md").read_text()


def test_bad_usage_exits_2():
    assert _run("published", "--only", "nope").returncode == 2
    assert _run("no-such-command").returncode == 2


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


def test_run_that_leaves_the_domain_exits_1():
    proc = _run(
        "run", "quadrotor/nonnegative-thrust", "--duration", "7", "--backend", "analytic", "--json"
    )
    assert proc.returncode == 1
    info = json.loads(proc.stdout)["backends"]["analytic"]
    assert info["status"] == "left-domain" and 6.0 < info["t_end"] < 7.0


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
