#!/usr/bin/env bash
# The test command: everything CI checks, from a fresh clone.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release --workspace
