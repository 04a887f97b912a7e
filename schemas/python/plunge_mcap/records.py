"""What the readers return: one dataclass per recorded message kind, numpy arrays inside
(read-only views of the message where the schema allows), SI units in every name."""

from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np

from plunge_mcap.schema.Checkpoint import Checkpoint as _CheckpointTable
from plunge_mcap.schema.ContactEvents import ContactEvents as _ContactEventsTable
from plunge_mcap.schema.ContactForces import ContactForces as _ContactForcesTable
from plunge_mcap.schema.ParticleFrame import ParticleFrame as _ParticleFrameTable

#: Fields of plunge.ProjectileState (schemas/fbs/plunge/ProjectileState.fbs).
PROJECTILE_FIELDS = (
    "step", "time_s", "x_m", "y_m", "vx_m_per_s", "vy_m_per_s", "angle_rad", "omega_rad_per_s",
    "force_x_n", "force_y_n", "torque_n_m", "contact_count", "depth_m",
)
#: Fields of plunge.Energy (schemas/fbs/plunge/Energy.fbs); the booked works and the half kick
#: are NaN in recordings made before them.
ENERGY_FIELDS = (
    "step", "time_s", "kinetic_j", "rotational_j", "gravitational_j", "elastic_j",
    "dissipated_normal_j", "dissipated_friction_j", "balance_error_j", "max_overlap_ratio",
    "contact_count", "slept_j", "lever_arm_work_j", "contact_work_j", "gravity_work_j", "half_kick_j",
)
#: Per-disc columns of plunge.ParticleFrame (schemas/fbs/plunge/ParticleFrame.fbs).
FRAME_COLUMNS = ("id", "x_m", "y_m", "vx_m_per_s", "vy_m_per_s", "angle_rad", "omega_rad_per_s", "radius_m")
#: Per-contact columns of plunge.ContactForces (schemas/fbs/plunge/ContactForces.fbs): on
#: `second` the force is normal_force_n * n + tangential_force_n * (-normal_y, normal_x), with
#: n = (normal_x, normal_y) from `first` to `second`; `second` = 2**32 - 1 - w stands for wall w.
CONTACT_FORCE_COLUMNS = ("first", "second", "normal_x", "normal_y", "overlap_m", "normal_force_n", "tangential_force_n")
#: Per-event columns of plunge.ContactEvents (schemas/fbs/plunge/ContactEvents.fbs): `kind` 0 a
#: contact began, 1 it ended; `peak_normal_force_n` the force at a begin, the contact's largest
#: at an end; walls as in CONTACT_FORCE_COLUMNS.
CONTACT_EVENT_COLUMNS = (
    "time_s", "kind", "first", "second", "point_x_m", "point_y_m", "normal_x", "normal_y", "overlap_m", "peak_normal_force_n",
)
#: Per-body columns of plunge.Checkpoint (f64, exact).
CHECKPOINT_COLUMNS = (
    "x_m", "y_m", "vx_m_per_s", "vy_m_per_s", "angle_rad", "omega_rad_per_s", "radius_m", "mass_kg",
    "force_x_n", "force_y_n", "torque_n_m",
)
#: The ledger of plunge.Checkpoint (J; the booked works and the half kick None in checkpoints
#: written before them).
LEDGER_FIELDS = (
    "kinetic_j", "rotational_j", "gravitational_j", "elastic_j", "dissipated_normal_j", "dissipated_friction_j",
    "slept_j", "lever_arm_work_j", "contact_work_j", "gravity_work_j", "half_kick_j",
)
#: The impact monitors a checkpoint of an impact carries (schemas/fbs/plunge/Checkpoint.fbs).
IMPACT_MONITOR_FIELDS = (
    "first_contact_s", "arrest_since_s", "descent_over", "max_depth_m", "time_of_max_depth_s",
    "peak_deceleration_m_per_s2", "max_overlap_ratio", "launch_total_energy_j", "asleep_disc_steps",
    "rest_since_s", "first_descent_max_depth_m", "time_of_first_descent_max_depth_s",
)

# Layouts of FlatBuffers structs in a vector (little-endian), read as structured arrays: the
# generated classes offer one struct at a time.
_CONTACT_FORCE = np.dtype([
    ("normal_x", "<f8"), ("normal_y", "<f8"), ("overlap_m", "<f8"), ("normal_force_n", "<f8"),
    ("tangential_force_n", "<f8"), ("first", "<u4"), ("second", "<u4"),
])
CONTACT_EVENT_DTYPE = np.dtype({
    "names": ["time_s", "point_x_m", "point_y_m", "normal_x", "normal_y", "overlap_m", "peak_normal_force_n", "first", "second", "kind"],
    "formats": ["<f8"] * 7 + ["<u4", "<u4", "u1"],
    "offsets": [0, 8, 16, 24, 32, 40, 48, 56, 60, 64],
    "itemsize": 72,
})
_PAIR_VALUE = np.dtype([("first", "<u4"), ("second", "<u4"), ("value", "<f8")])


