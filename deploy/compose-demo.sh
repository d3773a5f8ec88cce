#!/usr/bin/env bash
# `make compose-demo` (docs/compose.md): master and slave as two containers on an internal
# compose bridge, over Fast DDS through their netem shims (Case 1, the paper's jitter), then
# teleop-report on their outputs and a one-line summary.
#
#   deploy/compose-demo.sh [--out DIR] [--fault F] [--secured] [--duration S] [--no-report]
#                          [--monitor]
#
#   --out DIR      the run's directory, under the repository's out/ or anywhere (default
#                  out/compose): DIR/run/{master,slave} (each side's files and log),
#                  DIR/run/bridge.txt (addresses, interface counters, real-time status),
#                  DIR/report (report.md, figures, merged metrics.json), DIR/summary.txt
#   --fault F      kill-slave | kill-master: `docker kill -s KILL` that side's container at
#                  t = 5 s, `docker start` it again once the survivor holds (its second run
#                  writes DIR/run/SIDE-restart1); partition-slave | partition-master:
#                  `docker network disconnect` that container at t = 5 s for 4 s, then connect
#                  it again with its address
#   --secured      DDS-Security: credentials from deploy/security/make-pki.sh in DIR/pki, each
#                  container mounting only its own hosts/SIDE directory, read-only
#   --duration S   both sides' --duration (default: the scenario's, 30 s)
#   --monitor      also the `monitor` service (profile monitor, docs/monitor.md): the live page
#                  at http://127.0.0.1:${TELEOP_MONITOR_PORT:-8080}/ while the pair runs
#   --no-report    skip teleop-report (after a kill it reports what the killed side recorded)
#   --no-rt        leave docker-compose.rt.yml out even where it would give SCHED_FIFO (to see
#                  the sides without it)
#
# Environment: TELEOP_SCENARIO (default deploy/scenarios/case1_free_motion.pbtxt),
# TELEOP_NET (default 172.28.77), COMPOSE_PROJECT_NAME (default teleop), RUN_TIMEOUT (seconds,
# default 300).
#
# Steps: deploy/docker/engine.sh (docker.io, docker-compose and debootstrap when missing; dockerd
# when no engine answers; debian:bookworm when missing), docker-compose build (layer cache),
# the real-time probe (docker-compose.rt.yml where it helps), up, the fault, the outputs, down
# (containers and network removed, images kept). The files belong to the invoking user (under
# sudo: SUDO_UID), not root.
#
# Exit: 0 when both sides exited 0 and the report was made; 77 when no engine can be had here
# (the reason on stderr); 1 otherwise.
set -euo pipefail
me="compose-demo"
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/.." && pwd)
cd "$repo"

out=out/compose
fault=
secured=0
duration=
report=1
use_rt=1
while [ $# -gt 0 ]; do
  case $1 in
    --out) out=${2:?--out DIR}; shift 2 ;;
    --fault) fault=${2:?--fault F}; shift 2 ;;
    --secured) secured=1; shift ;;
    --duration) duration=${2:?--duration S}; shift 2 ;;
    --no-report) report=0; shift ;;
    --monitor) export COMPOSE_PROFILES=monitor; shift ;;
    --no-rt) use_rt=0; shift ;;
    -h|--help) sed -n '2,38p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "$me: unknown argument $1 (--help)" >&2; exit 2 ;;
  esac
done
case $fault in
  ''|kill-slave|kill-master|partition-slave|partition-master) ;;
  *) echo "$me: --fault $fault: kill-slave, kill-master, partition-slave or partition-master" >&2; exit 2 ;;
esac

# The invoking user: the files are theirs.
uid=$(id -u)
gid=$(id -g)
if [ "$uid" -eq 0 ] && [ -n "${SUDO_UID:-}" ]; then uid=$SUDO_UID; gid=${SUDO_GID:-$SUDO_UID}; fi

