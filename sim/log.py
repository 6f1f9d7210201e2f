"""MCAP logs of a run: every signal of every backend, the 3D view, and what replays it.

A log is one MCAP file (JSON messages, one JSON Schema per channel, schema encoding
``jsonschema``; readable by Foxglove and by :mod:`sim.replay`). Log time is simulation time
in integer nanoseconds (``round(t * 1e9)``), so the same run gives a byte-identical file.

Channels (``<backend>`` is ``mujoco`` or ``analytic``; fields are named after the rollout's
names; the ``description`` of each field in the channel's schema ends with its unit in
brackets, ``[reduced-model units]`` where the scenario states none; a ``units`` mapping on
the scenario or its plant, name -> unit, is used when there is one):

- ``/<backend>/state``: the reduced state at every recorded sample;
- ``/<backend>/control``: the commanded u, ``/<backend>/disturbance``: d,
  ``/<backend>/diagnostics``: the controller's diagnostics, each at every control instant
  (once per control period: on the MuJoCo backend the held values are not repeated per
  physics step); a kind with no names (a plant without disturbances) has no channel;
- ``/<backend>/control_applied``: MuJoCo's ``ctrl`` after ctrlrange clamping, by actuator name;
- ``/<backend>/qpos_qvel``: ``{"qpos": [...], "qvel": [...]}`` at every physics step, with
  ``"act": [...]`` (MuJoCo's actuator activations, e.g. the car's integrated steering
  setpoint) when the model has any;
- ``/<backend>/qacc_warmstart``: ``{"qacc_warmstart": [...]}`` at every control instant, for
  a model whose constraint solver runs (contacts, limits, equalities, friction loss): the
  solver's warm start, the last piece of MuJoCo's integration state, so that
  :func:`sim.replay.replay_check` re-steps every control period bit for bit;
- ``/<backend>/tf``: ``foxglove.FrameTransforms`` world -> every body at ``transform_rate``
  (and at the last sample); ``/scene``: one ``foxglove.SceneUpdate`` with the body geoms;
- ``/compare/summary``: one message, ``Comparison.as_dict()``;
- ``/status``: one message written when the file is finished: how the run ended
  (``completed``, ``diverged``, ``left-domain``, ``failed``, ``interrupted``), the message,
  and each backend's own status.

A value that is not finite (NaN, inf) is written as JSON ``null``.

``act`` and ``qacc_warmstart`` come from the rollout's channels of those names when the
backend records them; otherwise they are recovered here by stepping the logged controls
through MuJoCo again from the rollout's first state (exactly the backend's sequence of
calls), and written only when that reproduces every logged qpos and qvel bit for bit.

Metadata record ``osmc`` (every value is JSON text): the scenario, its description, its
parameters (name -> value, default, unit, description: what ``run --set`` changed), the
Case (x0, duration, control period, seed), the controller type and its design as far as it
serialises, timestep, integrator, perturbation, versions, git commit. Attachments: the
scene MJCF and every file it includes or loads, named by path relative to the scene's
folder, so that :func:`sim.replay.model_from_log` rebuilds the model without the repository.

The file is written by this module (records serialised with ``mcap.records``), because
``mcap.Writer.add_message`` costs several microseconds per message: the floats of a block
(every channel of it) are turned into exact decimal text at once by numpy (see
``_float_texts``: the digits of Python's repr for 98 % of values, 17 digits for the rest,
always reading back as the same double; Python's repr costs 0.9 us a float here, this 0.3),
laid between the fixed JSON pieces of each message and packed with numpy. A 20 s, 1 kHz
pendulum run of both backends (201k messages, 420k floats) takes about 0.35 s of CPU on a
shared 2-core machine (0.64 s with repr; ``bench/log_write.py``).
Chunks are closed at ``chunk_size`` bytes (uncompressed); a killed process loses at most
the chunk in progress, and :func:`sim.replay.open_log` reads a cut file linearly.
:class:`LogWriter` finishes the file (summary and index) in ``__exit__`` whatever happens,
KeyboardInterrupt included.
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import struct
import subprocess
import sys
import tempfile
import types
import xml.etree.ElementTree as ET
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import IO, Any

try:
    import fcntl
except ImportError:  # Windows: no lock against a second writer
    fcntl = None

import mujoco
import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from osmc.rollout import Rollout, Status
from sim import foxglove, signals
from sim.backends.mujoco import uses_constraint_solver
from sim.units import units as model_units

__all__ = [
    "CHUNK_SIZE",
    "COMPRESSIONS",
    "FORMAT",
    "METADATA_NAME",
    "PARTIAL_SUFFIX",
    "TRANSFORM_RATE",
    "LogError",
    "LogWarning",
    "LogWriter",
    "git_commit",
    "integration_state",
    "scene_files",
    "uses_constraint_solver",
    "write_log",
]

FORMAT = "osmc-log/2"  # 2: /scene and /<backend>/tf in protobuf (1: JSON)
PARTIAL_SUFFIX = ".partial"  # the name a log has while it is written
METADATA_NAME = "osmc"
TRANSFORM_RATE = 50.0  # Hz, FrameTransforms for the 3D view
CHUNK_SIZE = 1 << 20  # bytes of uncompressed messages per chunk
COMPRESSIONS = ("zstd", "lz4", "none")
REDUCED_UNITS = "reduced-model units"
_MAGIC = b"\x89MCAP0\r\n"
# A message record's header, packed: opcode, length, channel, sequence, log and publish time.
_MESSAGE_DTYPE = np.dtype(
    [
        ("opcode", "u1"),
        ("length", "<u8"),
        ("channel", "<u2"),
        ("sequence", "<u4"),
        ("log_time", "<u8"),
        ("publish_time", "<u8"),
    ]
)
_HEADER_SIZE = _MESSAGE_DTYPE.itemsize  # 31
MARK = "\x00" + "\x01" * (_HEADER_SIZE - 1)  # room for a record header, see _McapFile.messages
_MARK_BYTES = MARK.encode()
_ZSTD_LEVEL = 2  # measured on these logs: 30 % faster than the default 3, and smaller
_SLICE = 4096  # messages packed between chunk-size checks
_STATUSES = tuple(s.value for s in Status)


class LogError(Exception):
    """A log that cannot be written or read; the message is one line naming the file."""


class LogWarning(UserWarning):
    """A log that was read only in part (cut or unfinished)."""


# ------------------------------------------------------------------------ MCAP records


class _McapFile:
    """The MCAP records of one file, written in order to ``stream``: header, schemas and
    channels as they are registered, metadata and attachments outside chunks, messages in
    chunks with message indexes, and on :meth:`finish` the summary and footer."""

    def __init__(self, stream: IO[bytes], *, compression: str, chunk_size: int) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {COMPRESSIONS}, got {compression!r}")
        if compression == "zstd":
            import zstandard

            self._compress = zstandard.ZstdCompressor(level=_ZSTD_LEVEL).compress
        elif compression == "lz4":
            import lz4.frame

            self._compress = lz4.frame.compress
        else:
            self._compress = None
        self._compression = "" if compression == "none" else compression
        self._stream = stream
        self._chunk_size = int(chunk_size)
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._attachment_indexes: list[AttachmentIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = {}
        self._n_messages = 0
        self._t_min: int | None = None
        self._t_max = 0
        self._n_chunks = 0
        self._reset_chunk()
        self._crc: int | None = None
        self.finished = False

    # Offsets are counted here, not asked of the stream (which may not seek).
    def _write(self, data: bytes) -> None:
        self._stream.write(data)
        self._offset += len(data)
        if self._crc is not None:  # over the data section: the magic up to DataEnd
            self._crc = zlib.crc32(data, self._crc)

    @staticmethod
    def _record(record: Any) -> bytes:
        builder = RecordBuilder()
        record.write(builder)
        return builder.end()

    def start(self, *, library: str) -> None:
        self._offset = 0
        self._crc = 0  # running CRC-32 of the data section, written in DataEnd
        self._write(_MAGIC)
        self._write(self._record(Header(profile="", library=library)))

    def schema(self, name: str, schema: Mapping[str, Any] | bytes) -> int:
        """A schema record: a JSON Schema (encoding ``jsonschema``), or the bytes of a
        protobuf FileDescriptorSet (encoding ``protobuf``)."""
        binary = isinstance(schema, bytes)
        record = Schema(
            id=len(self._schemas) + 1,
            name=name,
            encoding="protobuf" if binary else "jsonschema",
            data=schema if binary else json.dumps(schema, separators=(",", ":")).encode(),
        )
        self._schemas.append(record)
        self._write(self._record(record))
        return record.id

    def channel(self, topic: str, schema_id: int, encoding: str = "json") -> int:
        record = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=encoding,
            schema_id=schema_id,
            metadata={},
        )
        self._channels.append(record)
        self._counts[record.id] = 0
        self._write(self._record(record))
        return record.id

    def metadata(self, name: str, values: Mapping[str, str]) -> None:
        data = self._record(Metadata(name=name, metadata=dict(values)))
        self._metadata_indexes.append(MetadataIndex(self._offset, len(data), name))
        self._write(data)

    def attachment(self, name: str, media_type: str, data: bytes) -> None:
        record = self._record(
            Attachment(create_time=0, log_time=0, name=name, media_type=media_type, data=data)
        )
        self._attachment_indexes.append(
            AttachmentIndex(
                offset=self._offset,
                length=len(record),
                log_time=0,
                create_time=0,
                data_size=len(data),
                name=name,
                media_type=media_type,
            )
        )
        self._write(record)

    # -------------------------------------------------------------------- messages
    def _reset_chunk(self) -> None:
        self._pieces: list[bytes] = []
        self._chunk_bytes = 0
        self._index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
        self._chunk_t: list[int | None] = [None, 0]

    def messages(self, channel_id: int, times_ns: Sequence[int], blob: bytes) -> None:
        """Append messages to the open chunk. ``blob`` holds one ``MARK + payload`` per
        message (:data:`MARK` is 31 bytes, a NUL and 30 0x01: the room for the record
        header, written here in place; JSON payloads hold no NUL), ``times_ns`` their log
        times. Packed with numpy, not per message."""
        buf = np.frombuffer(bytearray(blob), dtype=np.uint8)
        self._pack(channel_id, times_ns, buf, np.flatnonzero(buf == 0))

    def binary_messages(
        self, channel_id: int, times_ns: Sequence[int], payloads: Sequence[bytes]
    ) -> None:
        """:meth:`messages` of payloads that may hold any byte (protobuf), one per time."""
        buf = np.frombuffer(bytearray(b"".join(_MARK_BYTES + p for p in payloads)), np.uint8)
        lengths = np.array([len(p) + _HEADER_SIZE for p in payloads], dtype=np.int64)
        starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
        self._pack(channel_id, times_ns, buf, starts[: len(payloads)])

    def _pack(self, channel_id: int, times_ns, buf: np.ndarray, starts: np.ndarray) -> None:
        times = np.asarray(times_ns, dtype=np.int64).reshape(-1)
        if starts.size != times.size or (starts.size and starts[0] != 0):
            raise ValueError(f"{times.size} log times for {starts.size} marked payloads")
        if times.size and times.min() < 0:
            raise ValueError(f"log times must be >= 0 ns, got {int(times.min())}")
        if not times.size:
            return
        records = np.diff(starts, append=buf.size)
        head = np.empty(times.size, dtype=_MESSAGE_DTYPE)
        head["opcode"] = Opcode.MESSAGE
        head["length"] = records - 9
        head["channel"] = channel_id
        seq = self._counts[channel_id]
        head["sequence"] = np.arange(seq, seq + times.size)
        head["log_time"] = times
        head["publish_time"] = times
        buf[(starts[:, None] + np.arange(_HEADER_SIZE)).ravel()] = head.view(np.uint8)
        self._counts[channel_id] = seq + times.size
        for lo in range(0, times.size, _SLICE):
            hi = min(lo + _SLICE, times.size)
            first = int(starts[lo])
            last = int(starts[hi]) if hi < times.size else buf.size
            self._add(channel_id, times[lo:hi], starts[lo:hi] - first, buf[first:last])
            if self._chunk_bytes >= self._chunk_size:
                self.flush()

    def _add(self, ch: int, times: np.ndarray, starts: np.ndarray, records: np.ndarray) -> None:
        self._index.setdefault(ch, []).append((times, starts + self._chunk_bytes))
        self._pieces.append(records.tobytes())
        self._chunk_bytes += records.size
        self._n_messages += times.size
        lo, hi = int(times.min()), int(times.max())
        t = self._chunk_t
        t[0] = lo if t[0] is None else min(t[0], lo)
        t[1] = max(t[1], hi)
        self._t_min = lo if self._t_min is None else min(self._t_min, lo)
        self._t_max = max(self._t_max, hi)

    def flush(self) -> None:
        """Close the chunk in progress (if it holds messages) and write it."""
        if not self._pieces:
            return
        raw = b"".join(self._pieces)
        data = raw if self._compress is None else self._compress(raw)
        start, end = self._chunk_t
        chunk = self._record(
            Chunk(
                compression=self._compression,
                data=data,
                message_start_time=start,
                message_end_time=end,
                uncompressed_crc=zlib.crc32(raw),
                uncompressed_size=len(raw),
            )
        )
        chunk_offset = self._offset
        self._write(chunk)
        index_offsets, index_start = {}, self._offset
        for ch in sorted(self._index):
            parts = self._index[ch]
            pairs = np.empty((sum(p[0].size for p in parts), 2), dtype="<u8")
            pairs[:, 0] = np.concatenate([p[0] for p in parts])
            pairs[:, 1] = np.concatenate([p[1] for p in parts])
            body = pairs.tobytes()
            index_offsets[ch] = self._offset
            self._write(
                struct.pack("<BQHI", Opcode.MESSAGE_INDEX, 6 + len(body), ch, len(body)) + body
            )
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=start,
                message_end_time=end,
                chunk_start_offset=chunk_offset,
                chunk_length=len(chunk),
                message_index_offsets=index_offsets,
                message_index_length=self._offset - index_start,
                compression=self._compression,
                compressed_size=len(data),
                uncompressed_size=len(raw),
            )
        )
        self._n_chunks += 1
        self._reset_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """Write the last chunk, the data end, the summary (schemas, channels, statistics,
        chunk, attachment and metadata indexes), the summary offsets and the footer."""
        if self.finished:
            return
        self.flush()
        crc, self._crc = self._crc or 0, None
        self._write(self._record(DataEnd(data_section_crc=crc)))
        summary_start = self._offset
        builder = RecordBuilder()
        offsets = []
        stats = Statistics(
            attachment_count=len(self._attachment_indexes),
            channel_count=len(self._channels),
            channel_message_counts=dict(self._counts),
            chunk_count=self._n_chunks,
            message_count=self._n_messages,
            message_end_time=self._t_max,
            message_start_time=self._t_min or 0,
            metadata_count=len(self._metadata_indexes),
            schema_count=len(self._schemas),
        )
        groups = (
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [stats]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.ATTACHMENT_INDEX, self._attachment_indexes),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        )
        for opcode, records in groups:
            if not records:
                continue
            group_start = builder.count
            for record in records:
                record.write(builder)
            offsets.append(
                SummaryOffset(
                    group_opcode=opcode,
                    group_start=summary_start + group_start,
                    group_length=builder.count - group_start,
                )
            )
        summary_offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = zlib.crc32(summary)
        crc = zlib.crc32(
            struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start), crc
        )
        self._write(summary)
        self._write(
            self._record(
                Footer(
                    summary_start=summary_start,
                    summary_offset_start=summary_offset_start,
                    summary_crc=crc,
                )
            )
        )
        self._write(_MAGIC)
        self._stream.flush()
        self.finished = True


# --------------------------------------------------------------------------- payloads


def _key(name: str) -> str:
    return json.dumps(str(name))


# The exact decimal text of many floats at once (numpy, no per-value Python call): the
# shortest of 16 or 17 significant digits that reads back as the same double, in repr's
# layout (positional for 1e-4 <= |v| < 1e16, else d.ddde+XX; trailing zeros dropped).
#
# Why it is exact: with e = floor(log10 |v|), D = rint(|v| 10^(16 - e)) is computed in
# x87 extended precision (64-bit significand: the product and the power of ten are each
# within 2^-64 relative), so |D - |v| 10^(16 - e)| < 0.52 units of the 17th digit, while
# the doubles next to v lie at least 1.11 such units away (a double's spacing is at least
# 2^-53 |v|): D 10^(e - 16) is nearer v than any other double, and reads back as v. The
# 16-digit candidate is kept only where its distance to v, in extended precision, is below
# 0.49 of the spacing on either side. Where long double has no 64-bit significand
# (:data:`_EXACT_TEXT` false) the text is Python's repr, as is a row with a non-finite value.
_PAD = 0xFF  # marks unused bytes of the fixed-width texts; never in the output
_WIDTH = 24  # "-d.dddddddddddddddde+XXX"
_LD = np.longdouble
_EXACT_TEXT = np.finfo(_LD).nmant >= 63
_K0 = 350
_POW10 = np.array([_LD(f"1e{k}") for k in range(-_K0, _K0 + 11)], dtype=_LD)
_U10 = np.array([10**i for i in range(18)], dtype=np.uint64)
_ZERO, _DOT, _MINUS, _PLUS, _EXP = (ord(c) for c in "0.-+e")


def _scaled(a: np.ndarray, k: np.ndarray) -> np.ndarray:
    return np.rint(a * _POW10[k + _K0]).astype(np.uint64)


def _decimal(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(digits (n, 17) of 0-9, decimal exponent e, significant digits nd) of finite ``v``:
    |v| reads back from d0.d1...d(nd-1) x 10^e (see the comment above)."""
    a = np.abs(v)
    zero = a == 0.0
    a = np.where(zero, 1.0, a)
    e = np.floor(np.log10(a)).astype(np.int64)
    al = a.astype(_LD)
    D = _scaled(al, 16 - e)
    for bad, step in ((D >= _U10[17], 1), (D < _U10[16], -1)):  # log10 off by one
        if bad.any():
            e[bad] += step
            D[bad] = _scaled(al[bad], 16 - e[bad])
    D16 = _scaled(al, 15 - e)
    back = D16.astype(_LD) * _POW10[e - 15 + _K0]
    with np.errstate(over="ignore"):  # the spacing above the largest double is inf
        gap = np.minimum(np.spacing(a), a - np.nextafter(a, 0.0)).astype(_LD)
    ok16 = (np.abs(back - al) < gap * _LD(0.49)) & (D16 < _U10[16])
    D = np.where(ok16, D16 * np.uint64(10), D)
    D[zero] = 0
    e[zero] = 0
    hi = (D // np.uint64(10**9)).astype(np.uint32)  # the first 8 digits
    lo = (D - hi.astype(np.uint64) * np.uint64(10**9)).astype(np.uint32)  # the last 9
    digits = np.empty((v.size, 17), np.uint8)
    for part, first, count in ((hi, 0, 8), (lo, 8, 9)):
        for i in range(first + count - 1, first - 1, -1):
            q = part // np.uint32(10)
            digits[:, i] = part - q * np.uint32(10)
            part = q
    nd = 17 - np.argmax(digits[:, ::-1] != 0, axis=1)
    nd[zero] = 1
    return digits, e, nd


def _float_texts(v: np.ndarray) -> np.ndarray:
    """(n, _WIDTH) bytes: the text of each finite float of ``v``, padded with _PAD."""
    v = np.asarray(v, dtype=np.float64).reshape(-1)
    out = np.full((v.size, _WIDTH), _PAD, np.uint8)
    if not v.size:
        return out
    digits, e, nd = _decimal(v)
    out[:, 0] = np.where(np.signbit(v), _MINUS, _PAD)
    positional = (e >= -4) & (e <= 15)
    # One layout per class: e (positional) or the exponent's digit count; the text starts
    # at column 1, after the sign (or a pad).
    key = np.where(positional, e + 4, 20 + (np.abs(e) >= 100))
    cols = np.arange(17)[None, :]
    for c in np.flatnonzero(np.bincount(key, minlength=22)).tolist():
        rows = np.flatnonzero(key == c)
        block = out[rows]
        d = digits[rows] + np.uint8(_ZERO)
        n_sig = nd[rows]
        strip = cols >= n_sig[:, None]
        if 4 <= c < 20:  # positional, e >= 0: the integer digits, '.', the fraction
            ee = c - 4
            frac = d[:, ee + 1 :]
            frac[strip[:, ee + 1 :]] = _PAD
            block[:, 1 : ee + 2] = d[:, : ee + 1]
            block[:, ee + 2] = _DOT
            block[:, ee + 3 : 19] = frac
            block[n_sig <= ee + 1, ee + 3] = _ZERO  # "30.0"
        elif c < 4:  # positional, e < 0: "0.", -e - 1 zeros, the digits
            z = 3 - c
            block[:, 1] = _ZERO
            block[:, 2] = _DOT
            block[:, 3 : 3 + z] = _ZERO
            d[strip] = _PAD
            block[:, 3 + z : 20 + z] = d
        else:  # d[.ddd]e+XX
            d[strip] = _PAD
            block[:, 1] = d[:, 0]
            block[:, 2] = np.where(n_sig > 1, _DOT, _PAD)
            block[:, 3:19] = d[:, 1:]
            er = e[rows]
            ea = np.abs(er)
            block[:, 19] = _EXP
            block[:, 20] = np.where(er < 0, _MINUS, _PLUS)
            for j, place in enumerate((100, 10, 1) if c == 21 else (10, 1)):
                block[:, 21 + j] = ea // place % 10 + _ZERO
        out[rows] = block
    return out


def _finite_or_none(row: Iterable[float]) -> list[float | None]:
    return [v if math.isfinite(v) else None for v in row]


def _slow_formatted(pieces: Sequence[str], rows: np.ndarray, slow) -> bytes:
    """The rows through ``%r`` (Python's repr: exact), each after a :data:`MARK`; rows with a
    non-finite value through ``slow(row) -> dict`` (JSON null for the non-finite values)."""
    fmt = "%r".join(p.replace("%", "%%") for p in pieces)
    if np.isfinite(rows).all():
        n = rows.shape[0]
        return (((MARK.replace("%", "%%") + fmt) * n) % tuple(rows.ravel().tolist())).encode()
    return "".join(
        MARK + (fmt % tuple(r) if all(map(math.isfinite, r)) else json.dumps(slow(r)))
        for r in rows.tolist()
    ).encode()


def _assembled(pieces: Sequence[str], texts: np.ndarray) -> bytes:
    """``MARK pieces[0] v0 pieces[1] v1 ... pieces[c]`` per row of ``texts`` (n, c, _WIDTH)."""
    n, c = texts.shape[:2]
    parts = [np.frombuffer((MARK + pieces[0]).encode(), np.uint8)]
    parts += [np.frombuffer(p.encode(), np.uint8) for p in pieces[1:]]
    table = np.empty((n, sum(p.size for p in parts) + c * _WIDTH), np.uint8)
    at = 0
    for j, p in enumerate(parts):
        table[:, at : at + p.size] = p
        at += p.size
        if j < c:
            table[:, at : at + _WIDTH] = texts[:, j]
            at += _WIDTH
    flat = table.reshape(-1)
    return flat[flat != _PAD].tobytes()


def _payloads(jobs: Sequence[tuple[Sequence[str], np.ndarray, Any]]) -> list[bytes]:
    """The messages of several ``(pieces, rows, slow)`` jobs (see :func:`_rows_job`): each
    row as ``pieces[0] v0 pieces[1] ... v(c-1) pieces[c]`` after a :data:`MARK`, the floats
    of every job turned into text by one :func:`_float_texts` call."""
    fast = [i for i, (_, rows, _) in enumerate(jobs) if _EXACT_TEXT and np.isfinite(rows).all()]
    out: list[bytes] = [b""] * len(jobs)
    if fast:
        texts = _float_texts(np.concatenate([jobs[i][1].reshape(-1) for i in fast]))
        at = 0
        for i in fast:
            pieces, rows, _ = jobs[i]
            block = texts[at : at + rows.size].reshape(rows.shape[0], rows.shape[1], _WIDTH)
            out[i] = _assembled(pieces, block) if rows.shape[0] else b""
            at += rows.size
    for i, (pieces, rows, slow) in enumerate(jobs):
        if i not in fast and rows.shape[0]:
            out[i] = _slow_formatted(pieces, rows, slow)
    return out


def _rows_job(names: Sequence[str], rows: np.ndarray) -> tuple[list[str], np.ndarray, Any]:
    """One JSON object per row, ``{name: value}``, as a job of :func:`_payloads`."""
    names = [str(n) for n in names]
    rows = np.asarray(rows, dtype=float).reshape(-1, len(names))
    keys = [_key(n) for n in names]
    pieces = ["{" + keys[0] + ":", *(f",{k}:" for k in keys[1:]), "}"] if keys else ["{}"]
    return pieces, rows, lambda r: dict(zip(names, _finite_or_none(r), strict=True))


def _arrays_job(
    keys: Sequence[str], widths: Sequence[int], rows: np.ndarray
) -> tuple[list[str], np.ndarray, Any]:
    """``{"qpos": [...], "qvel": [...]}`` per row of the concatenated arrays, as a job."""
    rows = np.asarray(rows, dtype=float).reshape(-1, sum(widths))
    pieces = [""]  # the text before, between and after the values
    for i, (k, w) in enumerate(zip(keys, widths, strict=True)):
        pieces[-1] += ("{" if i == 0 else "],") + f"{_key(k)}:["
        if w:
            pieces += [","] * (w - 1) + [""]
    pieces[-1] += "]}" if keys else "{}"

    def slow(r: list[float]) -> dict[str, list[float | None]]:
        out, i = {}, 0
        for k, w in zip(keys, widths, strict=True):
            out[k] = _finite_or_none(r[i : i + w])
            i += w
        return out

    return pieces, rows, slow


def _json_lines(values: Iterable[Any]) -> bytes:
    """Compact JSON (non-finite numbers as null), each after a :data:`MARK`."""
    return "".join(
        MARK + json.dumps(_plain(v), separators=(",", ":"), allow_nan=False) for v in values
    ).encode()


def _plain(value: Any, depth: int = 0) -> Any:
    """JSON-ready: numbers (non-finite -> None), strings, lists, dicts; numpy unwrapped;
    dataclasses and simple objects by their fields; anything else by a short repr."""
    if value is None or isinstance(value, bool):
        return value
    if isinstance(value, str):
        return str(value)  # a StrEnum member (a Status) by its value
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), depth)
    if isinstance(value, Mapping):
        return {str(k): _plain(v, depth + 1) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v, depth + 1) for v in value]
    if isinstance(value, set | frozenset):  # in a reproducible order
        return sorted((_plain(v, depth + 1) for v in value), key=repr)
    if depth < 4 and is_dataclass(value) and not isinstance(value, type):
        out = {"type": type(value).__name__}
        out.update({f.name: _plain(getattr(value, f.name), depth + 1) for f in fields(value)})
        return out
    if isinstance(value, type | types.FunctionType | types.MethodType | types.ModuleType):
        return f"<{getattr(value, '__qualname__', type(value).__name__)}>"
    if isinstance(getattr(value, "py_func", None), types.FunctionType):  # a kernel (numba)
        return f"<{value.py_func.__qualname__}>"
    if depth < 4 and hasattr(value, "__dict__"):
        out = {"type": type(value).__name__}
        for k, v in vars(value).items():
            if not k.startswith("_") and not isinstance(v, types.FunctionType | types.MethodType):
                out[k] = _plain(v, depth + 1)
        return out
    text = repr(value)
    # A default repr carries a memory address: not reproducible, so not logged.
    return text if len(text) <= 200 and " at 0x" not in text else f"<{type(value).__qualname__}>"


