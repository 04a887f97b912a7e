#!/usr/bin/env python3
"""Interleaved wall-clock timing of shell commands, for ratios on a machine that drifts.

    benches/interleave.py PAIRS -- CMD_A ";;" CMD_B [";;" CMD_C ...]

Runs A, B, (C, ...) in turn PAIRS times (output discarded, a failing command stops it), then
prints each command's median and min–max wall time, and for two commands the per-round
ratio B/A (median, min–max): the only kind of speed figure that means anything here.
"""
import statistics
import subprocess
import sys
import time


def main() -> None:
    if len(sys.argv) < 4 or sys.argv[2] != "--":
        sys.exit(__doc__)
    rounds = int(sys.argv[1])
    commands = [c.strip() for c in " ".join(sys.argv[3:]).split(";;")]
    times = [[] for _ in commands]
    for _ in range(rounds):
        for k, command in enumerate(commands):
            start = time.perf_counter()
            subprocess.run(command, shell=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
            times[k].append(time.perf_counter() - start)
    for command, t in zip(commands, times):
        print(f"{statistics.median(t) * 1e3:9.1f} ms  ({min(t) * 1e3:.1f}–{max(t) * 1e3:.1f})  {command}")
    if len(commands) == 2:
        ratios = [b / a for a, b in zip(*times)]
        print(f"ratio second/first: median {statistics.median(ratios):.2f} ({min(ratios):.2f}–{max(ratios):.2f}), {rounds} rounds")


if __name__ == "__main__":
    main()