export COMPOSE_PROJECT_NAME=${COMPOSE_PROJECT_NAME:-teleop}
export TELEOP_NET=${TELEOP_NET:-172.28.77}
export TELEOP_SCENARIO=${TELEOP_SCENARIO:-deploy/scenarios/case1_free_motion.pbtxt}
export TELEOP_UID=$uid TELEOP_GID=$gid
limit=${RUN_TIMEOUT:-300}
ip_m=$TELEOP_NET.2
ip_s=$TELEOP_NET.3

# The run directory: under out/ it is a path inside the mounted out/; elsewhere out/'s mount is
# that directory's parent.
mkdir -p "$out"
out=$(cd "$out" && pwd)
export TELEOP_OUT_DIR TELEOP_RUN
TELEOP_OUT_DIR=$(dirname "$out")
TELEOP_RUN=$(basename "$out")
run=$out/run
files=(-f deploy/docker/docker-compose.yml)

t_start=$(date +%s)
# 1. The engine and the base image.
state=$(mktemp)
rc=0
bash deploy/docker/engine.sh --state "$state" || rc=$?
rm -f "$state"
if [ $rc -ne 0 ]; then
  if [ $rc -eq 77 ]; then echo "$me: no Docker engine here (above); nothing was run" >&2; fi
  exit "$rc"
fi
# Compose v1 (Debian 12's docker-compose) or, where only that is installed, v2 (`docker compose`).
if command -v docker-compose >/dev/null 2>&1; then compose=(docker-compose); else compose=(docker compose); fi
dc() { "${compose[@]}" "${files[@]}" "$@"; }

# 2. The image (the layer cache makes an unchanged tree a matter of seconds).
t0=$(date +%s)
if ! dc build master >"$out/build.log" 2>&1 || ! dc build slave >>"$out/build.log" 2>&1; then
  tail -n 20 "$out/build.log" >&2
  echo "$me: FAILED: docker-compose build (log $out/build.log)" >&2
  exit 1
fi
build_s=$(( $(date +%s) - t0 ))
# The build stage alone, tagged for its size (all cached by now).
DOCKER_BUILDKIT=0 docker build -q --target build -t teleop-build:local -f deploy/docker/Dockerfile . \
  >>"$out/build.log" 2>&1 || true
mb() { docker image inspect -f '{{.Size}}' "$1" 2>/dev/null | awk '{ printf "%.0f MB", $1 / 1e6 }'; }
echo "$me: image teleop:local $(mb teleop:local) (build stage teleop-build:local $(mb teleop-build:local)); docker-compose build took ${build_s} s"

# 3. Real time in the containers.
probe=$(bash deploy/docker/engine.sh rt-probe)
case $probe in
  plain) rt="SCHED_FIFO available (CAP_SYS_NICE)" ;;
  rt-runtime*)
    if [ $use_rt -eq 0 ]; then
      rt="SCHED_FIFO would need cpu_rt_runtime ${probe#rt-runtime } (docker-compose.rt.yml), left out (--no-rt)"
    else
    export TELEOP_RT_RUNTIME_US=${probe#rt-runtime }
    files+=(-f deploy/docker/docker-compose.rt.yml)
    rt="SCHED_FIFO available with cpu_rt_runtime ${TELEOP_RT_RUNTIME_US} us per service (docker-compose.rt.yml)"
    fi ;;
  *) rt="SCHED_FIFO NOT available in the containers here (${probe#none: }); the sides run SCHED_OTHER" ;;
esac
echo "$me: $rt"

# 4. A fresh run directory, the invoking user's.
dc down --remove-orphans >/dev/null 2>&1 || true
rm -rf "$run" "$out/report" "$out/summary.txt" "$out/pki"
mkdir -p "$run"
if [ $secured -eq 1 ]; then
  if ! bash deploy/security/make-pki.sh "$out/pki" --protection payload >"$out/pki.log" 2>&1; then
    tail -n 5 "$out/pki.log" >&2
    echo "$me: FAILED: deploy/security/make-pki.sh (log $out/pki.log)" >&2
    exit 1
  fi
  export TELEOP_PKI=$out/pki
  files+=(-f deploy/docker/docker-compose.secure.yml)
