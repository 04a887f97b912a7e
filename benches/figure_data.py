#!/usr/bin/env python3
"""The digest of what Figures 2 and 3 draw (docs/figures.md, "data digest"): the SHA-256 of the
`groups` of a `plunge-stats --json` report (and its `experiments` under --compare), keys sorted.
A figure's pixels depend on the system's fonts, its data does not: rerun the figure's input
command and `plunge-stats … --json | benches/figure_data.py`; the same digest means the figure
would be drawn from the same numbers. Usage: plunge-stats FILES… [flags] --json | benches/figure_data.py
"""
import hashlib
import json
import sys

report = json.load(sys.stdin)
data = {"groups": report["groups"], "experiments": report.get("experiments")}
print(hashlib.sha256(json.dumps(data, sort_keys=True, separators=(",", ":")).encode()).hexdigest())
