#!/usr/bin/env python3
"""The Python package's /contacts/forces reader against plunge-replay, and the forces
against the projectile's recorded contact force.

Usage: contact_forces.py RUN.mcap FORCES.csv

RUN.mcap is an impact recorded with `--contact-forces true` and a sample at every frame step;
FORCES.csv is `plunge-replay RUN.mcap -y '^/contacts/forces$' --format csv`. Checks that the
reader's arrays equal the CSV's rows, and that at every frame the forces on the projectile
(from its contacts' normals and components) add up to /projectile/state's force_x_n,
force_y_n at that step (to 1e-9 of the largest contact force). Exits 1 naming every mismatch.
"""

import csv
import sys

import numpy as np

from plunge_mcap import CONTACT_FORCE_COLUMNS, Recording

errors = []
run, forces_csv = sys.argv[1:3]
rec = Recording(run)
frames = list(rec.contact_forces())
with open(forces_csv, newline="") as f:
    rows = list(csv.DictReader(f))

read = {name: np.concatenate([getattr(m, name) for m in frames]) if frames else np.empty(0) for name in CONTACT_FORCE_COLUMNS}
if len(rows) == 0 or len(rows) != len(read["first"]):
    errors.append(f"{len(read['first'])} contacts read, {len(rows)} rows in the CSV")
else:
    for name in CONTACT_FORCE_COLUMNS:
        expected = np.asarray([int(r[name]) if name in ("first", "second") else float(r[name]) for r in rows], dtype=read[name].dtype)
        if not np.array_equal(read[name], expected):
            k = int(np.flatnonzero(read[name] != expected)[0])
            errors.append(f"{name}[{k}]: {read[name][k]!r} read, {expected[k]!r} in the CSV")

projectile = rec.projectile()
index = {int(s): k for k, s in enumerate(projectile["step"])}
# The projectile is the last disc of a frame (plunge numbers the bed first).
p = len(next(rec.frames())) - 1
checked = 0
for m in frames:
    k = index.get(m.step)
    if k is None:
        errors.append(f"/contacts/forces at step {m.step}: no /projectile/state sample at that step")
        continue
    fx = m.normal_force_n * m.normal_x - m.tangential_force_n * m.normal_y
    fy = m.normal_force_n * m.normal_y + m.tangential_force_n * m.normal_x
    on_second, on_first = m.second == p, m.first == p
    total = np.array([fx[on_second].sum() - fx[on_first].sum(), fy[on_second].sum() - fy[on_first].sum()])
    recorded = np.array([projectile["force_x_n"][k], projectile["force_y_n"][k]])
    scale = max(1e-300, float(np.abs(m.normal_force_n).max(initial=0.0)))
    if np.abs(total - recorded).max() > 1e-9 * scale:
        errors.append(f"step {m.step}: forces on the projectile add up to {total}, /projectile/state has {recorded}")
    checked += int(on_second.any() or on_first.any())
if checked == 0:
    errors.append("the projectile touched nothing at any frame step: nothing was checked")

if errors:
    print("\n".join(f"contact_forces: {run}: {e}" for e in errors), file=sys.stderr)
    sys.exit(1)
print(f"contact forces: OK: {len(frames)} frames, {len(rows)} contacts equal to plunge-replay's; "
      f"the projectile's contact force adds up at {checked} frames")