fi
chown -R "$uid:$gid" "$out" 2>/dev/null || true
export TELEOP_EXTRA_ARGS=
if [ -n "$duration" ]; then TELEOP_EXTRA_ARGS="--duration $duration"; fi

cid_m=
cid_s=
poller=
# shellcheck disable=SC2317  # invoked by the EXIT trap
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [ -n "$poller" ]; then kill "$poller" 2>/dev/null || true; wait "$poller" 2>/dev/null || true; fi
  # What this run made: its containers and its network (the images stay, as the build cache).
  dc down --remove-orphans -t 5 >/dev/null 2>&1 || true
  chown -R "$uid:$gid" "$out" 2>/dev/null || true
  exit "$rc"
}
trap cleanup EXIT
trap 'echo "$me: interrupted" >&2; exit 130' INT
trap 'echo "$me: terminated" >&2; exit 143' TERM

# 5. Up, detached; then watch.
if ! dc up -d --no-build >"$run/up.log" 2>&1; then
  cat "$run/up.log" >&2
  if grep -q 'rt_runtime_us: invalid argument' "$run/up.log"; then
    echo "$me: the engine's real-time budget ($(cat /sys/fs/cgroup/cpu/docker/cpu.rt_runtime_us 2>/dev/null) us) is taken by other containers (docker ps); or run with --no-rt" >&2
  fi
  echo "$me: FAILED: docker-compose up" >&2
  exit 1
fi
cid_m=$(dc ps -q master)
cid_s=$(dc ps -q slave)
net=$(docker inspect -f '{{range $k, $v := .NetworkSettings.Networks}}{{$k}}{{end}}' "$cid_m")
internal=$(docker network inspect -f '{{.Internal}}' "$net")
echo "$me: master $ip_m and slave $ip_s on network $net (internal: $internal), scenario $TELEOP_SCENARIO"
if [ "${COMPOSE_PROFILES:-}" = monitor ]; then
  echo "$me: monitor: http://127.0.0.1:${TELEOP_MONITOR_PORT:-8080}/ (teleop-monitor, docs/monitor.md)"
fi

pid_of() { docker inspect -f '{{.State.Pid}}' "$1" 2>/dev/null || echo 0; }
running() { [ "$(docker inspect -f '{{.State.Running}}' "$1" 2>/dev/null)" = true ]; }
# The last status line's t of a container (0 before the first).
t_of() {
  docker logs --tail 4 "$1" 2>&1 | awk '{ for (i = 1; i <= NF; i++) if ($i ~ /^t=/) { v = $i; sub(/^t=/, "", v); if (v == "") v = $(i + 1); split(v, a, "/"); t = a[1] } } END { print t + 0 }'
}
wait_t() {  # wait_t CONTAINER T: until its status line shows t >= T (bounded)
  local end=$(( $(date +%s) + limit ))
  while [ "$(date +%s)" -lt "$end" ] && running "$1"; do
    if awk -v a="$(t_of "$1")" -v b="$2" 'BEGIN { exit !(a >= b) }'; then return 0; fi
    sleep 0.2
  done
  return 1
}
wait_text() {  # wait_text CONTAINER TEXT SECONDS
  local end=$(( $(date +%s) + $3 ))
  while [ "$(date +%s)" -lt "$end" ]; do
    if docker logs --tail 20 "$1" 2>&1 | grep -q "$2"; then return 0; fi
    sleep 0.2
  done
  return 1
}

