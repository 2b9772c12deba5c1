#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, from Debian's slurm-wlm and munge, for the
# `cluster` tests (and for trying `mfvins bench --executor slurm` without a cluster).
#
#   bash ci/slurm_local.sh start   install what is missing, write the munge key and
#                                  slurm.conf (this host, all its CPUs), start munged,
#                                  slurmctld and slurmd, wait until sinfo shows the node idle
#   bash ci/slurm_local.sh stop    stop the three daemons this script started
#   bash ci/slurm_local.sh status  sinfo
#
# Everything lives under $SLURM_LOCAL_DIR (default /tmp/mfvins-slurm): configuration, state,
# logs, pid files. The daemons run as root (CI) with SlurmUser=root, on 127.0.0.1 (a
# container's hostname need not resolve). Any failure prints one
# line naming what did not come up, and the last lines of that daemon's log.
set -euo pipefail
DIR=${SLURM_LOCAL_DIR:-/tmp/mfvins-slurm}
CONF="$DIR/slurm.conf"
export SLURM_CONF="$CONF"

fail() {
  echo "slurm_local: $1" >&2
  [ -n "${2:-}" ] && [ -f "$2" ] && tail -n 5 "$2" | sed 's/^/  | /' >&2
  exit 1
}

install_packages() {
  local missing=()
  for pkg in slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  [ "$(id -u)" -eq 0 ] || fail "needs root to install ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" \
    >/dev/null || fail "apt-get could not install ${missing[*]}"
}

write_config() {
  mkdir -p "$DIR"/{state,spool,log,run,munge}
  local host cpus mem_mb
  host=$(hostname -s)
  cpus=$(nproc)
  mem_mb=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
  cat > "$CONF" <<EOF
# Written by ci/slurm_local.sh: one node, this host.
ClusterName=mfvins-local
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CryptoType=crypto/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
MinJobAge=30
InactiveLimit=0
KillWait=10
Waittime=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=main Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
  if [ -f "$DIR/run/munged.pid" ] && kill -0 "$(cat "$DIR/run/munged.pid")" 2>/dev/null; then return 0; fi
  local key=/etc/munge/munge.key
  if [ ! -s "$key" ]; then
    mkdir -p /etc/munge
    dd if=/dev/urandom of="$key" bs=1 count=1024 status=none
  fi
  chown root:root "$key" /etc/munge
  chmod 400 "$key"
  chmod 700 /etc/munge
  mkdir -p /var/lib/munge /var/log/munge /run/munge
  chown root:root /var/lib/munge /var/log/munge /run/munge
  chmod 711 /run/munge
  munged --force --key-file="$key" --pid-file="$DIR/run/munged.pid" \
    --log-file="$DIR/log/munged.log" --socket=/run/munge/munge.socket.2 \
    || fail "munged did not start" "$DIR/log/munged.log"
  munge -n | unmunge >/dev/null 2>&1 || fail "munge cannot encode and decode a credential" "$DIR/log/munged.log"
}

start() {
  install_packages
  write_config
  start_munge
  if ! scontrol ping >/dev/null 2>&1; then
    slurmctld -f "$CONF" || fail "slurmctld did not start" "$DIR/log/slurmctld.log"
  fi
  if ! [ -f "$DIR/run/slurmd.pid" ] || ! kill -0 "$(cat "$DIR/run/slurmd.pid")" 2>/dev/null; then
    slurmd -f "$CONF" || fail "slurmd did not start" "$DIR/log/slurmd.log"
  fi
  for _ in $(seq 1 60); do
    state=$(sinfo --noheader --format=%t 2>/dev/null | head -n 1 || true)
    case "$state" in
      idle|mix|alloc) echo "slurm_local: up ($(sinfo --noheader --format='%P %D node, %c CPUs, %t'))"; return 0 ;;
    esac
    sleep 1
  done
  fail "the node did not become idle in 60 s (sinfo says '${state:-nothing}')" "$DIR/log/slurmd.log"
}

stop() {
  for d in slurmd slurmctld munged; do
    pidf="$DIR/run/$d.pid"
    if [ -f "$pidf" ]; then
      kill "$(cat "$pidf")" 2>/dev/null || true
      rm -f "$pidf"
    fi
  done
  echo "slurm_local: stopped"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) sinfo ;;
  *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac
