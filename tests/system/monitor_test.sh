#!/usr/bin/env bash
# CTest monitor_live and monitor_browser (docs/monitor.md): teleop-monitor on a real Case 1 pair
# (master and slave as two processes on loopback through the netem shim, paper jitter).
#
#   tests/system/monitor_test.sh live|browser BUILD_DIR OUT_DIR
#
# Both: the monitor starts first (no pair yet: its frames say "no data"), then the pair; the
# monitor must see both sides running; kill -9 of the master at about t = 8 s: the monitor shows
# the master silent and the slave in its safe hold; the master is restarted (it rejoins the
# slave's session) and the monitor shows both running again; at the end SIGTERM stops the monitor
# (exit 0) and every point read from it is checked against the slave's recording: the q_s it
# showed for step k within 0.05 rad of the recorded q_s at step k.
# live: 5 WebSocket clients that read and 1 that stops reading, for 6 s: each reading client
#   keeps >= 80 % of the frame rate, and the monitor dropped frames for the stalled one.
# browser: headless Chromium (Debian's chromium) loads the page, while the pair runs and during
#   the hold; what the page shows (its #teleop-state and #teleop-history hook) is checked, and
#   screenshots are written (the hold's into MONITOR_SCREENSHOTS=DIR too, as monitor_hold.png,
#   e.g. docs/img; the running pair's is monitor_late's monitor_case1.png). Skips (77) when
#   chromium is not installed (deploy/bootstrap.sh installs it).
# late: for Case 1 and the 3-DOF experiment, a client that connects 12 s into the run: its first
#   message is the monitor's last window (backfill, >= 9.5 s of session time); each side's frames
#   carry its plant's link lengths from its digest (Case 1: 1 m, 2 m; 3-DOF: 1, 1, 0.5 m); lost
#   (never arrived) is 0 like the slave's own loss_in (the paper channel drops nothing) while
#   superseded (arrived, not used) is not; no clock offset in assume_synchronized mode. With
#   chromium (else that part is skipped), the page opened late shows the full window, the link
#   lengths, "0.0 %" lost; screenshots monitor_case1.png, monitor_3dof.png (into
#   MONITOR_SCREENSHOTS=DIR too, e.g. docs/img). Then Case 1 over a bursty lossy forward link
#   (networks/gilbert_elliott.pbtxt, constant delays) with the clocks estimated: forward samples
#   lost, backward none, nothing superseded beyond 10 %, the slave's loss_in not 0 either, and the
#   clock offset shown.
# secured: a shorter run with DDS-Security (deploy/security/make-pki.sh credentials, each side its
#   own --security-dir): a monitor with the read-only `monitor` identity sees both sides and the
#   session, its frames agree with the recording; a monitor without credentials, started at the
#   same time, sees nothing. No kill, no clients.
# Exit 0 when every check holds, 1 otherwise, 2 on bad usage.
set -euo pipefail
kind=${1:?usage: monitor_test.sh live|browser|secured|late BUILD_DIR OUT_DIR}
build=$(cd "${2:?usage: monitor_test.sh live|browser|secured|late BUILD_DIR OUT_DIR}" && pwd)
out=${3:?usage: monitor_test.sh live|browser|secured|late BUILD_DIR OUT_DIR}
me=monitor_$kind
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
case $kind in live|browser|secured|late) ;; *) echo "$me: expected live, browser, secured or late, got '$kind'" >&2; exit 2 ;; esac
chromium_bin=$(command -v chromium || command -v chromium-browser || true)
if [ "$kind" = browser ] && [ -z "$chromium_bin" ]; then
  echo "$me: skipped: chromium is not installed (deploy/bootstrap.sh installs Debian's chromium)"
  exit 77
fi
probe=$build/tests/system/teleop-ws-probe
monitor_bin=$build/common/tools/teleop-monitor

rm -rf "$out"
mkdir -p "$out/run"
out=$(cd "$out" && pwd)
source "$repo/deploy/lib/pair.sh"  # stops the sides on any exit; runs the pair_at_exit commands
source "$repo/deploy/lib/monitor.sh"  # monitor_start, monitor_stop
domain=$(pair_domain 150 199)
duration=26
# The browser run has Chromium's start and two screenshots before the restart: more time.
if [ "$kind" = browser ]; then duration=34; fi

