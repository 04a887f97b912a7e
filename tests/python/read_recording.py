#!/usr/bin/env python3
"""Reads a plunge recording with readers that share no code with plunge.

Usage: read_recording.py FILE.mcap

- the `mcap` package reads every record twice: a streaming pass over the whole file
  (every record, chunk and data-section CRCs checked) and the seeking reader (summary,
  indexes, chunk CRCs checked); both must see the same messages;
- the official `foxglove_schemas_flatbuffer` classes decode /particles/scene, /tf and /log;
- the classes generated from schemas/fbs/plunge (schemas/python/plunge_mcap/schema) decode our channels;
- the scene.toml attachment parses with tomllib and gives the disc count.

Exits 1 listing every mismatch; prints a one-line summary.
"""

import math
import struct
import sys
import tomllib
from collections import Counter, defaultdict
from pathlib import Path

from mcap.reader import NonSeekingReader, make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader

from foxglove_schemas_flatbuffer.FrameTransform import FrameTransform
from foxglove_schemas_flatbuffer.Log import Log
from foxglove_schemas_flatbuffer.SceneUpdate import SceneUpdate

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "schemas" / "python"))

from plunge_mcap.schema.Checkpoint import Checkpoint  # noqa: E402
from plunge_mcap.schema.ContactEvents import ContactEvents  # noqa: E402
from plunge_mcap.schema.ContactForces import ContactForces  # noqa: E402
from plunge_mcap.schema.Energy import Energy  # noqa: E402
from plunge_mcap.schema.ParticleFrame import ParticleFrame  # noqa: E402
from plunge_mcap.schema.ProjectileState import ProjectileState  # noqa: E402

# Topic -> schema name, written down here rather than read from plunge.
TOPICS = {
    "/particles/state": "plunge.ParticleFrame",
    "/contacts": "plunge.ContactEvents",
    "/projectile/state": "plunge.ProjectileState",
    "/energy": "plunge.Energy",
    "/checkpoint": "plunge.Checkpoint",
    "/particles/scene": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/log": "foxglove.Log",
}
# Channels a recording has only when asked for.
OPTIONAL_TOPICS = {
    "/contacts/forces": "plunge.ContactForces",
}

FOXGLOVE_LOG_LEVELS = {0, 1, 2, 3, 4, 5}

errors = []


def fail(message):
    errors.append(message)


def check(condition, message):
    if not condition:
        fail(message)
    return condition


