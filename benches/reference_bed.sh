# Sourced by the benchmark scripts, with the bed's file name (bed.csv or bed.mcap): builds
# plunge (release), makes a scratch directory (removed on exit) and prepares in it the paper
# preset's bed of seed 1. Sets root (the repository), work (the scratch directory), plunge
# (the binary) and bed (the bed's path).
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cargo build --release --quiet --manifest-path "$root/Cargo.toml"
plunge="$root/target/release/plunge"
bed="$work/$1"
"$plunge" prepare -o "$bed" >/dev/null 2>&1