fail=0
exec 3>&1  # the verdicts, also from checks whose output goes into a file
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "$me: ok: $what" >&3; else echo "$me: FAILED: $what" >&2; fail=1; fi
}
ge() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }'; }

if [ "$kind" = secured ]; then
  bash "$repo/deploy/security/make-pki.sh" "$out/pki" > "$out/pki.log" 2>&1 ||
    { cat "$out/pki.log" >&2; exit 1; }
  # The unauthenticated one first (monitor.sh keeps one monitor: its PID by hand).
  "$monitor_bin" --domain "$domain" --peer 127.0.0.1 --interface 127.0.0.1 --listen 127.0.0.1:0 \
    > "$out/monitor-plain.log" 2>&1 &
  plain_pid=$!
  stop_plain() { kill -TERM "$plain_pid" 2>/dev/null || true; wait "$plain_pid" 2>/dev/null || true; }
  pair_at_exit stop_plain
  monitor_start "$out/monitor.log" "$monitor_bin" --domain "$domain" --peer 127.0.0.1 \
    --interface 127.0.0.1 --listen 127.0.0.1:0 --security-dir "$out/pki/hosts/monitor" ||
    { cat "$out/monitor.log" >&2; exit 1; }
  pair_at_exit monitor_stop
  plain_port=
  for _ in $(seq 1 100); do
    plain_port=$(sed -n 's|^teleop-monitor: http://127.0.0.1:\([0-9]*\)/.*|\1|p' "$out/monitor-plain.log")
    [ -n "$plain_port" ] && break
    sleep 0.1
  done
  common=(--scenario "$repo/deploy/scenarios/case1_free_motion.pbtxt" --domain "$domain"
          --peer 127.0.0.1 --interface 127.0.0.1 --duration 14 --wait-timeout 30)
  pair_start slave "$out/run/slave.log" "$build/slave/teleop-slave" "${common[@]}" \
    --security-dir "$out/pki/hosts/slave" --out "$out/run/slave"
  pair_start master "$out/run/master.log" "$build/master/teleop-master" "${common[@]}" \
    --security-dir "$out/pki/hosts/master" --out "$out/run/master"
  check "the secured monitor (identity 'monitor') sees both sides and the session" \
    "$probe" wait --port "$MONITOR_PORT" --timeout 40 --expect master.data=true \
    --expect slave.data=true --expect session.scenario=case1_free_motion > "$out/frame-secured.json"
  "$probe" watch --port "$MONITOR_PORT" --clients 1 --seconds 4 --frames-out "$out/frames.csv" \
    > "$out/watch.json" || true
  check "meanwhile the monitor without credentials sees nothing (no session, no data)" \
    "$probe" wait --port "$plain_port" --timeout 2 --expect session=null --expect master.data=false \
    --expect slave.data=false > "$out/frame-plain.json"
  rc=0
  pair_wait --timeout 90 || rc=$?
  check "the secured pair ran to its end" test "$rc" -eq 0
  check "the secured run was secured" grep -q "DDS-Security on" "$out/run/slave.log"
  monitor_stop
  check "SIGTERM: the secured monitor exits 0 ($MONITOR_RC)" test "$MONITOR_RC" -eq 0
  if "$probe" compare --frames "$out/frames.csv" --recording "$out/run/slave/recording.mcap" \
    --tol 0.05 > "$out/compare.json"; then cmp_ok=0; else cmp_ok=1; fi
  cat "$out/compare.json"
  check "its q_s against the recording at the same step, within 0.05 rad" test "$cmp_ok" -eq 0
  [ "$fail" -eq 0 ] && echo "$me: all checks passed"
  exit "$fail"
fi