def _ns(t: float) -> int:
    return round(t * 1e9)


# ------------------------------------------------------------------------ scene files

# MJCF attributes that name files: includes, and assets (relative to meshdir/texturedir).
_FILE_ATTRS = (
    "file",
    "fileright",
    "fileleft",
    "fileup",
    "filedown",
    "filefront",
    "fileback",
)


def scene_files(scene: str | Path) -> dict[str, bytes]:
    """Every file the MJCF ``scene`` needs (itself, what it includes, the asset files it
    loads), by path relative to the scene's folder, read as bytes. Raises ValueError naming
    a file that is missing or lies outside the folder."""
    scene = Path(scene).resolve()
    root = scene.parent
    out: dict[str, bytes] = {}

    def rel(path: Path, why: str) -> str:
        path = path.resolve()
        try:
            name = path.relative_to(root).as_posix()
        except ValueError:
            raise ValueError(
                f"{scene}: {why} {path} lies outside the scene's folder {root}"
            ) from None
        if not path.is_file():
            raise ValueError(f"{scene}: {why} {path} does not exist")
        return name

    def visit(path: Path) -> None:
        name = rel(path, "the included file")
        if name in out:
            return
        out[name] = path.read_bytes()
        try:
            tree = ET.fromstring(out[name])
        except ET.ParseError as exc:
            raise ValueError(f"{path}: not valid XML: {exc}") from None
        dirs = {"meshdir": "", "texturedir": "", "assetdir": ""}
        for compiler in tree.iter("compiler"):
            for key in dirs:
                if key in compiler.attrib:
                    dirs[key] = compiler.attrib[key]
        for elem in tree.iter():
            for attr in _FILE_ATTRS:
                if attr not in elem.attrib:
                    continue
                value = elem.attrib[attr]
                if elem.tag == "include":
                    # MuJoCo resolves includes against the main model's folder.
                    visit(root / value)
                    continue
                sub = dirs["texturedir"] if elem.tag == "texture" else dirs["meshdir"]
                sub = sub or dirs["assetdir"]
                asset = root / sub / value
                out.setdefault(rel(asset, "the asset file"), asset.read_bytes())

    visit(scene)
    return out


