"""`Recording`: a plunge recording read on demand, through its summary and chunk indexes."""

import contextlib
import math
import os
from typing import Dict, Iterator, List, Optional

import numpy as np
from mcap.reader import make_reader

from plunge_mcap import consistency, records
from plunge_mcap.errors import DamagedFile, NoFrameAt, PlungeMcapError
from plunge_mcap.metadata import Value, typed_records
from plunge_mcap.schema.Energy import Energy
from plunge_mcap.schema.ProjectileState import ProjectileState

_INTEGER_FIELDS = {"contact_count"}
#: Slack on a frame's time (s), as plunge-replay's (log times are rounded to 1 ns).
_TIME_TOLERANCE_S = 1e-12


@contextlib.contextmanager
def _as_damage(path):
    """The package's errors pass; any other failure of reading the file (the mcap package's,
    an I/O error, a payload that does not decode) is the package's DamagedFile, naming it."""
    try:
        yield
    except PlungeMcapError:
        raise
    except Exception as e:  # noqa: BLE001 (one hierarchy for the caller; MemoryError is one too)
        raise DamagedFile(f"{path}: {type(e).__name__}: {e}") from e


class Recording:
    """A plunge recording (MCAP). Every reader takes a window of simulated time, `start_s` to
    `end_s` (s, both included; None: unbounded), found through the chunk indexes (log times
    are simulated times × `run.viewer_time_scale`) and then exact on the payloads' times."""

    def __init__(self, path):
        #: The path as given (in messages); the file is reopened by its absolute path.
        self.path = str(path)
        self._file = os.path.abspath(self.path)
        with _as_damage(self.path):
            self._open()

    def _open(self):
        with open(self._file, "rb") as f:
            reader = make_reader(f, validate_crcs=True)
            summary = reader.get_summary()
            if summary is None:
                raise DamagedFile(f"{self.path}: no summary (an unfinished file? `plunge-slice --recover` mends it)")
            # A file plunge wrote keeps plunge's rules (plunge_mcap.consistency); another
            # writer's is read as MCAP allows.
            self._plunge = consistency.written_by_plunge(reader.get_header())
            if self._plunge:
                consistency.check_section_crcs(self.path, self._file)
            self.topics: List[str] = sorted({c.topic for c in summary.channels.values()})
            #: Every metadata record as written (text).
            self.metadata_text: Dict[str, Dict[str, str]] = {}
            for m in reader.iter_metadata():
                if self._plunge and m.name in self.metadata_text:
                    raise DamagedFile(f"{self.path}: metadata record `{m.name}` is the second of that name: the file contradicts itself")
                self.metadata_text[m.name] = dict(m.metadata)
            if self._plunge:
                for channel in summary.channels.values():
                    schema = summary.schemas.get(channel.schema_id)
                    consistency.check_channel(self.path, channel, schema.name if schema else None)
        #: Every metadata record, values typed (numbers, flags, lists; hashes and paths as text).
        self.metadata: Dict[str, Dict[str, Value]] = typed_records(self.metadata_text)
        scale = self.metadata.get("run", {}).get("viewer_time_scale", 1.0)
        #: Log time (ns) per simulated second.
        self._ns_per_s = 1e9 * (scale if isinstance(scale, (int, float)) and scale > 0 else 1.0)
        if self._plunge:
            consistency.check_outcome(self.path, self.metadata_text)
            first = lambda topic: next(iter(self._messages(topic)), None)  # noqa: E731
            consistency.check_scene_against_data(self.path, self.metadata_text, first("/projectile/state"), first("/particles/state"))

    def _messages(self, topic: str, start_s: Optional[float] = None, end_s: Optional[float] = None, reverse: bool = False):
        """Messages of `topic` whose log times can hold simulated times in the window."""
        start = None if start_s is None else max(0, math.floor(start_s * self._ns_per_s))
        end = None if end_s is None else max(0, math.ceil(end_s * self._ns_per_s) + 1)
        last_sequence: Dict[int, int] = {}
        with _as_damage(self.path), open(self._file, "rb") as f:
            messages = make_reader(f, validate_crcs=True).iter_messages(topics=[topic], start_time=start, end_time=end, log_time_order=True, reverse=reverse)
            for schema, channel, message in messages:
                if self._plunge:
                    # Sequences increase in log-time order: read backwards, each message's
                    # own checks only.
                    consistency.check_message(self.path, channel.topic, schema.name if schema else None, message, self._ns_per_s, {} if reverse else last_sequence)
                yield message

    @staticmethod
    def _inside(time_s: float, start_s: Optional[float], end_s: Optional[float]) -> bool:
        return (start_s is None or time_s >= start_s) and (end_s is None or time_s <= end_s)

    def _scalars(self, topic: str, table, fields, start_s, end_s) -> Dict[str, np.ndarray]:
        rows = []
        for message in self._messages(topic, start_s, end_s):
            t = table.GetRootAs(message.data, 0)
            row = tuple(getattr(t, records.accessor(name))() for name in fields)
            if self._inside(row[1], start_s, end_s):
                rows.append(row)
        columns = list(zip(*rows)) if rows else [() for _ in fields]
        dtype = lambda name: np.uint64 if name == "step" else np.uint32 if name in _INTEGER_FIELDS else np.float64  # noqa: E731
        return {name: np.asarray(column, dtype=dtype(name)) for name, column in zip(fields, columns)}

    def projectile(self, start_s: Optional[float] = None, end_s: Optional[float] = None) -> Dict[str, np.ndarray]:
        """/projectile/state: one array per field of PROJECTILE_FIELDS."""
        return self._scalars("/projectile/state", ProjectileState, records.PROJECTILE_FIELDS, start_s, end_s)

    def energy(self, start_s: Optional[float] = None, end_s: Optional[float] = None) -> Dict[str, np.ndarray]:
        """/energy: one array per field of ENERGY_FIELDS."""
        return self._scalars("/energy", Energy, records.ENERGY_FIELDS, start_s, end_s)

    def contacts(self, start_s: Optional[float] = None, end_s: Optional[float] = None) -> Dict[str, np.ndarray]:
        """/contacts: every contact begin and end, one array per CONTACT_EVENT_COLUMNS, in time
        order (the window applies to each event's time)."""
        # A batch is stamped with the time of its last step and holds the events since the one
        # before: the window's last events may sit in the first batch stamped after it.
        batches = []
        for message in self._messages("/contacts", start_s, None):
            stamp_s, events = records.contact_events(message)
            batches.append(events)
            if end_s is not None and stamp_s >= end_s:
                break
        events = np.concatenate(batches) if batches else np.empty(0, dtype=records.CONTACT_EVENT_DTYPE)
        keep = np.ones(len(events), dtype=bool)
        if start_s is not None:
            keep &= events["time_s"] >= start_s
        if end_s is not None:
            keep &= events["time_s"] <= end_s
        return {name: np.ascontiguousarray(events[name][keep]) for name in records.CONTACT_EVENT_COLUMNS}

    def frames(self, start_s: Optional[float] = None, end_s: Optional[float] = None) -> Iterator[records.Frame]:
        """Every /particles/state frame in the window, in time order."""
        for message in self._messages("/particles/state", start_s, end_s):
            frame = records.frame(message)
            if self._inside(frame.time_s, start_s, end_s):
                yield frame

    def frame_at(self, time_s: float, nearest: bool = False) -> records.Frame:
        """The bed at simulated time `time_s` (s), by `plunge-replay --at-s`'s rule: the frame at
        or just before it, provided the time lies inside the recording and within the
        recording's frame interval (`run.frame_interval_s`; a frame every step: `run.dt_s`; a
        sweep run's start and end frames: only their own times) of that frame. Otherwise
        `NoFrameAt`, naming the frames on either side, unless `nearest`, which takes the nearest
        frame. Reads the chunks up to the time, from the last one back, and the next frame."""
        if not math.isfinite(time_s):
            raise NoFrameAt(f"{self.path}: time {time_s} s is not finite")
        before = next((m for m in self._messages("/particles/state", None, time_s, reverse=True) if records.frame_time_s(m) <= time_s + _TIME_TOLERANCE_S), None)
        after = next((m for m in self._messages("/particles/state", time_s, None) if records.frame_time_s(m) > time_s + _TIME_TOLERANCE_S), None)
        if before is None and after is None:
            raise NoFrameAt(f"{self.path}: no /particles/state frame in the recording")
        t = records.frame_time_s
        show = lambda m: f"{t(m)!r} s (step {records.frame(m).step})"  # noqa: E731
        if nearest:
            if before is None or (after is not None and t(after) - time_s < time_s - t(before)):
                return records.frame(after)
            return records.frame(before)
        if before is None:
            raise NoFrameAt(f"{self.path}: t = {time_s!r} s is before the first /particles/state frame, at {show(after)} (nearest=True takes it)")
        if after is None:
            if time_s > t(before) + _TIME_TOLERANCE_S:
                raise NoFrameAt(f"{self.path}: t = {time_s!r} s is beyond the recording: its last /particles/state frame is at {show(before)} (nearest=True takes it)")
            return records.frame(before)
        gap = self._frame_interval_s(t(after) - t(before))
        if time_s - t(before) > gap + _TIME_TOLERANCE_S:
            raise NoFrameAt(
                f"{self.path}: no /particles/state frame within {gap!r} s (the recording's frame interval) of t = {time_s!r} s: "
                f"the frames on either side are at {show(before)} and {show(after)} (nearest=True takes the nearer)"
            )
        return records.frame(before)

    def _frame_interval_s(self, between_s: float) -> float:
        """How far after a frame a time may be and still be answered by it (s), as plunge-replay
        reads it: `run.frame_interval_s`; a frame every step (0): `run.dt_s`; no periodic frames
        (inf): 0; a file without the key: the interval between the two frames around the time."""
        run = self.metadata.get("run", {})
        interval = run.get("frame_interval_s")
        if not isinstance(interval, (int, float)) or isinstance(interval, bool):
            return between_s
        if math.isinf(interval):
            return 0.0
        if interval > 0:
            return float(interval)
        dt = run.get("dt_s")
        return float(dt) if isinstance(dt, (int, float)) and not isinstance(dt, bool) else between_s

    def contact_forces(self, start_s: Optional[float] = None, end_s: Optional[float] = None) -> Iterator[records.ContactForces]:
        """Every /contacts/forces message in the window (none unless recorded)."""
        for message in self._messages("/contacts/forces", start_s, end_s):
            forces = records.contact_forces(message)
            if self._inside(forces.time_s, start_s, end_s):
                yield forces

    def checkpoints(self, start_s: Optional[float] = None, end_s: Optional[float] = None) -> Iterator[records.Checkpoint]:
        """Every /checkpoint in the window: the exact state at its step."""
        for message in self._messages("/checkpoint", start_s, end_s):
            checkpoint = records.checkpoint(message)
            if self._inside(checkpoint.time_s, start_s, end_s):
                yield checkpoint

    def log(self, start_s: Optional[float] = None, end_s: Optional[float] = None) -> List[records.LogEntry]:
        """/log: the run's warnings and errors (foxglove.Log), in the window of their log times."""
        from foxglove_schemas_flatbuffer.Log import Log

        entries = []
        for message in self._messages("/log", start_s, end_s):
            t_s = message.log_time / self._ns_per_s
            if self._inside(t_s, start_s, end_s):
                log = Log.GetRootAs(message.data, 0)
                level = log.Level()
                entries.append(records.LogEntry(log_time_ns=message.log_time, level=records.log_level_name(level), level_number=level, message=log.Message().decode()))
        return entries

    def dataframe(self, topic: str, start_s: Optional[float] = None, end_s: Optional[float] = None):
        """A pandas DataFrame of a per-sample topic (`/projectile/state`, `/energy`, `/contacts`),
        one row per sample or event. Needs pandas (`pip install 'plunge-mcap[pandas]'`)."""
        try:
            import pandas
        except ImportError as e:
            raise ImportError("Recording.dataframe needs pandas: pip install 'plunge-mcap[pandas]'") from e
        readers = {"/projectile/state": self.projectile, "/energy": self.energy, "/contacts": self.contacts}
        if topic not in readers:
            raise ValueError(f"{topic}: not a per-sample topic (one of {', '.join(readers)})")
        return pandas.DataFrame(readers[topic](start_s, end_s))
