#!/usr/bin/env python3
"""The stop rule `rest` on ladder runs recorded with the first-descent rule off (docs/stiff-limit.md).

For every combination folder of the given sweep folders (NAME=DIR), judges the runs with
`plunge-stats --stop-rule rest` and reads them as recorded (the first-descent rule off: the
maximum over the whole recording, to the cap). Prints, per preparation, rung and speed, how
the rule ends the runs (rebounded / at rest / still moving at the cap) and, for every run the
rule ends with a final verdict, by how much the whole recording's maximum exceeds the rule's:
the evidence that the rule's maximum no longer changes after it stops.

    benches/stop_rule_check.py --tools target/release pour=stiff-pour spread=stiff-spread
"""

import argparse
import collections
import json
import pathlib
import subprocess
import sys


def stats(tools, files, *flags):
    out = subprocess.run([str(tools / "plunge-stats"), "--json", *flags, *map(str, files)], capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit(f"plunge-stats {' '.join(flags)}: {out.stderr.strip()}")
    return {r["file"]: r for r in json.loads(out.stdout)["runs"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tools", type=pathlib.Path, default=pathlib.Path("target/release"), help="folder of plunge-stats")
    ap.add_argument("--rest-speed-m-per-s", type=float, help="the rule's rest speed (m/s; default the recordings')")
    ap.add_argument("sweeps", nargs="+", help="NAME=DIR: a sweep folder with one folder per contact.stiffness_factor")
    args = ap.parse_args()
    flags = ["--stop-rule", "rest"]
    if args.rest_speed_m_per_s:
        flags += ["--rest-speed-m-per-s", str(args.rest_speed_m_per_s)]
    print("| preparation | f | v₀ (m/s) | runs | rebounded | at rest | moving at the cap | largest later excess of the maximum (mm) |")
    print("|---|---|---|---|---|---|---|---|")
    totals = collections.Counter()
    for spec in args.sweeps:
        name, folder = spec.split("=", 1)
        for combination in sorted(pathlib.Path(folder).glob("contact.stiffness_factor=*"), key=lambda p: float(p.name.split("=")[1])):
            files = sorted((combination / "runs").glob("*.mcap"))
            if not files:
                continue
            judged, whole = stats(args.tools, files, *flags), stats(args.tools, files)
            by_speed = collections.defaultdict(list)
            for f, r in judged.items():
                by_speed[r["impact_speed_m_per_s"]].append((r, whole[f]))
            for v, runs in sorted(by_speed.items()):
                reasons = collections.Counter(r["stop_reason"] for r, _ in runs)
                final = [(r, w) for r, w in runs if r["stop_reason"] in ("rebounded", "at_rest")]
                excess = max((w["max_depth_m"] - r["max_depth_m"] for r, w in final), default=None)
                totals["final"] += len(final)
                totals["deeper later"] += sum(1 for r, w in final if w["max_depth_m"] - r["max_depth_m"] > 1e-6)
                shown = "—" if excess is None else f"{excess * 1e3:.4f}"
                print(f"| {name} | {combination.name.split('=')[1]} | {v:g} | {len(runs)} | {reasons['rebounded']} | {reasons['at_rest']} | {reasons['not_arrested']} | {shown} |")
    print(f"\n{totals['deeper later']} of {totals['final']} runs with a final verdict went > 1 µm deeper after it.")


if __name__ == "__main__":
    main()
