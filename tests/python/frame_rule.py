#!/usr/bin/env python3
"""`Recording.frame_at` answers by plunge-replay --at-s's rule: for each time, both answer with
the same frame (its step) or both refuse (NoFrameAt, exit 1); with nearest=True / --nearest
both take the same frame.

Usage: frame_rule.py PLUNGE_REPLAY RUN.mcap [RUN.mcap …]
"""

import subprocess
import sys

from plunge_mcap import NoFrameAt, PlungeMcapError, Recording

replay, runs = sys.argv[1], sys.argv[2:]
errors = []
checked = refused = 0
for run in runs:
    rec = Recording(run)
    times = [f.time_s for f in rec.frames()]
    end = times[-1]
    probes = sorted({-1e-4, 0.0, 0.3 * end, 0.5 * (times[0] + times[1]) if len(times) > 1 else 0.0, end, end * 1.2, end + 1.0})
    for t in probes:
        for nearest in (False, True):
            args = [replay, run, "--at-s", repr(t)] + (["--nearest"] if nearest else [])
            done = subprocess.run(args, capture_output=True, text=True)
            try:
                frame = rec.frame_at(t, nearest=nearest)
                answer = frame.step
            except NoFrameAt as e:
                assert isinstance(e, PlungeMcapError) and isinstance(e, LookupError)
                answer = None
            if done.returncode not in (0, 1):
                errors.append(f"{run} t={t} nearest={nearest}: plunge-replay exit {done.returncode}: {done.stderr}")
                continue
            replay_step = None
            if done.returncode == 0:
                # plunge-replay names the frame on stderr: "… frame at t = … s (step N, sequence …".
                replay_step = int(done.stderr.rsplit("(step ", 1)[1].split(",")[0])
            if answer != replay_step:
                errors.append(f"{run} t={t} nearest={nearest}: frame_at answers {answer}, plunge-replay {replay_step} ({done.stderr.strip()})")
            checked += 1
            refused += answer is None
if errors:
    print("\n".join(f"frame_rule: {e}" for e in errors), file=sys.stderr)
    sys.exit(1)
assert 0 < refused < checked, (refused, checked)
print(f"frame rule: OK: {checked} times, {refused} refused by both, the same frame otherwise")