def f32(x):
    """x rounded to the nearest float32, as a Python float."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def time_ns(time_s):
    return round(time_s * 1e9)


def foxglove_ns(t):
    return t.Sec() * 1_000_000_000 + t.Nsec()


def vector(table, name):
    """Every element of the vector field `name` of a generated table."""
    return [getattr(table, name)(j) for j in range(getattr(table, name + "Length")())]


def bfbs_for(schema_name):
    namespace, table = schema_name.split(".")
    return (REPO / "schemas" / "bfbs" / namespace / f"{table}.bfbs").read_bytes()


def main(path):
    # Pass 1: every record of the file, in order, with data-section and chunk CRCs.
    record_counts = Counter()
    with open(path, "rb") as f:
        for record in StreamReader(f, validate_crcs=True, emit_chunks=True).records:
            record_counts[type(record).__name__] += 1
    for kind in ("Header", "Schema", "Channel", "Chunk", "Metadata", "Attachment", "DataEnd", "Statistics", "Footer"):
        check(record_counts[kind] > 0, f"no {kind} record")
    with open(path, "rb") as f:
        streamed = [(c.topic, m.sequence, m.log_time, m.data) for _, c, m in NonSeekingReader(f, validate_crcs=True).iter_messages()]

    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        in_file_order = list(reader.iter_messages(log_time_order=False))
        in_time_order = list(reader.iter_messages())
        metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        attachments = {a.name: a for a in reader.iter_attachments()}

    # Both readers, and both orders, see the same messages.
    seeking = [(c.topic, m.sequence, m.log_time, m.data) for _, c, m in in_file_order]
    check(seeking == streamed, f"seeking reader: {len(seeking)} messages, streaming reader: {len(streamed)}, or they differ")
    check(sorted(seeking, key=lambda x: (x[0], x[1])) == sorted(
        [(c.topic, m.sequence, m.log_time, m.data) for _, c, m in in_time_order], key=lambda x: (x[0], x[1])
    ), "log-time order and file order hold different messages")
    times = [m.log_time for _, _, m in in_time_order]
    check(times == sorted(times), "iter_messages() is not in log-time order")

    # Summary: statistics agree with what was read; all eight channels with their schemas.
    if check(summary is not None and summary.statistics is not None, "no summary statistics"):
        stats = summary.statistics
        check(stats.message_count == len(in_file_order), f"statistics: {stats.message_count} messages, read {len(in_file_order)}")
        by_channel = Counter(m.channel_id for _, _, m in in_file_order)
        for channel_id, count in stats.channel_message_counts.items():
            check(by_channel[channel_id] == count, f"channel {channel_id}: statistics {count}, read {by_channel[channel_id]}")
        check(stats.metadata_count == len(metadata), "statistics metadata_count")
        check(stats.attachment_count == len(attachments), "statistics attachment_count")
        topics = {c.topic: c for c in summary.channels.values()}
        check(set(TOPICS) <= set(topics) <= set(TOPICS) | set(OPTIONAL_TOPICS), f"channels {sorted(topics)}")
        for topic, channel in topics.items():
            schema = summary.schemas.get(channel.schema_id)
            if not check(schema is not None, f"{topic}: no schema"):
                continue
            check(schema.name == {**TOPICS, **OPTIONAL_TOPICS}.get(topic), f"{topic}: schema {schema.name}")
            check(schema.encoding == "flatbuffer", f"{topic}: schema encoding {schema.encoding}")
            check(channel.message_encoding == "flatbuffer", f"{topic}: message encoding {channel.message_encoding}")
            check(schema.data == bfbs_for(schema.name), f"{topic}: schema data is not schemas/bfbs/…/{schema.name}.bfbs")

    # Metadata and the scene attachment.
    for name in ("scene", "run"):
        check(name in metadata, f"no '{name}' metadata")
    kind = metadata.get("run", {}).get("kind")
    impact = kind == "impact"
    if impact:
        check("outcome" in metadata, "an impact recording has no 'outcome' metadata")
    scene_toml = attachments.get("scene.toml")
    bed_count = None
    if check(scene_toml is not None, "no scene.toml attachment"):
        check(scene_toml.media_type == "application/toml", f"scene.toml media type {scene_toml.media_type}")
        try:
            scene = tomllib.loads(scene_toml.data.decode("utf-8"))
            bed_count = scene["bed"]["count"]
            check(str(scene.get("seed")) == metadata.get("run", {}).get("seed"), "scene.toml seed vs run metadata seed")
        except (tomllib.TOMLDecodeError, KeyError, UnicodeDecodeError) as e:
            fail(f"scene.toml: {e!r}")
    discs = None if bed_count is None else bed_count + (1 if impact else 0)

    # Every message: sequences 0, 1, … per channel; log time == publish time == payload time.
    sequences = defaultdict(int)
    counts = Counter()
    frames = {}  # log time -> ParticleFrame
    scenes = []
    checkpoints = []
    last_step = defaultdict(lambda: -1)
    for schema, channel, message in in_file_order:
        topic = channel.topic
        counts[topic] += 1
        what = f"{topic} #{message.sequence}"
        check(message.sequence == sequences[topic], f"{what}: expected sequence {sequences[topic]}")
        sequences[topic] += 1
        check(message.publish_time == message.log_time, f"{what}: publish_time != log_time")
        data = bytearray(message.data)
        try:
            payload_ns = decode(topic, data, what, frames, scenes, checkpoints, last_step, message, discs)
        except Exception as e:  # a message that does not decode
            fail(f"{what}: does not decode: {e!r}")
            continue
        if payload_ns is not None:
            check(message.log_time == payload_ns, f"{what}: log_time {message.log_time} vs payload {payload_ns}")

    # Scenes against the particle frame of the same time: one sphere per disc, where it is.
    matched = 0
    for log_time, update, what in scenes:
        frame = frames.get(log_time)
        entity = update.Entities(0)
        if frame is None:
            continue
        matched += 1
        check(entity.SpheresLength() == frame.IdLength(), f"{what}: {entity.SpheresLength()} spheres, {frame.IdLength()} discs")
        for k in range(min(entity.SpheresLength(), frame.IdLength())):
            sphere = entity.Spheres(k)
            size, position = sphere.Size(), sphere.Pose().Position()
            r = frame.RadiusM(k)
            if not check(size.X() == size.Y() == size.Z() and f32(size.X() / 2) == r, f"{what}: sphere {k} size {size.X()} vs 2·{r}"):
                break
            if not check((position.X(), position.Y()) == (frame.XM(k), frame.YM(k)), f"{what}: sphere {k} position"):
                break
    check(not scenes or matched > 0, "no /particles/scene has a /particles/state at its time")

    # Checkpoints against the particle frame of the same step (f32 rounding of the f64 state).
    for c, what in checkpoints:
        frame = frames.get(time_ns(c.TimeS()))
        if frame is not None and frame.Step() == c.Step():
            check([f32(x) for x in vector(c, "XM")] == vector(frame, "XM"), f"{what}: x_m vs /particles/state as f32")
            check([f32(x) for x in vector(c, "VyMPerS")] == vector(frame, "VyMPerS"), f"{what}: vy vs /particles/state as f32")

    for topic in ("/particles/state", "/particles/scene", "/energy", "/checkpoint", "/tf"):
        check(counts[topic] > 0, f"no {topic} message")
    if impact:
        check(counts["/projectile/state"] > 0, "no /projectile/state in an impact recording")
        if "error" not in metadata.get("outcome", {}):
            check(counts["/contacts"] > 0, "no /contacts in a completed impact recording")

    if errors:
        print(f"read_recording: {path}: {len(errors)} mismatches:", file=sys.stderr)
        for e in errors[:50]:
            print(f"  {e}", file=sys.stderr)
        return 1
    topics = ", ".join(f"{t} {counts[t]}" for t in {**TOPICS, **OPTIONAL_TOPICS} if counts[t])
    print(
        f"read_recording: {path}: OK: {kind or '?'}, {len(in_file_order)} messages ({topics}), "
        f"{discs} discs, {len(metadata)} metadata, {len(attachments)} attachments, "
        f"{sum(record_counts.values())} records"
    )
    return 0


def finite(values, what):
    bad = [v for v in values if not math.isfinite(v)]
    return check(not bad, f"{what}: non-finite values {bad[:3]}")


def increasing(topic, step, what, last_step):
    check(step > last_step[topic], f"{what}: step {step} after {last_step[topic]}")
    last_step[topic] = step


def decode(topic, data, what, frames, scenes, checkpoints, last_step, message: Message, discs):
    """Decodes one message; returns the time its payload gives (ns), if any."""
    if topic == "/particles/state":
        f = ParticleFrame.GetRootAs(data, 0)
        n = f.IdLength()
        check(discs is None or n == discs, f"{what}: {n} ids, the scene has {discs} discs")
        check(vector(f, "Id") == list(range(n)), f"{what}: ids are not 0..{n}")
        for name in ("XM", "YM", "VxMPerS", "VyMPerS", "AngleRad", "OmegaRadPerS", "RadiusM"):
            if check(getattr(f, name + "Length")() == n, f"{what}: {name} has {getattr(f, name + 'Length')()} values, {n} ids"):
                finite(vector(f, name), f"{what}: {name}")
        check(all(r > 0 for r in vector(f, "RadiusM")), f"{what}: a radius ≤ 0")
        increasing(topic, f.Step(), what, last_step)
        frames[message.log_time] = f
        return time_ns(f.TimeS())
    if topic == "/projectile/state":
        p = ProjectileState.GetRootAs(data, 0)
        fields = [p.TimeS(), p.XM(), p.YM(), p.VxMPerS(), p.VyMPerS(), p.AngleRad(), p.OmegaRadPerS(),
                  p.ForceXN(), p.ForceYN(), p.TorqueNM(), p.DepthM()]
        finite(fields, what)
        increasing(topic, p.Step(), what, last_step)
        return time_ns(p.TimeS())
    if topic == "/energy":
        e = Energy.GetRootAs(data, 0)
        finite([e.TimeS(), e.KineticJ(), e.RotationalJ(), e.GravitationalJ(), e.ElasticJ(), e.DissipatedNormalJ(),
                e.DissipatedFrictionJ(), e.BalanceErrorJ(), e.MaxOverlapRatio()], what)
        check(e.KineticJ() >= 0 and e.RotationalJ() >= 0 and e.ElasticJ() >= 0, f"{what}: a negative energy")
        check(e.DissipatedNormalJ() >= 0 and e.DissipatedFrictionJ() >= 0, f"{what}: negative dissipation")
        increasing(topic, e.Step(), what, last_step)
        return time_ns(e.TimeS())
    if topic == "/checkpoint":
        c = Checkpoint.GetRootAs(data, 0)
        n = c.XMLength()
        check(discs is None or n == discs, f"{what}: {n} bodies, the scene has {discs} discs")
        for name in ("XM", "YM", "VxMPerS", "VyMPerS", "AngleRad", "OmegaRadPerS", "RadiusM", "MassKg",
                     "ForceXN", "ForceYN", "TorqueNM"):
            if check(getattr(c, name + "Length")() == n, f"{what}: {name} has {getattr(c, name + 'Length')()} values, x_m {n}"):
                finite(vector(c, name), f"{what}: {name}")
        check(c.ProjectileIndex() in (-1, n - 1), f"{what}: projectile_index {c.ProjectileIndex()} of {n}")
        check(c.DtS() > 0, f"{what}: dt_s {c.DtS()}")
        pairs = [(c.Springs(k).First(), c.Springs(k).Second()) for k in range(c.SpringsLength())]
        check(pairs == sorted(set(pairs)), f"{what}: springs are not sorted by pair")
        check(all(c.Springs(k).SpringM() != 0 for k in range(c.SpringsLength())), f"{what}: a zero spring")
        finite([c.KineticJ(), c.RotationalJ(), c.GravitationalJ(), c.ElasticJ(), c.DissipatedNormalJ(), c.DissipatedFrictionJ()], what)
        check(c.Step() >= last_step[topic], f"{what}: step {c.Step()} before {last_step[topic]}")
        last_step[topic] = c.Step()
        checkpoints.append((c, what))
        return time_ns(c.TimeS())
    if topic == "/contacts":
        b = ContactEvents.GetRootAs(data, 0)
        check(b.EventsLength() > 0, f"{what}: no events")
        for k in range(b.EventsLength()):
            e = b.Events(k)
            check(e.Kind() in (0, 1), f"{what}: event {k} kind {e.Kind()}")
            check(e.TimeS() <= b.TimeS(), f"{what}: event {k} after its batch")
            check(e.First() < e.Second(), f"{what}: event {k} bodies {e.First()}, {e.Second()}")
            if not finite([e.TimeS(), e.PointXM(), e.PointYM(), e.NormalX(), e.NormalY(), e.OverlapM(), e.PeakNormalForceN()],
                          f"{what}: event {k}"):
                break
            check(abs(math.hypot(e.NormalX(), e.NormalY()) - 1) < 1e-9, f"{what}: event {k} normal is not a unit vector")
        increasing(topic, b.Step(), what, last_step)
        return time_ns(b.TimeS())
    if topic == "/contacts/forces":
        b = ContactForces.GetRootAs(data, 0)
        for k in range(b.ForcesLength()):
            f = b.Forces(k)
            check(f.First() < f.Second(), f"{what}: contact {k} bodies {f.First()}, {f.Second()}")
            if not finite([f.NormalX(), f.NormalY(), f.OverlapM(), f.NormalForceN(), f.TangentialForceN()], f"{what}: contact {k}"):
                break
            check(f.OverlapM() > 0, f"{what}: contact {k} overlap {f.OverlapM()} m")
            check(abs(math.hypot(f.NormalX(), f.NormalY()) - 1) < 1e-9, f"{what}: contact {k} normal is not a unit vector")
        increasing(topic, b.Step(), what, last_step)
        return time_ns(b.TimeS())
    if topic == "/particles/scene":
        u = SceneUpdate.GetRootAs(data, 0)
        if not check(u.EntitiesLength() == 1, f"{what}: {u.EntitiesLength()} entities"):
            return None
        entity = u.Entities(0)
        check(entity.FrameId() == b"world", f"{what}: frame_id {entity.FrameId()!r}")
        check(discs is None or entity.SpheresLength() == discs, f"{what}: {entity.SpheresLength()} spheres, {discs} discs")
        scenes.append((message.log_time, u, what))
        return foxglove_ns(entity.Timestamp())
    if topic == "/tf":
        t = FrameTransform.GetRootAs(data, 0)
        check((t.ParentFrameId(), t.ChildFrameId()) == (b"world", b"bed"), f"{what}: {t.ParentFrameId()!r} -> {t.ChildFrameId()!r}")
        r = t.Rotation()
        check((r.X(), r.Y(), r.Z(), r.W()) == (0, 0, 0, 1), f"{what}: not the identity")
        return foxglove_ns(t.Timestamp())
    if topic == "/log":
        log = Log.GetRootAs(data, 0)
        check(log.Level() in FOXGLOVE_LOG_LEVELS, f"{what}: level {log.Level()}")
        check(bool(log.Message()), f"{what}: empty message")
        check(log.Name() == b"plunge", f"{what}: name {log.Name()!r}")
        return foxglove_ns(log.Timestamp())
    fail(f"{what}: unknown topic")
    return None


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    try:
        status = main(sys.argv[1])
    except Exception as e:  # an unreadable file, a CRC mismatch, a missing record…
        print(f"read_recording: {sys.argv[1]}: cannot read: {e!r}", file=sys.stderr)
        status = 1
    sys.exit(status)