@functools.cache
def git_commit() -> str | None:
    """The checkout's HEAD commit, or None outside a git checkout (cached per process).

    Asked only where ``sim`` is imported from a checkout (:func:`sim.models.checkout_root`):
    from an installed wheel, git would name whatever repository the virtualenv sits in."""
    from sim.models import checkout_root

    root = checkout_root()
    if root is None:
        return None
    try:
        proc = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = proc.stdout.strip()
    return commit if proc.returncode == 0 and re.fullmatch(r"[0-9a-f]{40}", commit) else None


@functools.cache
def _versions() -> dict[str, str | None]:
    from importlib.metadata import PackageNotFoundError, version

    out: dict[str, str | None] = {"python": sys.version.split()[0]}
    for pkg in ("osmc", "mujoco", "numpy", "scipy", "mcap"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    out["mujoco_library"] = mujoco.mj_versionString()
    return out


def _unit(units: Mapping[str, str], name: str) -> str:
    return str(units.get(name, REDUCED_UNITS))


def _field_schema(title: str, description: str, fields_: Mapping[str, str]) -> dict[str, Any]:
    return {
        "title": title,
        "description": description + "; null marks a value that was not finite",
        "type": "object",
        "properties": {k: {"type": "number", "description": v} for k, v in fields_.items()},
        "required": list(fields_),
    }


def _joint_units(model: mujoco.MjModel) -> tuple[list[str], list[str]]:
    """A unit for every qpos and every qvel coordinate, from the joint types."""
    t = mujoco.mjtJoint
    qpos, qvel = [""] * model.nq, [""] * model.nv
    for j in range(model.njnt):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}"
        a, v = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
        kind = int(model.jnt_type[j])
        if kind == t.mjJNT_FREE:
            qpos[a : a + 7] = [f"{name} position {c}, world frame [m]" for c in "xyz"] + [
                f"{name} quaternion {c} [1]" for c in "wxyz"
            ]
            qvel[v : v + 6] = [f"{name} linear velocity {c}, world frame [m/s]" for c in "xyz"] + [
                f"{name} angular velocity {c}, body frame [rad/s]" for c in "xyz"
            ]
        elif kind == t.mjJNT_BALL:
            qpos[a : a + 4] = [f"{name} quaternion {c} [1]" for c in "wxyz"]
            qvel[v : v + 3] = [f"{name} angular velocity {c} [rad/s]" for c in "xyz"]
        elif kind == t.mjJNT_SLIDE:
            qpos[a], qvel[v] = f"{name} [m]", f"{name} [m/s]"
        else:
            qpos[a], qvel[v] = f"{name} [rad]", f"{name} [rad/s]"
    return qpos, qvel


