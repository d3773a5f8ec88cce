#!/usr/bin/env bash
# CTest pair_lib_sigint and soak_sigint: a script that starts a master + slave pair through
# deploy/lib/pair.sh, interrupted with SIGINT in the middle of the run. Checks: the script exits
# 130; both sides are gone (their PIDs, and no process left whose command line names this test's
# output directory); both sides' files are complete (side.json and metrics.json written, side.json
# says a signal stopped the side, teleop-report reads both recordings to their footers).
#
#   tests/system/pair_sigint_test.sh lib|soak|netns BUILD_DIR OUT_DIR
#
# lib: a small driver (written into OUT_DIR) that sources pair.sh, starts a 60 s Case 1 pair and
# calls pair_wait. soak: tests/stress/soak.sh --minutes 1 --floor-seconds 0. netns:
# deploy/netns/run-pair.sh with a 60 s run (root only, else exit 77); also checks that it wrote
# netns.txt with what it had (run=stopped, the veth counters) and removed both namespaces.
# Exit 0 when every check holds, 1 otherwise, 2 on bad usage.
set -euo pipefail
me=pair_sigint_test
usage="usage: pair_sigint_test.sh lib|soak|netns BUILD_DIR OUT_DIR"
what=${1:?$usage}
build=$(cd "${2:?$usage}" && pwd)
out=${3:?$usage}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
report_bin=$build/common/tools/teleop-report

rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)

case $what in
  lib)
    run=$out/run
    cat > "$out/driver.sh" <<EOF
set -euo pipefail
source "$repo/deploy/lib/pair.sh"
domain=\$(pair_domain 200 229)
common=(--scenario "$repo/deploy/scenarios/case1_free_motion.pbtxt" --domain "\$domain"
        --peer 127.0.0.1 --interface 127.0.0.1 --duration 60 --quiet --wait-timeout 30)
mkdir -p "$run"
pair_start slave "$run/slave.log" "$build/slave/teleop-slave" "\${common[@]}" --out "$run/slave"
pair_start master "$run/master.log" "$build/master/teleop-master" "\${common[@]}" --out "$run/master"
echo "\${PAIR_PID[master]} \${PAIR_PID[slave]}" > "$out/pids"
pair_wait
echo "driver: both sides ran to the end (not expected here)"
EOF
    cmd=(bash "$out/driver.sh")
    ;;
  soak)
    run=$out/soak/run
    cmd=(bash "$repo/tests/stress/soak.sh" --build "$build" --out "$out/soak" --minutes 1
         --floor-seconds 0 --domain $(( 200 + $$ % 30 )))
    ;;
  netns)
    if [ "$(id -u)" -ne 0 ]; then
      echo "$me: skipped: netns needs root to create network namespaces (uid $(id -u))"
      exit 77
    fi
    run=$out/run
    cmd=(env RUN_PAIR_TIMEOUT=150 bash "$repo/deploy/netns/run-pair.sh" "$build" "$run"
         --duration 60 --quiet --wait-timeout 30)
    ;;
  *) echo "$me: first argument '$what': expected lib, soak or netns" >&2; exit 2 ;;
esac

# Job control on: a background job then keeps SIGINT (without it bash starts the script with
# SIGINT ignored, and an ignored signal cannot be trapped).
set -m
"${cmd[@]}" > "$out/script.log" 2>&1 &
script=$!
set +m

fail=0
check() {  # DESCRIPTION COMMAND...
  local d=$1
  shift
  if "$@"; then echo "$me: ok: $d"; else echo "$me: FAILED: $d" >&2; fail=1; fi
}
# Mid-run: both recordings hold steps (each has grown past 64 kB: a few hundred steps after its
# header), then 2 s more.
size() { stat -c %s "$1" 2>/dev/null || echo 0; }
started=0
for _ in $(seq 900); do
  if [ "$(size "$run/master/recording.mcap")" -gt 65536 ] && [ "$(size "$run/slave/recording.mcap")" -gt 65536 ]; then
    started=1
    break
  fi
  kill -0 "$script" 2>/dev/null || break
  sleep 0.1
