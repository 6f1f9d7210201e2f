"""Cold start of ``sim run``: the first run after install (numba compiles every kernel)
against a later one (the kernels loaded from numba's disk cache) (not a test).

The package is copied to a temporary folder (so that no ``__pycache__`` of this checkout's
numba cache is seen) and ``python -m sim run SCENARIO --duration 1 --quiet`` runs there
``--runs`` times in fresh processes; the first compiles, the later ones read the cache.
Printed: wall seconds of each run, and of ``python -c "import sim.api"`` as the floor.

    python bench/cold_start.py [--scenario inverted-pendulum/hjb] [--runs 3]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _copy(dst: Path) -> None:
    ignore = shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc")
    for name in ("osmc", "sim", "models"):
        shutil.copytree(ROOT / name, dst / name, ignore=ignore)


def _timed(cmd: list[str], cwd: Path, env: dict) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, cwd=cwd, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="inverted-pendulum/hjb")
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        _copy(root)
        env = {**os.environ, "PYTHONPATH": str(root), "OSMC_MODELS_DIR": str(root / "models")}
        env.pop("NUMBA_CACHE_DIR", None)
        run = [sys.executable, "-m", "sim", "run", args.scenario, "--duration", "1", "--quiet"]
        for i in range(args.runs):
            label = "first (compiles)" if i == 0 else "later (cache)"
            print(f"sim run {args.scenario}, {label}: {_timed(run, root, env):.2f} s")
        floor = _timed([sys.executable, "-c", "import sim.api"], root, env)
        print(f"python -c 'import sim.api': {floor:.2f} s")


if __name__ == "__main__":
    main()
