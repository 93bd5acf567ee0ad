#!/usr/bin/env bash
# Starts a one-node Slurm on this machine (munged, slurmctld, slurmd) for tests/slurm.rs.
# Idempotent: what already runs is left alone. Needs root and Debian's slurm-wlm and munge
# (apt-get install -y slurm-wlm munge). Writes /etc/slurm/slurm.conf, but never over a
# configuration that is not its own.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
conf=/etc/slurm/slurm.conf
state=/var/lib/gdamp-slurm
marker="# gdamp test cluster"

for tool in munged slurmctld slurmd sbatch squeue scontrol; do
  command -v "$tool" >/dev/null || { echo "start.sh: $tool is missing; apt-get install -y slurm-wlm munge" >&2; exit 1; }
done
[ "$(id -u)" = 0 ] || { echo "start.sh: run as root (it starts the Slurm daemons)" >&2; exit 1; }

# munge: a key, then the daemon (as the munge user, as Debian's service runs it)
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
  fi
  chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
  chmod 0700 /etc/munge
  chmod 0400 /etc/munge/munge.key
  runuser -u munge -- /usr/sbin/munged
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  munge -n | unmunge >/dev/null
fi

# the configuration, for this machine's name and cores
if [ -e "$conf" ] && ! head -1 "$conf" | grep -q "^$marker"; then
  echo "start.sh: $conf is not the test cluster's; not touching it" >&2
  exit 1
fi
host="$(hostname -s)"
mkdir -p /etc/slurm "$state/ctld" "$state/d"
# the node's memory as slurmd will find it (a little under, so it is never drained for less):
# gdamp asks each task for the memory its estimate gives (--mem)
memory_mb=$(awk '/^MemTotal:/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)
sed -e "s|@HOST@|$host|g" -e "s|@CPUS@|$(nproc)|g" -e "s|@MEMORY_MB@|$memory_mb|g" -e "s|@STATE@|$state|g" \
  "$here/slurm.conf.in" > "$conf.new"
if ! cmp -s "$conf.new" "$conf"; then
  mv "$conf.new" "$conf"
  changed=1
else
  rm "$conf.new"
  changed=0
fi

running() { [ -f "$1" ] && kill -0 "$(cat "$1")" 2>/dev/null; }
if running "$state/slurmctld.pid" && [ "$changed" = 1 ]; then
  scontrol reconfigure
fi
running "$state/slurmctld.pid" || slurmctld
for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.2; done
scontrol ping | grep -q UP || { echo "start.sh: slurmctld did not come up; see $state/slurmctld.log" >&2; exit 1; }
running "$state/slurmd.pid" || slurmd
# the node takes a moment to register
for _ in $(seq 150); do
  s="$(sinfo -h -n "$host" -o %T 2>/dev/null || true)"
  case "$s" in idle*|mixed*|allocated*) break ;; esac
  case "$s" in down*|drain*) scontrol update nodename="$host" state=resume 2>/dev/null || true ;; esac
  sleep 0.2
done
s="$(sinfo -h -n "$host" -o %T)"
case "$s" in
  idle*|mixed*|allocated*) echo "slurm: node $host $s, $(nproc) CPUs" ;;
  *) echo "start.sh: node $host is '$s'; see $state/slurmd.log" >&2; exit 1 ;;
esac
