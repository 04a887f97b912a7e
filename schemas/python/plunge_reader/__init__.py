"""Read plunge recordings (MCAP with FlatBuffers messages) into numpy arrays.

`Recording(path)` opens a recording; its methods return the scalar channels
(/projectile/state, /energy) as dicts of 1-D arrays, one element per message, the
particle frames (/particles/state) one `Frame` at a time, and the contact forces
(/contacts/forces, in recordings made with `--contact-forces true`) one `ContactForces`
at a time. Units are SI, named in the keys.
Messages come in log-time order, through the file's summary and indexes (`mcap`'s seeking
reader, which checks the chunks' CRCs).
"""

from bisect import bisect_right
from dataclasses import dataclass
from typing import Dict, Iterator, List, Optional

import numpy as np
from mcap.reader import make_reader

from plunge.ContactForces import ContactForces as _ContactForcesTable
from plunge.Energy import Energy
from plunge.ParticleFrame import ParticleFrame
from plunge.ProjectileState import ProjectileState

__all__ = [
    "Recording", "Frame", "ContactForces", "PROJECTILE_FIELDS", "ENERGY_FIELDS", "FRAME_COLUMNS", "CONTACT_FORCE_COLUMNS",
]

#: Fields of plunge.ProjectileState (schemas/fbs/plunge/ProjectileState.fbs).
PROJECTILE_FIELDS = (
    "step", "time_s", "x_m", "y_m", "vx_m_per_s", "vy_m_per_s", "angle_rad", "omega_rad_per_s",
    "force_x_n", "force_y_n", "torque_n_m", "contact_count", "depth_m",
)
#: Fields of plunge.Energy (schemas/fbs/plunge/Energy.fbs).
ENERGY_FIELDS = (
    "step", "time_s", "kinetic_j", "rotational_j", "gravitational_j", "elastic_j",
    "dissipated_normal_j", "dissipated_friction_j", "balance_error_j", "max_overlap_ratio",
    "contact_count", "slept_j", "lever_arm_work_j",
)
#: Per-disc columns of plunge.ParticleFrame (schemas/fbs/plunge/ParticleFrame.fbs).
FRAME_COLUMNS = ("id", "x_m", "y_m", "vx_m_per_s", "vy_m_per_s", "angle_rad", "omega_rad_per_s", "radius_m")

#: Per-contact columns of plunge.ContactForces (schemas/fbs/plunge/ContactForces.fbs): on
#: `second` the force is normal_force_n * n + tangential_force_n * (-normal_y, normal_x), with
#: n = (normal_x, normal_y) from `first` to `second`; `second` = 2**32 - 1 - w stands for wall w.
CONTACT_FORCE_COLUMNS = ("first", "second", "normal_x", "normal_y", "overlap_m", "normal_force_n", "tangential_force_n")

#: The layout of a plunge.ContactForce struct in a FlatBuffers vector (little-endian, 48 bytes).
_CONTACT_FORCE_DTYPE = np.dtype([
    ("normal_x", "<f8"), ("normal_y", "<f8"), ("overlap_m", "<f8"), ("normal_force_n", "<f8"),
    ("tangential_force_n", "<f8"), ("first", "<u4"), ("second", "<u4"),
])

_INTEGER_FIELDS = {"step", "contact_count"}


def _accessor(field: str) -> str:
    """The generated class's method for a schema field: `vx_m_per_s` -> `VxMPerS`."""
    return "".join(part[:1].upper() + part[1:] for part in field.split("_"))


@dataclass(frozen=True)
class Frame:
    """One /particles/state message: the whole bed at one step (arrays are read-only views)."""

    step: int
    time_s: float
    log_time_ns: int
    id: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    vx_m_per_s: np.ndarray
    vy_m_per_s: np.ndarray
    angle_rad: np.ndarray
    omega_rad_per_s: np.ndarray
    radius_m: np.ndarray

    def __len__(self) -> int:
        return len(self.id)


@dataclass(frozen=True)
class ContactForces:
    """One /contacts/forces message: every touching contact at one step (CONTACT_FORCE_COLUMNS)."""

    step: int
    time_s: float
    log_time_ns: int
    first: np.ndarray
    second: np.ndarray
    normal_x: np.ndarray
    normal_y: np.ndarray
    overlap_m: np.ndarray
    normal_force_n: np.ndarray
    tangential_force_n: np.ndarray

    def __len__(self) -> int:
        return len(self.first)


