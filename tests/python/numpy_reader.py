#!/usr/bin/env python3
"""The installed Python package (`pip install ./schemas/python`) reads a recording into numpy
arrays holding exactly what plunge-replay decodes from it.

Usage: numpy_reader.py RUN.mcap PROJECTILE.csv ENERGY.csv BED_AT_T.csv T_S

The CSVs come from `plunge-replay RUN.mcap -y /projectile/state --format csv`, `-y /energy
--format csv` and `--at-s T_S` (numbers in shortest round-trip form: f64 for the scalar
channels, f32 for the frame's columns). Exits 1 naming every mismatch.
"""

import csv
import sys

import numpy as np

from plunge_mcap import ENERGY_FIELDS, FRAME_COLUMNS, PROJECTILE_FIELDS, Recording

errors = []


def table(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return rows


def compare(what, arrays, rows, fields, parse):
    if len(rows) == 0 or len(arrays[fields[0]]) != len(rows):
        errors.append(f"{what}: {len(arrays[fields[0]])} messages read, {len(rows)} in the CSV")
        return
    for name in fields:
        expected = np.asarray([parse(name, r[name]) for r in rows], dtype=arrays[name].dtype)
        if not np.array_equal(arrays[name], expected):
            k = int(np.flatnonzero(arrays[name] != expected)[0])
            errors.append(f"{what}.{name}[{k}]: {arrays[name][k]!r} read, {expected[k]!r} in the CSV")


def scalar(name, text):
    return int(text) if name in ("step", "contact_count") else float(text)


run, projectile_csv, energy_csv, bed_csv, at_s = sys.argv[1:6]
rec = Recording(run)
compare("/projectile/state", rec.projectile(), table(projectile_csv), PROJECTILE_FIELDS, scalar)
compare("/energy", rec.energy(), table(energy_csv), ENERGY_FIELDS, scalar)
frame = rec.frame_at(float(at_s))
columns = {name: getattr(frame, name) for name in FRAME_COLUMNS}
compare(f"frame at {at_s} s", columns, table(bed_csv), FRAME_COLUMNS, lambda n, t: int(t) if n == "id" else np.float32(t))
frames = list(rec.frames())
if not frames or any(len(f) != len(frame) for f in frames) or any(a.log_time_ns >= b.log_time_ns for a, b in zip(frames, frames[1:])):
    errors.append(f"frames: {len(frames)} read, not all of {len(frame)} discs in increasing log time")
if "scene" not in rec.metadata or "/particles/state" not in rec.topics:
    errors.append(f"metadata {sorted(rec.metadata)} / topics {rec.topics}")

if errors:
    print("\n".join(f"numpy_reader: {run}: {e}" for e in errors), file=sys.stderr)
    sys.exit(1)
print(f"numpy reader: OK: {len(rec.projectile()['time_s'])} projectile samples, {len(frames)} frames of {len(frame)} discs, equal to plunge-replay's")
