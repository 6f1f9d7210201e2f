"""Reading, summarising, plotting and replaying the MCAP logs of :mod:`sim.log`, from the
log alone.

- :func:`open_log` reads a log into memory (:class:`LogData`). A cut or unfinished file (no
  summary) is read linearly with mcap's ``StreamReader`` up to its last complete record,
  and the complete messages of a chunk the file ends inside are recovered too; a
  :class:`~sim.log.LogWarning` names the byte offset where the file ends. Anything that is
  not an MCAP file, or is damaged inside, raises :class:`~sim.log.LogError` with a one-line
  message naming the file. The input file is only read.
- :func:`summary`, :func:`plot`, :func:`compare_logs`: what the run was, how it ended, its
  signals, and the differences between two logs.
- :func:`model_from_log` compiles the MJCF attachments in a temporary folder (not the
  repository's models); :func:`replay_check` sets every logged qpos/qvel into MjData of
  that model and checks, bit for bit, the state round trip, the reduced state through the
  scenario's adapter and the FrameTransforms recomputed from qpos.
"""

from __future__ import annotations

import io
import json
import math
import re
import struct
import tempfile
import warnings
import zlib
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np

from sim.log import METADATA_NAME, LogError, LogWarning

__all__ = [
    "ChannelData",
    "LogData",
    "LogError",
    "LogMismatch",
    "LogWarning",
    "compare_logs",
    "model_from_log",
    "open_log",
    "plot",
    "plot_labels",
    "replay_check",
    "summary",
]

_MAGIC = b"\x89MCAP0\r\n"
_OPCODES = {
    0x01: "header",
    0x02: "footer",
    0x03: "schema",
    0x04: "channel",
    0x05: "message",
    0x06: "chunk",
    0x07: "message index",
    0x08: "chunk index",
    0x09: "attachment",
    0x0A: "attachment index",
    0x0B: "statistics",
    0x0C: "metadata",
    0x0D: "metadata index",
    0x0E: "summary offset",
    0x0F: "data end",
}
_UNIT = re.compile(r"\[([^\[\]]*)\]\s*$")


# ------------------------------------------------------------------------- the data


def _parse_path(path: str) -> list[str | int]:
    """``"transforms[0].translation.x"`` -> ["transforms", 0, "translation", "x"]."""
    out: list[str | int] = []
    for part in path.split("."):
        m = re.fullmatch(r"([^\[\]]*)((?:\[\d+\])*)", part)
        if m is None:
            raise KeyError(f"bad field path {path!r}")
        if m.group(1):
            out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return out