if [ "$kind" = late ]; then
  # late_run NAME SCENARIO LINKS: one pair, the monitor started before it, everything read late.
  late_run() {
    local name=$1 scenario=$2 links=$3 dir=$out/$1 t= devtools= chromium_pid=
    mkdir -p "$dir/run"
    monitor_start "$dir/monitor.log" "$monitor_bin" --domain "$domain" --peer 127.0.0.1 \
      --interface 127.0.0.1 --listen 127.0.0.1:0 || { cat "$dir/monitor.log" >&2; return 1; }
    local port=$MONITOR_PORT
    if [ -n "$chromium_bin" ]; then
      # Chromium started now on a blank page (its start takes seconds on a loaded machine), sent
      # to the monitor's page at t = 12 s.
      "$chromium_bin" --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run \
        --user-data-dir="$dir/chromium-profile" --window-size=1280,1000 \
        --remote-debugging-address=127.0.0.1 --remote-debugging-port=0 \
        about:blank > "$dir/chromium.log" 2>&1 &
      chromium_pid=$!
      for _ in $(seq 1 300); do
        devtools=$(sed -n 's|^DevTools listening on ws://127.0.0.1:\([0-9]*\)/.*|\1|p' "$dir/chromium.log")
        [ -n "$devtools" ] && break
        sleep 0.1
      done
      check "$name: chromium started with a DevTools port ($devtools)" test -n "$devtools"
    fi
    local common=(--scenario "$repo/deploy/scenarios/$scenario.pbtxt" --domain "$domain"
                  --peer 127.0.0.1 --interface 127.0.0.1 --duration 24 --wait-timeout 30)
    pair_start slave "$dir/run/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$dir/run/slave"
    pair_start master "$dir/run/master.log" "$build/master/teleop-master" "${common[@]}" --out "$dir/run/master"
    check "$name: the monitor sees both sides running and the session" \
      "$probe" wait --port "$port" --timeout 40 --expect master.data=true --expect slave.data=true \
      --expect session.scenario="$scenario" > "$dir/frame-running.json"
    for _ in $(seq 1 400); do  # session time 12 s: the window has been full for 2 s
      t=$("$probe" get --port "$port" | sed -n 's/.*"t_s": \([0-9.]*\).*/\1/p')
      ge "${t:-0}" 12 && break
      sleep 0.05
    done
    echo "$me: $name: connecting late, at t = $t s"
    if [ -n "$devtools" ]; then
      local ds="document.getElementById('teleop-state').dataset"
      check "$name: the page opened at t = $t s shows the full window at once, the link lengths, 0.0 % lost" \
        "$probe" page --devtools "$devtools" --navigate "http://127.0.0.1:$port/" --timeout 30 \
        --wait-js "+$ds.frames > 20 && +$ds.backfilled > 400 && +$ds.backfillSpan >= 9.5 && +$ds.histSpan >= 9.5 && $ds.linkM == '${links//[\[\]]/}' && $ds.lostFwdText == '0.0 %'" \
        --js "JSON.stringify($ds)" --screenshot "$dir/monitor_$name.png" > "$dir/page-state.json"
      check "$name: a screenshot of the page (monitor_$name.png)" test -s "$dir/monitor_$name.png"
      kill -TERM "$chromium_pid" 2>/dev/null || true
      wait "$chromium_pid" 2>/dev/null || true
    else
      echo "$me: $name: the page part skipped (no chromium)"
    fi
    check "$name: a client connecting at t = $t s first gets the last window (backfill)" \
      "$probe" backfill --port "$port" --out "$dir/backfill.json" > "$dir/backfill-summary.json"
    cat "$dir/backfill-summary.json"
    local span
    span=$(sed -n 's/.*"span_s": \([0-9.]*\).*/\1/p' "$dir/backfill-summary.json")
    check "$name: the backfill spans the whole 10 s window ($span s >= 9.5)" ge "${span:-0}" 9.5
    check "$name: each side's frames carry its plant's link lengths $links (from its digest)" \
      "$probe" wait --port "$port" --timeout 5 --expect master.link_length_m="$links" \
      --expect slave.link_length_m="$links" > "$dir/frame-links.json"
    check "$name: nothing lost on the paper channel (fwd.loss = bwd.loss = 0)" \
      "$probe" wait --port "$port" --timeout 5 --expect fwd.loss=0 --expect bwd.loss=0 \
      > "$dir/frame-loss.json"
    local sup
    sup=$(sed -n 's/.*"fwd": {[^}]*"superseded": \([0-9.e-]*\).*/\1/p' "$dir/frame-loss.json")
    check "$name: but samples superseded (fwd.superseded $sup > 0.05: the jitter reorders)" ge "${sup:-0}" 0.05
    check "$name: no clock offset shown in assume_synchronized mode (offset_ms null)" \
      "$probe" wait --port "$port" --timeout 5 --expect clock.mode=assume_synchronized \
      --expect clock.offset_ms=null > /dev/null
    local rc=0
    pair_wait --timeout 90 || rc=$?
    check "$name: the pair ran to its end" test "$rc" -eq 0
    monitor_stop
    check "$name: SIGTERM: the monitor exits 0 ($MONITOR_RC)" test "$MONITOR_RC" -eq 0
    local loss_in
    loss_in=$(sed -n 's/.*"loss_in": \([0-9.e-]*\).*/\1/p' "$dir/run/slave/side.json")
    check "$name: the slave's own loss_in ($loss_in) is 0 too" test "$loss_in" = 0
  }
  # lossy_run: Case 1 over deploy/scenarios/networks/gilbert_elliott.pbtxt (bursty forward loss,
  # 3.2 % in the long run, constant 0.3 s delays: nothing reordered) with the clocks estimated.
  lossy_run() {
    local dir=$out/lossy t= f lost=0 sup_max=0 n=0 bwd_ok=1 devtools= chromium_pid=
    mkdir -p "$dir/run"
    monitor_start "$dir/monitor.log" "$monitor_bin" --domain "$domain" --peer 127.0.0.1 \
      --interface 127.0.0.1 --listen 127.0.0.1:0 || { cat "$dir/monitor.log" >&2; return 1; }
    local port=$MONITOR_PORT
    if [ -n "$chromium_bin" ]; then
      "$chromium_bin" --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run \
        --user-data-dir="$dir/chromium-profile" --window-size=1280,1000 \
        --remote-debugging-address=127.0.0.1 --remote-debugging-port=0 \
        about:blank > "$dir/chromium.log" 2>&1 &
      chromium_pid=$!
      for _ in $(seq 1 300); do
        devtools=$(sed -n 's|^DevTools listening on ws://127.0.0.1:\([0-9]*\)/.*|\1|p' "$dir/chromium.log")
        [ -n "$devtools" ] && break
        sleep 0.1
      done
    fi
    local common=(--scenario "$repo/deploy/scenarios/case1_free_motion.pbtxt"
                  --network "$repo/deploy/scenarios/networks/gilbert_elliott.pbtxt"
                  --clock-mode estimate --domain "$domain" --peer 127.0.0.1 --interface 127.0.0.1
                  --duration 26 --wait-timeout 30)
    pair_start slave "$dir/run/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$dir/run/slave"
    pair_start master "$dir/run/master.log" "$build/master/teleop-master" "${common[@]}" --out "$dir/run/master"
    check "lossy: the monitor sees both sides in estimate mode" \
      "$probe" wait --port "$port" --timeout 40 --expect master.data=true --expect slave.data=true \
      --expect session.clock_mode=estimate > /dev/null
    # The page opened at t = 12 s; then ten frames a second apart: the forward direction loses
    # some (a 1 s window holds about ten bursts), the backward none, and neither reorders.
    for _ in $(seq 1 400); do
      t=$("$probe" get --port "$port" | sed -n 's/.*"t_s": \([0-9.]*\).*/\1/p')
      ge "${t:-0}" 12 && break
      sleep 0.05
    done
    if [ -n "$devtools" ]; then
      local ds="document.getElementById('teleop-state').dataset"
      check "lossy: the page shows the estimated offset and forward samples lost" \
        "$probe" page --devtools "$devtools" --navigate "http://127.0.0.1:$port/" --timeout 30 \
        --wait-js "+$ds.frames > 30 && $ds.clockText.includes('estimated and applied') && +$ds.lostFwd > 0" \
        --js "JSON.stringify($ds)" --screenshot "$dir/monitor_estimate.png" > "$dir/page-state.json"
      kill -TERM "$chromium_pid" 2>/dev/null || true
      wait "$chromium_pid" 2>/dev/null || true
    fi
    for k in $(seq 1 10); do
      "$probe" get --port "$port" > "$dir/frame-$k.json"
      f=$(sed -n 's/.*"fwd": {\([^}]*\)}.*/\1/p' "$dir/frame-$k.json")
      ge "$(echo "$f" | sed -n 's/.*"loss": \([0-9.e-]*\).*/\1/p')" 0.000001 && lost=$((lost + 1))
      sup=$(echo "$f" | sed -n 's/.*"superseded": \([0-9.e-]*\).*/\1/p')
      ge "${sup:-0}" "$sup_max" && sup_max=$sup
      grep -q '"bwd": {[^}]*"loss": 0,' "$dir/frame-$k.json" || bwd_ok=0
      n=$((n + 1))
      sleep 1
    done
    check "lossy: the forward direction lost samples in $lost of $n frames (>= 5)" test "$lost" -ge 5
    check "lossy: the backward direction lost none (its link has no loss)" test "$bwd_ok" -eq 1
    check "lossy: nothing superseded beyond 10 % (constant delays: no reordering; largest $sup_max)" \
      bash -c "awk -v a='$sup_max' 'BEGIN { exit !(a + 0 <= 0.1) }'"
    check "lossy: the clock offset is shown where it is estimated" \
      bash -c "grep -q '\"clock\": {\"mode\": \"estimate\", \"valid\": true, \"offset_ms\": [-0-9]' '$dir/frame-$n.json'"
    local rc=0
    pair_wait --timeout 90 || rc=$?
    check "lossy: the pair ran to its end" test "$rc" -eq 0
    monitor_stop
    local loss_in
    loss_in=$(sed -n 's/.*"loss_in": \([0-9.e-]*\).*/\1/p' "$dir/run/slave/side.json")
    echo "$me: lossy: the slave's own loss_in $loss_in; the monitor's fwd.loss in its frames: $(
      sed -n 's/.*"fwd": {[^}]*"loss": \([0-9.e-]*\).*/\1/p' "$dir"/frame-*.json | tr '\n' ' ')"
    check "lossy: the slave's own loss_in ($loss_in) is not 0 either" ge "${loss_in:-0}" 0.001
  }
  pair_at_exit monitor_stop
  late_run case1 case1_free_motion "[1,2]"
  late_run 3dof experiment_3dof "[1,1,0.5]"
  lossy_run
  if [ -n "${MONITOR_SCREENSHOTS:-}" ] && [ -n "$chromium_bin" ]; then
    mkdir -p "$MONITOR_SCREENSHOTS"
    cp "$out/case1/monitor_case1.png" "$out/3dof/monitor_3dof.png" "$out/lossy/monitor_estimate.png" \
      "$MONITOR_SCREENSHOTS/"
    echo "$me: screenshots copied into $MONITOR_SCREENSHOTS"
  fi
  [ "$fail" -eq 0 ] && echo "$me: all checks passed"
  exit "$fail"
