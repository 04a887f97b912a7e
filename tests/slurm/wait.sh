# Helpers for tests that drive the CI Slurm cluster (tests/slurm/cluster.sh).
# Source this file (it sets no shell options); SLURM_CONF must be exported.

# slurm_wait JOBID DEADLINE_S: poll `squeue -h -j JOBID` every 0.5 s until the
# job (all of its array tasks) has left the queue. Returns 0 once gone; after
# DEADLINE_S seconds prints what squeue still shows and returns 1.
slurm_wait() {
  local job=$1 end=$((SECONDS + $2)) out
  while :; do
    # Finished jobs drop out of squeue's default listing at once; a purged or
    # unknown id makes squeue fail with "Invalid job id": gone too. Any other
    # failure (slurmctld unreachable) is not taken as gone: keep polling.
    # (timeout: squeue alone retries a dead slurmctld for ~15 s.)
    if out=$(timeout 5 squeue -h -j "$job" 2>&1); then
      if [[ -z $out ]]; then return 0; fi
    elif [[ $out == *"Invalid job id"* ]]; then
      return 0
    fi
    if ((SECONDS >= end)); then
      echo "slurm_wait: job $job still queued after $2 s:" >&2
      timeout 5 squeue -j "$job" >&2 || true
      return 1
    fi
    sleep 0.5
  done
}

# slurm_task_states JOBID: one line "TASKID STATE EXITCODE" per array task,
# sorted, e.g. "0 COMPLETED 0:0", "1 FAILED 3:0" (EXITCODE is status:signal).
# Tasks not yet started share one line with a range, e.g. "2-4 PENDING 0:0";
# a non-array job prints TASKID "-". Fails if the job id is unknown. Reads `scontrol -o show job`, which still
# lists finished jobs for MinJobAge seconds (600 in cluster.sh).
slurm_task_states() {
  scontrol -o show job "$1" | awk '{
    task = "-"; state = "?"; code = "?"
    for (i = 1; i <= NF; i++) {
      if ($i ~ /^ArrayTaskId=/) task = substr($i, 13)
      else if ($i ~ /^JobState=/) state = substr($i, 10)
      else if ($i ~ /^ExitCode=/) code = substr($i, 10)
    }
    print task, state, code
  }' | sort -n   # scontrol lists the tasks last-first
}
