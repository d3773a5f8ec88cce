#!/usr/bin/env bash
# The main job: master and slave as two processes on this host, over UDP through the netem shim,
# Case 1 with the paper's jitter; then the report, and an offline replay of the run's recorded
# per-packet delays in teleop-sim packet mode, compared with the networked trajectory.
# Environment: SCENARIO (default Case 1), CONTROLLER (a law for both sides and the replay:
# aftc, ftc, pd, wave, tdpa; default the scenario's), DURATION (seconds, for both sides and the
# replay; default the scenario's), OUT (default out/demo).
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$here/lib/pair.sh"  # pair_start, pair_wait; stops both sides on Ctrl-C, TERM or an error
source "$here/lib/monitor.sh"  # monitor_start, monitor_stop
scenario=${SCENARIO:-deploy/scenarios/case1_free_motion.pbtxt}
out=${OUT:-out/demo}
run=()  # the law and the duration, for both sides and the replay
[ -z "${CONTROLLER:-}" ] || run+=(--controller "$CONTROLLER")
[ -z "${DURATION:-}" ] || run+=(--duration "$DURATION")
domain=$(pair_domain 100 199)  # a domain of its own: other runs on this host do not interfere

rm -rf "$out"  # before either side starts: nothing writes here yet
mkdir -p "$out/run"
echo "demo: slave and master on 127.0.0.1, DDS domain $domain, scenario $scenario${CONTROLLER:+, controller $CONTROLLER}"
common=(--scenario "$scenario" "${run[@]}" --domain "$domain" --peer 127.0.0.1 --interface 127.0.0.1)

# The live page (teleop-monitor, docs/monitor.md) beside the pair, on this host's loopback:
# port TELEOP_MONITOR_PORT (default 8080), or any free one when that is taken. MONITOR=0: none.
if [ "${MONITOR:-1}" != 0 ] && [ -x "$build/common/tools/teleop-monitor" ]; then
  started=0
  for listen in "127.0.0.1:${TELEOP_MONITOR_PORT:-8080}" 127.0.0.1:0; do
    if monitor_start "$out/run/monitor.log" "$build/common/tools/teleop-monitor" --domain "$domain" \
      --peer 127.0.0.1 --interface 127.0.0.1 --listen "$listen"; then started=1; break; fi
  done
  if [ $started = 1 ]; then
    pair_at_exit monitor_stop
    echo "demo: live page of the run: $MONITOR_URL (teleop-monitor; ssh -L from elsewhere, docs/monitor.md)"
  else
    echo "demo: teleop-monitor did not start (see $out/run/monitor.log); running without the live page"
  fi
fi
pair_start slave "$out/run/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$out/run/slave"
pair_start master - "$build/master/teleop-master" "${common[@]}" --out "$out/run/master"
rc=0
pair_wait || rc=$?
if [ "$rc" != 0 ]; then
  echo "demo: FAILED: master exit ${PAIR_RC[master]}, slave exit ${PAIR_RC[slave]} (slave log: $out/run/slave.log)" >&2
  tail -n 5 "$out/run/slave.log" >&2 || true
  exit "$rc"
fi
tail -n 1 "$out/run/slave.log"

# The replay: the same scenario in teleop-sim's packet mode, each direction replaying the delays
# and drops the shims recorded (slave: forward, master: backward); the trace paths are relative
# to the override file's directory.
cat > "$out/replay-network.pbtxt" <<'NET'
# deploy/demo.sh: the networked run's recorded per-packet delays and drops, replayed.
network {
  channel: PACKET
  forward { trace_file: "run/slave/packets_in.csv" reorder: INDEPENDENT }
  backward { trace_file: "run/master/packets_in.csv" reorder: INDEPENDENT }
}
NET
"$build/common/tools/teleop-sim" --scenario "$scenario" "${run[@]}" \
  --network "$out/replay-network.pbtxt" --out "$out/replay-run" -q

"$build/common/tools/teleop-report" "$out/run" "$out/replay-run" --out "$out" \
  --label networked --label replay \
  --title "$(basename "$scenario" .pbtxt)${CONTROLLER:+, $CONTROLLER} over Fast DDS through the netem shim, and its offline replay"
# The replay against the networked run in words; the figures in replay_vs_networked.json.
said=$("$build/common/tools/teleop-compare" "$out/networked" "$out/replay" \
  --json "$out/replay_vs_networked.json" --label "the networked run" --label replay)
echo "demo: report in $out/report.md (figures $out/*.png; metrics $out/networked/metrics.json, $out/replay/metrics.json; the comparison $out/replay_vs_networked.json)"
if [ -n "${MONITOR_URL:-}" ]; then
  echo "demo: the live page of the run was $MONITOR_URL (teleop-monitor, stopped with the demo)"
fi
echo "demo: $said"
