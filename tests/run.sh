#!/usr/bin/env bash
# The test command: everything CI checks, from a fresh clone.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --workspace
# The committed generated schema code and .bfbs must match what flatc 25.12.19 makes now.
schemas/generate.sh --check
