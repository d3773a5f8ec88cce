#!/usr/bin/env bash
# CTest monitor_drive (docs/monitor.md#driving-the-master, README "Drive it yourself"): a person's
# drag in the browser drives the master, and the slave follows it under the paper's jitter.
#
#   tests/system/monitor_drive_test.sh BUILD_DIR OUT_DIR
#
# The pair with deploy/scenarios/drive.pbtxt (the master reads a console; the paper's jittering
# delays on the PACKET channel) on loopback, `teleop-monitor --drive`, and headless Chromium on
# its page, driven through the DevTools protocol: "take the controls" and "Engage" are clicked
# (Input.dispatchMouseEvent on their centres), then teleop-ws-probe drag presses the mouse on the
# master's end effector, moves it along a path (DRIVE_PATH: offsets from the end effector [m],
# default 0.5 m towards the base, 0.3 m sideways and back) in DRIVE_SECONDS (10), holds it 3 s and releases; "Engage" is
# clicked off. After the pair's end, from its recordings (teleop-report's trajectory.csv, with
# awk): the master's last recorded console input equals the page's final q_ref (1e-6 rad); while
# the coupling acted (op_flags bit 16, from 0.5 s after engage) the master's RMS and max
# |q_ref - q_m| per joint, the master's range of motion against the reference's, and the
# slave's RMS |e_s| (its error to the delayed master), against
# bounds with a margin; the figures are printed and written to OUT_DIR/figures.json.
# TELEOP_UPDATE_SCREENSHOTS=1 copies the page half-way along the path into docs/img/drive.png.
# Exit 0 when every check holds, 1 otherwise, 2 on bad usage, 77 when chromium is missing.
set -euo pipefail
me=monitor_drive
usage="usage: monitor_drive_test.sh BUILD_DIR OUT_DIR"
build=$(cd "${1:?$usage}" && pwd)
out=${2:?$usage}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
chromium_bin=$(command -v chromium || command -v chromium-browser || true)
if [ -z "$chromium_bin" ]; then
  echo "$me: skipped: chromium is not installed (deploy/bootstrap.sh --for test installs Debian's chromium)"
  exit 77
fi
probe=$build/tests/system/teleop-ws-probe
path=${DRIVE_PATH:-}  # default: from the arm's pose (below)
seconds=${DRIVE_SECONDS:-10}
hold=3
# Bounds, from the figures measured on 2026-12-24 with K_c = 100 N m/rad and the master's gravity
# compensation (2 cores, loaded; per joint): the master's |q_ref - q_m| RMS 0.137, 0.151 rad, max
# 0.23, 0.27 rad (the master's own law pulls it towards the delayed slave, so it lags a moving
# reference); q_m's range 1.03 and 1.00 of q_ref's; the slave's |e_s| RMS 0.057, 0.030 rad, max
# 0.11 rad. The bounds are about twice the measured errors (the slave's 2.5 times) and a quarter
# of the range ratio, so a starved run passes and a broken drag does not.
max_master_rms=${DRIVE_MAX_MASTER_RMS:-0.3}    # rad, |q_ref - q_m| while the coupling acts
max_master_max=${DRIVE_MAX_MASTER_MAX:-0.6}    # rad
min_range_ratio=${DRIVE_MIN_RANGE_RATIO:-0.25}  # the master's range of motion over the reference's
max_slave_rms=${DRIVE_MAX_SLAVE_RMS:-0.15}     # rad, |e_s| while the coupling acts

rm -rf "$out"
mkdir -p "$out/run"
out=$(cd "$out" && pwd)
source "$repo/deploy/lib/pair.sh"  # stops the sides on any exit; runs the pair_at_exit commands
source "$repo/deploy/lib/monitor.sh"
domain=$(pair_domain 200 229)

fail=0
check() {  # check DESCRIPTION COMMAND...
  local what=$1
  shift
  if "$@"; then echo "$me: ok: $what"; else echo "$me: FAILED: $what" >&2; fail=1; fi
}
ge() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 >= b + 0) }'; }
lt() { awk -v a="$1" -v b="$2" 'BEGIN { exit !(a != "" && a + 0 < b + 0) }'; }
give_up() { echo "$me: FAILED: $*" >&2; exit 1; }

