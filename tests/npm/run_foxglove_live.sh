#!/usr/bin/env bash
# CTest monitor_foxglove (docs/monitor.md#foxglove-and-lichtblick): a live teleop-monitor read by
# npm's @foxglove/ws-protocol client (tests/npm/foxglove_client.mjs). Installs
# @foxglove/ws-protocol, ws and protobufjs once into BUILD_DIR/npm-foxglove (pinned versions;
# reused while they stay the same), starts the monitor and a real Case 1 pair on loopback (two
# processes through the netem shim, a DDS domain of its own), and while the pair runs the node
# client subscribes to every channel the monitor advertises for CLIENT_SECONDS (default 8) and
# decodes every message with the advertised schemas. Checks: the channels and their schemas, the
# rates, nothing that does not decode, log time = the step's time, the frames' angles = the
# state's q, the monitor's JSON stream still served (it counts the Foxglove client); at the end
# every state message against the side's own recording at the same step (teleop-ws-probe
# compare, per side). Prints the figures (channels, messages per second, agreement, the pair's
# deadline misses).
#
#   run_foxglove_live.sh SOURCE_DIR BUILD_DIR OUT_DIR
#
# Exit 0 when every check holds, 1 otherwise, 77 (skip) without node/npm or a reachable registry.
set -euo pipefail
src=$(cd "${1:?usage: run_foxglove_live.sh SOURCE_DIR BUILD_DIR OUT_DIR}" && pwd)
build=$(cd "${2:?usage: run_foxglove_live.sh SOURCE_DIR BUILD_DIR OUT_DIR}" && pwd)
out=${3:?usage: run_foxglove_live.sh SOURCE_DIR BUILD_DIR OUT_DIR}
me=monitor_foxglove
repo=$(cd "$src/../.." && pwd)
client_s=${CLIENT_SECONDS:-8}
packages=(@foxglove/ws-protocol@0.8.0 ws@8.23.4 protobufjs@8.8.1)
prefix=$build/npm-foxglove

source "$src/npm_tools.sh"

probe=$build/tests/system/teleop-ws-probe
monitor_bin=$build/common/tools/teleop-monitor
rm -rf "$out"
mkdir -p "$out/run"
out=$(cd "$out" && pwd)
source "$repo/deploy/lib/pair.sh"     # stops the sides on any exit; pair_at_exit
source "$repo/deploy/lib/monitor.sh"  # monitor_start, monitor_stop
domain=$(pair_domain 200 219)

fail=0
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "$me: ok: $what"; else echo "$me: FAILED: $what" >&2; fail=1; fi
}
ge() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }'; }
# The value of KEY in a channel's line of the client's summary: channel TOPIC KEY
channel() {
  node -e 'const j = JSON.parse(require("fs").readFileSync(process.argv[1]));
    const c = j.channels.find((c) => c.topic === process.argv[2]);
    console.log(c ? c[process.argv[3]] : "");' "$out/client.json" "$1" "$2"
}
jq_node() {  # jq_node FILE EXPR (EXPR on `j`)
  node -e 'const j = JSON.parse(require("fs").readFileSync(process.argv[1])); console.log(eval(process.argv[2]));' "$1" "$2"
}

monitor_start "$out/monitor.log" "$monitor_bin" --domain "$domain" --peer 127.0.0.1 \
  --interface 127.0.0.1 --listen 127.0.0.1:0 || { cat "$out/monitor.log" >&2; exit 1; }
pair_at_exit monitor_stop
common=(--scenario "$repo/deploy/scenarios/case1_free_motion.pbtxt" --domain "$domain"
        --peer 127.0.0.1 --interface 127.0.0.1 --duration $(( client_s + 12 )) --wait-timeout 30)
pair_start slave "$out/run/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$out/run/slave"
pair_start master "$out/run/master.log" "$build/master/teleop-master" "${common[@]}" --out "$out/run/master"
check "the monitor sees both sides running" \
  "$probe" wait --port "$MONITOR_PORT" --timeout 40 --expect master.data=true \
  --expect slave.data=true > "$out/frame-running.json"

node_rc=0
node "$src/foxglove_client.mjs" "$prefix" "ws://127.0.0.1:$MONITOR_PORT" "$client_s" "$out/client" \
  > "$out/client.out" 2> "$out/client.err" &
