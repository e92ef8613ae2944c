#!/usr/bin/env bash
# wait-jobs.sh TIMEOUT JOBID... : waits until the jobs (array tasks included) have left the queue;
# prints one line per task "JOBID_TASK STATE EXITCODE"; exits 0 only if all COMPLETED with 0:0.
set -uo pipefail
limit=$1; shift
ids=$(IFS=,; echo "$*")
end=$((SECONDS + limit))
while [ -n "$(squeue -h -j "$ids" 2>/dev/null)" ]; do
  if [ "$SECONDS" -ge "$end" ]; then
    echo "wait-jobs: timeout after ${limit}s" >&2; squeue -j "$ids" -o '%i %T %r' >&2; exit 124
  fi
  sleep 0.5
done
status=0
for j in "$@"; do
  while read -r line; do
    [ -n "$line" ] || continue
    state=$(grep -o 'JobState=[A-Z_]*' <<<"$line" | cut -d= -f2)
    code=$(grep -o ' ExitCode=[0-9:]*' <<<"$line" | cut -d= -f2)
    id=$(grep -o '^JobId=[0-9]*' <<<"$line" | cut -d= -f2)
    task=$(grep -o 'ArrayTaskId=[0-9]*' <<<"$line" | cut -d= -f2)
    echo "${id}${task:+_$task} $state $code"
    if [ "$state" != COMPLETED ] || [ "$code" != 0:0 ]; then status=1; fi
  done < <(scontrol show job -o "$j")
done
exit $status
