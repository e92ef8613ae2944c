#!/usr/bin/env bash
# Starts a one-node Slurm cluster on localhost (munge, slurmctld, slurmd) for tests, without
# systemd, as root. Idempotent. Its partitions mirror RWTH CLAIX (c23ms, devel) plus "debug", so
# scripts written by `surfrec slurm` run unmodified. Stop it with stop-slurm.sh.
#   SLURM_CI_DIR   state, spool, logs and pid files (default /tmp/surfrec-slurm)
set -euo pipefail
dir=${SLURM_CI_DIR:-/tmp/surfrec-slurm}
timeout=${SLURM_CI_TIMEOUT:-60}
conf=/etc/slurm/slurm.conf
here=$(cd "$(dirname "$0")" && pwd)

pid_runs() {  # pid_runs PIDFILE NAME: the process in PIDFILE is alive and called NAME
  [ -s "$1" ] || return 1
  local pid; pid=$(cat "$1")
  [ -r "/proc/$pid/comm" ] && [ "$(cat "/proc/$pid/comm")" = "$2" ]
}

need=()
for p in munge slurmctld slurmd slurm-client; do dpkg -s "$p" >/dev/null 2>&1 || need+=("$p"); done
if [ ${#need[@]} -gt 0 ]; then
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq --no-install-recommends "${need[@]}" || { apt-get update -qq; apt-get install -y -qq --no-install-recommends "${need[@]}"; }
fi
mkdir -p "$dir/state" "$dir/spool" "$dir/log"

# munge: key, runtime folder (systemd would make it), daemon
[ -s /etc/munge/munge.key ] || mungekey --create --keyfile=/etc/munge/munge.key
chown munge:munge /etc/munge/munge.key && chmod 0400 /etc/munge/munge.key
install -d -o munge -g munge -m 0755 /run/munge
if ! pid_runs /run/munge/munged.pid munged; then
  rm -f /run/munge/munged.pid
  runuser -u munge -- /usr/sbin/munged
fi
for _ in $(seq 1 $((timeout * 4))); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.25; done
munge -n | unmunge >/dev/null || { echo "start-slurm: munge does not work" >&2; exit 1; }

cpus=$(nproc)
mem_mb=$(( $(awk '/^MemTotal:/ {print int($2 / 1024)}' /proc/meminfo) / 2 ))
wanted=$(mktemp)
cat > "$wanted" <<CONF
ClusterName=surfrec-ci
SlurmctldHost=localhost
SlurmUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=500
EnforcePartLimits=ALL
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
ReturnToService=2
InactiveLimit=0
MinJobAge=3600
KillWait=5
Waittime=0
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb Features=hpcwork State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
PartitionName=c23ms Nodes=ALL MaxTime=INFINITE State=UP
PartitionName=devel Nodes=ALL MaxTime=INFINITE State=UP
CONF
mkdir -p /etc/slurm
if ! cmp -s "$wanted" "$conf"; then
  install -m 0644 "$wanted" "$conf"
  if pid_runs "$dir/slurmd.pid" slurmd || pid_runs "$dir/slurmctld.pid" slurmctld; then "$here/stop-slurm.sh" --keep-munge; fi
fi
rm -f "$wanted"

pid_runs "$dir/slurmctld.pid" slurmctld || /usr/sbin/slurmctld
pid_runs "$dir/slurmd.pid" slurmd || /usr/sbin/slurmd -N localhost

state=""
for _ in $(seq 1 $((timeout * 4))); do
  state=$(sinfo -h -n localhost -o '%T' 2>/dev/null || true)
  case "$state" in
    idle|mixed|allocated) echo "start-slurm: node localhost is $state"; exit 0 ;;
    down*|drain*) scontrol update NodeName=localhost State=RESUME 2>/dev/null || true ;;
  esac
  sleep 0.25
done
echo "start-slurm: not ready after ${timeout}s (node state: ${state:-none})" >&2
tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
exit 1
