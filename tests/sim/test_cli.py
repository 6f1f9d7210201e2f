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