done
if [ $started = 0 ] && ! kill -0 "$script" 2>/dev/null; then
  rc=0
  wait "$script" || rc=$?
  if [ "$rc" = 77 ]; then
    echo "$me: skipped: the script could not run here (exit 77):"
    sed 's/^/  | /' "$out/script.log"
    exit 77
  fi
fi
check "both sides are in their run (recordings past 64 kB)" test $started = 1
sleep 2
# The sides' PIDs: the children of the script (soak.sh) or what the driver wrote down.
pids=$(ps -o pid= --ppid "$script" | tr '\n' ' ')
echo "$me: SIGINT to the script (PID $script; its children: $pids)"
t0=$(date +%s%N)
kill -INT "$script"
rc=0
wait "$script" || rc=$?
t1=$(date +%s%N)
echo "$me: the script exited $rc after $(( (t1 - t0) / 1000000 )) ms; its output:"
sed 's/^/  | /' "$out/script.log"
[ -s "$out/pids" ] && pids="$pids $(cat "$out/pids")"

check "the script's exit code is 130 (got $rc)" test "$rc" = 130
gone=1
for p in $pids; do
  if [ -d "/proc/$p" ] && grep -qa -- "$out" "/proc/$p/cmdline" 2>/dev/null; then
    echo "$me: PID $p is still running: $(tr '\0' ' ' < "/proc/$p/cmdline")" >&2
    gone=0
  fi
done
check "the sides' PIDs ($pids) are gone" test $gone = 1
left=""
for d in /proc/[0-9]*; do
  if grep -qa -- "$out/" "$d/cmdline" 2>/dev/null; then left+=" ${d#/proc/}"; fi
done
check "no process names $out in its command line${left:+ (left:$left)}" test -z "$left"
check "the script said both sides were stopped" grep -q "pair: stopped: master exit" "$out/script.log"
for side in master slave; do
  sj=$run/$side/side.json
  check "$side: side.json written" test -s "$sj"
  check "$side: metrics.json written" test -s "$run/$side/metrics.json"
  if [ -s "$sj" ]; then
    check "$side: side.json says a signal stopped it" \
      bash -c "grep -q '\"stopped\": {' '$sj'"
    steps=$(sed -n 's/^  "steps": \([0-9]*\),$/\1/p' "$sj")
    check "$side: it ran ${steps:-no} steps, stopped before the 60 s end" \
      awk -v s="${steps:-0}" 'BEGIN { exit !(s > 500 && s < 60000) }'
  fi
done
if [ -s "$run/master/side.json" ] && [ -s "$run/slave/side.json" ]; then
  rrc=0
  "$report_bin" "$run" --out "$out/report" > "$out/report.log" 2>&1 || rrc=$?
  check "teleop-report reads the interrupted run (exit $rrc)" test $rrc = 0
  check "both recordings end with their footer" bash -c "! grep -q -E 'truncated|unfinished' '$out/report.log'"
fi
if [ "$what" = netns ]; then
  nt=$run/netns.txt
  check "run-pair.sh wrote netns.txt though interrupted" test -s "$nt"
  if [ -s "$nt" ]; then
    check "netns.txt says the run was stopped" grep -qx "run=stopped" "$nt"
    tx=$(sed -n 's/^master_veth_tx_packets=//p' "$nt")
    check "netns.txt has the veth counters (master sent ${tx:-no} packets)" \
      awk -v n="${tx:-0}" 'BEGIN { exit !(n > 100) }'
    for ns in $(sed -n 's/^\(master\|slave\)_ns=//p' "$nt"); do
      check "namespace $ns is gone" bash -c "! ip netns list | grep -qw '$ns'"
    done
  fi
fi
if [ $fail != 0 ]; then
  for side in master slave; do
    [ -f "$run/$side.log" ] && { echo "$me: the end of $run/$side.log:" >&2; tail -n 5 "$run/$side.log" >&2; }
  done
  exit 1
fi
echo "$me: passed ($what; files in $out)"
