#!/usr/bin/env bash
# A single-node Slurm on this machine (Debian's slurm-wlm and munge, configured under a
# work folder, daemons stopped at the end), a 3-recording `monotag batch --slurm` array
# submitted with sbatch, waited for, and its outputs checked. Usage:
#   benchmarks/slurm_batch.sh [WORK]      (default /tmp/monotag_slurm; needs root for munge)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
work="${1:-/tmp/monotag_slurm}"
monotag="${MONOTAG:-$root/build/tools/cli/monotag}"
for tool in sbatch slurmctld slurmd munged squeue sacct; do
  command -v "$tool" > /dev/null || { echo "slurm_batch: $tool missing (scripts/setup.sh installs slurm-wlm and munge)"; exit 2; }
done
rm -rf "$work" && mkdir -p "$work"/{state,spool,log}
host="$(hostname -s)"
cpus="$(nproc)"
memory_mb="$(awk '/MemTotal/ {print int($2 / 1024 * 0.8)}' /proc/meminfo)"

# munge: a key of its own and a daemon on a socket under WORK.
mkdir -p "$work/munge"
dd if=/dev/urandom bs=1 count=1024 of="$work/munge/munge.key" status=none
chmod 400 "$work/munge/munge.key"
munged --key-file="$work/munge/munge.key" --socket="$work/munge/munge.socket" \
       --pid-file="$work/munge/munged.pid" --log-file="$work/munge/munged.log" --seed-file="$work/munge/seed" --force
export SLURM_CONF="$work/slurm.conf"
cat > "$SLURM_CONF" <<CONF
ClusterName=monotag
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
NodeName=$host CPUs=$cpus RealMemory=$memory_mb State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
stop() {
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2> /dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2> /dev/null || true
  [ -f "$work/munge/munged.pid" ] && kill "$(cat "$work/munge/munged.pid")" 2> /dev/null || true
}
trap stop EXIT
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do sinfo -h -o %T 2> /dev/null | grep -qE "idle|mixed" && break; sleep 1; done
sinfo

# Three recordings and their array.
for seed in 1 2 3; do
  "$monotag" -v 0 synth --scenario desk_loop --seed "$seed" --frames 60 --out "$work/rec$seed" --force
done
printf "rec1\nrec2\nrec3\n" > "$work/recordings.txt"
"$monotag" batch "$work/recordings.txt" --out "$work/batch" --slurm --cpus-per-task 1 --mem-gb 2 --time-min 20
start=$(date +%s.%N)
job=$(sbatch --parsable "$work/batch/batch.sbatch")
echo "slurm_batch: submitted array $job"
while squeue -h -j "$job" 2> /dev/null | grep -q .; do sleep 1; done
end=$(date +%s.%N)
"$monotag" batch "$work/recordings.txt" --out "$work/batch" --collect
cat "$work/batch/summary.md"
for seed in 1 2 3; do
  test -f "$work/batch/runs/rec$seed/summary.json" || { echo "slurm_batch: rec$seed has no output"; exit 1; }
done
printf "slurm_batch: 3 tasks done in %.1f s (submit to last task end)\n" "$(echo "$end - $start" | bc)"