fi

# The monitor, before the pair. Port 0: the kernel picks one; the start-up line names it.
monitor_start "$out/monitor.log" "$monitor_bin" --domain "$domain" --peer 127.0.0.1 \
  --interface 127.0.0.1 --listen 127.0.0.1:0 || { cat "$out/monitor.log" >&2; exit 1; }
pair_at_exit monitor_stop
port=$MONITOR_PORT
echo "$me: monitor on port $port (DDS domain $domain), started before the pair"
check "no pair yet: the frame says no data for both sides" \
  "$probe" wait --port "$port" --timeout 5 --expect master.data=false --expect slave.data=false \
  --expect session=null > "$out/frame-nodata.json"
check "GET / serves the page" bash -c "'$probe' get --port $port --path / | grep -q teleop-state"
check "an unknown path is 404" bash -c "! '$probe' get --port $port --path /nothing >/dev/null"
# Bytes that are not HTTP: the monitor closes that connection and serves the next one. It may
# close before it has read all of them: then the write fails (EPIPE, SIGPIPE ignored) or the read
# ends in a reset; either is a closed connection. Only a read still waiting after 15 s is not.
check "garbage instead of HTTP: that connection closed, the page still served" bash -c "
  trap '' PIPE
  exec 5<>/dev/tcp/127.0.0.1/$port || exit 1
  printf 'NOT HTTP AT ALL\r\n\r\n\001\377' >&5 2>/dev/null
  timeout 15 cat <&5 >/dev/null 2>&1; [ \$? -ne 124 ] || exit 1
  '$probe' get --port $port --path / | grep -q teleop-state"