monitor_start "$out/monitor.log" "$build/common/tools/teleop-monitor" --domain "$domain" \
  --peer 127.0.0.1 --interface 127.0.0.1 --listen 127.0.0.1:0 --drive ||
  { cat "$out/monitor.log" >&2; give_up "teleop-monitor --drive did not start"; }
pair_at_exit monitor_stop
port=$MONITOR_PORT
echo "$me: teleop-monitor --drive on port $port (DDS domain $domain)"

# Headless Chromium on a blank page (its start takes seconds on a loaded machine), its profile in
# OUT_DIR; stopped at exit.
"$chromium_bin" --headless --no-sandbox --disable-gpu --hide-scrollbars --no-first-run \
  --user-data-dir="$out/chromium-profile" --window-size=1280,1000 \
  --remote-debugging-address=127.0.0.1 --remote-debugging-port=0 \
  about:blank > "$out/chromium.log" 2>&1 &
chromium_pid=$!
stop_chromium() { kill -TERM "$chromium_pid" 2>/dev/null || true; wait "$chromium_pid" 2>/dev/null || true; }
pair_at_exit stop_chromium

common=(--scenario "$repo/deploy/scenarios/drive.pbtxt" --domain "$domain" --peer 127.0.0.1
        --interface 127.0.0.1 --duration 45 --wait-timeout 30 --no-realtime)
pair_start slave "$out/run/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$out/run/slave"
pair_start master "$out/run/master.log" "$build/master/teleop-master" "${common[@]}" --out "$out/run/master"

devtools=
for _ in $(seq 1 300); do  # its DevTools line comes once it listens
  devtools=$(sed -n 's|^DevTools listening on ws://127.0.0.1:\([0-9]*\)/.*|\1|p' "$out/chromium.log")
  [ -n "$devtools" ] && break
  sleep 0.1
done
[ -n "$devtools" ] || { cat "$out/chromium.log" >&2; give_up "chromium gave no DevTools port in 30 s"; }
"$probe" wait --port "$port" --timeout 40 --expect master.data=true --expect slave.data=true \
  --expect session.scenario=drive > "$out/frame-running.json" ||
  give_up "the monitor did not see both sides of the drive scenario within 40 s"
echo "$me: both sides running; Chromium's DevTools on port $devtools"

td=teleopDrive
page() { "$probe" page --devtools "$devtools" "$@"; }
check "the page shows the drive panel (teleopDrive.enabled, 2 joints, the end effector placed)" \
  page --navigate "http://127.0.0.1:$port/" --timeout 30 \
  --wait-js "$td.enabled && $td.dof === 2 && $td.ee_client !== null && $td.state !== null" \
  --js "JSON.stringify({state: $td.state, ee: $td.ee_client})" > "$out/page-enabled.json"
check "take the controls (#drive-open clicked): this page drives, disengaged" \
  page --click "#drive-open" --timeout 10 \
  --wait-js "$td.open && $td.driving && $td.sent > 10 && $td.state === 'disengaged'" \
  --js "JSON.stringify({state: $td.state, sent: $td.sent, q_ref: $td.q_ref})" > "$out/page-open.json"
check "Engage (#drive-engage clicked): the master says engaged" \
  page --click "#drive-engage" --timeout 10 --wait-js "$td.engaged && $td.state === 'engaged'" \
  --js "JSON.stringify({state: $td.state, q_ref: $td.q_ref})" > "$out/page-engaged.json"