# The interfaces' counters, from each container's network namespace (/proc/PID/net/dev), every
# 0.5 s while it runs; a restarted container's interface starts from 0, so each counter is
# accumulated; a reconnected container gets another interface (eth1): the eth* are summed.
poll() {
  local side cid pid k key v
  declare -A last base cur
  while true; do
    for side in master slave; do
      if [ $side = master ]; then cid=$cid_m; else cid=$cid_s; fi
      pid=$(pid_of "$cid")
      [ "$pid" -gt 0 ] 2>/dev/null || continue
      # shellcheck disable=SC2046
      set -- $(sed -n 's/^ *\(eth[0-9]*\|lo\): *\(.*\)/\1 \2/p' "/proc/$pid/net/dev" 2>/dev/null | awk '{ print $1, $3, $11 }' | tr '\n' ' ')
      while [ $# -ge 3 ]; do
        for k in "$1_rx:$2" "$1_tx:$3"; do
          key=${side}_${k%%:*}
          v=${k#*:}
          if [ -n "${last[$key]:-}" ] && [ "$v" -lt "${last[$key]}" ]; then base[$key]=$(( ${base[$key]:-0} + last[$key] )); fi
          last[$key]=$v
          cur[$key]=$(( ${base[$key]:-0} + v ))
        done
        shift 3
      done
    done
    # What was last read of each: an exited container's namespace is gone.
    for key in "${!cur[@]}"; do echo "$key=${cur[$key]}"; done >"$run/counters.tmp"
    mv "$run/counters.tmp" "$run/counters.txt" 2>/dev/null || true
    sleep 0.5
  done
}
poll &
poller=$!

# The control thread's scheduling class and the locked memory, once the loop runs.
sched=()
look_rt() {
  local side cid pid cls uid_ lck
  for side in master slave; do
    if [ $side = master ]; then cid=$cid_m; else cid=$cid_s; fi
    pid=$(pid_of "$cid")
    cls=$(ps -L -o cls=,rtprio=,comm= -p "$pid" 2>/dev/null | awk '$3 == "control" { print $1 " " $2 }' || true)
    uid_=$(awk '/^Uid:/ { print $2 }' "/proc/$pid/status" 2>/dev/null || true)
    lck=$(awk '/^VmLck:/ { print $2 " " $3 }' "/proc/$pid/status" 2>/dev/null || true)
    sched+=("$side: control thread ${cls:-?} (uid ${uid_:-?}, VmLck ${lck:-?})")
  done
}
wait_t "$cid_s" 1 || true
look_rt
if [ $secured -eq 1 ]; then
  for side in master slave; do
    if [ $side = master ]; then cid=$cid_m; else cid=$cid_s; fi
    ro=writable
    if ! docker exec "$cid" sh -c 'touch /run/teleop/pki/.w' 2>/dev/null; then ro=read-only; fi
    echo "$side: /run/teleop/pki ($ro): $(docker exec "$cid" ls /run/teleop/pki | tr '\n' ' ')" >>"$run/credentials.txt"
  done
  echo "$me: credentials seen in the containers: $(tr '\n' ';' <"$run/credentials.txt")"
fi

# 6. The fault. Its times on the run's clock: the wall-clock time minus the run's start, which
# the first status line of a side gives (its docker timestamp minus the t it shows).
t0=
run_start() {  # run_start CONTAINER: the wall-clock time of the run's t = 0
  local line ts t
  line=$(docker logs -t "$1" 2>&1 | grep -m1 -E ' t= *[0-9.]+/' || true)
  [ -n "$line" ] || return 1
  ts=$(date -d "${line%% *}" +%s.%N) || return 1
  t=$(echo "$line" | sed -E 's/.* t= *([0-9.]+)\/.*/\1/')
  awk -v ts="$ts" -v t="$t" 'BEGIN { printf "%.3f", ts - t }'
}
at() { awk -v w="$1" -v z="$t0" 'BEGIN { if (z == "") print "?"; else printf "%.2f", w - z }'; }
now() { date +%s.%N; }
# until_t T: sleep until the run's clock reads T, from the wall clock (one docker call for t0;
# polling the status lines instead was late by 15 s once, the engine slow under load).
until_t() {
  t0=$(run_start "$cs" || true)
  if [ -z "$t0" ]; then wait_t "$cv" "$1" || true; return; fi
  local s
  s=$(awk -v z="$t0" -v t="$1" -v w="$(now)" 'BEGIN { d = z + t - w; printf "%.3f", (d > 0 ? d : 0) }')
  if [ "$s" = 0.000 ]; then
    echo "$me: warning: the fault comes late (t=$(at "$(now)") s, asked for t=$1 s): this script was slowed (a busy machine or engine)" >&2
  fi
  sleep "$s"
}
fault_note=
case $fault in
  kill-*)
    victim=${fault#kill-}
    if [ "$victim" = slave ]; then cv=$cid_s; cs=$cid_m; survivor=master; else cv=$cid_m; cs=$cid_s; survivor=slave; fi
    until_t 5
    w=$(now)
    docker kill -s KILL "$cv" >/dev/null
    t_kill=$(at "$w")
    echo "$me: docker kill -s KILL $victim at t=$t_kill s"
    if wait_text "$cs" 'SAFE HOLD' 30; then
      echo "$me: the $survivor holds: $(docker logs --tail 20 "$cs" 2>&1 | grep 'SAFE HOLD' | tail -n 1)"
    else
      echo "$me: the $survivor did not report SAFE HOLD within 30 s" >&2
    fi
    w=$(now)
    docker start "$cv" >/dev/null
    t_start_again=$(at "$w")
    echo "$me: docker start $victim at t=$t_start_again s (its second run writes $run/$victim-restart1)"
    fault_note="kill -9 $victim at t=$t_kill s, docker start at t=$t_start_again s" ;;
  partition-*)
    victim=${fault#partition-}
    if [ "$victim" = slave ]; then cv=$cid_s; cs=$cid_m; ip_v=$ip_s; else cv=$cid_m; cs=$cid_s; ip_v=$ip_m; fi
    until_t 5
    docker network disconnect "$net" "$cv"
    w0=$(now)
    echo "$me: docker network disconnect $net $victim at t=$(at "$w0") s"
    sleep 4
    w1=$(now)
    docker network connect --ip "$ip_v" "$net" "$cv"
    w2=$(now)
    cut=$(awk -v a="$w0" -v c="$w2" 'BEGIN { printf "%.2f", c - a }')
    echo "$me: docker network connect --ip $ip_v $net $victim: connected again at t=$(at "$w2") s (connect took $(awk -v b="$w1" -v c="$w2" 'BEGIN { printf "%.2f", c - b }') s; cut for $cut s)"
    fault_note="the $victim cut off the bridge from t=$(at "$w0") s to t=$(at "$w2") s ($cut s)" ;;
esac

# 7. Both sides to their end (bounded).
end=$(( $(date +%s) + limit ))
while { running "$cid_m" || running "$cid_s"; } && [ "$(date +%s)" -lt "$end" ]; do sleep 0.5; done
timed_out=0
if running "$cid_m" || running "$cid_s"; then
  timed_out=1
  echo "$me: timeout after ${limit}s: stopping the containers" >&2
  docker stop -t 10 "$cid_m" "$cid_s" >/dev/null 2>&1 || true
fi
kill "$poller" 2>/dev/null || true
wait "$poller" 2>/dev/null || true
poller=
code_m=$(docker inspect -f '{{.State.ExitCode}}' "$cid_m")
code_s=$(docker inspect -f '{{.State.ExitCode}}' "$cid_s")
docker logs "$cid_m" >"$run/master.log" 2>&1 || true
docker logs "$cid_s" >"$run/slave.log" 2>&1 || true
# counter SIDE_IF_DIR: IF eth sums eth0, eth1, ...
counter() {
  local side=${1%%_*} rest=${1#*_}
  local ifc=${rest%_*} dir=${rest##*_}
  if [ "$ifc" = eth ]; then
    awk -F= -v p="^${side}_eth[0-9]+_${dir}\$" '$1 ~ p { n += $2; any = 1 } END { if (any) print n }' "$run/counters.txt" 2>/dev/null
  else
    sed -n "s/^$1=//p" "$run/counters.txt" 2>/dev/null | head -n 1
  fi
}
{
  echo "network=$net"
  echo "internal=$internal"
  echo "master_ip=$ip_m"
  echo "slave_ip=$ip_s"
  for side in master slave; do
    for c in eth_tx eth_rx lo_tx lo_rx; do echo "${side}_${c}_packets=$(counter "${side}_$c")"; done
  done
  echo "master_exit=$code_m"
  echo "slave_exit=$code_s"
  echo "realtime=$rt"
  for s in "${sched[@]}"; do echo "sched=$s"; done
  echo "image_mb=$(mb teleop:local | cut -d' ' -f1)"
  echo "build_stage_mb=$(mb teleop-build:local | cut -d' ' -f1)"
  echo "build_s=$build_s"
} >"$run/bridge.txt"
echo "$me: exits: master $code_m, slave $code_s; ${sched[*]}"
for side in master slave; do
  w=$(grep -h -m1 -E 'SCHED_FIFO not available|mlockall failed' "$run/$side.log" || true)
  if [ -n "$w" ]; then echo "$me: $w"; fi
done
echo "$me: across the bridge: master eth sent $(counter master_eth_tx) / received" \
  "$(counter master_eth_rx) packets, slave eth sent $(counter slave_eth_tx) / received" \
  "$(counter slave_eth_rx); loopback: master $(counter master_lo_tx), slave $(counter slave_lo_tx)" \
  "(read every 0.5 s while each runs)"
rm -f "$run/counters.txt"

# One side's figure: the first number after "KEY": (flat, or the first of a one-line object).
json_num() { sed -n "s/.*\"$2\": *{\{0,1\}[^0-9-]*\(-\{0,1\}[0-9][0-9.eE+-]*\).*/\1/p" "$1" 2>/dev/null | head -n 1 || true; }
json_sub() { sed -n "s/.*\"$2\": *{[^}]*\"$3\": *\(-\{0,1\}[0-9][0-9.eE+-]*\).*/\1/p" "$1" 2>/dev/null | head -n 1 || true; }
side_line() {  # side_line DIR: the side's own figures
  local sj=$1/side.json
  [ -f "$sj" ] || { echo "$(basename "$1"): no side.json"; return; }
  echo "$(basename "$1"): steps $(json_num "$sj" steps), first_step $(json_num "$sj" first_step)," \
    "deadline_miss_ratio $(json_num "$sj" deadline_miss_ratio), delay_est_error_ms p99" \
    "$(json_sub "$sj" delay_est_error_ms p99), shim datagrams $(json_sub "$sj" shim datagrams)," \
    "holds $(json_sub "$sj" safety hold_entries) ($(json_sub "$sj" safety hold_s) s)," \
    "resumes $(json_sub "$sj" safety resumes), peer_gone $(sed -n 's/.*"peer_gone": *\(.*\),$/\1/p' "$sj" | head -n 1)"
}

# From a side's 2 Hz status lines: when it first showed SAFE HOLD, and when it first showed plain
# control again (neither SAFE HOLD nor resuming) after that.
hold_window() {
  awk '{ t = ""; for (i = 1; i <= NF; i++) if ($i ~ /^t=/) { v = $i; sub(/^t=/, "", v); if (v == "") v = $(i + 1); split(v, a, "/"); t = a[1] } }
       t == "" { next }
       /SAFE HOLD/ && a0 == "" { a0 = t }
       a0 != "" && b0 == "" && !/SAFE HOLD|resuming/ { b0 = t }
       END { if (a0 != "") printf "status lines: SAFE HOLD from t=%s s, plain control again at t=%s s", a0, (b0 == "" ? "?" : b0); else printf "status lines: no SAFE HOLD" }' "$1"
}

fail=0
if [ $timed_out -eq 1 ]; then fail=1; fi
[ "$code_m" = 0 ] || fail=1
[ "$code_s" = 0 ] || fail=1
for d in "$run"/master "$run"/slave "$run"/*-restart*; do
  [ -d "$d" ] && echo "$me: $(side_line "$d")" | tee -a "$out/summary.txt"
done
if [ -n "$fault" ]; then
  for side in master slave; do echo "$me: $side: $(hold_window "$run/$side.log")" | tee -a "$out/summary.txt"; done
fi
for d in "$run"/*-restart*; do
  [ -d "$d" ] || continue
  side=$(basename "$d" | sed 's/-restart.*//')
  echo "$me: $(basename "$d"): $(grep -m1 'rejoining' "$run/$side.log" || echo 'no "rejoining" line')" | tee -a "$out/summary.txt"
done

# 8. The report, in a container of the same image (no host build needed).
if [ $report -eq 1 ] && [ -f "$run/master/recording.mcap" ] && [ -f "$run/slave/recording.mcap" ]; then
  if dc run --rm -T report >"$out/report.log" 2>&1; then
    metrics=$(ls "$out"/report/*-networked/metrics.json 2>/dev/null | head -n 1 || true)
    if [ -n "$metrics" ]; then
      line="bounded $(sed -n 's/.*"bounded": *\([a-z]*\).*/\1/p' "$metrics" | head -n 1), rms_error_late_rad $(json_num "$metrics" rms_error_late_rad), delay_est_error_ms p99 $(json_sub "$metrics" delay_est_error_ms p99), deadline misses master $(json_num "$run/master/side.json" deadline_miss_ratio) slave $(json_num "$run/slave/side.json" deadline_miss_ratio), slave shim datagrams $(json_sub "$run/slave/side.json" shim datagrams), master $(json_sub "$run/master/side.json" shim datagrams)"
      case $fault in
        kill-*) echo "$me: merged (partial: the ${fault#kill-}'s half ends at the kill; its second run is $run/${fault#kill-}-restart1): $line" | tee -a "$out/summary.txt" ;;
        *) echo "$me: merged: $line" | tee -a "$out/summary.txt" ;;
      esac
    fi
    echo "$me: report in $out/report/report.md (figures $out/report/*.png; metrics ${metrics:-none})"
    traj=$(ls "$out"/report/*-networked/trajectory.csv 2>/dev/null | head -n 1 || true)
    if [ -n "$fault" ] && [ -n "$traj" ]; then
      # The safety layer's modes, every 10 ms of the merged trajectory: 0 control, 1 hold, 2 resuming.
      modes=$(awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) { if ($i == "mode_m") a = i; if ($i == "mode_s") b = i }; next }
        NR == 2 { pm = $a; ps = $b; next }
        $a != "" && $a != pm { printf "master %s->%s at t=%.2f; ", pm, $a, $1; pm = $a }
        $b != "" && $b != ps { printf "slave %s->%s at t=%.2f; ", ps, $b, $1; ps = $b }' "$traj")
      echo "$me: modes (0 control, 1 hold, 2 resuming; every 10 ms): ${modes:-none changed}" | tee -a "$out/summary.txt"
    fi
    grep -h 'unfinished' "$out/report.log" | sed "s/^/$me: /" | tee -a "$out/summary.txt" || true
  else
    tail -n 10 "$out/report.log" >&2
    echo "$me: FAILED: teleop-report (log $out/report.log)" >&2
    fail=1
  fi
fi
echo "$me: ${fault_note:+$fault_note; }$rt; wall time $(( $(date +%s) - t_start )) s; outputs $run"
if [ $fail -ne 0 ]; then
  for side in master slave; do echo "$me: the end of $run/$side.log:" >&2; tail -n 5 "$run/$side.log" >&2; done
  echo "$me: FAILED" >&2
  exit 1
fi