# ------------------------------------------------------------------ integration state


def integration_state(prepared: Any, rollout: Rollout) -> tuple[Any, Any, str]:
    """``(act, qacc_warmstart, note)`` of a MuJoCo rollout of ``prepared``: the actuator
    activations after every physics step (N+1 rows; None when the model has none) and the
    solver's warm start at the start of every control period (one row per period; None when
    the model's constraint solver never runs, see :func:`uses_constraint_solver`).

    Taken from ``rollout.channels["act"]`` / ``["qacc_warmstart"]`` when the backend
    recorded them; otherwise recovered by stepping the rollout's logged controls through
    MuJoCo again from its first state, the backend's sequence of calls (``set_state``,
    ``mj_forward``, then per period ``apply`` and per step ``before_step``, ``mj_step``).
    A recovery that does not reproduce every logged qpos and qvel bit for bit gives
    ``(None, None, why)``: the log then holds neither and the replay check says so."""
    model = prepared.model
    ch = rollout.channels
    need_act, need_ws = model.na > 0, uses_constraint_solver(model)
    act = ch.get("act") if need_act else None
    ws = ch.get("qacc_warmstart") if need_ws else None
    if (act is not None or not need_act) and (ws is not None or not need_ws):
        return act, ws, ""
    if "control_index" not in ch or rollout.n_intervals == 0:
        return None, None, "no control periods to recover act/qacc_warmstart from"
    qpos, qvel = np.asarray(ch["qpos"]), np.asarray(ch["qvel"])
    ci = np.asarray(ch["control_index"])
    n = rollout.n_intervals
    starts = np.flatnonzero(np.concatenate([[True], ci[1:] != ci[:-1]]))
    adapter = prepared.scenario.adapter(model, nominal=prepared.nominal)
    step_forces = bool(getattr(adapter, "has_step_forces", False))
    data = mujoco.MjData(model)
    for x0 in (prepared.case.x0, rollout.x[0]):
        mujoco.mj_resetData(model, data)
        data.time = float(rollout.t[0])
        adapter.set_state(data, [float(v) for v in x0])
        mujoco.mj_forward(model, data)
        if np.array_equal(data.qpos, qpos[0]) and np.array_equal(data.qvel, qvel[0]):
            break
    else:
        return None, None, "the rollout's first qpos/qvel is not its initial state's"
    acts = np.empty((n + 1, model.na))
    warm = np.empty((starts.size, model.nv))
    got = np.empty((n + 1, model.nq + model.nv))
    acts[0], got[0] = data.act, np.concatenate([data.qpos, data.qvel])
    bounds = [*starts.tolist(), n]
    u, d = np.asarray(rollout.u), np.asarray(rollout.d)
    step = mujoco.mj_step
    for j in range(starts.size):
        k0, k1 = bounds[j], bounds[j + 1]
        warm[j] = data.qacc_warmstart
        adapter.apply(data, u[k0].tolist(), d[k0].tolist())
        for i in range(k0, k1):
            if step_forces:
                adapter.before_step(data)
            step(model, data)
            acts[i + 1] = data.act
            got[i + 1, : model.nq] = data.qpos
            got[i + 1, model.nq :] = data.qvel
    if not np.array_equal(got, np.hstack([qpos, qvel])):
        return None, None, "stepping the logged controls again did not reproduce qpos/qvel"
    return (acts if need_act else None), (warm if need_ws else None), "recovered by re-stepping"


# ---------------------------------------------------------------------------- writer


def _whole(method: Callable) -> Callable:
    """``method`` run inside :func:`sim.signals.deferred`: an interrupt (SIGINT, SIGTERM)
    that comes while it writes waits until its records are whole."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        with signals.deferred():
            return method(self, *args, **kwargs)

    return wrapper


def _locked(path: Path) -> bool:
    """Whether another process holds the lock of the log being written at ``path``."""
    if fcntl is None:
        return False
    try:
        fd = os.open(path, os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)  # and with it our probe's lock
    return False


def _busy(path: Path, partial: Path) -> LogError:
    return LogError(
        f"{path}: another process is writing this log ({partial} is locked); choose "
        "another --log path or wait for it to finish"
    )


def _opening(path: Path) -> tuple[IO[bytes], Path]:
    """A new hidden file beside ``path``, locked (``fcntl.flock`` where the platform has
    it), for the log's opening records."""
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".opening", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp's 0600 -> a plain file's mode
        if fcntl is not None:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)  # a new file: free
        return os.fdopen(fd, "wb"), Path(name)
    except BaseException:
        os.close(fd)
        Path(name).unlink(missing_ok=True)
        raise


def _publish(opening: Path, path: Path, partial: Path) -> None:
    """Give the file holding a log's opening records its ``.partial`` name: so that a
    ``.partial`` file, whenever a process dies, is a log that replay reads (never an empty
    file). A ``.partial`` file another process holds locked refuses this one; one nobody
    holds (left by a killed run) is replaced."""
    try:
        os.link(opening, partial)  # fails if it exists: no second writer slips in
    except FileExistsError:
        if _locked(partial):
            raise _busy(path, partial) from None
        os.replace(opening, partial)
    except OSError:  # a file system without hard links
        if _locked(partial):
            raise _busy(path, partial) from None
        os.replace(opening, partial)
    else:
        opening.unlink()


