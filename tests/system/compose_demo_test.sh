#!/usr/bin/env bash
# CTest compose_demo (docs/compose.md): the compose pair built and run for real.
# deploy/compose-demo.sh runs master and slave as two containers on an internal bridge, Case 1
# with the paper's jitter for 20 s through the shims, and teleop-report in a container; then the
# checks: both sides exited 0 with complete files; the loop stayed bounded; rms_error_late_rad
# <= 0.05 rad (the host pair's goal); delay_est_error_ms p99 <= 2 ms (the goal, 1 ms, is printed
# as met or not: below); each side's shim saw
# more than 10000 datagrams and each container's eth0 sent and received more than 10000 packets
# while its loopback stayed silent (the traffic crossed the bridge); the network is internal;
# the files belong to the invoking user: under sudo SUDO_UID, as plain root (CI) uid 65534, so
# that the change of user inside the containers is exercised too (as another user, with the
# capabilities kept); and nothing of the run is left (containers, network). It prints the
# SCHED_FIFO status and the figures.
#
#   tests/system/compose_demo_test.sh OUT_DIR
#
# An engine this test started is stopped when it ends, by its process id; one that was running
# is left alone. Images are kept: the layer cache makes a second run's build a few seconds.
# Exit 0 when every check holds, 1 otherwise, 77 (skip) where no engine can be had (not root and
# none answers, docker.io not installable, dockerd does not start), with the reason.
set -euo pipefail
me=compose_demo
out=${1:?usage: compose_demo_test.sh OUT_DIR}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)

# shellcheck source=compose_engine.sh
. "$here/compose_engine.sh"
compose_engine_up "$me"

# Whose files: the invoking user's.
if [ "$(id -u)" -eq 0 ] && [ -z "${SUDO_UID:-}" ]; then
  export SUDO_UID=65534 SUDO_GID=65534
fi
want_uid=${SUDO_UID:-$(id -u)}

rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)
export COMPOSE_PROJECT_NAME=teleop-test TELEOP_NET=172.28.78
t0=$(date +%s)
rc=0
RUN_TIMEOUT=200 bash "$repo/deploy/compose-demo.sh" --out "$out" --duration 20 || rc=$?
wall=$(( $(date +%s) - t0 ))

fail=0
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "$me: ok: $what"; else echo "$me: FAILED: $what" >&2; fail=1; fi
}
json_num() { sed -n "s/.*\"$2\": *{\{0,1\}[^0-9-]*\(-\{0,1\}[0-9][0-9.eE+-]*\).*/\1/p" "$1" | head -n 1; }
json_sub() { sed -n "s/.*\"$2\": *{[^}]*\"$3\": *\(-\{0,1\}[0-9][0-9.eE+-]*\).*/\1/p" "$1" | head -n 1; }
le() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 <= b + 0) }'; }
gt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 > b + 0) }'; }
val() { sed -n "s/^$1=//p" "$out/run/bridge.txt" 2>/dev/null | head -n 1; }

check "deploy/compose-demo.sh exited 0 (exit $rc, ${wall} s)" test $rc -eq 0
check "the network was internal ($(val internal))" test "$(val internal)" = true
for side in master slave; do
  sj=$out/run/$side/side.json
  check "$side exited 0 ($(val ${side}_exit))" test "$(val ${side}_exit)" = 0
  for f in side.json metrics.json recording.mcap packets_in.csv; do
    check "$side/$f exists" test -s "$out/run/$side/$f"
  done
  [ -f "$sj" ] || continue
  steps=$(json_num "$sj" steps)
  check "$side ran 20 s ($steps steps)" test "$steps" = 20000
  datagrams=$(json_sub "$sj" shim datagrams)
  check "$side: its shim saw $datagrams datagrams (> 10000)" gt "$datagrams" 10000
  miss=$(json_num "$sj" deadline_miss_ratio)
  check "$side: deadline_miss_ratio $miss < 0.05" le "$miss" 0.05
  for c in eth_tx eth_rx; do
    n=$(val "${side}_${c}_packets")
    check "$side's $c: $n packets across the bridge (> 10000)" gt "$n" 10000
  done
  lo=$(val "${side}_lo_tx_packets")
  check "$side's loopback: $lo packets (none)" test "$lo" = 0
done
metrics=$(ls "$out"/report/*-networked/metrics.json 2>/dev/null | head -n 1 || true)
if [ -n "$metrics" ]; then
  bounded=$(sed -n 's/.*"bounded": *\([a-z]*\).*/\1/p' "$metrics" | head -n 1)
  rms=$(json_num "$metrics" rms_error_late_rad)
  p99=$(json_sub "$metrics" delay_est_error_ms p99)
  check "bounded is $bounded" test "$bounded" = true
  check "rms_error_late_rad $rms <= 0.05" le "$rms" 0.05
  # The goal is 1 ms (met on a quiet machine: 0.63 ms in make compose-demo's cold run). Under
  # load from other processes the containers' threads that are not real-time (listener, shim,
  # publisher) wake later than the same threads of the netns pair: 0.89 to 1.21 ms against 0.72
  # to 0.81 back to back (docs/compose.md). The test guards the estimate itself (a broken one is
  # off by milliseconds to seconds), not that noise: it fails above 2 ms and says where it stood.
  check "delay_est_error_ms p99 $p99 <= 2 (goal 1: $(awk -v a="$p99" 'BEGIN { print (a <= 1 ? "met" : "not met under this load") }'))" le "$p99" 2
  check "report.md written" test -s "$out/report/report.md"
else
  check "teleop-report wrote $out/report/<controller>-networked/metrics.json" false
fi
# The files are the invoking user's (uid $want_uid), not root's.
if [ -d "$out/run" ]; then
  others=$(find "$out/run" "$out/report" ! -uid "$want_uid" 2>/dev/null | head -n 3 | tr '\n' ' ')
  check "every output belongs to uid $want_uid${others:+ (not: $others)}" test -z "$others"
fi
# Nothing of the run is left: the compose project's containers and network are gone.
left=$(docker ps -aq --filter "label=com.docker.compose.project=$COMPOSE_PROJECT_NAME" | tr '\n' ' ')
check "no container left${left:+ ($left)}" test -z "$left"
nets=$(docker network ls -q --filter "label=com.docker.compose.project=$COMPOSE_PROJECT_NAME" | tr '\n' ' ')
check "no network left${nets:+ ($nets)}" test -z "$nets"

echo "$me: $(val realtime)"
sed -n 's/^sched=/compose_demo: /p' "$out/run/bridge.txt" 2>/dev/null || true
echo "$me: image $(val image_mb) MB (build stage $(val build_stage_mb) MB), build $(val build_s) s, wall ${wall} s"
if [ -f "$out/summary.txt" ]; then cat "$out/summary.txt"; fi
if [ $fail -ne 0 ]; then exit 1; fi
echo "$me: passed (outputs in $out)"