# The path, from the end effector: 0.5 m towards the base, 0.3 m sideways, back to the start
# (1.38 m in 10 s): both joints move, and the arm stays inside its reach (1 m to 3 m) whether it
# starts at Case 1's pose or hangs down. Link lengths 1 m and 2 m (drive.pbtxt).
if [ -z "$path" ]; then
  path=$(page --js "(() => { const q = $td.q_ref, a = q[0] + q[1];
    const x = Math.cos(q[0]) + 2 * Math.cos(a), y = Math.sin(q[0]) + 2 * Math.sin(a), r = Math.hypot(x, y);
    const ux = x / r, uy = y / r, f = (v) => v.toFixed(4);
    return f(-0.5 * ux) + ',' + f(-0.5 * uy) + ';' + f(-0.5 * ux - 0.3 * uy) + ',' + f(-0.5 * uy + 0.3 * ux) + ';0,0'; })()")
fi
t_engaged=$("$probe" get --port "$port" | sed -n 's/.*"t_s": \([0-9.]*\).*/\1/p' | head -n 1)
echo "$me: engaged at about t = ${t_engaged:-?} s; dragging along '$path' (relative) in $seconds s, hold $hold s"
sleep 1  # the coupling's ramp, and the master settled on the reference it was given
if "$probe" drag --devtools "$devtools" --path "$path" --relative --seconds "$seconds" \
  --hold "$hold" --screenshot "$out/drive.png" > "$out/drag.json"; then drag_ok=0; else drag_ok=1; fi
check "the drag: pressed on the end effector, $(sed -n 's/.*"moves": \([0-9]*\).*/\1/p' "$out/drag.json") moves, released" \
  test "$drag_ok" -eq 0
check "a screenshot of the page while driving (drive.png)" test -s "$out/drive.png"
q_ref=$(sed -n 's/.*"q_ref": \[\([^]]*\)\].*/\1/p' "$out/drag.json")
echo "$me: the page's final q_ref [$q_ref]; moved from [$(sed -n 's/.*"q_ref_before": \[\([^]]*\)\].*/\1/p' "$out/drag.json")]"
check "Engage clicked off: the master says disengaged" \
  page --click "#drive-engage" --timeout 10 --wait-js "!$td.engaged && $td.state === 'disengaged'" \
  --js "JSON.stringify({state: $td.state, q_ref: $td.q_ref, sent: $td.sent})" > "$out/page-released.json"

rc=0
pair_wait --timeout 120 || rc=$?
check "the pair ran to its end (master ${PAIR_RC[master]:-?}, slave ${PAIR_RC[slave]:-?})" test "$rc" -eq 0
stop_chromium
monitor_stop
check "SIGTERM: the monitor exits 0 ($MONITOR_RC)" test "$MONITOR_RC" -eq 0

"$build/common/tools/teleop-report" "$out/run" --out "$out/report" > "$out/report.log" 2>&1 ||
  { tail -n 20 "$out/report.log" >&2; give_up "teleop-report failed"; }
traj=$(find "$out/report" -name trajectory.csv | head -n 1)
[ -s "$traj" ] || give_up "no trajectory.csv under $out/report"
echo "$me: figures from $traj"

