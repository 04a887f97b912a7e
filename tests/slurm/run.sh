#!/usr/bin/env bash
# `plunge sweep --slurm --submit` on a real single-node Slurm (tests/slurm/cluster.sh): the
# sweep's statistics equal a local run's; a failed task is reported by its exit status and by
# `--status`, and re-submitting only the missing runs completes the sweep. Stops the cluster
# it started whatever happens. Usage: tests/slurm/run.sh [TARGET_DIR [PROFILE]] (default target
# and release: the binaries are TARGET_DIR/PROFILE/…).
set -euo pipefail
cd "$(dirname "$0")/../.."
repo=$PWD
target=${1:-${CARGO_TARGET_DIR:-target}}
[[ $target == /* ]] || target=$repo/$target
bin=$target/${2:-release}
work=$(mktemp -d /tmp/plunge-slurm.XXXXXX)
chmod 755 "$work"   # munged (user munge) must reach its socket folder below
cleanup() { tests/slurm/cluster.sh stop "$work/cluster" >/dev/null || true; rm -rf "$work"; }
trap cleanup EXIT
started=$SECONDS
tests/slurm/cluster.sh start "$work/cluster"
export SLURM_CONF=$work/cluster/slurm.conf
echo "slurm test: cluster up in $((SECONDS - started)) s"
# shellcheck source=tests/slurm/wait.sh
source tests/slurm/wait.sh
sweep=$repo/fixtures/sweeps/cluster.toml
fail() { echo "slurm test FAILED: $*" >&2; exit 1; }

# The impact job id printed by --submit ("submitted impacts: job N").
impacts_job() { sed -n 's/^submitted impacts: job \([0-9]*\)$/\1/p' <<<"$1"; }
# The per-run statistics of a sweep folder, paths relative to it.
stats() { (cd "$1" && "$bin/plunge-stats" runs/*.mcap --json); }

t0=$SECONDS
"$bin/plunge" sweep "$sweep" --out "$work/local" --jobs 2 2>/dev/null
echo "slurm test: local sweep in $((SECONDS - t0)) s"

# 1. The whole sweep on Slurm: beds array, then impacts afterok.
t0=$SECONDS
out=$("$bin/plunge" sweep "$sweep" --out "$work/slurm" --slurm --submit)
echo "$out"
job=$(impacts_job "$out"); [[ -n $job ]] || fail "no impact job id in: $out"
slurm_wait "$job" 300 || fail "the sweep did not finish in time"
echo "slurm test: Slurm sweep in $((SECONDS - t0)) s"
slurm_task_states "$job"
"$bin/plunge" sweep --out "$work/slurm" --status || fail "--status: the Slurm sweep is not complete"
diff <(stats "$work/local") <(stats "$work/slurm") >/dev/null || fail "Slurm and local statistics differ"
echo "slurm test: statistics of the Slurm sweep = the local sweep's"

# 2. A bad manifest line (negative speed) fails its task; --status names it; once mended,
#    --only-missing re-submits just that task and completes the sweep.
"$bin/plunge" sweep "$sweep" --out "$work/retry" --slurm >/dev/null
manifest=$work/retry/manifest.jsonl
cp "$manifest" "$work/manifest.good"
sed -i '3s/"impact_speed_m_per_s":/"impact_speed_m_per_s":-/' "$manifest"
out=$("$bin/plunge" sweep --out "$work/retry" --slurm --submit)
job=$(impacts_job "$out"); [[ -n $job ]] || fail "no impact job id in: $out"
slurm_wait "$job" 300 || fail "the sweep with a bad line did not finish in time"
states=$(slurm_task_states "$job")
echo "$states"
[[ $(grep -c ' FAILED ' <<<"$states") == 1 && $(grep -c ' COMPLETED ' <<<"$states") == 5 ]] \
  || fail "expected 1 failed and 5 completed tasks"
grep -q '^2 FAILED 1:0$' <<<"$states" || fail "task 2 should have failed with exit status 1"
if status=$("$bin/plunge" sweep --out "$work/retry" --status); then fail "--status must fail on an incomplete sweep"; fi
echo "$status"
grep -q '5 done, 1 failed, 0 missing' <<<"$status" || fail "--status does not report the failed task"
grep -q 'failed: task 2 .*impact_speed_m_per_s' <<<"$status" || fail "--status does not say why task 2 failed"
cp "$work/manifest.good" "$manifest"
out=$("$bin/plunge" sweep --out "$work/retry" --slurm --only-missing --submit)
echo "$out"
grep -q -- '--array=2$' "$work/retry/slurm/impacts.sbatch" || fail "--only-missing should submit task 2 alone"
job=$(impacts_job "$out"); [[ -n $job ]] || fail "no impact job id in: $out"
slurm_wait "$job" 300 || fail "the re-submitted task did not finish in time"
"$bin/plunge" sweep --out "$work/retry" --status || fail "the re-submitted sweep is not complete"
diff <(stats "$work/local") <(stats "$work/retry") >/dev/null || fail "re-submitted sweep's statistics differ from the local sweep's"
echo "slurm test: OK (failed task reported, re-submitted alone, statistics equal) in $((SECONDS - started)) s"
