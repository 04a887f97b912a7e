"""Whether a recording plunge wrote agrees with itself, read independently of the Rust reader
(format/src/mcap_file/consistency.rs states the same rules): each plunge topic's channel has its
topic's schema; a plunge message's log time is its payload's time × the time scale (as plunge's
writer rounds it); a channel's sequence numbers increase in log-time order; a metadata name
appears once; an outcome's stop reason is one of its set; an impact's scene speed is its first
projectile sample's and the bed count its first frame's. Each refusal is a `DamagedFile` naming
the record. Python's FlatBuffers has no verifier: a payload of another schema is caught by its
time, or by failing to decode."""

import math
import struct
import zlib

from plunge_mcap.errors import DamagedFile
from plunge_mcap.schema.Checkpoint import Checkpoint
from plunge_mcap.schema.ContactEvents import ContactEvents
from plunge_mcap.schema.ContactForces import ContactForces
from plunge_mcap.schema.Energy import Energy
from plunge_mcap.schema.ParticleFrame import ParticleFrame
from plunge_mcap.schema.ProjectileState import ProjectileState

#: The schema of each topic plunge records (schemas/src/lib.rs, `topics::ALL` and `OPTIONAL`).
TOPIC_SCHEMAS = {
    "/particles/state": "plunge.ParticleFrame",
    "/contacts": "plunge.ContactEvents",
    "/contacts/forces": "plunge.ContactForces",
    "/projectile/state": "plunge.ProjectileState",
    "/energy": "plunge.Energy",
    "/checkpoint": "plunge.Checkpoint",
    "/particles/scene": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/log": "foxglove.Log",
}
_TIMED = {
    "plunge.ParticleFrame": ParticleFrame, "plunge.ContactEvents": ContactEvents, "plunge.ContactForces": ContactForces,
    "plunge.ProjectileState": ProjectileState, "plunge.Energy": Energy, "plunge.Checkpoint": Checkpoint,
}
#: Stop reasons of an impact (format/src/descent.rs) and of a bed preparation.
IMPACT_STOP_REASONS = {"arrested", "not_arrested", "bottomed_out", "interrupted", "at_rest", "rebounded"}
PREPARATION_STOP_REASONS = {"settled", "interrupted"}


def written_by_plunge(header) -> bool:
    return header is not None and header.library.startswith("plunge ")


def check_channel(path, channel, schema_name):
    expected = TOPIC_SCHEMAS.get(channel.topic)
    if expected is not None and schema_name != expected:
        raise DamagedFile(f"{path}: channel {channel.id} ({channel.topic}) has schema {schema_name or 'none'}, not its topic's {expected}: the file contradicts itself")


def payload_time_s(path, schema_name, message):
    table = _TIMED.get(schema_name)
    if table is None:
        return None
    try:
        return table.GetRootAs(message.data, 0).TimeS()
    except Exception as e:  # a payload of another schema: any decoding failure
        raise DamagedFile(f"{path}: message {message.sequence} (log time {message.log_time} ns): its payload is no {schema_name}: {e}") from None


def check_message(path, topic, schema_name, message, ns_per_s, last_sequence):
    """Refuses a message whose log time is not its payload's time × the time scale, or whose
    sequence does not exceed the last of its channel (`last_sequence`, a dict, updated)."""
    t = payload_time_s(path, schema_name, message)
    if t is not None:
        expected = t * ns_per_s
        if not (math.isfinite(expected) and expected >= 0 and math.floor(expected + 0.5) == message.log_time):
            raise DamagedFile(
                f"{path}: message {message.sequence} on {topic} (log time {message.log_time} ns): its payload's time {t!r} s "
                f"× the time scale is {expected!r} ns, not its log time: the file contradicts itself"
            )
    last = last_sequence.get(message.channel_id)
    if last is not None and message.sequence <= last:
        raise DamagedFile(
            f"{path}: message {message.sequence} on {topic} (log time {message.log_time} ns) comes after message {last} of its "
            "channel: a duplicated or overlapping run of messages, the file contradicts itself"
        )
    last_sequence[message.channel_id] = message.sequence


def check_outcome(path, metadata_text):
    kind = metadata_text.get("run", {}).get("kind")
    reason = metadata_text.get("outcome", {}).get("stop_reason")
    if reason is None:
        return
    known = {"prepare": PREPARATION_STOP_REASONS, "impact": IMPACT_STOP_REASONS}.get(kind, PREPARATION_STOP_REASONS | IMPACT_STOP_REASONS)
    if reason not in known:
        raise DamagedFile(f"{path}: metadata outcome.stop_reason = {reason!r} is no stop reason of a {kind or 'plunge'} recording: the file contradicts itself")


def check_scene_against_data(path, metadata_text, first_projectile, first_frame):
    """The scene's impact speed against the first projectile sample (at step 0), its bed count
    against the first frame's disc count (with the projectile of an impact)."""
    scene = metadata_text.get("scene", {})
    kind = metadata_text.get("run", {}).get("kind")
    if kind == "impact" and first_projectile is not None and "projectile.impact_speed_m_per_s" in scene:
        speed = float(scene["projectile.impact_speed_m_per_s"])
        state = ProjectileState.GetRootAs(first_projectile.data, 0)
        launched = math.hypot(state.VxMPerS(), state.VyMPerS())
        if state.Step() == 0 and abs(launched - speed) > 1e-12 * speed:
            raise DamagedFile(
                f"{path}: metadata scene.projectile.impact_speed_m_per_s = {speed} m/s, but the first /projectile/state sample "
                f"(step 0, message {first_projectile.sequence}) moves at {launched!r} m/s: the file contradicts itself"
            )
    if first_frame is not None and "bed.count" in scene:
        discs = ParticleFrame.GetRootAs(first_frame.data, 0).XMLength()
        expected = int(float(scene["bed.count"])) + (1 if kind == "impact" else 0)
        if discs != expected:
            raise DamagedFile(
                f"{path}: metadata scene.bed.count = {scene['bed.count']}, but the first /particles/state frame "
                f"(message {first_frame.sequence}) holds {discs} discs: the file contradicts itself"
            )


def check_section_crcs(path, file_name):
    """The data-section and summary-section CRCs of a finished file (MCAP specification: the
    data-end record, 13 bytes, ends the data section just before the summary; the footer, 29
    bytes, and the magic end the file), so one flipped byte anywhere is refused before a value
    is read. A CRC of 0 is damage in a file plunge wrote (it always computes them)."""
    with open(file_name, "rb") as f:
        data = f.read()
    if len(data) < 8 + 29 + 8 or data[-37] != 0x02:
        raise DamagedFile(f"{path}: no footer record at its end: not a finished recording")
    summary_start, _, summary_crc = struct.unpack_from("<QQI", data, len(data) - 8 - 20)
    data_end = (summary_start if summary_start else len(data) - 37) - 13
    if data_end < 8 or data[data_end] != 0x0F:
        raise DamagedFile(f"{path}: no data-end record at byte {data_end}: the file is damaged")
    (data_crc,) = struct.unpack_from("<I", data, data_end + 9)
    sections = [("data section", 0, data_end, data_crc)]
    if summary_start:
        sections.append(("summary section", summary_start, len(data) - 8 - 4, summary_crc))
    view = memoryview(data)  # sections without a copy of each
    for name, start, end, stored in sections:
        computed = zlib.crc32(view[start:end])
        if stored != computed:
            raise DamagedFile(f"{path}: {name} (bytes {start}–{end}) fails its CRC (stored {stored:08X}, computed {computed:08X}): the file is damaged")