# The figures, with awk from the CSV's header (columns by name).
awk -F, -v qref="$q_ref" '
  NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
  function v(name) { return $(col[name]) + 0 }
  {
    last_in1 = $(col["op_in_m_1"]); last_in2 = $(col["op_in_m_2"])
    active = int(v("op_flags_m") / 16) % 2
    if (active && t_on == "") t_on = v("t")
    if (!active || v("t") < t_on + 0.5) next
    n++; t_last = v("t")
    for (j = 1; j <= 2; ++j) {
      r = v("q_ref_m_" j); m = v("q_m_" j)
      if (n == 1 || r < rlo[j]) rlo[j] = r; if (n == 1 || r > rhi[j]) rhi[j] = r
      if (n == 1 || m < mlo[j]) mlo[j] = m; if (n == 1 || m > mhi[j]) mhi[j] = m
      em = r - m; es = v("e_s_" j)
      sm[j] += em * em; ss[j] += es * es
      if (em < 0) em = -em
      if (em > mm[j]) mm[j] = em
      if (es < 0) es = -es
      if (es > ms[j]) ms[j] = es
    }
  }
  END {
    if (n == 0 || split(qref, q, ",") != 2) { print "{\"engaged_rows\": 0}"; exit }
    d1 = last_in1 - q[1]; if (d1 < 0) d1 = -d1
    d2 = last_in2 - q[2]; if (d2 < 0) d2 = -d2
    printf "{\"engaged_rows\": %d, \"engaged_from_s\": %.3f, \"engaged_to_s\": %.3f, ", n, t_on + 0.5, t_last
    printf "\"master_rms_rad\": [%.5f, %.5f], \"master_max_rad\": [%.5f, %.5f], ", sqrt(sm[1] / n), sqrt(sm[2] / n), mm[1], mm[2]
    printf "\"q_ref_range_rad\": [%.5f, %.5f], \"q_m_range_rad\": [%.5f, %.5f], ", rhi[1] - rlo[1], rhi[2] - rlo[2], mhi[1] - mlo[1], mhi[2] - mlo[2]
    printf "\"q_m_over_q_ref_range\": [%.3f, %.3f], ", (mhi[1] - mlo[1]) / (rhi[1] - rlo[1] + 1e-12), (mhi[2] - mlo[2]) / (rhi[2] - rlo[2] + 1e-12)
    printf "\"slave_rms_e_rad\": [%.5f, %.5f], \"slave_max_e_rad\": [%.5f, %.5f], ", sqrt(ss[1] / n), sqrt(ss[2] / n), ms[1], ms[2]
    printf "\"op_in_last\": [%.9f, %.9f], \"page_q_ref\": [%.9f, %.9f], \"op_in_minus_q_ref_max\": %.3g}\n", last_in1, last_in2, q[1], q[2], (d1 > d2 ? d1 : d2)
  }' "$traj" > "$out/figures.json"
cat "$out/figures.json"
fig() { sed -n "s/.*\"$1\": \\[\\([^,]*\\), \\([^]]*\\)\\].*/\\$2/p" "$out/figures.json"; }
num() { sed -n "s/.*\"$1\": \\([0-9.e+-]*\\).*/\\1/p" "$out/figures.json"; }
rows=$(num engaged_rows)
check "the coupling acted for the drag and the hold (${rows:-0} rows of 10 ms >= $(( (${seconds%.*} + hold) * 100 )))" \
  test "${rows:-0}" -ge $(( (${seconds%.*} + hold) * 100 ))
check "the page gave its final q_ref ([$q_ref])" test -n "$q_ref"
check "the master's last recorded console input is the page's final q_ref (max diff $(num op_in_minus_q_ref_max) <= 1e-6 rad)" \
  lt "$(num op_in_minus_q_ref_max)" 1.000001e-6
for j in 1 2; do
  check "the master follows the reference: joint $j RMS |q_ref - q_m| $(fig master_rms_rad $j) < $max_master_rms rad" \
    lt "$(fig master_rms_rad $j)" "$max_master_rms"
  check "the master follows the reference: joint $j max |q_ref - q_m| $(fig master_max_rad $j) < $max_master_max rad" \
    lt "$(fig master_max_rad $j)" "$max_master_max"
  check "the master moves with the reference: joint $j range $(fig q_m_range_rad $j) rad over the reference's $(fig q_ref_range_rad $j) rad = $(fig q_m_over_q_ref_range $j) >= $min_range_ratio" \
    ge "$(fig q_m_over_q_ref_range $j)" "$min_range_ratio"
  check "the slave follows the master under the jitter: joint $j RMS |e_s| $(fig slave_rms_e_rad $j) < $max_slave_rms rad" \
    lt "$(fig slave_rms_e_rad $j)" "$max_slave_rms"
done

if [ "${TELEOP_UPDATE_SCREENSHOTS:-0}" = 1 ] && [ -s "$out/drive.png" ]; then
  cp "$out/drive.png" "$repo/docs/img/drive.png"
  echo "$me: the screenshot copied into docs/img/drive.png"
fi
[ "$fail" -eq 0 ] && echo "$me: all checks passed"
exit "$fail"
