#!/usr/bin/env python3
"""The Python block of schemas/python/README.md runs as written on a recording.

Usage: readme_examples.py README.md RUN.mcap

The README opens "run.mcap"; the block runs in a folder where that name is RUN.mcap.
"""

import os
import re
import sys
import tempfile

readme, run = sys.argv[1:3]
with open(readme) as f:
    blocks = re.findall(r"```python\n(.*?)```", f.read(), flags=re.S)
if len(blocks) != 1:
    sys.exit(f"readme_examples: {readme}: expected one python block, found {len(blocks)}")
folder = tempfile.mkdtemp()
os.symlink(os.path.abspath(run), os.path.join(folder, "run.mcap"))
os.chdir(folder)
namespace = {}
exec(compile(blocks[0], readme, "exec"), namespace)
rec = namespace["rec"]
assert isinstance(rec.metadata["scene"]["bed.count"], int), rec.metadata["scene"]["bed.count"]
assert rec.metadata["scene"]["gravity_m_per_s2"][1] < 0
assert len(namespace["c"]["time_s"]) > 0 and (namespace["c"]["time_s"] <= 2e-4).all(), "contacts in the window"
assert (namespace["e"]["time_s"] <= 2e-4).all() and len(namespace["e"]["time_s"]) > 0
print(f"README examples: OK on {run} ({len(namespace['p']['time_s'])} projectile samples)")

# What the examples claim, checked against the readers without windows.
import numpy as np  # noqa: E402

everything = rec.contacts()
inside = everything["time_s"] <= 2e-4
assert all(np.array_equal(namespace["c"][k], everything[k][inside]) for k in everything), "contacts(end_s) is the full list cut"
times = [f.time_s for f in rec.frames()]
before = max(t for t in times if t <= 2e-4)
assert rec.frame_at(2e-4).time_s == before, (rec.frame_at(2e-4).time_s, before)
assert all(f.time_s >= 1e-4 for f in rec.frames(start_s=1e-4))
entries = rec.log()
assert all(e.level in {"unknown", "debug", "info", "warning", "error", "fatal"} and isinstance(e.level_number, int) for e in entries), entries
assert any(e.level == "warning" and "overlap" in e.message for e in entries), "the run's overlap warning, by name"
checkpoints = list(rec.checkpoints())
assert len(checkpoints) >= 2 and all(cp.impact is not None for cp in checkpoints), "impact checkpoints carry their monitors"
assert checkpoints[0].step == 0 and checkpoints[0].bodies["x_m"].dtype == np.float64
print(f"readers: OK ({len(everything['time_s'])} contact events, {len(times)} frames, {len(checkpoints)} checkpoints)")
os.remove(os.path.join(folder, "run.mcap"))
os.rmdir(folder)
