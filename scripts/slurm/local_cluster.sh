#!/usr/bin/env bash
# A one-node SLURM cluster on this machine, to run DexDrummer's sweeps through hydra's submitit
# launcher exactly as on a real cluster (`make test-slurm` runs the test against it).
#
#   scripts/slurm/local_cluster.sh start    # install (root, apt) if missing, configure, start, wait for the node
#   scripts/slurm/local_cluster.sh status   # the daemons, `sinfo`, `squeue`
#   scripts/slurm/local_cluster.sh env      # the line to `eval` so that sinfo/sbatch/squeue find this cluster
#   scripts/slurm/local_cluster.sh stop     # cancel the jobs, stop slurmd, slurmctld and munged
#
# Everything lives under $DEXDRUMMER_SLURM_DIR (default /tmp/dexdrummer-slurm): slurm.conf, the munge
# key and socket, the daemons' logs, pid files, spool and state. Nothing is written to /etc; the
# clients find this cluster through SLURM_CONF=$DEXDRUMMER_SLURM_DIR/slurm.conf (`env` prints it),
# which sbatch passes on to the jobs (they run `srun` inside). Debian/Ubuntu's `slurm-wlm` and
# `munge` (installed with apt-get when missing and we are root; otherwise one line says what to
# install). The daemons run as root, as do the jobs of a root user.
#
# How this maps to a real cluster. There, an administrator runs munged, slurmctld and slurmd on
# many nodes with a site slurm.conf; a user only submits. The sweep is the same command with the
# SLURM launcher and the site's names (`dexdrummer sweep --help`, docs/sweeps_and_report.md):
#
#   dexdrummer sweep fixed_vs_reactive scale=paper out=/shared/sweeps/fvr \
#       hydra/launcher=submitit_slurm \
#       hydra.launcher.partition=gpu           # PartitionName here: `local`, this one node
#       hydra.launcher.account=my_lab          # accounting: none here (AccountingStorageType=none)
#       hydra.launcher.qos=normal              # QoS: none here (needs accounting; `additional_parameters` for others)
#       hydra.launcher.cpus_per_task=16        # CPUs= of the node here: all of this machine's cores
#       hydra.launcher.mem_gb=64               # RealMemory= here: this machine's memory (DefMemPerCPU: its share per CPU)
#       hydra.launcher.gpus_per_node=1         # GRES: none here (no GPU on the node)
#       hydra.launcher.timeout_min=2880        # the partition's MaxTime bounds it (INFINITE here)
#       hydra.launcher.array_parallelism=64    # how many runs at once (here the node's CPUs bound it)
#
# out= must be on a file system the compute nodes share with the submitting host (here it is one
# machine). Each run is one job of a job array; hydra.launcher.submitit_folder (OUT/.submitit/JOB by
# default) holds each job's stdout/stderr. A job that reaches its time limit or is cancelled gets
# SIGTERM first (KillWait later SIGKILL), writes its checkpoint and ends; the same sweep command
# again skips the finished runs (DONE) and continues the others from their checkpoints.
#
# The settings below and why: ProctrackType=proctrack/linuxproc and TaskPlugin=task/none track and
# place a job's processes without cgroups (containers and VMs often have no writable cgroup tree;
# a real site uses proctrack/cgroup, task/cgroup,task/affinity to confine jobs to their CPUs and
# memory). AccountingStorageType=accounting_storage/none: no slurmdbd, so no `sacct`, account or QoS
# enforcement; finished jobs are recorded by JobCompType=jobcomp/filetxt in jobcomp.txt instead.
# SelectType=select/cons_tres with CR_Core_Memory: cores and memory are what jobs are given, as on
# most sites; DefMemPerCPU gives a job without --mem its share, so two 1-CPU jobs run side by side.
set -euo pipefail

DIR=${DEXDRUMMER_SLURM_DIR:-/tmp/dexdrummer-slurm}
CONF=$DIR/slurm.conf
PARTITION=${DEXDRUMMER_SLURM_PARTITION:-local}
CTLD_PORT=${DEXDRUMMER_SLURM_CTLD_PORT:-6817}
SLURMD_PORT=${DEXDRUMMER_SLURM_SLURMD_PORT:-6818}
NODE=$(hostname -s)
PACKAGES="slurm-wlm munge"
export SLURM_CONF=$CONF

say() { echo "local_cluster: $*"; }
die() { echo "local_cluster: error: $*" >&2; exit 1; }

pid_alive() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }

install_packages() {
  if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null; then
    return
  fi
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    say "installing $PACKAGES"
    export DEBIAN_FRONTEND=noninteractive
    apt-get install -y -qq --no-install-recommends $PACKAGES >/dev/null 2>&1 ||
      (apt-get update -qq >/dev/null && apt-get install -y -qq --no-install-recommends $PACKAGES >/dev/null)
  else
    die "needs $PACKAGES (apt-get install --no-install-recommends $PACKAGES, as root)"
  fi
}

write_conf() {
  # The node as slurmd sees it (CPUs, sockets, cores, threads, RealMemory), less 5% of the memory
  # for the system: a node whose RealMemory exceeds what it has is set DRAINED.
  local node_line cpus mem
  node_line=$(slurmd -C | head -1)
  cpus=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$node_line")
  mem=$(sed -n 's/.* RealMemory=\([0-9]*\).*/\1/p' <<<"$node_line")
  mem=$((mem * 95 / 100))
  node_line=$(sed -e "s/^NodeName=[^ ]*/NodeName=$NODE NodeAddr=127.0.0.1/" -e "s/RealMemory=[0-9]*/RealMemory=$mem/" <<<"$node_line")
  cat >"$CONF" <<EOF
# Written by scripts/slurm/local_cluster.sh (its header says how each setting maps to a real cluster).
ClusterName=dexdrummer-local
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$DIR/munge/munge.socket.2
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/jobcomp.txt
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
DefMemPerCPU=$((mem / cpus))
ReturnToService=2
KillWait=30
SlurmctldTimeout=30
SlurmdTimeout=60
$node_line State=UNKNOWN
PartitionName=$PARTITION Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
  pid_alive "$DIR/munge/munged.pid" && return
  mkdir -p "$DIR/munge"
  chmod 700 "$DIR/munge"
  [ -f "$DIR/munge/munge.key" ] || mungekey --create --keyfile="$DIR/munge/munge.key"
  chmod 400 "$DIR/munge/munge.key"
  # --force: munged refuses a socket directory it did not expect (ours, not /run/munge) without it.
  munged --force --key-file="$DIR/munge/munge.key" --socket="$DIR/munge/munge.socket.2" \
    --pid-file="$DIR/munge/munged.pid" --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/munged.seed"
}

wait_idle() {
  local t
  for t in $(seq 1 60); do
    state=$(sinfo -h -n "$NODE" -o %t 2>/dev/null || true)
    case "$state" in
      idle|mix|alloc) say "node $NODE $state (partition $PARTITION); export SLURM_CONF=$CONF"; return 0 ;;
      down*|drain*|fail*) scontrol update nodename="$NODE" state=resume 2>/dev/null || true ;;
    esac
    sleep 1
  done
  die "node $NODE not idle after 60 s (sinfo: ${state:-no answer}); see $DIR/log/"
}

start() {
  install_packages
  mkdir -p "$DIR/state" "$DIR/spool" "$DIR/log"
  pid_alive "$DIR/slurmctld.pid" || write_conf
  start_munge
  pid_alive "$DIR/slurmctld.pid" || slurmctld -f "$CONF"
  pid_alive "$DIR/slurmd.pid" || slurmd -f "$CONF" -N "$NODE"
  wait_idle
}

stop_daemon() {  # NAME PIDFILE: SIGTERM, then SIGKILL after 10 s
  local name=$1 pidfile=$2 pid t
  pid_alive "$pidfile" || { rm -f "$pidfile"; return 0; }
  pid=$(cat "$pidfile")
  kill "$pid"
  for t in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
  if kill -0 "$pid" 2>/dev/null; then say "$name ($pid) still running: SIGKILL"; kill -9 "$pid"; fi
  rm -f "$pidfile"
  say "stopped $name ($pid)"
}

stop() {
  if pid_alive "$DIR/slurmctld.pid"; then
    scancel --full --quiet --partition="$PARTITION" 2>/dev/null || true
    # The jobs' steps end with SIGTERM (KillWait, 30 s, before SIGKILL): let them write their checkpoints.
    for _ in $(seq 1 40); do [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 1; done
  fi
  stop_daemon slurmd "$DIR/slurmd.pid"
  stop_daemon slurmctld "$DIR/slurmctld.pid"
  stop_daemon munged "$DIR/munge/munged.pid"
}

status() {
  local d rc=0
  for d in slurmctld:"$DIR/slurmctld.pid" slurmd:"$DIR/slurmd.pid" munged:"$DIR/munge/munged.pid"; do
    if pid_alive "${d#*:}"; then say "${d%%:*} running ($(cat "${d#*:}"))"; else say "${d%%:*} not running"; rc=1; fi
  done
  if [ $rc = 0 ]; then sinfo; squeue; fi
  return $rc
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) status ;;
  env) echo "export SLURM_CONF=$CONF" ;;
  *) echo "usage: $0 start|stop|status|env" >&2; exit 2 ;;
esac
