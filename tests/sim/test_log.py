"""MCAP logs: channels and schemas, metadata and attachments, exact read-back, Foxglove
messages against the published schemas, and a file that is always finished.

The published Foxglove JSON schemas are in ``data/foxglove/`` (FrameTransforms in full,
SceneUpdate with the item schemas of the primitive arrays osmc leaves empty left out).
``jsonschema`` is not a dependency, so :func:`schema_errors` below checks the subset of
JSON Schema those files and the osmc channel schemas use (type, required, properties,
items, prefixItems, min/maxItems, minimum/maximum, const, enum, oneOf), and, stricter
than the schemas, refuses a field a schema does not declare (a misspelt field name).
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader

from osmc.rollout import Rollout, RolloutError, Status
from sim import foxglove
from sim.log import LogWriter, scene_files, write_log
from sim.models import MODELS_DIR, model_path
from sim.replay import open_log
from sim.runner import prepare, validate

NAME = "inverted-pendulum/hjb"
DATA = Path(__file__).parent / "data" / "foxglove"
ROOT = Path(__file__).resolve().parents[2]


# ------------------------------------------------------------------ schema subset


def _is(value, kind: str) -> bool:
    number = isinstance(value, int | float) and not isinstance(value, bool)
    return {
        "integer": isinstance(value, int) and not isinstance(value, bool),
        "number": number,
        "string": isinstance(value, str),
        "boolean": isinstance(value, bool),
        "object": isinstance(value, dict),
        "array": isinstance(value, list),
        "null": value is None,
    }[kind]


def schema_errors(value, schema: dict, path: str = "$") -> list[str]:
    """Where ``value`` breaks ``schema`` (empty: it validates)."""
    errors: list[str] = []
    kind = schema.get("type")
    if kind is not None:
        kinds = kind if isinstance(kind, list) else [kind]
        if not any(_is(value, k) for k in kinds):
            return [f"{path}: {value!r} is not of type {kind}"]
    if "const" in schema and value != schema["const"]:
        errors.append(f"{path}: {value!r} != {schema['const']!r}")
    if "enum" in schema and value not in schema["enum"]:
        errors.append(f"{path}: {value!r} not in {schema['enum']}")
    if "oneOf" in schema:
        n = sum(not schema_errors(value, s, path) for s in schema["oneOf"])
        if n != 1:
            errors.append(f"{path}: {value!r} matches {n} of oneOf")
    if _is(value, "number"):
        if "minimum" in schema and value < schema["minimum"]:
            errors.append(f"{path}: {value} < {schema['minimum']}")
        if "maximum" in schema and value > schema["maximum"]:
            errors.append(f"{path}: {value} > {schema['maximum']}")
    if isinstance(value, dict):
        props = schema.get("properties")
        for key in schema.get("required", []):
            if key not in value:
                errors.append(f"{path}: required field {key!r} missing")
        for key, sub in value.items():
            if props is not None and key in props:
                errors += schema_errors(sub, props[key], f"{path}.{key}")
            elif props is not None:
                errors.append(f"{path}.{key}: not a field of {schema.get('title', 'the schema')}")
    if isinstance(value, list):
        prefix = schema.get("prefixItems", [])
        for i, sub in enumerate(value):
            s = prefix[i] if i < len(prefix) else schema.get("items")
            if s is not None:
                errors += schema_errors(sub, s, f"{path}[{i}]")
        if len(value) < schema.get("minItems", 0) or len(value) > schema.get("maxItems", 1e18):
            errors.append(f"{path}: {len(value)} items outside the bounds")
    return errors


def published(name: str) -> dict:
    return json.loads((DATA / f"{name}.json").read_text())


# ------------------------------------------------------------------------ fixtures


@pytest.fixture(scope="module")
def run():
    prepared = prepare(NAME)
    comparison, rollouts = validate(prepared, duration=0.5)
    return prepared, comparison, rollouts


@pytest.fixture(scope="module")
def log_path(run, tmp_path_factory):
    prepared, comparison, rollouts = run
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    write_log(path, rollouts=rollouts, prepared=prepared, comparison=comparison, seed=0)
    return path


def _read(path: Path):
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        messages = [
            (
                ch.topic,
                msg.log_time,
                json.loads(msg.data) if ch.message_encoding == "json" else msg.data,
            )
            for _, ch, msg in reader.iter_messages(log_time_order=False)
        ]
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    return summary, messages, metadata, attachments


# -------------------------------------------------------------------------- tests


def test_schema_subset_validator_refuses_what_the_schemas_forbid():
    ok = {"transforms": []}
    assert schema_errors(ok, published("FrameTransforms")) == []
    assert schema_errors({}, published("FrameTransforms"))  # required field missing
    bad = {"transforms": [{"timestamp": {"sec": -1, "nsec": 0}}]}
    errs = schema_errors(bad, published("FrameTransforms"))
    assert any("< 0" in e for e in errs) and any("child_frame_id" in e for e in errs)
    assert schema_errors({"deletions": [], "entities": [], "typo": 1}, published("SceneUpdate"))
    assert schema_errors(1.5, {"type": "integer"}) and not schema_errors(2, {"type": "number"})


def _protobuf_class(name: str, descriptor_set: bytes):
    """The message class of ``name`` built from a serialised FileDescriptorSet alone."""
    from google.protobuf import descriptor_pool, message_factory
    from google.protobuf.descriptor_pb2 import FileDescriptorSet

    pool = descriptor_pool.DescriptorPool()
    for file in FileDescriptorSet.FromString(descriptor_set).file:
        pool.Add(file)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


def test_every_channel_has_a_schema_and_its_messages_validate(run, log_path):
    units = dict(run[0].scenario.units)
    summary, messages, _, _ = _read(log_path)
    topics = {ch.topic for ch in summary.channels.values()}
    per_backend = ("state", "control", "disturbance", "diagnostics")
    expected = {f"/{b}/{k}" for b in ("mujoco", "analytic") for k in per_backend}
    expected |= {"/mujoco/control_applied", "/mujoco/qpos_qvel", "/mujoco/tf"}
    expected |= {"/scene", "/compare/summary", "/status"}
    assert topics == expected
    schemas, decoders = {}, {}
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        if ch.topic in ("/mujoco/tf", "/scene"):
            # Foxglove's 3D messages in protobuf: the log's own FileDescriptorSet (Foxglove's
            # official .proto files) decodes each message, with no help from this project;
            # decoded, it has the shape of Foxglove's published JSON schema.
            assert ch.message_encoding == "protobuf" and schema.encoding == "protobuf"
            decoders[ch.topic] = _protobuf_class(schema.name, schema.data)
            schemas[ch.topic] = published(schema.name.removeprefix("foxglove."))
            continue
        assert ch.message_encoding == "json" and schema.encoding == "jsonschema"
        schemas[ch.topic] = json.loads(schema.data)
        if ch.topic.endswith(("/state", "/control", "/disturbance", "/diagnostics")):
            # Every named field has a description ending in its unit (sim.units).
            for name, prop in schemas[ch.topic]["properties"].items():
                unit = units.get(name, "reduced-model units")
                assert prop["description"].endswith(f"[{unit}]"), (ch.topic, name)
    counts = {}
    for topic, _, msg in messages:
        if topic in decoders:
            msg = foxglove.to_dict(decoders[topic].FromString(msg))
        assert schema_errors(msg, schemas[topic]) == [], topic
        counts[topic] = counts.get(topic, 0) + 1
    assert counts["/mujoco/state"] == counts["/mujoco/qpos_qvel"] == 501
    assert counts["/analytic/control"] == counts["/mujoco/control_applied"] == 500
    assert counts["/mujoco/tf"] == 26  # 50 Hz over 0.5 s and the last sample
    assert counts["/scene"] == counts["/status"] == counts["/compare/summary"] == 1
    assert summary.statistics.message_count == len(messages)


def test_metadata_and_attachments_describe_the_run(log_path, run):
    prepared, _, _ = run
    _, _, metadata, attachments = _read(log_path)
    md = {k: json.loads(v) for k, v in metadata["osmc"].items()}
    case = prepared.case
    assert md["scenario"] == NAME and md["description"] == prepared.scenario.description
    assert md["case"]["x0"] == list(case.x0) and md["case"]["seed"] == 0
    assert md["case"]["duration"] == case.duration and md["control_dt"] == case.control_dt
    assert md["controller"]["type"] == type(case.make_controller()).__name__
    assert md["controller"]["design"]["M"] == case.make_controller().M
    assert md["timestep"] == prepared.model.opt.timestep == 0.001
    assert md["integrator"] == "mjINT_RK4" and md["perturbation"] == {}
    assert md["versions"]["mujoco"] == mujoco.__version__ == "4.0.1"
    assert set(md["versions"]) >= {"osmc", "mujoco", "numpy", "scipy", "mcap"}
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    assert md["git_commit"] == (head.stdout.strip() if head.returncode == 0 else None)
    folder = MODELS_DIR / "inverted_pendulum"
    assert attachments == {
        "scene.xml": (folder / "scene.xml").read_bytes(),
        "inverted_pendulum.xml": (folder / "inverted_pendulum.xml").read_bytes(),
    }
    assert md["scene"] == "scene.xml"


def test_read_back_signals_equal_the_rollouts_exactly(log_path, run):
    _, _, rollouts = run
    log = open_log(log_path)
    for backend, r in rollouts.items():
        st = log[f"/{backend}/state"]
        x = np.column_stack([st.field(n) for n in r.state_names])
        assert np.array_equal(x.view(np.int64), r.x.view(np.int64))
        assert np.max(np.abs(st.t - r.t)) <= 0.5e-9
        assert np.array_equal(st.log_time, np.round(r.t * 1e9).astype(np.int64))
        for kind, names, arr in (
            ("control", r.input_names, r.u),
            ("disturbance", r.disturbance_names, r.d),
            ("diagnostics", r.diagnostic_names, r.diagnostics),
        ):
            got = np.column_stack([log[f"/{backend}/{kind}"].field(n) for n in names])
            assert np.array_equal(got, arr), kind  # 1 ms control = 1 ms steps: every row
    m = rollouts["mujoco"]
    qq = log["/mujoco/qpos_qvel"]
    assert np.array_equal(np.array([msg["qpos"] for msg in qq.messages]), m.channels["qpos"])
    assert np.array_equal(np.array([msg["qvel"] for msg in qq.messages]), m.channels["qvel"])
    applied = log["/mujoco/control_applied"].field("torque")
    assert np.array_equal(applied, m.channels["ctrl_applied"][:, 0])


def test_controls_are_logged_once_per_control_period(tmp_path):
    # Double integrator ODSMC: T = 50 ms over 1 ms physics steps.
    prepared = prepare("double-integrator/odsmc-controller1")
    _, rollouts = validate(prepared, duration=0.5)
    path = write_log(tmp_path / "d.mcap", rollouts=rollouts, prepared=prepared, seed=0)
    log = open_log(path)
    m = rollouts["mujoco"]
    assert len(log["/mujoco/state"]) == m.n_intervals + 1 == 501
    u = log["/mujoco/control"]
    assert len(u) == 10 and np.allclose(u.t, np.arange(10) * 0.05, atol=1e-9)
    assert np.array_equal(u.field("u"), m.u[::50, 0])


def test_foxglove_messages_validate_against_the_published_schemas(log_path, run):
    _, _, rollouts = run
    log = open_log(log_path)
    tf, scene = log["/mujoco/tf"], log["/scene"]
    assert tf.schema_name == "foxglove.FrameTransforms" == published("FrameTransforms")["title"]
    assert scene.schema_name == "foxglove.SceneUpdate" == published("SceneUpdate")["title"]
    for msg in tf.messages:
        assert schema_errors(msg, published("FrameTransforms")) == []
    assert schema_errors(scene.messages[0], published("SceneUpdate")) == []
    # Oracle: the pole turns about the world y axis by x1 about the pivot at (0, 0, 0.3).
    x1 = rollouts["mujoco"].x[:, 0]
    k = np.round(tf.log_time / 1e6).astype(int)  # sample index at 1 ms
    for msg, kk in zip(tf.messages, k, strict=True):
        pole = {t["child_frame_id"]: t for t in msg["transforms"]}["pole"]
        half = x1[kk] / 2
        r, p = pole["rotation"], pole["translation"]
        assert np.allclose([r["x"], r["y"], r["z"], r["w"]], [0, np.sin(half), 0, np.cos(half)])
        assert np.allclose([p["x"], p["y"], p["z"]], [0, 0, 0.3], atol=1e-15)
        stamp = msg["transforms"][0]["timestamp"]
        assert stamp["sec"] * 10**9 + stamp["nsec"] == kk * 10**6
    ents = {e["frame_id"]: e for e in scene.messages[0]["entities"]}
    assert set(ents) == {"world", "base", "pole"}
    (cyl,) = ents["pole"]["cylinders"]  # the capsule fromto 0 0 0 -> 0 0 0.2, radius 0.01
    assert np.allclose([cyl["size"][c] for c in "xyz"], [0.02, 0.02, 0.2])
    assert np.allclose(cyl["pose"]["position"]["z"], 0.1)
    ends = sorted(s["pose"]["position"]["z"] for s in ents["pole"]["spheres"])
    assert np.allclose(ends, [0.0, 0.2])
    (floor,) = ents["world"]["cubes"]  # plane size 2 2 0.1: a 4 m x 4 m slab
    assert np.allclose([floor["size"][c] for c in "xy"], [4.0, 4.0])


def test_free_body_rotation_is_written_xyzw():
    model = mujoco.MjModel.from_xml_path(str(model_path("quadrotor", scene=True)))
    qpos = np.zeros(model.nq)
    qpos[:3] = [1.0, -2.0, 3.0]
    q = np.array([0.9, 0.1, -0.3, 0.2])
    qpos[3:7] = q / np.linalg.norm(q)  # MuJoCo's w, x, y, z
    (msg,) = foxglove.frame_transforms(model, qpos[None], [1_500_000_000])
    (t,) = msg["transforms"]
    w, x, y, z = qpos[3:7]
    assert np.allclose([t["rotation"][c] for c in "xyzw"], [x, y, z, w], rtol=0, atol=1e-15)
    assert [t["translation"][c] for c in "xyz"] == [1.0, -2.0, 3.0]
    assert t["timestamp"] == {"sec": 1, "nsec": 500_000_000}
    assert schema_errors(msg, published("FrameTransforms")) == []
    (line,) = foxglove.frame_transforms_json(model, qpos[None], [1_500_000_000])
    assert json.loads(line) == msg
    qpos[0] = np.nan
    (line,) = foxglove.frame_transforms_json(model, qpos[None], [0])
    assert json.loads(line)["transforms"][0]["translation"]["x"] is None


def test_every_scene_gives_a_valid_scene_update():
    for stem in (
        "car",
        "double_integrator",
        "inverted_pendulum",
        "lane_change",
        "quadrotor",
        "tora",
    ):
        model = mujoco.MjModel.from_xml_path(str(model_path(stem, scene=True)))
        msg = json.loads(json.dumps(foxglove.scene_update(model)))
        assert schema_errors(msg, published("SceneUpdate")) == [], stem
        n_prims = sum(
            len(e["cubes"]) + len(e["cylinders"]) + len(e["spheres"]) for e in msg["entities"]
        )
        visible = model.geom_rgba[:, 3] > 0  # the car's contact spheres are invisible
        capsules = int(np.sum(visible & (model.geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE)))
        # One primitive per visible geom, two more per capsule (its end spheres).
        assert n_prims == int(visible.sum()) + 2 * capsules, stem


def test_the_same_run_gives_a_byte_identical_file(run, tmp_path):
    prepared, comparison, rollouts = run
    a = write_log(tmp_path / "a.mcap", rollouts=rollouts, prepared=prepared, comparison=comparison)
    b = write_log(tmp_path / "b.mcap", rollouts=rollouts, prepared=prepared, comparison=comparison)
    assert a.read_bytes() == b.read_bytes()


def _status(path: Path) -> dict:
    _, messages, _, _ = _read(path)
    (status,) = [m for topic, _, m in messages if topic == "/status"]
    return status


def test_keyboard_interrupt_half_way_leaves_a_finished_indexed_file(run, tmp_path):
    prepared, _, rollouts = run
    path = tmp_path / "interrupted.mcap"
    r = rollouts["mujoco"]
    with pytest.raises(KeyboardInterrupt), LogWriter(path, prepared=prepared, seed=0) as w:
        w.write_rollout_block("mujoco", r, 0, 200)
        w.flush()
        w.write_rollout_block("mujoco", r, 200, 250)
        raise KeyboardInterrupt
    summary, _, _, _ = _read(path)
    assert summary is not None and summary.chunk_indexes  # the seeking reader's index
    counts = summary.statistics.channel_message_counts
    by_topic = {ch.topic: counts[cid] for cid, ch in summary.channels.items()}
    assert by_topic["/mujoco/state"] == 250 and by_topic["/status"] == 1
    status = _status(path)
    assert status["status"] == "interrupted" and status["backends"]["mujoco"]["n_samples"] == 250
    assert status["t_end"] == r.t[249]
    assert open_log(path).complete


def test_status_follows_how_the_body_ended(run, tmp_path):
    prepared, _, rollouts = run
    r = rollouts["mujoco"]
    with pytest.raises(ValueError), LogWriter(tmp_path / "f.mcap", prepared=prepared) as w:
        w.write_rollout_block("mujoco", r, 0, 10)
        raise ValueError("boom")
    assert _status(tmp_path / "f.mcap")["status"] == "failed"
    assert _status(tmp_path / "f.mcap")["message"] == "ValueError: boom"
    partial = Rollout(**{**r.__dict__, "status": Status.DIVERGED, "message": "went off"})
    err = RolloutError("went off at t=0.1", partial, 0.1, r.x[100])
    with pytest.raises(RolloutError), LogWriter(tmp_path / "d.mcap", prepared=prepared) as w:
        w.write_rollout_block("mujoco", partial, 0, 101)
        raise err
    assert _status(tmp_path / "d.mcap")["status"] == "diverged"
    # No exception, no status given: the first backend status that is not 'completed'.
    path = write_log(tmp_path / "w.mcap", rollouts={"mujoco": partial}, prepared=prepared)
    status = _status(path)
    assert (status["status"], status["message"]) == ("diverged", "went off")
    with pytest.raises(ValueError, match="status must be one of"):
        LogWriter(tmp_path / "x.mcap", prepared=prepared).set_status("exploded")


def test_non_finite_values_are_logged_as_null(run, tmp_path):
    prepared, _, rollouts = run
    r = rollouts["analytic"]
    x = r.x.copy()
    x[3] = [math.nan, math.inf]
    bad = Rollout(**{**r.__dict__, "x": x})
    path = write_log(tmp_path / "n.mcap", rollouts={"analytic": bad}, prepared=prepared)
    _, messages, _, _ = _read(path)
    states = [m for topic, _, m in messages if topic == "/analytic/state"]
    assert states[3] == {"x1": None, "x2": None} and states[4]["x1"] == r.x[4, 0]
    got = open_log(path)["/analytic/state"].field("x1")
    assert math.isnan(got[3]) and np.array_equal(np.delete(got, 3), np.delete(r.x[:, 0], 3))


def test_scene_files_are_the_scene_and_what_it_includes(tmp_path):
    files = scene_files(model_path("tora", scene=True))
    assert sorted(files) == ["scene.xml", "tora.xml"]
    (tmp_path / "sub").mkdir()
    (tmp_path / "outside.xml").write_text("<mujoco/>")
    scene = tmp_path / "sub" / "scene.xml"
    scene.write_text('<mujoco><include file="../outside.xml"/></mujoco>')
    with pytest.raises(ValueError, match="outside the scene's folder"):
        scene_files(scene)
    scene.write_text('<mujoco><include file="missing.xml"/></mujoco>')
    with pytest.raises(ValueError, match="does not exist"):
        scene_files(scene)


def test_a_model_without_activations_or_constraints_logs_neither(log_path, run, tmp_path):
    from sim.log import uses_constraint_solver

    prepared, comparison, rollouts = run
    assert prepared.model.na == 0 and not uses_constraint_solver(prepared.model)
    log = open_log(log_path)
    assert "/mujoco/qacc_warmstart" not in log.channels
    assert set(log["/mujoco/qpos_qvel"].messages[0]) == {"qpos", "qvel"}
    seen: list[float] = []
    write_log(
        tmp_path / "p.mcap",
        rollouts=rollouts,
        prepared=prepared,
        comparison=comparison,
        block_seconds=0.1,
        progress=seen.append,
    )
    # One call per block of 0.1 s of the 0.5 s run (the last one holds the final sample).
    assert seen == pytest.approx([0.0, 0.2, 0.4, 0.6, 0.8, 1.0], abs=1e-12)
