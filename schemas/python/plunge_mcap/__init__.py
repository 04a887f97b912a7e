"""Read plunge recordings (MCAP with FlatBuffers messages) into numpy arrays.

`Recording(path)` opens a recording; its readers return the per-sample channels
(/projectile/state, /energy, /contacts) as dicts of 1-D arrays, the frames, contact forces and
checkpoints one dataclass at a time, and /log as a list; each takes a window of simulated time
(`start_s`, `end_s`). Metadata values come typed. Units are SI, named in the keys. The classes
generated from the schemas (schemas/fbs/plunge) are in `plunge_mcap.schema`.
"""

import importlib.metadata

from plunge_mcap.errors import DamagedFile, NoFrameAt, PlungeMcapError
from plunge_mcap.metadata import typed
from plunge_mcap.records import (
    CHECKPOINT_COLUMNS, CONTACT_EVENT_COLUMNS, CONTACT_FORCE_COLUMNS, ENERGY_FIELDS, FRAME_COLUMNS, IMPACT_MONITOR_FIELDS,
    LEDGER_FIELDS, PROJECTILE_FIELDS, Checkpoint, ContactForces, Frame, LogEntry,
)
from plunge_mcap.recording import Recording

try:
    __version__ = importlib.metadata.version("plunge-mcap")
except importlib.metadata.PackageNotFoundError:  # imported from the source tree, not installed
    __version__ = "unknown"

__all__ = [
    "Recording", "Frame", "ContactForces", "Checkpoint", "LogEntry", "typed", "PROJECTILE_FIELDS", "ENERGY_FIELDS",
    "FRAME_COLUMNS", "CONTACT_FORCE_COLUMNS", "CONTACT_EVENT_COLUMNS", "CHECKPOINT_COLUMNS", "LEDGER_FIELDS",
    "IMPACT_MONITOR_FIELDS", "PlungeMcapError", "DamagedFile", "NoFrameAt", "__version__",
]