def accessor(field: str) -> str:
    """The generated class's method for a schema field: `vx_m_per_s` -> `VxMPerS`."""
    return "".join(part[:1].upper() + part[1:] for part in field.split("_"))


def _struct_vector(table, data: bytes, field_id: int, dtype) -> np.ndarray:
    """The vector of structs in field `field_id` of `table` (empty when absent)."""
    offset = table._tab.Offset(4 + 2 * field_id)
    if offset == 0:
        return np.empty(0, dtype=dtype)
    return np.frombuffer(data, dtype=dtype, count=table._tab.VectorLen(offset), offset=table._tab.Vector(offset))


def _column(table, name: str, dtype) -> np.ndarray:
    values = getattr(table, accessor(name) + "AsNumpy")()
    # The generated classes return 0 for an absent vector.
    return values if isinstance(values, np.ndarray) else np.empty(0, dtype=dtype)


@dataclass(frozen=True)
class Frame:
    """One /particles/state message: the whole bed at one step (f32 columns, FRAME_COLUMNS)."""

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


@dataclass(frozen=True)
class Checkpoint:
    """One /checkpoint message: the exact state at one step (f64), enough to restart it.

    `bodies` holds CHECKPOINT_COLUMNS (the projectile, if any, at `projectile_index`),
    `springs` and `open_contacts` are structured arrays (first, second, value: the tangential
    spring in m, the peak normal force in N), `ledger` LEDGER_FIELDS, `impact` the impact's
    monitors (IMPACT_MONITOR_FIELDS; None outside impacts and in older recordings).
    """

    step: int
    time_s: float
    dt_s: float
    log_time_ns: int
    projectile_index: Optional[int]
    bodies: Dict[str, np.ndarray]
    springs: np.ndarray
    open_contacts: np.ndarray
    asleep: Optional[np.ndarray]
    calm_steps: Optional[np.ndarray]
    ledger: Dict[str, float]
    impact: Optional[Dict[str, object]]


@dataclass(frozen=True)
class LogEntry:
    """One /log message (foxglove.Log): its log time, level by name (`debug`, `info`,
    `warning`, `error`, `fatal`; `unknown`) and as foxglove.LogLevel's number, and its text."""

    log_time_ns: int
    level: str
    level_number: int
    message: str


def log_level_name(number: int) -> str:
    """foxglove.LogLevel's name of `number`, lower case (`unknown` for a number outside it)."""
    from foxglove_schemas_flatbuffer.LogLevel import LogLevel

    names = {v: k.lower() for k, v in vars(LogLevel).items() if not k.startswith("_") and isinstance(v, int)}
    return names.get(number, "unknown")


def frame(message) -> Frame:
    t = _ParticleFrameTable.GetRootAs(message.data, 0)
    columns = {name: _column(t, name, np.uint32 if name == "id" else np.float32) for name in FRAME_COLUMNS}
    return Frame(step=t.Step(), time_s=t.TimeS(), log_time_ns=message.log_time, **columns)


def frame_time_s(message) -> float:
    return _ParticleFrameTable.GetRootAs(message.data, 0).TimeS()


def contact_forces(message) -> ContactForces:
    t = _ContactForcesTable.GetRootAs(message.data, 0)
    records = _struct_vector(t, message.data, 2, _CONTACT_FORCE)
    return ContactForces(step=t.Step(), time_s=t.TimeS(), log_time_ns=message.log_time, **{name: records[name] for name in CONTACT_FORCE_COLUMNS})


def contact_events(message):
    """The time stamp (s) of one /contacts message and its events, a structured array of
    CONTACT_EVENT_COLUMNS."""
    t = _ContactEventsTable.GetRootAs(message.data, 0)
    return t.TimeS(), _struct_vector(t, message.data, 2, CONTACT_EVENT_DTYPE)


def checkpoint(message) -> Checkpoint:
    t = _CheckpointTable.GetRootAs(message.data, 0)
    optional = lambda v: v if isinstance(v, np.ndarray) else None  # noqa: E731
    m = t.Impact()
    impact = None if m is None else {name: getattr(m, accessor(name))() for name in IMPACT_MONITOR_FIELDS}
    return Checkpoint(
        step=t.Step(), time_s=t.TimeS(), dt_s=t.DtS(), log_time_ns=message.log_time,
        projectile_index=None if t.ProjectileIndex() < 0 else t.ProjectileIndex(),
        bodies={name: _column(t, name, np.float64) for name in CHECKPOINT_COLUMNS},
        springs=_struct_vector(t, message.data, 15, _PAIR_VALUE),
        open_contacts=_struct_vector(t, message.data, 27, _PAIR_VALUE),
        asleep=optional(t.AsleepAsNumpy()), calm_steps=optional(t.CalmStepsAsNumpy()),
        ledger={name: getattr(t, accessor(name))() for name in LEDGER_FIELDS},
        impact=impact,
    )
