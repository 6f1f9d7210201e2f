"""Writing the MCAP log of one 20 s, 1 kHz pendulum run with both backends (not a test).

Runs ``inverted-pendulum/hjb`` once on both backends (20 s, 1 ms control period and
timestep), then writes its log ``--rounds`` times and prints the wall time of each write
(median and minimum), the file size, the message count, and the CPU time of one write
(``time.process_time``, which a busy neighbour on a shared machine does not inflate).
Then reads the log back once and prints the time of that, and the speed of this machine
in the numbers the write depends on: ``json.dumps`` of a small dict, ``repr`` of a 17-digit
float, and the log writer's own exact float-to-text conversion (numpy, vectorised: the
write turns 420k floats into text) per value on the run's own floats.

    python bench/log_write.py [--rounds 5] [--compression zstd] [--out /tmp/bench.mcap]
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

from sim.log import _PAD, COMPRESSIONS, _float_texts, write_log
from sim.replay import open_log
from sim.runner import prepare, validate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--compression", choices=COMPRESSIONS, default="zstd")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()

    prepared = prepare("inverted-pendulum/hjb")
    comparison, rollouts = validate(prepared)
    n = sum(r.n_intervals + 1 for r in rollouts.values())
    print(f"rollouts: {', '.join(f'{k} {r.n_intervals + 1} samples' for k, r in rollouts.items())}")
    out = args.out or Path(tempfile.mkdtemp()) / "bench.mcap"
    walls, cpus = [], []
    for _ in range(args.rounds):
        w0, c0 = time.perf_counter(), time.process_time()
        write_log(
            out,
            rollouts=rollouts,
            prepared=prepared,
            comparison=comparison,
            seed=0,
            compression=args.compression,
        )
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    r0 = time.perf_counter()
    log = open_log(out)
    read = time.perf_counter() - r0
    n_msgs = sum(len(c.log_time) for c in log.channels.values())
    print(
        f"write ({args.compression}): median {statistics.median(walls):.3f} s, "
        f"min {min(walls):.3f} s wall; median {statistics.median(cpus):.3f} s CPU "
        f"({args.rounds} rounds)"
    )
    print(
        f"{out.stat().st_size / 1e6:.2f} MB, {n_msgs} messages "
        f"({n} state samples), {1e6 * min(walls) / n_msgs:.2f} us per message"
    )
    print(f"read back (open_log): {read:.3f} s")
    dumps = min(timeit.repeat(lambda: json.dumps({"a": 1.5, "b": 2.25, "c": "x"}), number=20000))
    value = 1.2345678901234567
    rep = min(timeit.repeat(lambda: repr(value), number=200000))
    values = np.concatenate([r.x.ravel() for r in rollouts.values()])
    vector = min(timeit.repeat(lambda: _float_texts(values), number=1, repeat=3))
    texts = _float_texts(values)
    joined = np.hstack([texts, np.full((len(values), 1), ord(","), np.uint8)]).ravel()
    back = np.array(joined[joined != _PAD].tobytes().decode()[:-1].split(","), dtype=float)
    assert np.array_equal(back, values)  # exact: the text reads back as the same doubles
    print(
        f"this machine: json.dumps(small dict) {dumps / 20000 * 1e6:.2f} us, "
        f"repr(17-digit float) {rep / 200000 * 1e6:.3f} us, "
        f"the log's float text {vector / len(values) * 1e6:.3f} us per value "
        f"({len(values)} state values, read back exactly)"
    )


if __name__ == "__main__":
    main()
