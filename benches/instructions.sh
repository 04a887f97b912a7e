#!/usr/bin/env bash
# Instructions a step and a candidate pair of the reference impact, counted exactly by
# valgrind's callgrind (no hardware counters are needed, and the count does not drift with
# the machine's load as times do).
#   benches/instructions.sh [STEPS] [RECORDING]
# Prepares the paper preset's bed (seed 1), runs `plunge bench` under callgrind for STEPS
# (default 1000) and for twice as many steps with recording RECORDING (default off), and
# prints, for the STEPS between the two — the setup (bed, launch, first rebuild) cancels —
# the instructions a step of each part of the step, by function, and a candidate pair or a
# disc. Valgrind counts each byte of a `rep stosb` (`memset`) as an instruction: that line is
# shown apart and left out of the total. Needs valgrind:
#   apt-get install -y --no-install-recommends valgrind
set -euo pipefail
steps=${1:-1000} recording=${2:-off}
source "$(dirname "$0")/reference_bed.sh" bed.mcap
for s in "$steps" $((2 * steps)); do
    valgrind --tool=callgrind --callgrind-out-file="$work/callgrind-$s.out" \
        "$plunge" bench --bed "$bed" --steps "$s" --recording "$recording" >"$work/bench-$s.txt" 2>/dev/null
    callgrind_annotate --threshold=100 --auto=no "$work/callgrind-$s.out" >"$work/annotate-$s.txt"
done
python3 - "$work" "$steps" "$recording" <<'EOF'
import re
import sys

work, steps, recording = sys.argv[1], int(sys.argv[2]), sys.argv[3]
# (part of a step, substrings of the functions it is summed over, counted a what)
parts = [
    ("pass A of the AVX2 kernel", ["kernel::simd::compute"], "candidate pair"),
    ("pass B (canonical-order sums)", ["kernel::simd::near_pairs"], "candidate pair"),
    ("half-kicks and drift", ["bridge_producer_consumer"], "disc"),
    ("neighbour rebuilds", ["neighbours::", "BedBlocks::index"], None),
    ("projectile and wall contacts", ["forces::evaluate"], None),
]
MEMSET = "memset"


def counts(s):
    """Instructions by function of the run of s steps, and its program total."""
    by_function, total = {}, None
    for line in open(f"{work}/annotate-{s}.txt"):
        m = re.match(r"\s*([\d,]+) \(\s*[\d.]+%\)\s+(.*)$", line)
        if not m:
            continue
        n = int(m.group(1).replace(",", ""))
        if "PROGRAM TOTALS" in m.group(2):
            total = n
        else:
            name = m.group(2).rsplit(" [", 1)[0]
            by_function[name] = by_function.get(name, 0) + n
    return by_function, total


def bench_value(s, key):
    text = open(f"{work}/bench-{s}.txt").read()
    return int(re.search(rf"^{key}=(\d+)", text, re.M).group(1))


(short, short_total), (long, long_total) = counts(steps), counts(2 * steps)
pairs, discs = bench_value(2 * steps, "candidate_pairs"), bench_value(2 * steps, "atoms")


def per_step(patterns):
    total = lambda c: sum(n for name, n in c.items() if any(p in name for p in patterns))
    return (total(long) - total(short)) / steps


memset = per_step([MEMSET])
whole = (long_total - short_total) / steps - memset
print(f"{steps} steps, recording {recording}, {pairs} candidate pairs and {discs} discs at the end")
for name, patterns, unit in parts:
    n = per_step(patterns)
    each = f"  {n / (discs if unit == 'disc' else pairs):7.1f} a {unit}" if unit else ""
    print(f"{name:32s} {n:12,.0f} a step{each}")
print(f"{'memset (rep stosb bytes)':32s} {memset:12,.0f} a step  (left out)")
print(f"{'whole step':32s} {whole:12,.0f} a step  {whole / pairs:7.1f} a candidate pair")
EOF