node_pid=$!
sleep 2
check "meanwhile the JSON stream goes on and counts the Foxglove client" \
  "$probe" wait --port "$MONITOR_PORT" --timeout 10 --expect monitor.foxglove_clients=1 \
  --expect slave.data=true > "$out/frame-with-client.json"
wait "$node_pid" || node_rc=$?
cp "$out/client/client.json" "$out/client.json" 2>/dev/null || true
cat "$out/client.err" >&2
check "the npm client connected, subscribed to every channel and decoded every message (exit $node_rc)" \
  test "$node_rc" -eq 0
"$probe" get --port "$MONITOR_PORT" > "$out/frame-after.json" || true
fox_dropped=$(jq_node "$out/frame-after.json" 'j.monitor.foxglove_dropped' 2>/dev/null || echo "?")

rc=0
pair_wait --timeout 120 || rc=$?
check "the pair ran to its end" test "$rc" -eq 0
monitor_stop
check "SIGTERM: the monitor exits 0 ($MONITOR_RC)" test "$MONITOR_RC" -eq 0
[ -s "$out/client.json" ] || { echo "$me: FAILED: no summary from the client" >&2; exit 1; }

echo "$me: serverInfo: $(jq_node "$out/client.json" 'JSON.stringify(j.serverInfo)')"
echo "$me: channels the npm client saw (topic, schema, messages, per second over ${client_s} s):"
jq_node "$out/client.json" 'j.channels.map((c) => `  ${c.topic} ${c.schemaName} ${c.messages} msgs ${c.rate_hz.toFixed(1)} /s (schema files: ${c.schemaFiles.join(" ")})`).join("\n")'
check "six channels: /master and /slave state, tf, safety" test \
  "$(jq_node "$out/client.json" 'j.channels.map((c) => c.topic + "=" + c.schemaName).sort().join(" ")')" = \
  "/master/safety=teleop.channels.SafetyEvent /master/state=teleop.channels.JointState /master/tf=foxglove.FrameTransforms /slave/safety=teleop.channels.SafetyEvent /slave/state=teleop.channels.JointState /slave/tf=foxglove.FrameTransforms"
for side in master slave; do
  r=$(channel "/$side/state" rate_hz)
  check "/$side/state: every sample the monitor gets, about 1 kHz ($r /s >= 500)" ge "$r" 500
  r=$(channel "/$side/tf" rate_hz)
  check "/$side/tf: once per display tick, about 50 Hz ($r /s >= 25)" ge "$r" 25
  n=$(channel "/$side/safety" messages)
  check "/$side/safety: the first sample's mode at least ($n messages >= 1)" ge "$n" 1
done
check "every state message's log time is its step's time (t_send)" test \
  "$(jq_node "$out/client.json" 'j.log_time_checks.mismatched')" = 0
tfd=$(jq_node "$out/client.json" 'j.tf_vs_state.max_abs_diff_rad')
check "the frames' joint angles are the state's q at the same step ($tfd rad <= 1e-12)" \
  awk -v d="$tfd" 'BEGIN { exit !(d <= 1e-12) }'

echo "$me: agreement with each side's recording (q at the same step):"
for side in master slave; do
  rec=$out/run/$side/recording.mcap
  [ -f "$rec" ] || rec=$out/run/$side/recording.pb
  cmp_rc=0
  "$probe" compare --side "$side" --frames "$out/client/${side}_state.csv" --recording "$rec" \
    --tol 1e-12 > "$out/compare-$side.json" || cmp_rc=$?
  echo "  $side ($(basename "$rec")): $(cat "$out/compare-$side.json")"
  check "$side: every state message equals the recording at its step (tol 1e-12)" test "$cmp_rc" -eq 0
  missing=$(sed -n 's/.*"not_in_recording": \([0-9]*\).*/\1/p' "$out/compare-$side.json")
  check "$side: every state message's step is in the recording ($missing not)" test "${missing:-1}" = 0
done

echo "$me: the pair's deadline misses with the Foxglove client on for ${client_s} s of the run:"
for side in master slave; do
  node -e 'const j = JSON.parse(require("fs").readFileSync(process.argv[1]));
    console.log(`  ${process.argv[2]}: ${j.deadline_misses} of ${j.steps} steps (${(100 * j.deadline_miss_ratio).toFixed(3)} %)`);' \
    "$out/run/$side/side.json" "$side"
done
echo "$me: messages dropped for the Foxglove client (monitor.foxglove_dropped): $fox_dropped"
[ "$fail" -eq 0 ] && echo "$me: all checks passed"
exit "$fail"
