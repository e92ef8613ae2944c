#!/usr/bin/env bash
# Stops the daemons start-slurm.sh started, by their PID files only (never by name).
#   --keep-munge   leave munged running
set -uo pipefail
dir=${SLURM_CI_DIR:-/tmp/surfrec-slurm}

alive() { [ -r "/proc/$1/stat" ] && [ "$(cut -d' ' -f3 "/proc/$1/stat")" != Z ]; }
stop() {  # stop PIDFILE NAME
  [ -s "$1" ] || return 0
  local pid; pid=$(cat "$1")
  if [ -r "/proc/$pid/comm" ] && [ "$(cat "/proc/$pid/comm")" = "$2" ]; then
    kill -TERM "$pid" 2>/dev/null
    for _ in $(seq 1 60); do alive "$pid" || break; sleep 0.25; done
    alive "$pid" && kill -KILL "$pid" 2>/dev/null
    echo "stop-slurm: stopped $2 (pid $pid)"
  fi
  rm -f "$1"
}

if [ -s "$dir/slurmctld.pid" ] && command -v squeue >/dev/null; then
  jobs=$(squeue -h -o '%A' 2>/dev/null || true)
  if [ -n "$jobs" ]; then
    scancel $jobs 2>/dev/null || true
    for _ in $(seq 1 40); do [ -z "$(squeue -h 2>/dev/null)" ] && break; sleep 0.25; done
  fi
fi
stop "$dir/slurmd.pid" slurmd
stop "$dir/slurmctld.pid" slurmctld
[ "${1:-}" = "--keep-munge" ] || stop /run/munge/munged.pid munged
exit 0