common=(--scenario "$repo/deploy/scenarios/case1_free_motion.pbtxt" --domain "$domain"
        --peer 127.0.0.1 --interface 127.0.0.1 --duration "$duration" --wait-timeout 30)
pair_start slave "$out/run/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$out/run/slave"
pair_start master "$out/run/master.log" "$build/master/teleop-master" "${common[@]}" --out "$out/run/master"
check "the monitor sees both sides running (plain mode) and the session" \
  "$probe" wait --port "$port" --timeout 40 --expect master.data=true --expect slave.data=true \
  --expect slave.mode=plain --expect session.scenario=case1_free_motion \
  --expect session.clock_mode=assume_synchronized > "$out/frame-running.json"

frames_csv=()
devtools=
if [ "$kind" = browser ]; then
  # One headless Chromium for the run, on the page, driven through its DevTools port.
  "$chromium_bin" --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run \
    --user-data-dir="$out/chromium-profile" --window-size=1280,1000 \
    --remote-debugging-address=127.0.0.1 --remote-debugging-port=0 \
    "http://127.0.0.1:$port/" > "$out/chromium.log" 2>&1 &
  chromium_pid=$!
  stop_chromium() { kill -TERM "$chromium_pid" 2>/dev/null || true; wait "$chromium_pid" 2>/dev/null || true; }
  pair_at_exit stop_chromium
  for _ in $(seq 1 300); do  # its DevTools line comes once it listens
    devtools=$(sed -n 's|^DevTools listening on ws://127.0.0.1:\([0-9]*\)/.*|\1|p' "$out/chromium.log")
    [ -n "$devtools" ] && break
    sleep 0.1
  done
  check "chromium started with a DevTools port ($devtools)" test -n "$devtools"
