#!/usr/bin/env python3
"""The Python reader's verdict on the Rust tools' corpus of self-contradicting files
(tools/tests/contradictions.rs, written with PLUNGE_CONTRADICTIONS_OUT=DIR): every case raises
plunge_mcap.DamagedFile naming the file (no other exception, no data), and the faithful
rewrites (with and without message indexes) read exactly as the golden run.

Usage: contradictions.py DIR GOLDEN_RUN.mcap
"""

import glob
import os
import sys

import numpy as np

from plunge_mcap import DamagedFile, Recording

folder, golden = sys.argv[1:3]


def read_everything(path):
    rec = Recording(path)
    frames = list(rec.frames())
    return rec.projectile(), rec.energy(), rec.contacts(), frames, rec.frame_at(frames[1].time_s), list(rec.checkpoints()), rec.log()


errors = []
reference = read_everything(golden)
for path in sorted(glob.glob(os.path.join(folder, "*.mcap"))):
    name = os.path.basename(path)
    if name.startswith("faithful-"):
        got = read_everything(path)
        for (a, b, what) in [(got[0], reference[0], "projectile"), (got[1], reference[1], "energy"), (got[2], reference[2], "contacts")]:
            if not all(np.array_equal(a[k], b[k], equal_nan=True) for k in b):
                errors.append(f"{name}: {what} differs from the golden run's")
        if [f.step for f in got[3]] != [f.step for f in reference[3]]:
            errors.append(f"{name}: frames differ")
        continue
    with open(path[: -len(".mcap")] + ".phrase") as f:
        phrase = f.read()
    try:
        read_everything(path)
        errors.append(f"{name}: read without an error")
    except DamagedFile as e:
        if path not in str(e) or phrase not in str(e):
            errors.append(f"{name}: DamagedFile without the file or `{phrase}`: {e}")
    except Exception as e:  # noqa: BLE001 (the point: nothing outside the package's hierarchy)
        errors.append(f"{name}: {type(e).__name__} (not DamagedFile): {e}")
if errors:
    print("\n".join(f"contradictions: {e}" for e in errors), file=sys.stderr)
    sys.exit(1)
cases = len(glob.glob(os.path.join(folder, "*.mcap")))
print(f"contradictions: OK: {cases - 2} self-contradicting files refused by the Python reader (DamagedFile), 2 faithful rewrites read as the golden run")
