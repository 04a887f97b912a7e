#!/usr/bin/env bash
# The test command: everything CI checks, from a fresh clone.
set -euo pipefail
cd "$(dirname "$0")/.."
# The `ci` profile (Cargo.toml): release optimisation without link-time optimisation, with debug
# assertions and overflow checks, so the kernel test (the unchecked and AVX2 contact kernels
# against the checked one) runs with every unchecked access asserting its bound.
cargo test --profile ci --workspace
# The committed generated schema code and .bfbs must match what flatc 25.12.19 makes now.
schemas/generate.sh --check
# Independent Python readers (the mcap package, Foxglove's official FlatBuffers classes and
# the classes generated in schemas/python) on fresh recordings of the small scene.
venv=target/test-venv
[[ -x $venv/bin/python ]] || python3 -m venv "$venv"
PIP_DISABLE_PIP_VERSION_CHECK=1 "$venv/bin/python" -m pip install --quiet \
  'mcap==1.6.*' 'flatbuffers==25.12.19' 'foxglove-schemas-flatbuffer==0.4.*' 'numpy>=1.22'
bin=${CARGO_TARGET_DIR:-target}/ci   # the binaries `cargo test --profile ci` built above
plunge=$bin/plunge
recordings=$(mktemp -d "${TMPDIR:-/tmp}/plunge-python.XXXXXX")
trap 'rm -rf "$recordings"' EXIT
"$plunge" prepare --scene fixtures/scenes/small.toml -o "$recordings/bed.mcap" >/dev/null
"$plunge" run --scene fixtures/scenes/small.toml --bed "$recordings/bed.mcap" --out-dir "$recordings" \
  -o run.mcap --time-cap-s 5e-4 >/dev/null
"$venv/bin/python" tests/python/read_recording.py "$recordings/bed.mcap"
"$venv/bin/python" tests/python/read_recording.py "$recordings/run.mcap"
# The Python package (schemas/python: plunge_mcap, the numpy reader, and the generated classes
# below it) installs with pip, reads what plunge-replay decodes, and its README's examples run.
"$venv/bin/python" -m pip install --quiet ./schemas/python
"$venv/bin/python" tests/python/readme_examples.py schemas/python/README.md "$recordings/run.mcap"
replay=$bin/plunge-replay
"$replay" "$recordings/run.mcap" -y /projectile/state --format csv > "$recordings/projectile.csv"
"$replay" "$recordings/run.mcap" -y /energy --format csv > "$recordings/energy.csv"
"$replay" "$recordings/run.mcap" --at-s 2e-4 > "$recordings/bed-at.csv" 2>/dev/null
"$venv/bin/python" tests/python/numpy_reader.py "$recordings/run.mcap" "$recordings/projectile.csv" \
  "$recordings/energy.csv" "$recordings/bed-at.csv" 2e-4
# The same with log times stretched 1000-fold for viewing: frame_at still seeks simulated time.
"$plunge" run --scene fixtures/scenes/small.toml --bed "$recordings/bed.mcap" --out-dir "$recordings" \
  -o scaled.mcap --time-cap-s 5e-4 --viewer-time-scale 1000 >/dev/null
"$replay" "$recordings/scaled.mcap" -y /projectile/state --format csv > "$recordings/scaled-projectile.csv"
"$replay" "$recordings/scaled.mcap" -y /energy --format csv > "$recordings/scaled-energy.csv"
"$replay" "$recordings/scaled.mcap" --at-s 2e-4 > "$recordings/scaled-bed-at.csv" 2>/dev/null
"$venv/bin/python" tests/python/numpy_reader.py "$recordings/scaled.mcap" "$recordings/scaled-projectile.csv" \
  "$recordings/scaled-energy.csv" "$recordings/scaled-bed-at.csv" 2e-4
# The tools' corpus of self-contradicting files (every CRC and index rewritten) through the
# Python reader: each refused with DamagedFile naming the file; faithful rewrites read as the
# golden run.
PLUNGE_CONTRADICTIONS_OUT="$recordings/contradictions" cargo test --quiet --profile ci -p plunge-tools --test contradictions >/dev/null
"$venv/bin/python" tests/python/contradictions.py "$recordings/contradictions" fixtures/golden/run.mcap
# 500 seeded single-bit flips and 60 cuts of the golden run through the package: each read as
# the intact file or refused with the package's own error, never changed numbers.
"$venv/bin/python" tests/python/bit_flips.py fixtures/golden/run.mcap 500 60 2026
# frame_at answers by plunge-replay --at-s's rule (the same frame, or both refuse), on a run with
# periodic frames and on a sweep's run (frames at its start and end only).
"$plunge" sweep fixtures/sweeps/small.toml --out "$recordings/sweep" --set stop.time_cap_s=5e-4 >/dev/null 2>&1
"$venv/bin/python" tests/python/frame_rule.py "$replay" "$recordings/run.mcap" "$recordings/sweep/runs/run-seed1-v10mps.mcap"
# /contacts/forces (recorded on request) through the package, against plunge-replay and against
# the projectile's recorded contact force.
"$plunge" run --scene fixtures/scenes/small.toml --bed "$recordings/bed.mcap" --out-dir "$recordings" \
  -o forces.mcap --time-cap-s 5e-4 --contact-forces true --frame-interval-s 2e-5 --sample-interval-s 2e-5 >/dev/null
"$venv/bin/python" tests/python/read_recording.py "$recordings/forces.mcap"
"$replay" "$recordings/forces.mcap" -y '^/contacts/forces$' --format csv > "$recordings/forces.csv"
"$venv/bin/python" tests/python/contact_forces.py "$recordings/forces.mcap" "$recordings/forces.csv"
# The bed-structure metrics of plunge-stats against freud (neighbours, hexatic order) and a
# sampled packing fraction, on the small bed (the CSV of the same scene and seed is the same bed).
"$venv/bin/python" -m pip install --quiet 'freud-analysis==3.4.*'
"$plunge" prepare --scene fixtures/scenes/small.toml -o "$recordings/bed.csv" >/dev/null
"$bin/plunge-stats" --bed-structure --json "$recordings/bed.mcap" > "$recordings/structure.json"
"$venv/bin/python" tests/python/structure_freud.py "$recordings/bed.csv" "$recordings/structure.json" 0.01
# A sliced recording (plunge-slice) is a valid MCAP for the independent reader too.
"$bin/plunge-slice" "$recordings/run.mcap" -o "$recordings/sliced.mcap" --every 2 -n '/contacts'
"$venv/bin/python" - "$recordings/sliced.mcap" <<'PY'
import sys
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    reader = make_reader(f, validate_crcs=True)
    summary = reader.get_summary()
    assert summary is not None and summary.statistics.message_count > 0, "sliced file has no summary"
    topics = {channel.topic for _, channel, _ in reader.iter_messages()}
    assert "/contacts" not in topics and "/projectile/state" in topics, topics
    print(f"sliced recording: OK: {summary.statistics.message_count} messages, topics {sorted(topics)}")
PY
# Sweeps on a real single-node Slurm (installs slurm-wlm and munge if missing; needs root).
tests/slurm/run.sh "${CARGO_TARGET_DIR:-target}" ci
