#!/usr/bin/env bash
# The study on a real Slurm: starts a single-node cluster (munge, slurmctld, slurmd as root;
# recipe in the README's "On a cluster" section), submits a preset with `vtlift plan --engine
# slurm` + submit.sh, waits, and compares the merged run byte for byte with a single-machine
# `vtlift reproduce` of the same preset. Then it runs the jobs again into a fresh folder, kills
# one array task while it runs, resubmits, and compares again. The daemons it started are
# stopped by PID at the end.
#
# Usage: bash scripts/slurm_check.sh VTLIFT_BINARY REFERENCE_RUN_DIR [PRESET]
#   REFERENCE_RUN_DIR: the output of `vtlift reproduce --preset PRESET --out DIR` on all cores,
#   DIR given as an absolute path (the model sidecars record the data folder as given).
# The Slurm runs write into that same path (the reference is moved aside meanwhile and put
# back at the end) with as many threads per task: the model sidecars record the data folder
# and the thread count (the weights themselves are the same for any thread count).
# Needs root and Debian's slurm-wlm and munge (CI installs them).
set -euo pipefail

bin="$(realpath "$1")"
run="$(realpath "$2")"
preset="${3:-smoke}"
log() { echo "slurm_check: $*" >&2; }

work="$(mktemp -d /tmp/vtlift-slurm.XXXXXX)"
ref="$work/single-machine"
mv "$run" "$ref"
pids=()
stop() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 1
  for p in "${pids[@]}"; do kill -9 "$p" 2>/dev/null || true; done
  rm -rf "$run" && mv "$ref" "$run"
}
trap stop EXIT

# --- a single-node cluster -------------------------------------------------------------
mkdir -p /etc/munge /run/munge /var/log/munge /var/lib/munge
[ -f /etc/munge/munge.key ] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null
chmod 400 /etc/munge/munge.key
chown -R munge:munge /etc/munge /run/munge /var/log/munge /var/lib/munge
if pgrep -x munged >/dev/null; then
  log "munged is already running: using it (and leaving it running)"
else
  munged --force
  sleep 1
  [ -f /run/munge/munged.pid ] && pids+=("$(cat /run/munge/munged.pid)")
fi
if pgrep -x slurmctld >/dev/null || pgrep -x slurmd >/dev/null; then
  log "a slurmctld or slurmd is already running on this machine; stop it first"
  exit 1
fi

host="$(hostname)"
cpus="$(nproc)"
mem=$(( $(awk '/MemTotal/ {print int($2/1024)}' /proc/meminfo) - 512 ))
mkdir -p "$work/state" "$work/spool"
export SLURM_CONF="$work/slurm.conf"
cat > "$SLURM_CONF" <<EOF
ClusterName=local
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/ctld.log
SlurmdLogFile=$work/d.log
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 30); do
  [ -f "$work/slurmctld.pid" ] && [ -f "$work/slurmd.pid" ] && break
  sleep 1
done
for d in slurmctld slurmd; do
  if [ -f "$work/$d.pid" ]; then pids+=("$(cat "$work/$d.pid")"); else
    log "$d did not start"; tail -n 20 "$work/ctld.log" "$work/d.log" >&2 2>/dev/null || true; exit 1
  fi
done
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -q idle && break
  sleep 1
done
sinfo -h -o %T | grep -q idle || { log "the node never became idle"; cat "$work/d.log" >&2; exit 1; }
log "cluster up on $host ($cpus CPUs, $mem MiB)"

# --- submit, wait, compare ------------------------------------------------------------
submit() { # $1 plan dir; prints the job ids, one per line
  bash "$1/submit.sh" | awk '{print $2}'
}
wait_jobs() { # job ids...
  local t=0
  while squeue -h -j "$(IFS=,; echo "$*")" 2>/dev/null | grep -q .; do
    sleep 2; t=$((t + 2))
    [ "$t" -lt 1800 ] || { log "jobs still queued after 30 min"; squeue >&2; exit 1; }
  done
}
# The merged outputs a single-machine run writes: everything but wall-clock records
# (stage times, timing sidecars, the summary's stage table and the report that shows them).
outputs() { # the merged outputs under the reference, one path per line
  (cd "$ref" && find $(ls -d data eval forecast models branches stress stress_bank.json 2>/dev/null) \
    -type f ! -name '*.timing.json' | sort)
}
compare() { # $1 run dir
  local d=0
  while IFS= read -r f; do
    if ! cmp -s "$ref/$f" "$1/$f"; then log "differs: $f"; d=1; fi
  done < <(outputs)
  local n; n=$(outputs | wc -l)
  [ "$d" = 0 ] || { log "the Slurm run differs from the single-machine run"; exit 1; }
  log "$n files identical to the single-machine run"
}

plan() { # $1 plan dir
  "$bin" plan --preset "$preset" --engine slurm --out "$1" --run-dir "$run" --shards 3 --cpus "$cpus"
}
plan "$work/plan"
mapfile -t ids < <(submit "$work/plan")
log "submitted ${ids[*]}"
wait_jobs "${ids[@]}"
[ -f "$run/summary.md" ] || { log "the merge job wrote no summary"; tail -n 30 "$work"/plan/logs/* >&2; exit 1; }
compare "$run"

# --- kill one array task mid-run, resubmit, compare again ------------------------------
rm -rf "$run"
plan "$work/plan2" >/dev/null
mapfile -t ids < <(submit "$work/plan2")
# Kill the first array task seen running (SIGKILL, as a node failure would), trying each
# array in turn: smoke units take seconds, so a task may finish before the signal lands.
killed=""
for _ in $(seq 2400); do
  task="$(squeue -h -t R -r -o %i 2>/dev/null | grep _ | head -n 1 || true)"
  if [ -n "$task" ] && scancel --signal=KILL "$task" 2>/dev/null; then killed="$task"; break; fi
  sleep 0.1
done
[ -n "$killed" ] || { log "no array task was caught running"; exit 1; }
log "killed task $killed while it ran; its dependants can never start: cancelling them"
scancel "${ids[@]}" 2>/dev/null || true
wait_jobs "${ids[@]}"
[ ! -f "$run/summary.md" ] || { log "the killed run still merged"; exit 1; }
mapfile -t ids < <(submit "$work/plan2")
log "resubmitted ${ids[*]}"
wait_jobs "${ids[@]}"
[ -f "$run/summary.md" ] || { log "the resubmitted merge wrote no summary"; tail -n 30 "$work"/plan2/logs/* >&2; exit 1; }
compare "$run"
log "pass"