def _leaves(value: Any, prefix: str = "") -> Iterable[tuple[str, Any]]:
    """Every numeric leaf of a decoded JSON message as (path, value)."""
    if isinstance(value, dict):
        for k, v in value.items():
            yield from _leaves(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _leaves(v, f"{prefix}[{i}]")
    elif value is None or (isinstance(value, int | float) and not isinstance(value, bool)):
        yield prefix, value


@dataclass(frozen=True)
class ChannelData:
    """One channel of a log: its topic, schema, the log times (int ns) and the messages
    (decoded JSON) in file order."""

    topic: str
    schema_name: str
    schema: dict[str, Any] | None
    log_time: np.ndarray
    messages: list[Any] = field(repr=False)

    @property
    def t(self) -> np.ndarray:
        """Log times in seconds (simulation time)."""
        return self.log_time.astype(float) / 1e9

    def __len__(self) -> int:
        return len(self.messages)

    def field(self, path: str) -> np.ndarray:
        """The values of one numeric field (``"x1"``, ``"qpos[0]"``, ``"a.b[2]"``) as floats;
        JSON null (a non-finite value) becomes NaN. KeyError names the valid fields."""
        keys = _parse_path(path)
        out = np.empty(len(self.messages))
        for i, msg in enumerate(self.messages):
            v = msg
            try:
                for k in keys:
                    v = v[k]
            except (KeyError, IndexError, TypeError):
                valid = ", ".join(self.fields()) or "none"
                raise KeyError(
                    f"{self.topic} has no numeric field {path!r}; fields: {valid}"
                ) from None
            out[i] = math.nan if v is None else v
        return out

    def fields(self) -> list[str]:
        """The numeric field paths of the first message."""
        return [p for p, _ in _leaves(self.messages[0])] if self.messages else []

    def unit(self, path: str) -> str:
        """The unit of a field: the bracketed end of its schema description, or ''."""
        node: Any = self.schema or {}
        for k in _parse_path(path):
            if isinstance(k, int):
                items = node.get("prefixItems")
                node = items[k] if isinstance(items, list) and k < len(items) else {}
            else:
                node = (node.get("properties") or {}).get(k, {})
        m = _UNIT.search(str(node.get("description", "")))
        return m.group(1) if m else ""


@dataclass(frozen=True)
class LogData:
    """A log read into memory.

    Attributes:
        path: the file.
        metadata: the ``osmc`` metadata record, every value decoded from JSON.
        metadata_records: every metadata record as written (name -> str -> str).
        attachments: name -> bytes.
        channels: topic -> :class:`ChannelData`.
        complete: the file ends with its summary, footer and magic.
        size: bytes in the file; ``end_offset``: where a cut file's complete records end.
        warnings: what was wrong with a cut file.
    """

    path: Path
    metadata: dict[str, Any]
    metadata_records: dict[str, dict[str, str]]
    attachments: dict[str, bytes]
    channels: dict[str, ChannelData]
    complete: bool
    size: int
    end_offset: int
    warnings: tuple[str, ...] = ()

    def __getitem__(self, topic: str) -> ChannelData:
        if topic not in self.channels:
            raise KeyError(
                f"{self.path}: no channel {topic!r}; channels: {', '.join(self.channels)}"
            )
        return self.channels[topic]

    @property
    def status(self) -> dict[str, Any] | None:
        """The ``/status`` record (how the run ended), or None for an unfinished log."""
        ch = self.channels.get("/status")
        return ch.messages[-1] if ch is not None and ch.messages else None

    @property
    def backends(self) -> tuple[str, ...]:
        """The backends with a ``/<backend>/state`` channel, in file order."""
        return tuple(t.split("/")[1] for t in self.channels if re.fullmatch(r"/[^/]+/state", t))


# --------------------------------------------------------------------------- reading


def _fail(path: Path, problem: str) -> LogError:
    return LogError(f"{path}: {' '.join(str(problem).split())}")


def _frame(data: bytes) -> tuple[int, bool, tuple[int, int] | None]:
    """Walk the top-level records. Returns (offset after the last complete record,
    complete: footer and magic found, (offset, opcode) of a record the file ends inside)."""
    off, size = len(_MAGIC), len(data)
    while off < size:
        if off + 9 > size:
            return off, False, (off, -1)
        opcode = data[off]
        (length,) = struct.unpack_from("<Q", data, off + 1)
        end = off + 9 + length
        if end > size:
            return off, False, (off, opcode)
        if opcode == 0x02:  # footer
            if data[end : end + len(_MAGIC)] == _MAGIC:
                return end + len(_MAGIC), True, None
            return end, False, (end, -2)
        off = end
    return off, False, None


def _decompress(compression: str, data: bytes, *, partial: bool) -> bytes:
    """A chunk's records; ``partial``: as much as the start of a cut chunk gives."""
    if compression == "zstd":
        import zstandard

        if partial:
            return zstandard.ZstdDecompressor().decompressobj().decompress(data)
        return zstandard.ZstdDecompressor().decompress(data)
    if compression == "lz4":
        import lz4.frame

        if partial:
            return lz4.frame.LZ4FrameDecompressor().decompress(data)
        return lz4.frame.decompress(data)
    if compression == "":
        return data
    raise ValueError(f"unknown chunk compression {compression!r}")


def _records(raw: bytes, *, partial: bool) -> Iterable[tuple[int, int, int]]:
    """(opcode, body start, body end) of the records in a chunk's data; ``partial`` stops
    quietly at a record the data ends inside."""
    off, n = 0, len(raw)
    while off < n:
        if off + 9 > n:
            if partial:
                return
            raise ValueError(f"a record header overruns its chunk at {off}")
        opcode = raw[off]
        (length,) = struct.unpack_from("<Q", raw, off + 1)
        end = off + 9 + length
        if end > n:
            if partial:
                return
            raise ValueError(f"a record overruns its chunk at {off}")
        yield opcode, off + 9, end
        off = end


def _chunk_parts(body: bytes) -> tuple[int, str, bytes]:
    """(uncompressed crc, compression, compressed data) of a chunk record's body, which may
    be cut short."""
    (crc,) = struct.unpack_from("<I", body, 24)
    (n,) = struct.unpack_from("<I", body, 28)
    compression = body[32 : 32 + n].decode()
    (size,) = struct.unpack_from("<Q", body, 32 + n)
    return crc, compression, body[40 + n : 40 + n + size]


def open_log(path: str | Path) -> LogData:
    """Read the MCAP log ``path`` (see the module docstring); raises LogError."""
    from mcap.exceptions import EndOfFile, McapError
    from mcap.records import Attachment, Channel, Chunk, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise _fail(path, f"cannot read the file: {exc.strerror or exc}") from None
    if not data:
        raise _fail(path, "the file is empty, not an MCAP log")
    if not data.startswith(_MAGIC):
        if len(data) < len(_MAGIC) and _MAGIC.startswith(data):
            raise _fail(path, f"the file ends at byte {len(data)}, inside the MCAP magic")
        raise _fail(path, "not an MCAP file (it does not start with the MCAP magic)")
    end, complete, cut = _frame(data)
    if len(data) > len(_MAGIC) and data[len(_MAGIC)] != 0x01:
        raise _fail(path, "damaged MCAP file: its first record is not a header")
    if end == len(_MAGIC):
        raise _fail(path, f"the file ends at byte {len(data)}, before its MCAP header is complete")
    schemas: dict[int, tuple[str, str, bytes]] = {}
    channels: dict[int, tuple[str, int, str]] = {}
    messages: dict[int, list[tuple[int, bytes]]] = {}
    metadata: dict[str, dict[str, str]] = {}
    attachments: dict[str, bytes] = {}

    def take(record: Any) -> None:
        if isinstance(record, Chunk):
            raw = _decompress(record.compression, record.data, partial=False)
            if record.uncompressed_crc and zlib.crc32(raw) != record.uncompressed_crc:
                raise ValueError("a chunk's CRC does not match its data")
            take_chunk(raw, partial=False)
        elif isinstance(record, Schema):
            schemas.setdefault(record.id, (record.name, record.encoding, record.data))
        elif isinstance(record, Channel):
            channels.setdefault(
                record.id, (record.topic, record.schema_id, record.message_encoding)
            )
        elif isinstance(record, Message):
            messages.setdefault(record.channel_id, []).append((record.log_time, record.data))
        elif isinstance(record, Metadata):
            metadata.setdefault(record.name, dict(record.metadata))
        elif isinstance(record, Attachment):
            attachments.setdefault(record.name, record.data)

    def take_chunk(raw: bytes, *, partial: bool) -> None:
        # Messages parsed here in one loop (mcap's per-record objects cost ~10 us each).
        unpack = struct.Struct("<HIQ").unpack_from
        for opcode, lo, hi in _records(raw, partial=partial):
            if opcode == 0x05:
                if hi - lo < 22:
                    raise ValueError("a message record is too short")
                ch, _, log_time = unpack(raw, lo)
                messages.setdefault(ch, []).append((log_time, raw[lo + 22 : hi]))
            elif opcode == 0x03:
                take(Schema.read(_ReadStream(raw[lo:hi])))
            elif opcode == 0x04:
                take(Channel.read(_ReadStream(raw[lo:hi])))

    boundary_errors = (McapError, struct.error, UnicodeDecodeError, ValueError, EOFError)
    try:
        import zstandard

        boundary_errors += (zstandard.ZstdError,)
    except ImportError:  # pragma: no cover - mcap brings zstandard
        pass
    warn: list[str] = []
    try:
        reader = StreamReader(io.BytesIO(data[:end]), emit_chunks=True)
        records = reader.records
        while True:
            try:
                record = next(records)
            except StopIteration:
                break
            except EndOfFile:
                if complete:
                    raise
                break
            take(record)
        if cut is not None and cut[1] == 0x06 and len(data) - cut[0] > 9 + 40:
            _, compression, part = _chunk_parts(data[cut[0] + 9 :])
            take_chunk(_decompress(compression, part, partial=True), partial=True)
    except boundary_errors as exc:
        raise _fail(path, f"damaged MCAP file: {type(exc).__name__}: {exc}") from None
    except RuntimeError as exc:  # lz4
        raise _fail(path, f"damaged MCAP file: {exc}") from None

    n_msgs = sum(len(v) for v in messages.values())
    if not complete:
        if cut is None:
            where = f"the file ends at byte {len(data)} after a complete record"
        elif cut[1] == -1:
            where = f"the file ends at byte {len(data)} inside a record header at byte {cut[0]}"
        elif cut[1] == -2:
            where = f"the file ends at byte {len(data)} after its footer, without the magic"
        else:
            kind = _OPCODES.get(cut[1], f"opcode 0x{cut[1]:02x}")
            where = f"the file ends at byte {len(data)} inside a {kind} record at byte {cut[0]}"
        warn.append(
            f"{path}: cut or unfinished MCAP file (no summary): {where}; read linearly, "
            f"{n_msgs} complete messages recovered"
        )
    elif end != len(data):
        warn.append(f"{path}: {len(data) - end} bytes after the end of the MCAP file ignored")

    out_channels: dict[str, ChannelData] = {}
    for cid, (topic, sid, encoding) in channels.items():
        items = messages.get(cid, [])
        schema_name, schema = "", None
        if sid in schemas:
            schema_name, s_enc, s_data = schemas[sid]
            if s_enc == "jsonschema":
                try:
                    schema = json.loads(s_data)
                except (UnicodeDecodeError, ValueError):
                    raise _fail(path, f"the schema of {topic} is not JSON") from None
        if encoding != "json":
            warn.append(f"{path}: channel {topic} has encoding {encoding!r}, not JSON: skipped")
            continue
        try:  # one parse for the whole channel, then message by message to name a bad one
            decoded = json.loads(b"[" + b",".join(p for _, p in items) + b"]")
            if len(decoded) != len(items):
                raise ValueError("a payload holds more than one JSON value")
        except (UnicodeDecodeError, ValueError):
            decoded = []
            for k, (t, payload) in enumerate(items):
                try:
                    decoded.append(json.loads(payload))
                except (UnicodeDecodeError, ValueError):
                    raise _fail(
                        path, f"message {k} on {topic} (log time {t} ns) is not valid JSON"
                    ) from None
        times = np.array([t for t, _ in items], dtype=np.int64)
        out_channels[topic] = ChannelData(topic, schema_name, schema, times, decoded)
    decoded_md: dict[str, Any] = {}
    for k, v in metadata.get(METADATA_NAME, {}).items():
        try:
            decoded_md[k] = json.loads(v)
        except ValueError:
            decoded_md[k] = v
    for w in warn:
        warnings.warn(LogWarning(w), stacklevel=2)
    return LogData(
        path=path,
        metadata=decoded_md,
        metadata_records=metadata,
        attachments=attachments,
        channels=out_channels,
        complete=complete,
        size=len(data),
        end_offset=end,
        warnings=tuple(warn),
    )


class _ReadStream:
    """The piece of mcap's ReadDataStream that the record parsers use, over bytes, raising
    on a short read (mcap's returns what there is)."""

    def __init__(self, data: bytes) -> None:
        self._data, self._pos = data, 0

    @property
    def count(self) -> int:
        return self._pos

    def read(self, n: int) -> bytes:
        if self._pos + n > len(self._data):
            raise EOFError("record ends early")
        out = self._data[self._pos : self._pos + n]
        self._pos += n
        return out

    def read1(self) -> int:
        return self.read(1)[0]

    def read2(self) -> int:
        return struct.unpack("<H", self.read(2))[0]

    def read4(self) -> int:
        return struct.unpack("<I", self.read(4))[0]

    def read8(self) -> int:
        return struct.unpack("<Q", self.read(8))[0]

    def read_prefixed_string(self) -> str:
        return self.read(self.read4()).decode()


# --------------------------------------------------------------------------- summary


def summary(log: LogData) -> dict[str, Any]:
    """What the run was and how it ended: scenario, status and message, duration (s), each
    backend's status, end time, sample count and final state, and the comparison figures
    (max |a - b| and RMS per signal, time to divergence, observables)."""
    md = log.metadata
    status = log.status
    backends: dict[str, Any] = {}
    t_lo, t_hi = math.inf, -math.inf
    for b in log.backends:
        ch = log[f"/{b}/state"]
        entry: dict[str, Any] = {"n_samples": len(ch)}
        if len(ch):
            t = ch.t
            t_lo, t_hi = min(t_lo, t[0]), max(t_hi, t[-1])
            entry["t_end"] = float(t[-1])
            entry["final_state"] = {
                k: (math.nan if v is None else v) for k, v in ch.messages[-1].items()
            }
        if status is not None and b in status.get("backends", {}):
            entry["status"] = status["backends"][b].get("status")
            entry["message"] = status["backends"][b].get("message")
        backends[b] = entry
    comparison = None
    if "/compare/summary" in log.channels and log["/compare/summary"].messages:
        c = log["/compare/summary"].messages[-1]
        comparison = {
            "max_abs": {k: v.get("max_abs") for k, v in c.get("signals", {}).items()},
            "rms": {k: v.get("rms") for k, v in c.get("signals", {}).items()},
            "time_to_divergence": c.get("time_to_divergence"),
            "observables": c.get("observables", {}),
        }
    case = md.get("case", {}) if isinstance(md.get("case"), dict) else {}
    declared = md.get("parameters") if isinstance(md.get("parameters"), dict) else {}
    parameters = {k: v.get("value") if isinstance(v, dict) else v for k, v in declared.items()}
    return {
        "file": str(log.path),
        "complete": log.complete,
        "warnings": list(log.warnings),
        "scenario": md.get("scenario"),
        "description": md.get("description"),
        "seed": case.get("seed"),
        "parameters": parameters,
        "status": status["status"] if status else "unfinished",
        "message": status["message"] if status else "the log has no /status record",
        "duration": float(t_hi - t_lo) if t_hi >= t_lo else 0.0,
        "backends": backends,
        "comparison": comparison,
    }


# ----------------------------------------------------------------------------- plot


def plot_labels(log: LogData, channel: str, fields: str | Sequence[str]) -> dict[str, Any]:
    """The axis labels :func:`plot` uses: ``x`` (simulation time [s]), ``y`` (the field
    and its unit, or the units of the fields in brackets), ``lines`` (each field and its
    unit)."""
    ch = log[channel]
    names = [fields] if isinstance(fields, str) else list(fields)
    if not names:
        raise ValueError("plot: name at least one field")
    valid = set(ch.fields())
    for n in names:
        if n not in valid:
            raise KeyError(f"{channel} has no numeric field {n!r}; fields: {', '.join(valid)}")
    units = [ch.unit(n) for n in names]
    lines = [f"{n} [{u}]" if u else n for n, u in zip(names, units, strict=True)]
    if len(names) == 1:
        y = lines[0]
    else:
        distinct = list(dict.fromkeys(u for u in units if u))
        y = "[" + ", ".join(distinct) + "]" if distinct else "value"
    return {"x": "simulation time [s]", "y": y, "lines": lines, "fields": names}


def plot(
    log: LogData,
    channel: str,
    fields: str | Sequence[str],
    out_png: str | Path,
    *,
    title: str | None = None,
    size: tuple[float, float] = (8.0, 4.5),
    dpi: int = 100,
) -> Path:
    """Plot numeric ``fields`` of ``channel`` against simulation time into ``out_png``
    (matplotlib's Agg canvas, no display needed); the axes carry the units from the
    channel's schema. Returns the path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    ch = log[channel]
    labels = plot_labels(log, channel, fields)
    fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    t = ch.t
    for name, label in zip(labels["fields"], labels["lines"], strict=True):
        ax.plot(t, ch.field(name), label=label)
    if len(labels["lines"]) > 1:
        ax.legend(loc="best")
    ax.set_xlabel(labels["x"])
    ax.set_ylabel(labels["y"])
    scenario = log.metadata.get("scenario", "")
    ax.set_title(title if title is not None else f"{scenario} {channel}".strip())
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out


# --------------------------------------------------------------------------- replay


def _safe_name(log: LogData, name: str) -> PurePosixPath:
    p = PurePosixPath(name)
    if p.is_absolute() or ".." in p.parts or "\\" in name or not p.parts:
        raise _fail(log.path, f"attachment name {name!r} is not a relative path inside the log")
    return p


def model_from_log(log: LogData, *, stepped: bool = False):
    """The MjModel of the log's scene, compiled from its attachments in a temporary folder.

    ``stepped=True`` also applies the run's perturbation, timestep and integrator from the
    metadata (the model the MuJoCo backend stepped, with the scene's visual extras).
    Raises LogError when an attachment is missing or the model does not compile."""
    import mujoco

    scene = log.metadata.get("scene", "scene.xml")
    if scene not in log.attachments:
        have = ", ".join(sorted(log.attachments)) or "none"
        raise _fail(
            log.path,
            f"the log has no attachment {scene!r} (the scene MJCF; attachments: {have}): "
            "the model cannot be rebuilt from the log alone",
        )
    with tempfile.TemporaryDirectory(prefix="osmc-log-") as tmp:
        root = Path(tmp)
        for name, data in log.attachments.items():
            dest = root.joinpath(*_safe_name(log, name).parts)
            dest.parent.mkdir(parents=True, exist_ok=True)
            dest.write_bytes(data)
        try:
            model = mujoco.MjModel.from_xml_path(str(root / scene))
        except ValueError as exc:
            problem = str(exc).replace(str(root) + "/", "").strip()
            raise _fail(
                log.path, f"the model in the log's attachments does not compile: {problem}"
            ) from None
    if stepped:
        from sim.perturb import perturb_model

        md = log.metadata
        model = perturb_model(model, md.get("perturbation") or {})
        if "timestep" in md:
            model.opt.timestep = float(md["timestep"])
        if "integrator" in md:
            model.opt.integrator = int(mujoco.mjtIntegrator.__members__[md["integrator"]])
    return model


def _array_field(ch: ChannelData, key: str) -> np.ndarray:
    rows = [[math.nan if v is None else v for v in m[key]] for m in ch.messages]
    return np.array(rows, dtype=float).reshape(len(rows), -1)


def _qpos_qvel(log: LogData, backend: str) -> tuple[np.ndarray, ...]:
    """(log times, qpos, qvel, act or None) of ``/<backend>/qpos_qvel``."""
    ch = log[f"/{backend}/qpos_qvel"]
    has_act = bool(ch.messages) and "act" in ch.messages[0]
    act = _array_field(ch, "act") if has_act else None
    return ch.log_time, _array_field(ch, "qpos"), _array_field(ch, "qvel"), act


def _bitwise(a: np.ndarray, b: np.ndarray) -> tuple[bool, float]:
    """(equal bit for bit, max |a - b|)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        return False, math.inf
    equal = bool(np.array_equal(a.view(np.int64), b.view(np.int64)))
    diff = float(np.max(np.abs(a - b))) if a.size else 0.0
    return equal, diff if math.isfinite(diff) else (0.0 if equal else math.inf)


def replay_check(
    log: LogData,
    *,
    backend: str = "mujoco",
    physics: bool = True,
    progress: Callable[[float], None] | None = None,
) -> dict[str, Any]:
    """Replay the logged MuJoCo states on the model from the log and check them exactly.

    For every ``/<backend>/qpos_qvel`` message: qpos, qvel (and act, where logged) set into
    MjData, ``mj_forward``, read back with ``mj_getState`` (the round trip); the reduced
    state through the scenario's adapter (when the scenario is known to this code) against
    ``/<backend>/state``; the FrameTransforms recomputed from qpos by ``mj_kinematics``
    against ``/<backend>/tf``. ``physics=True`` adds ``physics``: every control period
    stepped again from its logged state (qpos, qvel, act and the solver's warm start
    ``/<backend>/qacc_warmstart`` where the model needs them) with the logged u and d
    through the adapter, against the logged qpos/qvel/act of each physics step and the
    logged applied ctrl. Each check gives ``equal`` (bit for bit), ``max_abs`` and the count
    compared, or ``skipped`` and why; ``ok`` is true when every check that ran is equal.
    ``progress(fraction)`` is called every 1000 samples."""
    import mujoco

    from sim import foxglove

    model = model_from_log(log)
    times, qpos, qvel, act = _qpos_qvel(log, backend)
    n_act = 0 if act is None else act.shape[1]
    if (
        qpos.shape[1:] != (model.nq,)
        or qvel.shape[1:] != (model.nv,)
        or n_act
        not in (
            0,
            model.na,
        )
    ):
        raise _fail(
            log.path,
            f"logged qpos/qvel/act have {qpos.shape[1:]}/{qvel.shape[1:]}/({n_act},) columns, "
            f"the model from the log nq={model.nq}, nv={model.nv}, na={model.na}",
        )
    report = progress if progress is not None else (lambda _: None)
    n_total = 2 * len(times) if physics else len(times)
    data = mujoco.MjData(model)
    spec = int(mujoco.mjtState.mjSTATE_QPOS) | int(mujoco.mjtState.mjSTATE_QVEL)
    logged_state = [qpos, qvel]
    if act is not None:
        spec |= int(mujoco.mjtState.mjSTATE_ACT)
        logged_state.append(act)
    back = np.empty((len(times), mujoco.mj_stateSize(model, spec)))
    for k in range(len(times)):
        data.qpos[:] = qpos[k]
        data.qvel[:] = qvel[k]
        if act is not None:
            data.act[:] = act[k]
        mujoco.mj_forward(model, data)
        mujoco.mj_getState(model, data, back[k], spec)
        if not k % 1000:
            report(k / n_total)
    checks: dict[str, Any] = {}
    eq, diff = _bitwise(back, np.hstack(logged_state))
    checks["state_roundtrip"] = {"equal": eq, "max_abs": diff, "n": len(times)}

    scenario = log.metadata.get("scenario")
    try:
        from sim.scenarios import load

        adapter_cls = load(scenario).adapter if isinstance(scenario, str) else None
    except KeyError:
        adapter_cls = None
    state_topic = f"/{backend}/state"
    if adapter_cls is not None and state_topic in log.channels:
        adapter = adapter_cls(model, nominal=model)
        x = np.asarray(adapter.states_from(qpos, qvel), dtype=float).reshape(len(times), -1)
        st = log[state_topic]
        names = list(st.messages[0]) if st.messages else []
        logged = np.column_stack([st.field(n) for n in names]) if names else np.empty((0, 0))
        _, i_q, i_s = np.intersect1d(times, st.log_time, return_indices=True)
        eq, diff = _bitwise(x[i_q], logged[i_s])
        checks["reduced_state"] = {"equal": eq, "max_abs": diff, "n": int(i_q.size)}
    else:
        checks["reduced_state"] = {"skipped": f"no adapter for scenario {scenario!r}"}

    tf_topic = f"/{backend}/tf"
    if tf_topic in log.channels:
        tf = log[tf_topic]
        _, i_q, i_t = np.intersect1d(times, tf.log_time, return_indices=True)
        pos, quat = foxglove.poses(model, qpos[i_q], data=mujoco.MjData(model))
        frames = foxglove.body_frame_names(model)[1:]
        logged_pos = np.empty_like(pos)
        logged_quat = np.empty_like(quat)
        ok_frames = True
        for j, k in enumerate(i_t.tolist()):
            items = tf.messages[k]["transforms"]
            ok_frames &= [it["child_frame_id"] for it in items] == list(frames)
            for b, it in enumerate(items[: len(frames)]):
                tr, ro = it["translation"], it["rotation"]
                logged_pos[j, b] = (tr["x"], tr["y"], tr["z"])
                logged_quat[j, b] = (ro["x"], ro["y"], ro["z"], ro["w"])
        eq_p, d_p = _bitwise(pos, logged_pos)
        eq_q, d_q = _bitwise(quat, logged_quat)
        checks["frame_transforms"] = {
            "equal": bool(eq_p and eq_q and ok_frames),
            "max_abs": max(d_p, d_q),
            "n": int(i_q.size),
            "n_logged": len(tf),
        }
    if physics:
        checks["physics"] = _physics(
            log,
            backend,
            model,
            adapter_cls,
            times,
            (qpos, qvel, act),
            lambda f: report((len(times) + f * len(times)) / n_total),
        )
    ran = [c for c in checks.values() if "equal" in c]
    out = {
        "ok": bool(ran) and all(c["equal"] for c in ran),
        "model": {"nq": model.nq, "nv": model.nv, "na": model.na, "nbody": model.nbody},
        "checks": checks,
    }
    if physics:
        out["physics"] = checks["physics"]  # also at the top level, as before
    return out


def _physics(log, backend, nominal, adapter_cls, times, state, report) -> dict[str, Any]:
    """Each control period stepped again on the model from the log (perturbation, timestep
    and integrator applied), from the logged state with the logged u and d through the
    adapter, against the logged qpos/qvel/act and applied ctrl of each physics step."""
    import mujoco

    qpos, qvel, act = state
    topics = [f"/{backend}/{k}" for k in ("control", "control_applied")]
    if adapter_cls is None or any(t not in log.channels for t in topics):
        return {"skipped": "no adapter, or no control/control_applied channel"}
    model = model_from_log(log, stepped=True)
    if model.na and act is None:
        return {"skipped": "the model has actuator activations, which the log does not hold"}
    from sim.log import uses_constraint_solver

    warm_topic = f"/{backend}/qacc_warmstart"
    warm = None
    if uses_constraint_solver(model):
        if warm_topic not in log.channels:
            return {
                "skipped": "the model's constraint solver runs, and the log holds no "
                f"{warm_topic} (the solver's warm start) to re-step from"
            }
        warm = _array_field(log[warm_topic], "qacc_warmstart")
    adapter = adapter_cls(model, nominal=nominal)
    cu, ca = (log[t] for t in topics)
    u = [list(m.values()) for m in cu.messages]
    # A plant without disturbance channels has no disturbance channel.
    cd = log.channels.get(f"/{backend}/disturbance")
    d = [list(m.values()) for m in cd.messages] if cd is not None else [[] for _ in u]
    applied = np.array([list(m.values()) for m in ca.messages], dtype=float)
    lo, hi = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    limited = model.actuator_ctrllimited.astype(bool)
    starts = np.searchsorted(times, cu.log_time)
    if not np.array_equal(times[np.minimum(starts, len(times) - 1)], cu.log_time):
        return {"skipped": "control instants are not physics-step times of the log"}
    if warm is not None and (
        warm.shape != (len(starts), model.nv)
        or not np.array_equal(log[warm_topic].log_time, cu.log_time)
    ):
        return {"skipped": f"{warm_topic} does not have one row per control instant"}
    bounds = [*starts.tolist(), len(times) - 1]
    data = mujoco.MjData(model)
    got_q, want_q, got_c = [], [], []
    for j in range(len(starts)):
        i0, i1 = bounds[j], bounds[j + 1]
        if i1 <= i0:
            continue
        data.qpos[:], data.qvel[:] = qpos[i0], qvel[i0]
        if act is not None:
            data.act[:] = act[i0]
        if warm is not None:
            data.qacc_warmstart[:] = warm[j]
        data.time = times[i0] / 1e9
        adapter.apply(data, u[j], d[j])
        ctrl = data.ctrl.copy()
        ctrl[limited] = np.clip(ctrl[limited], lo[limited], hi[limited])
        got_c.append(ctrl)
        for i in range(i0, i1):
            if adapter.has_step_forces:
                adapter.before_step(data)
            mujoco.mj_step(model, data)
            got_q.append(np.concatenate([data.qpos, data.qvel, data.act]))
            want_q.append(
                np.concatenate([qpos[i + 1], qvel[i + 1], act[i + 1] if act is not None else []])
            )
        if not j % 1000:
            report(j / len(starts))
    eq_q, d_q = _bitwise(np.array(got_q), np.array(want_q))
    n_c = min(len(got_c), len(applied))
    eq_c, d_c = _bitwise(np.array(got_c)[:n_c], applied[:n_c])
    return {
        "equal": eq_q and eq_c,
        "max_abs": d_q,
        "ctrl_max_abs": d_c,
        "n_steps": len(got_q),
        "n_periods": len(got_c),
        "act": act is not None,
        "warmstart": warm is not None,
    }


# -------------------------------------------------------------------------- compare

_SKIP = ("/scene", "/status", "/compare/summary")


def _numeric_table(ch: ChannelData) -> tuple[list[str], np.ndarray]:
    if not ch.messages:
        return [], np.empty((0, 0))
    names = [p for p, _ in _leaves(ch.messages[0])]
    rows = []
    for msg in ch.messages:
        leaves = dict(_leaves(msg))
        rows.append([math.nan if leaves.get(n) is None else leaves[n] for n in names])
    return names, np.array(rows, dtype=float).reshape(len(rows), len(names))


class LogMismatch(ValueError):
    """Two logs that do not compare like with like (other scenarios, other state layouts);
    the message is one line naming both."""


def compare_logs(
    a: LogData,
    b: LogData,
    *,
    topics: Sequence[str] | None = None,
    threshold: float = 0.0,
    force: bool = False,
) -> dict:
    """Per channel and numeric field, max |a - b| and RMS over the log times the two logs
    share (exactly, in ns); topics only in one log are listed. ``topics`` limits the
    comparison (default: every shared channel but /scene, /status, /compare/summary).

    ``exceeding`` lists the ``<topic>.<field>`` whose max |a - b| is above ``threshold``
    (or NaN). Logs of different scenarios, or a shared channel whose fields differ, raise
    LogMismatch unless ``force``: their numbers would compare unlike quantities."""
    if not (isinstance(threshold, int | float) and math.isfinite(threshold) and threshold >= 0):
        raise ValueError(f"threshold must be a finite number >= 0, got {threshold!r}")
    scenarios = (a.metadata.get("scenario"), b.metadata.get("scenario"))
    if scenarios[0] != scenarios[1] and not force:
        raise LogMismatch(
            f"{a.path} is a log of {scenarios[0]!r}, {b.path} of {scenarios[1]!r}: different "
            "scenarios (--force compares them anyway)"
        )
    shared = [t for t in a.channels if t in b.channels and t not in _SKIP]
    if topics is not None:
        missing = [t for t in topics if t not in shared]
        if missing:
            raise KeyError(f"not in both logs: {', '.join(missing)}")
        shared = list(topics)
    if not force:
        for topic in shared:
            fa, fb = _numeric_table(a[topic])[0], _numeric_table(b[topic])[0]
            if fa != fb:
                raise LogMismatch(
                    f"{topic} has fields {', '.join(fa)} in {a.path} and {', '.join(fb)} in "
                    f"{b.path}: different state layouts (--force compares the shared ones)"
                )
    out: dict[str, Any] = {
        "a": str(a.path),
        "b": str(b.path),
        "only_in_a": [t for t in a.channels if t not in b.channels],
        "only_in_b": [t for t in b.channels if t not in a.channels],
        "channels": {},
    }
    overall = 0.0
    exceeding: list[str] = []
    for topic in shared:
        ca, cb = a[topic], b[topic]
        na, ta = _numeric_table(ca)
        nb, tb = _numeric_table(cb)
        _, ia, ib = np.intersect1d(ca.log_time, cb.log_time, return_indices=True)
        fields_out = {}
        for j, name in enumerate(na):
            if name not in nb:
                continue
            d = np.abs(ta[ia, j] - tb[ib, nb.index(name)])
            mx = float(np.max(d)) if d.size else 0.0
            fields_out[name] = {
                "max_abs": mx,
                "rms": float(np.sqrt(np.mean(d**2))) if d.size else 0.0,
                "n_shared": int(d.size),
            }
            if not math.isnan(mx):
                overall = max(overall, mx)
            if not mx <= threshold:  # NaN exceeds too
                exceeding.append(f"{topic}.{name}")
        out["channels"][topic] = {
            "n_a": len(ca),
            "n_b": len(cb),
            "n_shared": int(ia.size),
            "fields": fields_out,
        }
    out["max_abs"] = overall
    out["threshold"] = float(threshold)
    out["exceeding"] = exceeding
    return out