fi
ds="document.getElementById('teleop-state').dataset"
shoot() {  # shoot NAME CONDITION: once the page shows CONDITION, its hook, state and a screenshot
  local name=$1 cond=$2
  check "chromium: the page shows $name ($cond)" \
    "$probe" page --devtools "$devtools" --timeout 30 --wait-js "$cond" \
    --js "JSON.stringify($ds)" --screenshot "$out/$name.png" > "$out/$name-state.json"
  check "chromium: a screenshot of the page ($name.png)" test -s "$out/$name.png"
  # The hook: the slave's points the page drew, "seq q0 q1" per line, as frames CSV.
  "$probe" page --devtools "$devtools" \
    --js "document.getElementById('teleop-history').textContent.split('\\n').join('|')" |
    tr '|' '\n' | awk 'NF >= 3 { printf "0,0,%s", $1; for (i = 2; i <= NF; ++i) printf ",%s", $i; print ",-,-" }' \
    > "$out/$name-points.csv" || true
  frames_csv+=("$out/$name-points.csv")
}

if [ "$kind" = live ]; then
  "$probe" watch --port "$port" --clients 5 --stalled 1 --seconds 6 \
    --frames-out "$out/frames.csv" > "$out/watch.json" || true
  cat "$out/watch.json"
  rates=$(grep -o '"reads": true, "frames": [0-9]*, "rate_hz": [0-9.]*' "$out/watch.json" |
    sed 's/.*"rate_hz": //')
  n_readers=$(echo "$rates" | grep -c . || true)
  check "five reading clients got frames" test "$n_readers" -eq 5
  for r in $rates; do check "a reading client's frame rate $r Hz >= 40 (80 % of 50 Hz)" ge "$r" 40; done
  dropped=$(sed -n 's/.*"monitor_dropped": \([0-9]*\).*/\1/p' "$out/watch.json")
  check "the monitor dropped frames for the stalled client ($dropped), not for the others" ge "${dropped:-0}" 1
  check "every client stayed connected and got well-formed frames" \
    bash -c "! grep -q '\"ok\": false' '$out/watch.json'"
  frames_csv+=("$out/frames.csv")
