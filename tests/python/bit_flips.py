#!/usr/bin/env python3
"""A seeded corpus of damaged copies of a recording through the Python package: single-bit
flips at uniformly drawn bytes and cuts at drawn lengths. Each copy either reads exactly as the
intact file (every reader: projectile, energy, contacts, frames, frame_at, checkpoints, log,
metadata) or raises an error of the package's own hierarchy (PlungeMcapError): never changed
numbers without an error, never a foreign exception.

Usage: bit_flips.py RUN.mcap N_FLIPS N_CUTS SEED
"""

import os
import random
import sys
import tempfile

import numpy as np

from plunge_mcap import PlungeMcapError, Recording

run, flips, cuts, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])


def answers(path):
    rec = Recording(path)
    frames = list(rec.frames())
    out = {"metadata": rec.metadata_text, "frames": [(f.step, f.x_m.tobytes(), f.vy_m_per_s.tobytes()) for f in frames]}
    for name, arrays in [("projectile", rec.projectile()), ("energy", rec.energy()), ("contacts", rec.contacts())]:
        out[name] = {k: np.asarray(v).tobytes() for k, v in arrays.items()}
    out["frame_at"] = rec.frame_at(frames[1].time_s).x_m.tobytes()
    out["checkpoints"] = [(c.step, c.bodies["x_m"].tobytes()) for c in rec.checkpoints()]
    out["log"] = [(e.level, e.message) for e in rec.log()]
    return out


intact_bytes = open(run, "rb").read()
intact = answers(run)
rng = random.Random(seed)
folder = tempfile.mkdtemp()
damaged = os.path.join(folder, "damaged.mcap")
counts = {"refused": 0, "same": 0}
errors = []
cases = [("flip", rng.randrange(len(intact_bytes)), 1 << rng.randrange(8)) for _ in range(flips)]
cases += [("cut", rng.randrange(len(intact_bytes)), 0) for _ in range(cuts)]
for kind, at, mask in cases:
    data = bytearray(intact_bytes)
    if kind == "flip":
        data[at] ^= mask
    else:
        data = data[:at]
    with open(damaged, "wb") as f:
        f.write(data)
    try:
        got = answers(damaged)
    except PlungeMcapError:
        counts["refused"] += 1
        continue
    except Exception as e:  # noqa: BLE001 (the point: nothing outside the package's hierarchy)
        errors.append(f"{kind} at byte {at} (mask {mask:#04x}): {type(e).__name__}: {e}")
        continue
    if got != intact:
        changed = [k for k in intact if got.get(k) != intact[k]]
        errors.append(f"{kind} at byte {at} (mask {mask:#04x}): read without an error, {changed} changed")
    else:
        counts["same"] += 1
os.remove(damaged)
os.rmdir(folder)
if errors:
    print("\n".join(f"bit_flips: {e}" for e in errors[:40]), file=sys.stderr)
    print(f"bit_flips: {len(errors)} of {len(cases)} damaged copies broke the rule", file=sys.stderr)
    sys.exit(1)
print(f"bit flips: OK: {len(cases)} damaged copies ({flips} flips, {cuts} cuts): {counts['refused']} refused (PlungeMcapError), {counts['same']} read as the intact file")
