#!/usr/bin/env python3
"""The digest of what a figure draws (docs/figures.md, "data digest"): the SHA-256, keys sorted,
of the `groups` of a `plunge-stats --json` report (and its `experiments` under --compare), or
of the `rows` of a `plunge accuracy` accuracy.json without their wall times (the accuracy
figure's errors; its wall-time axis is a measurement and differs from run to run).
A figure's pixels depend on the system's fonts, its data does not: rerun the figure's input
command and `plunge-stats … --json | benches/figure_data.py`; the same digest means the figure
would be drawn from the same numbers. Usage: plunge-stats FILES… [flags] --json | benches/figure_data.py, or benches/figure_data.py < ACC/accuracy.json
"""
import hashlib
import json
import sys

report = json.load(sys.stdin)
if "rows" in report:
    wall_times = ("mean_wall_time_s", "speed_up")
    data = [{k: v for k, v in row.items() if k not in wall_times} for row in report["rows"]]
else:
    data = {"groups": report["groups"], "experiments": report.get("experiments")}
print(hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":")).encode()).hexdigest())