else
  shoot monitor-case1 "+$ds.frames > 250 && $ds.modeM == 'plain' && $ds.modeS == 'plain' && $ds.scenario == 'case1_free_motion'"
fi

# kill -9 of the master at t >= 8 s (session time, from the monitor) and its restart.
"$probe" wait --port "$port" --timeout 30 --expect master.data=true > /dev/null
for _ in $(seq 1 300); do
  t=$("$probe" get --port "$port" | sed -n 's/.*"t_s": \([0-9.]*\).*/\1/p')
  ge "${t:-0}" 8 && break
  sleep 0.05
done
kill -KILL "${PAIR_PID[master]}"
wait "${PAIR_PID[master]}" 2>/dev/null || true
PAIR_RC[master]=137
echo "$me: master killed (SIGKILL) at t = $t s"
check "the monitor shows the master silent and the slave holding" \
  "$probe" wait --port "$port" --timeout 10 --expect master.data=false --expect slave.mode=hold \
  > "$out/frame-hold.json"
if [ "$kind" = browser ]; then
  t_hold=$(sed -n 's/.*"t_s": \([0-9.]*\).*/\1/p' "$out/frame-hold.json" | head -n 1)
  # Two seconds of the hold on the plots.
  shoot monitor-hold "$ds.modeS == 'hold' && $ds.modeM == 'no data' && +$ds.tS > ${t_hold:-0} + 2"
fi
pair_start master "$out/run/master-restarted.log" "$build/master/teleop-master" "${common[@]}" \
  --out "$out/run/master-restarted"
check "the monitor shows the restarted master and the slave out of its hold" \
  "$probe" wait --port "$port" --timeout 40 --expect master.data=true --expect slave.mode=plain \
  > "$out/frame-rejoined.json"
if [ "$kind" = live ]; then
  "$probe" watch --port "$port" --clients 1 --seconds 3 --frames-out "$out/frames-after.csv" \
    > "$out/watch-after.json" || true
  frames_csv+=("$out/frames-after.csv")
fi

rc=0
pair_wait --timeout 90 || rc=$?
check "the slave ran to its end (exit ${PAIR_RC[slave]}) and the restarted master too (${PAIR_RC[master]})" \
  test "$rc" -eq 0
monitor_stop
check "SIGTERM: the monitor exits 0 ($MONITOR_RC)" test "$MONITOR_RC" -eq 0
check "the monitor said it stopped on SIGTERM" grep -q "stopped (SIGTERM)" "$out/monitor.log"

# What the monitor (and the page) showed against the slave's own recording, step by step.
cat "${frames_csv[@]}" > "$out/points.csv"
if "$probe" compare --frames "$out/points.csv" --recording "$out/run/slave/recording.mcap" \
  --tol 0.05 > "$out/compare.json"; then cmp_ok=0; else cmp_ok=1; fi
cat "$out/compare.json"
points=$(sed -n 's/.*"points": \([0-9]*\).*/\1/p' "$out/compare.json")
check "q_s shown vs recorded at the same step: within 0.05 rad at every one of $points points" \
  test "$cmp_ok" -eq 0
check "at least 100 points compared" ge "${points:-0}" 100

if [ "$kind" = browser ] && [ -n "${MONITOR_SCREENSHOTS:-}" ]; then
  mkdir -p "$MONITOR_SCREENSHOTS"
  cp "$out/monitor-hold.png" "$MONITOR_SCREENSHOTS/monitor_hold.png"
  echo "$me: screenshots copied into $MONITOR_SCREENSHOTS"
fi
[ "$fail" -eq 0 ] && echo "$me: all checks passed"
exit "$fail"