class LogWriter:
    """A log written block by block; use it as a context manager.

    ``__enter__`` writes the header, the ``osmc`` metadata, the scene attachments and the
    ``/scene`` message; :meth:`write_rollout_block` appends samples; ``__exit__`` (also on an
    exception or KeyboardInterrupt, which it lets through) writes ``/status`` and finishes
    the file with its summary and index. The status is what :meth:`set_status` said, else
    ``interrupted`` for KeyboardInterrupt, the rollout's status for a RolloutError,
    ``failed`` for any other exception, else the first backend status other than
    ``completed`` among the blocks written, else ``completed``.

    The file is written to ``<path>.partial`` beside ``path``, locked against a second
    writer, and renamed onto ``path`` only once finished: an existing log is never replaced
    by an unfinished one, and a killed process leaves the ``.partial`` file, which
    :func:`sim.replay.open_log` reads up to its last chunk.

    Args:
        path: the ``.mcap`` file to write (replaced, once finished, if it exists).
        prepared: the :class:`sim.runner.Prepared` scenario the rollouts ran.
        seed: the disturbance seed of the run.
        extra_metadata: more JSON-serialisable entries for the ``osmc`` metadata record.
        compression: ``"zstd"``, ``"lz4"`` or ``"none"``.
        transform_rate: Hz of the FrameTransforms (the last sample is always included).
        chunk_size: bytes of uncompressed messages after which a chunk is closed.
    """

    def __init__(
        self,
        path: str | Path,
        *,
        prepared: Any,
        seed: int | None = None,
        extra_metadata: Mapping[str, Any] | None = None,
        compression: str = "zstd",
        transform_rate: float = TRANSFORM_RATE,
        chunk_size: int = CHUNK_SIZE,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression must be one of {COMPRESSIONS}, got {compression!r}")
        if not (math.isfinite(transform_rate) and transform_rate > 0):
            raise ValueError(f"transform_rate must be > 0 Hz, got {transform_rate!r}")
        if not chunk_size > 0:
            raise ValueError(f"chunk_size must be > 0 bytes, got {chunk_size!r}")
        self.path = Path(path)
        self.partial_path = self.path.with_name(self.path.name + PARTIAL_SUFFIX)
        if self.path.exists() and not self.path.is_file():
            raise LogError(f"{self.path}: not a regular file; a log is written to a file")
        self.prepared = prepared
        self.seed = prepared.scenario.default_seed if seed is None else int(seed)
        self.extra_metadata = dict(extra_metadata or {})
        self.compression = compression
        self.transform_rate = float(transform_rate)
        self.chunk_size = int(chunk_size)
        self._file: _McapFile | None = None
        self._stream: IO[bytes] | None = None
        self._published = False  # the file has its .partial name (see _publish)
        self._status: tuple[str, str] | None = None
        self._backends: dict[str, dict[str, Any]] = {}
        self._schema_ids: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        from sim.models import model_path

        self.scene_path = model_path(prepared.scenario.model, scene=True)
        self.attachments = scene_files(self.scene_path)
        self.scene_name = self.scene_path.name
        try:
            self.scene_model = mujoco.MjModel.from_xml_path(str(self.scene_path))
        except ValueError as exc:
            raise ValueError(f"{self.scene_path}: {exc}") from exc
        stepped = prepared.model
        if (self.scene_model.nq, self.scene_model.nv, self.scene_model.nu) != (
            stepped.nq,
            stepped.nv,
            stepped.nu,
        ) or foxglove.body_frame_names(self.scene_model) != foxglove.body_frame_names(stepped):
            raise ValueError(
                f"{self.scene_path}: the scene's bodies, joints or actuators differ from the "
                f"model the run steps ({prepared.scenario.model})"
            )
        self._scratch = mujoco.MjData(self.scene_model)
        self.units = dict(
            getattr(prepared.scenario, "units", None)
            or getattr(prepared.case.plant, "units", None)
            or model_units(prepared.scenario.model)
        )

    # ------------------------------------------------------------------ context
    def __enter__(self) -> LogWriter:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with signals.deferred():
            if _locked(self.partial_path):  # refused before any work
                raise _busy(self.path, self.partial_path)
            self._stream, opening = _opening(self.path)  # closed in close()
        try:
            with signals.deferred():  # an interrupt waits for whole records
                self._file = _McapFile(
                    self._stream, compression=self.compression, chunk_size=self.chunk_size
                )
                self._file.start(library=f"osmc {FORMAT}")
                self._file.metadata(
                    METADATA_NAME,
                    {
                        k: json.dumps(_plain(v), sort_keys=True, ensure_ascii=False)
                        for k, v in self.metadata().items()
                    },
                )
                for name, data in sorted(self.attachments.items()):
                    media = (
                        "application/xml" if name.endswith(".xml") else "application/octet-stream"
                    )
                    self._file.attachment(name, media, data)
                self._messages(
                    "/scene",
                    foxglove.SCENE_UPDATE,
                    foxglove.descriptor_set(foxglove.SCENE_UPDATE),
                    [0],
                    [
                        foxglove.to_protobuf(
                            foxglove.SCENE_UPDATE,
                            foxglove.scene_update(self.scene_model, time_ns=0),
                        )
                    ],
                )
                self._stream.flush()
                _publish(opening, self.path, self.partial_path)
                self._published = True
        except KeyboardInterrupt as exc:  # held until the records above were whole
            if not self._published:
                self._stream.close()
                opening.unlink(missing_ok=True)
                raise
            self.__exit__(type(exc), exc, exc.__traceback__)  # finished, ``interrupted``
            raise
        except BaseException:
            self._stream.close()
            opening.unlink(missing_ok=True)
            raise
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if self._status is None and exc is not None:
            from osmc.rollout import RolloutError

            if isinstance(exc, KeyboardInterrupt):
                self._status = (Status.INTERRUPTED.value, "interrupted (KeyboardInterrupt)")
            elif isinstance(exc, RolloutError):
                self._status = (exc.rollout.status.value, str(exc))
            else:
                self._status = (Status.FAILED.value, f"{type(exc).__name__}: {exc}")
        self.close()
        return False

    def close(self) -> None:
        """Write ``/status``, finish the file and rename it onto ``path`` (idempotent).

        A file that cannot be finished (disk full, say) stays at ``partial_path``, readable
        up to its last whole chunk, and ``path`` is left as it was: LogError says so."""
        if self._file is None or self._stream is None or self._stream.closed:
            return
        with signals.deferred():  # an interrupt waits for the finished file
            self._finish()

    def _finish(self) -> None:
        assert self._file is not None and self._stream is not None
        try:
            if not self._file.finished:
                status, message = self._status or self._default_status()
                t_end = max((b["t_end"] for b in self._backends.values()), default=0.0)
                record = {
                    "status": status,
                    "message": message,
                    "t_end": t_end,
                    "backends": {
                        k: {key: b[key] for key in ("status", "message", "t_end", "n_samples")}
                        for k, b in self._backends.items()
                    },
                }
                self._messages(
                    "/status", "osmc.Status", _STATUS_SCHEMA, [_ns(t_end)], _json_lines([record])
                )
                self._file.finish()
            self._stream.flush()
            os.fsync(self._stream.fileno())
            os.replace(self.partial_path, self.path)
        except OSError as exc:
            raise LogError(
                f"{self.path}: {exc.strerror or exc}; the unfinished log is kept at "
                f"{self.partial_path} (readable up to its last chunk) and {self.path} was not "
                "changed"
            ) from exc
        finally:
            try:
                self._stream.close()  # releases the lock
            except OSError:
                pass

    def _default_status(self) -> tuple[str, str]:
        for b in self._backends.values():
            if b["status"] != Status.COMPLETED.value:
                return b["status"], b["message"]
        return Status.COMPLETED.value, ""

    def set_status(self, status: str, message: str = "") -> None:
        """How the run ended (one of ``osmc.rollout.Status``), written to ``/status``."""
        if str(status) not in _STATUSES:
            raise ValueError(f"status must be one of {', '.join(_STATUSES)}, got {status!r}")
        self._status = (str(status), str(message))

    def set_backend_status(self, backend: str, status: str, message: str = "") -> None:
        """How one backend's run ended, for ``/status`` (a backend stopped by an interrupt
        while another was stepping ends ``interrupted`` after a piece that completed)."""
        if str(status) not in _STATUSES:
            raise ValueError(f"status must be one of {', '.join(_STATUSES)}, got {status!r}")
        if backend not in self._backends:
            raise ValueError(
                f"backend {backend!r} has logged nothing; logged: {list(self._backends)}"
            )
        self._backends[backend]["status"] = str(status)
        self._backends[backend]["message"] = str(message)

    # ----------------------------------------------------------------- metadata
    def metadata(self) -> dict[str, Any]:
        """The ``osmc`` metadata record, before JSON encoding of its values."""
        p = self.prepared
        sc, case, model = p.scenario, p.case, p.model
        try:
            controller = case.make_controller()
            ctl = {"type": type(controller).__name__, "design": _plain(controller)}
        except Exception as exc:  # the log still records what it can
            ctl = {"type": None, "design": f"not available: {type(exc).__name__}: {exc}"}
        declared = getattr(sc, "parameters", None) or {}
        values = dict(getattr(p, "params", None) or {})
        parameters = {
            name: {
                "value": values.get(name, float(par.default)),
                "default": float(par.default),
                "unit": par.unit,
                "description": par.description,
            }
            for name, par in declared.items()
        }
        return {
            "format": FORMAT,
            "scenario": sc.name,
            "description": sc.description,
            "tags": list(sc.tags),
            "model": sc.model,
            "scene": self.scene_name,
            "parameters": parameters,
            "case": {
                "x0": list(case.x0),
                "duration": case.duration,
                "control_dt": case.control_dt,
                "seed": self.seed,
                "analytic_method": case.analytic_method,
                "disturbance": case.make_disturbance is not None,
            },
            "plant": _plain(case.plant),
            "controller": ctl,
            "control_dt": case.control_dt,
            "timestep": float(model.opt.timestep),
            "integrator": mujoco.mjtIntegrator(model.opt.integrator).name,
            "perturbation": dict(p.model_metadata.get("perturbation", {})),
            "model_metadata": _plain(p.model_metadata),
            "units": self.units or REDUCED_UNITS,
            "transform_rate": self.transform_rate,
            "versions": dict(_versions()),
            "git_commit": git_commit(),
            **{str(k): v for k, v in self.extra_metadata.items()},
        }

    # ----------------------------------------------------------------- messages
    def _messages(self, topic, schema_name, schema, times, payloads) -> None:
        if self._file is None:
            raise RuntimeError("LogWriter: use it as a context manager (with LogWriter(...) as w)")
        ch = self._channels.get(topic)
        if ch is None:
            sid = self._schema_ids.get(schema_name)
            if sid is None:
                sid = self._schema_ids[schema_name] = self._file.schema(schema_name, schema)
            encoding = "protobuf" if isinstance(schema, bytes) else "json"
            ch = self._channels[topic] = self._file.channel(topic, sid, encoding)
        if isinstance(schema, bytes):
            self._file.binary_messages(ch, times, payloads)
        else:
            self._file.messages(ch, times, payloads)

    def _register(self, backend: str, rollout: Rollout) -> dict[str, Any]:
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", backend):
            raise ValueError(f"backend name {backend!r} must be letters, digits, _ . -")
        u = self.units
        info: dict[str, Any] = {
            "names": (
                rollout.state_names,
                rollout.input_names,
                rollout.disturbance_names,
                rollout.diagnostic_names,
            ),
            "schemas": {
                "state": _field_schema(
                    f"osmc.{backend}.state",
                    f"reduced state on the {backend} backend",
                    {n: f"state {n} [{_unit(u, n)}]" for n in rollout.state_names},
                ),
                "control": _field_schema(
                    f"osmc.{backend}.control",
                    f"commanded control u on the {backend} backend, held over the period",
                    {n: f"input {n} [{_unit(u, n)}]" for n in rollout.input_names},
                ),
                "disturbance": _field_schema(
                    f"osmc.{backend}.disturbance",
                    f"disturbance on the {backend} backend, held over the period",
                    {n: f"disturbance {n} [{_unit(u, n)}]" for n in rollout.disturbance_names},
                ),
                "diagnostics": _field_schema(
                    f"osmc.{backend}.diagnostics",
                    f"controller diagnostics on the {backend} backend",
                    {n: f"diagnostic {n} [{_unit(u, n)}]" for n in rollout.diagnostic_names},
                ),
            },
            "status": rollout.status.value,
            "message": rollout.message,
            "t_end": 0.0,
            "n_samples": 0,
            "last_tf": None,
        }
        if "qpos" in rollout.channels and "qvel" in rollout.channels:
            m = self.scene_model
            qpos_u, qvel_u = _joint_units(m)
            actuators = [
                mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"actuator{i}"
                for i in range(m.nu)
            ]
            info["actuators"] = actuators
            info["schemas"]["control_applied"] = _field_schema(
                f"osmc.{backend}.control_applied",
                "MuJoCo ctrl of each actuator after ctrlrange clamping",
                {
                    a: f"ctrl of actuator {a} (force or torque = gear * ctrl, gear "
                    f"{float(m.actuator_gear[i, 0]):g}) [actuator ctrl units]"
                    for i, a in enumerate(actuators)
                },
            )
            act, warmstart, note = integration_state(self.prepared, rollout)
            info["act"], info["warmstart"], info["integration_note"] = act, warmstart, note
            arrays = [("qpos", qpos_u), ("qvel", qvel_u)]
            if act is not None:
                arrays.append(
                    (
                        "act",
                        [
                            f"activation of actuator {actuators[int(i)]} [activation units]"
                            for i in np.flatnonzero(m.actuator_actnum > 0)
                            for _ in range(int(m.actuator_actnum[i]))
                        ],
                    )
                )
            info["arrays"] = tuple((k, len(d)) for k, d in arrays)
            info["schemas"]["qpos_qvel"] = {
                "title": f"osmc.{backend}.qpos_qvel",
                "description": "MuJoCo qpos and qvel (and act, the actuator activations, "
                "where the model has any) after each physics step; "
                "null marks a value that was not finite",
                "type": "object",
                "properties": {
                    key: {
                        "type": "array",
                        "description": f"MuJoCo {key}",
                        "prefixItems": [{"type": "number", "description": d} for d in desc],
                        "minItems": len(desc),
                        "maxItems": len(desc),
                    }
                    for key, desc in arrays
                },
                "required": [k for k, _ in arrays],
            }
            if warmstart is not None:
                info["schemas"]["qacc_warmstart"] = {
                    "title": f"osmc.{backend}.qacc_warmstart",
                    "description": "MuJoCo qacc_warmstart (the constraint solver's warm "
                    "start) at the start of each control period",
                    "type": "object",
                    "properties": {
                        "qacc_warmstart": {
                            "type": "array",
                            "description": "qacc_warmstart per degree of freedom",
                            "prefixItems": [
                                {"type": "number", "description": f"dof {i} [qvel units / s]"}
                                for i in range(m.nv)
                            ],
                            "minItems": m.nv,
                            "maxItems": m.nv,
                        }
                    },
                    "required": ["qacc_warmstart"],
                }
        self._backends[backend] = info
        return info

    @_whole
    def write_rollout_block(self, backend: str, rollout: Rollout, start: int, stop: int) -> None:
        """Log samples ``start <= k < stop`` of ``rollout`` (of its N+1) on ``/<backend>/*``:
        states at t[k]; u, d and diagnostics of the intervals k < N that begin a control
        period; for a rollout with qpos/qvel channels (MuJoCo) also qpos/qvel, the applied
        ctrl and the FrameTransforms. Blocks of one backend must come in order."""
        n = rollout.n_intervals
        if not (0 <= start <= stop <= n + 1):
            raise ValueError(f"block [{start}, {stop}) outside the rollout's 0..{n + 1} samples")
        info = self._backends.get(backend) or self._register(backend, rollout)
        if info["names"] != (
            rollout.state_names,
            rollout.input_names,
            rollout.disturbance_names,
            rollout.diagnostic_names,
        ):
            raise ValueError(f"backend {backend!r}: the rollout's names changed between blocks")
        if start < info["n_samples"]:
            raise ValueError(
                f"backend {backend!r}: block [{start}, {stop}) overlaps the samples already "
                f"logged (0..{info['n_samples']})"
            )
        self._block(
            info,
            backend,
            rollout,
            start,
            stop,
            last=stop == n + 1,
            act=info.get("act"),
            warm=info.get("warmstart"),
        )
        info["n_samples"] = stop

    @_whole
    def write_piece(self, backend: str, piece: Rollout) -> None:
        """Log one piece of a run as the run goes (:func:`sim.runner.stream`): the pieces
        of one backend in order, each starting at the previous one's last sample (logged
        once). The piece's own ``act`` and ``qacc_warmstart`` channels are logged (the
        MuJoCo backend records them whenever the model needs them)."""
        info = self._backends.get(backend)
        if info is None:
            info = self._register(backend, piece)
            start = 0
        else:
            if info["names"] != (
                piece.state_names,
                piece.input_names,
                piece.disturbance_names,
                piece.diagnostic_names,
            ):
                raise ValueError(f"backend {backend!r}: the rollout's names changed between pieces")
            if piece.t[0] != info["t_end"]:
                raise ValueError(
                    f"backend {backend!r}: a piece starting at t={piece.t[0]!r} s does not "
                    f"continue the log, which ends at t={info['t_end']!r} s"
                )
            start = 1
        ch = piece.channels
        need_warm, need_act = info.get("warmstart") is not None, info.get("act") is not None
        warm = ch.get("qacc_warmstart") if need_warm else None
        act = ch.get("act") if need_act else None
        if (need_warm and warm is None) or (need_act and act is None):
            raise ValueError(
                f"backend {backend!r}: a piece without the act/qacc_warmstart channels the "
                "log's first piece had"
            )
        base = int(ch["control_index"][0]) if "control_index" in ch and piece.n_intervals else 0
        self._block(
            info,
            backend,
            piece,
            start,
            piece.n_intervals + 1,
            last=True,
            act=act,
            warm=warm,
            warm_base=base,
            first_interval=0,
        )
        info["n_samples"] += piece.n_intervals + 1 - start

    def _block(
        self,
        info: dict[str, Any],
        backend: str,
        rollout: Rollout,
        start: int,
        stop: int,
        *,
        last: bool,
        act: np.ndarray | None,
        warm: np.ndarray | None,
        warm_base: int = 0,
        first_interval: int | None = None,
    ) -> None:
        """Samples ``start <= k < stop`` of ``rollout`` and its intervals from
        ``first_interval`` (default ``start``) to ``stop``; ``last``: the FrameTransforms
        include the block's last sample; ``warm`` row ``i`` is control period
        ``warm_base + i``."""
        n = rollout.n_intervals
        info["status"], info["message"] = rollout.status.value, rollout.message
        if stop == start:
            return
        schemas = info["schemas"]
        t = rollout.t
        times = np.round(t[start:stop] * 1e9).astype(np.int64)
        # (kind, log times, (pieces, rows, slow)): formatted together, written in this order.
        jobs: list[tuple[str, Any, tuple]] = [
            ("state", times, _rows_job(rollout.state_names, rollout.x[start:stop]))
        ]
        # Intervals of this block that begin a control period.
        hi = min(stop, n)
        ks = np.arange(start if first_interval is None else first_interval, hi)
        if "control_index" in rollout.channels and ks.size:
            ci = np.asarray(rollout.channels["control_index"])
            prev = np.concatenate([[np.nan], ci[:-1]])
            ks = ks[ci[ks] != prev[ks]]
        ctimes = np.round(t[ks] * 1e9).astype(np.int64)
        for kind, names, arr in (
            ("control", rollout.input_names, rollout.u),
            ("disturbance", rollout.disturbance_names, rollout.d),
            ("diagnostics", rollout.diagnostic_names, rollout.diagnostics),
        ):
            if names:  # e.g. a plant without disturbance channels: no channel
                jobs.append((kind, ctimes, _rows_job(names, arr[ks])))
        m = self.scene_model
        if "qpos_qvel" in schemas:
            qpos = np.asarray(rollout.channels["qpos"])[start:stop]
            qvel = np.asarray(rollout.channels["qvel"])[start:stop]
            columns = [qpos, qvel]
            if act is not None:
                columns.append(np.asarray(act)[start:stop])
            keys, widths = zip(*info["arrays"], strict=True)
            jobs.append(("qpos_qvel", times, _arrays_job(keys, widths, np.hstack(columns))))
            if warm is not None and ks.size:
                ci = np.asarray(rollout.channels["control_index"])[ks].astype(np.int64)
                rows = np.asarray(warm)[ci - warm_base]
                jobs.append(
                    ("qacc_warmstart", ctimes, _arrays_job(("qacc_warmstart",), (m.nv,), rows))
                )
            applied = np.asarray(rollout.channels.get("ctrl_applied", np.empty((0, m.nu))))
            if applied.shape[0] >= hi:
                rows = applied[ks].reshape(-1, m.nu)
                jobs.append(("control_applied", ctimes, _rows_job(info["actuators"], rows)))
        for (kind, when, _), blob in zip(jobs, _payloads([j for _, _, j in jobs]), strict=True):
            self._messages(f"/{backend}/{kind}", schemas[kind]["title"], schemas[kind], when, blob)
        if "qpos_qvel" in schemas:
            # FrameTransforms: the first sample of every 1/transform_rate slot, and the last.
            t_first = info.setdefault("t_first", float(t[0]))
            slot = np.floor((t[start:stop] - t_first) * self.transform_rate + 1e-9).astype(np.int64)
            prev_slot = info["last_tf"]
            pick = []
            for i, s in enumerate(slot.tolist()):
                if prev_slot is None or s > prev_slot:
                    pick.append(i)
                    prev_slot = s
            if last and (not pick or pick[-1] != stop - start - 1):
                pick.append(stop - start - 1)
            info["last_tf"] = prev_slot
            if pick:
                tf_times = times[pick].tolist()
                self._messages(
                    f"/{backend}/tf",
                    foxglove.FRAME_TRANSFORMS,
                    foxglove.descriptor_set(foxglove.FRAME_TRANSFORMS),
                    tf_times,
                    [
                        foxglove.to_protobuf(foxglove.FRAME_TRANSFORMS, msg)
                        for msg in foxglove.frame_transforms(
                            m, qpos[pick], tf_times, data=self._scratch
                        )
                    ],
                )
        info["t_end"] = float(t[stop - 1])

    @_whole
    def write_comparison(self, comparison: Any) -> None:
        """``/compare/summary``: one message, the comparison's ``as_dict()``, at the end time
        of the backends logged so far."""
        payload = comparison.as_dict() if hasattr(comparison, "as_dict") else dict(comparison)
        t_end = max((b["t_end"] for b in self._backends.values()), default=0.0)
        self._messages(
            "/compare/summary",
            "osmc.ComparisonSummary",
            _COMPARISON_SCHEMA,
            [_ns(t_end)],
            _json_lines([payload]),
        )

    def flush(self) -> None:
        """Close the chunk in progress and write it to disk."""
        if self._file is not None:
            self._file.flush()


_STATUS_SCHEMA = {
    "title": "osmc.Status",
    "description": "how the run ended, written once when the log is finished",
    "type": "object",
    "properties": {
        "status": {"type": "string", "enum": list(_STATUSES), "description": "run status"},
        "message": {"type": "string", "description": "why it ended so (empty when completed)"},
        "t_end": {"type": "number", "description": "last logged simulation time, s"},
        "backends": {
            "type": "object",
            "description": "per backend: status, message, t_end (s), n_samples",
        },
    },
    "required": ["status", "message", "t_end", "backends"],
}

_COMPARISON_SCHEMA = {
    "title": "osmc.ComparisonSummary",
    "description": "sim.comparison.Comparison.as_dict(): per signal max_abs, rms, final, "
    "threshold (units of the signal) and time_to_divergence (s, null when none); the "
    "observables of both sides (a = mujoco, b = analytic)",
    "type": "object",
    "properties": {
        "signals": {"type": "object"},
        "time_to_divergence": {"type": ["number", "null"]},
        "n_shared_states": {"type": "integer"},
        "n_shared_controls": {"type": "integer"},
        "observables": {"type": "object"},
    },
    "required": ["signals", "time_to_divergence", "n_shared_states", "n_shared_controls"],
}


def write_log(
    path: str | Path,
    *,
    rollouts: Mapping[str, Rollout],
    prepared: Any,
    comparison: Any = None,
    status: str | None = None,
    message: str = "",
    seed: int | None = None,
    extra_metadata: Mapping[str, Any] | None = None,
    compression: str = "zstd",
    transform_rate: float = TRANSFORM_RATE,
    chunk_size: int = CHUNK_SIZE,
    block_seconds: float = 1.0,
    progress: Callable[[float], None] | None = None,
) -> Path:
    """Write the rollouts of one run (``{"mujoco": ..., "analytic": ...}``), the comparison
    and how the run ended to the MCAP log ``path``; returns the path.

    The backends are written interleaved in blocks of ``block_seconds`` of simulated time,
    so chunks cover one time span each; ``progress(fraction)`` is called after each block.
    ``status`` defaults to the first backend status other than ``completed``."""
    if not block_seconds > 0:
        raise ValueError(f"block_seconds must be > 0 s, got {block_seconds!r}")
    with LogWriter(
        path,
        prepared=prepared,
        seed=seed,
        extra_metadata=extra_metadata,
        compression=compression,
        transform_rate=transform_rate,
        chunk_size=chunk_size,
    ) as writer:
        cursors = {k: 0 for k in rollouts}
        t_hi = t_lo = min((float(r.t[0]) for r in rollouts.values()), default=0.0)
        span = max((float(r.t[-1]) for r in rollouts.values()), default=0.0) - t_lo
        while any(cursors[k] <= r.n_intervals for k, r in rollouts.items()):
            if progress is not None:
                progress((t_hi - t_lo) / span if span > 0 else 1.0)
            t_hi += block_seconds
            for k, r in rollouts.items():
                lo = cursors[k]
                if lo > r.n_intervals:
                    continue
                hi = min(int(np.searchsorted(r.t, t_hi, side="left")), r.n_intervals + 1)
                if hi > lo:
                    writer.write_rollout_block(k, r, lo, hi)
                    cursors[k] = hi
        if comparison is not None:
            writer.write_comparison(comparison)
        if status is not None:
            writer.set_status(status, message)
    return Path(path)