class Recording:
    """A plunge recording, read on demand."""

    def __init__(self, path):
        self.path = str(path)
        with open(self.path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            if summary is None:
                raise ValueError(f"{self.path}: no summary (an unfinished file? `plunge-slice --recover` mends it)")
            self.topics: List[str] = sorted({c.topic for c in summary.channels.values()})
            self.metadata: Dict[str, Dict[str, str]] = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
        self._frame_times: Optional[List[float]] = None

    def _messages(self, topic: str):
        with open(self.path, "rb") as f:
            for _, _, message in make_reader(f).iter_messages(topics=[topic], log_time_order=True):
                yield message

    def _scalars(self, topic: str, table, fields) -> Dict[str, np.ndarray]:
        rows = []
        for message in self._messages(topic):
            t = table.GetRootAs(message.data, 0)
            rows.append(tuple(getattr(t, _accessor(name))() for name in fields))
        columns = list(zip(*rows)) if rows else [() for _ in fields]
        return {
            name: np.asarray(column, dtype=np.uint64 if name == "step" else np.uint32 if name in _INTEGER_FIELDS else np.float64)
            for name, column in zip(fields, columns)
        }

    def projectile(self) -> Dict[str, np.ndarray]:
        """/projectile/state: one array per field of PROJECTILE_FIELDS."""
        return self._scalars("/projectile/state", ProjectileState, PROJECTILE_FIELDS)

    def energy(self) -> Dict[str, np.ndarray]:
        """/energy: one array per field of ENERGY_FIELDS."""
        return self._scalars("/energy", Energy, ENERGY_FIELDS)

    def frames(self) -> Iterator[Frame]:
        """Every /particles/state frame, in log-time order."""
        for message in self._messages("/particles/state"):
            yield _frame(message)

    def contact_forces(self) -> Iterator[ContactForces]:
        """Every /contacts/forces message, in log-time order (none unless recorded)."""
        for message in self._messages("/contacts/forces"):
            yield _contact_forces(message)

    def frame_at(self, time_s: float) -> Frame:
        """The frame at or just before simulated time `time_s` (s): the payloads' exact
        simulated time, as `plunge-replay --at-s` looks it up, not the log time (which
        `--viewer-time-scale` stretches)."""
        if self._frame_times is None:
            self._frame_times = [ParticleFrame.GetRootAs(m.data, 0).TimeS() for m in self._messages("/particles/state")]
        k = bisect_right(self._frame_times, time_s) - 1
        if k < 0:
            raise ValueError(f"{self.path}: no /particles/state frame at or before {time_s} s")
        for index, message in enumerate(self._messages("/particles/state")):
            if index == k:
                return _frame(message)
        raise ValueError(f"{self.path}: frame {k} vanished while reading")


def _frame(message) -> Frame:
    t = ParticleFrame.GetRootAs(message.data, 0)

    def column(name: str, dtype) -> np.ndarray:
        values = getattr(t, _accessor(name) + "AsNumpy")()
        # The generated classes return 0 for an absent vector.
        return values if isinstance(values, np.ndarray) else np.empty(0, dtype=dtype)

    columns = {name: column(name, np.uint32 if name == "id" else np.float32) for name in FRAME_COLUMNS}
    return Frame(step=t.Step(), time_s=t.TimeS(), log_time_ns=message.log_time, **columns)


def _contact_forces(message) -> ContactForces:
    t = _ContactForcesTable.GetRootAs(message.data, 0)
    # A vector of structs is one contiguous block: read it as a structured array (the
    # generated classes offer only one struct at a time). Field 2 is at vtable slot 8.
    offset = t._tab.Offset(8)
    if offset == 0:
        records = np.empty(0, dtype=_CONTACT_FORCE_DTYPE)
    else:
        start = t._tab.Vector(offset)
        records = np.frombuffer(message.data, dtype=_CONTACT_FORCE_DTYPE, count=t._tab.VectorLen(offset), offset=start)
    return ContactForces(
        step=t.Step(), time_s=t.TimeS(), log_time_ns=message.log_time,
        **{name: records[name] for name in CONTACT_FORCE_COLUMNS},
    )
