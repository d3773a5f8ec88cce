#!/usr/bin/env bash
# The main job: master and slave as two processes on this host, over UDP through the netem shim,
# Case 1 with the paper's jitter; then the report, and an offline replay of the run's recorded
# per-packet delays in teleop-sim packet mode, compared with the networked trajectory.
set -euo pipefail
build=${1:-build}
scenario=${SCENARIO:-deploy/scenarios/case1_free_motion.pbtxt}
out=out/demo
domain=$(( ($$ % 100) + 100 ))   # a domain of its own: other runs on this host do not interfere

rm -rf "$out"
mkdir -p "$out/run"
echo "demo: slave and master on 127.0.0.1, DDS domain $domain, scenario $scenario"
"$build/slave/teleop-slave" --scenario "$scenario" --domain "$domain" --peer 127.0.0.1 \
  --interface 127.0.0.1 --out "$out/run/slave" 2> "$out/run/slave.log" &
slave=$!
trap 'kill $slave 2>/dev/null || true' EXIT
"$build/master/teleop-master" --scenario "$scenario" --domain "$domain" --peer 127.0.0.1 \
  --interface 127.0.0.1 --out "$out/run/master"
wait $slave
trap - EXIT
tail -n 1 "$out/run/slave.log"

# The replay: the same scenario in teleop-sim's packet mode, each direction replaying the delays
# and drops the shims recorded (slave: forward, master: backward).
awk -v fwd="$PWD/$out/run/slave/packets_in.csv" -v bwd="$PWD/$out/run/master/packets_in.csv" '
  /^network \{/ { skip = 1; next }
  skip && /^\}/ { skip = 0; next }
  !skip { print }
  END {
    print "network {"
    print "  channel: PACKET"
    print "  forward { trace_file: \"" fwd "\" reorder: INDEPENDENT }"
    print "  backward { trace_file: \"" bwd "\" reorder: INDEPENDENT }"
    print "}"
  }' "$scenario" > "$out/replay.pbtxt"
"$build/common/tools/teleop-sim" --scenario "$out/replay.pbtxt" --out "$out/replay-run" -q

"$build/common/tools/teleop-report" "$out/run" "$out/replay-run" --out "$out" \
  --label networked --label replay \
  --title "Case 1 over Fast DDS through the netem shim (paper jitter), and its offline replay"
"$build/common/tools/teleop-compare" "$out/networked" "$out/replay" > "$out/replay_vs_networked.json"
echo "demo: networked vs offline replay: $(cat "$out/replay_vs_networked.json")"
echo "demo: report in $out/report.md (figures $out/*.png; metrics $out/networked/metrics.json, $out/replay/metrics.json)"
