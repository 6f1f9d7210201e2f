"""Simulate, render and encode a 10 s, 640x480, 30 fps video of a scenario (not a test).

Prints the wall time of each phase, in one fresh process (the import of mujoco, the sim
modules and mediapy are phases too: a CLI call pays them):

- ``imports``: mujoco and the sim modules (after ``select_gl_backend()``);
- ``registry``: the scenario registry (it imports every scenario module, and scipy with them);
- ``prepare``: model, reduced plant and design;
- ``simulate``: the MuJoCo rollout;
- ``video setup``: mediapy's import, the scene model, the renderer and ffmpeg's start;
- ``render``: scene updates, rendering and overlays of all frames;
- ``encode``: the time the renderer waited for ffmpeg: for a free frame buffer, and for the
  last frames and the end of the file (a writer thread hands each frame to ffmpeg, which
  encodes in its own process, while the next one renders: its work overlaps ``render``);
- ``total``: from the start of ``imports`` to the finished file (the target: 5 s).

    python bench/video.py [--scenario quadrotor/published] [--camera chase] [--rounds 1]
"""

from __future__ import annotations

import time

T_START = time.perf_counter()

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from sim.video import select_gl_backend  # noqa: E402

BACKEND = select_gl_backend()  # before the first `import mujoco`


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="quadrotor/published")
    parser.add_argument("--camera", default="chase", help="a camera of the scene, or 'free'")
    parser.add_argument("--duration", type=float, default=10.0, help="simulated s")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--fps", type=float, default=30.0)
    parser.add_argument("--out", default=None, help="video path (default: a temporary file)")
    parser.add_argument("--no-overlay", action="store_true")
    args = parser.parse_args()

    t0 = time.perf_counter()
    import mujoco  # noqa: F401

    from sim.runner import prepare, run
    from sim.scenarios import load
    from sim.video import gl_backend_in_use, render_rollout

    t1 = time.perf_counter()
    load(args.scenario)
    t1r = time.perf_counter()
    prepared = prepare(args.scenario)
    t2 = time.perf_counter()
    rollout = run(prepared, "mujoco", duration=args.duration)
    t3 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(args.out) if args.out else Path(tmp) / "bench.mp4"
        info = render_rollout(
            path,
            prepared,
            rollout,
            camera=None if args.camera == "free" else args.camera,
            width=args.width,
            height=args.height,
            fps=args.fps,
            overlay=not args.no_overlay,
        )
        t4 = time.perf_counter()
        size = path.stat().st_size
    phases = {
        "imports": t1 - t0,
        "registry": t1r - t1,
        "prepare": t2 - t1r,
        "simulate": t3 - t2,
        "video setup": info.timings["setup"],
        "render": info.timings["render"],
        "encode": info.timings["encode"],
        "total": t4 - T_START,
    }
    print(
        f"{args.scenario}: {rollout.t[-1]:g} s simulated, {info.frames} frames "
        f"{args.width}x{args.height} at {args.fps:g} fps, camera {args.camera}, "
        f"MUJOCO_GL={BACKEND} (mujoco uses {gl_backend_in_use()}), {size / 1e3:.0f} kB"
    )
    for name, seconds in phases.items():
        print(f"  {name:12s} {seconds:6.2f} s")
    print(f"  {'per frame':12s} {1e3 * info.timings['render'] / info.frames:6.2f} ms (render)")


if __name__ == "__main__":
    main()
