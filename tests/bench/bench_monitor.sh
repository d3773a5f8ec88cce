#!/usr/bin/env bash
# What teleop-monitor costs (issue 12, "Must show" 3): the same Case 1 pair (paper jitter, two
# 1 kHz processes on loopback) for PAIR_SECONDS without a monitor and then with one attached and
# CLIENTS WebSocket clients reading it all along; the pair's deadline misses and late error in
# each, against the machine's floor (rt_floor: two bare 1 kHz SCHED_FIFO loops, FLOOR_SECONDS
# before and after); and the monitor's CPU (utime + stime from /proc/PID/stat over the run) and
# memory (VmRSS sampled each second, VmHWM at the end). Prints the figures and writes
# OUT_DIR/summary.json. A benchmark: nothing is asserted.
#
#   bash tests/bench/bench_monitor.sh [BUILD_DIR [OUT_DIR]]   (defaults: build, out/bench/monitor)
#
# Environment: PAIR_SECONDS (default 30), FLOOR_SECONDS (default 15), CLIENTS (default 2).
set -euo pipefail
build=${1:-build}
out=${2:-out/bench/monitor}
duration=${PAIR_SECONDS:-30}
floor_s=${FLOOR_SECONDS:-15}
clients=${CLIENTS:-2}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$here/../../deploy/lib/pair.sh"  # pair_start, pair_wait, pair_domain; traps
source "$here/../stress/json.sh"         # json_fields
source "$here/../../deploy/lib/monitor.sh"  # monitor_start, monitor_stop
floor_bin="$build/tests/bench/rt_floor"
monitor_bin="$build/common/tools/teleop-monitor"
probe="$build/tests/system/teleop-ws-probe"
for f in "$build/master/teleop-master" "$build/slave/teleop-slave" "$floor_bin" "$monitor_bin" "$probe"; do
  [ -x "$f" ] || { echo "bench_monitor: missing $f (build first: make build)" >&2; exit 2; }
done
rm -rf "$out"  # nothing runs yet
mkdir -p "$out"
out=$(cd "$out" && pwd)
hz=$(getconf CLK_TCK)

run_pair() {  # NAME DOMAIN
  local common=(--scenario deploy/scenarios/case1_free_motion.pbtxt --duration "$duration"
                --domain "$2" --peer 127.0.0.1 --interface 127.0.0.1 --quiet)
  mkdir -p "$out/$1"
  pair_start slave "$out/$1/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$out/$1/slave"
  pair_start master "$out/$1/master.log" "$build/master/teleop-master" "${common[@]}" --out "$out/$1/master"
}
wait_pair() {  # NAME [TICK]
  local rc=0
  pair_wait --timeout $(( duration + 120 )) ${2:+--tick "$2"} || rc=$?
  if [ "$rc" != 0 ]; then
    echo "bench_monitor: the $1 run failed: master exit ${PAIR_RC[master]}, slave exit ${PAIR_RC[slave]}" >&2
    exit 1
  fi
}
cpu_ticks() { awk '{ sub(/.*\) /, ""); print $12 + $13 }' "/proc/$1/stat"; }  # utime + stime
rss_kb() { awk '/^VmRSS:/ { print $2 }' "/proc/$1/status"; }
sample_monitor() {  # pair_wait's tick: the monitor's resident memory
  rss_kb "$monitor_pid" >> "$out/with/monitor-rss.txt" 2>/dev/null || true
}

echo "machine floor: rt_floor, 2 bare 1 kHz SCHED_FIFO loops, ${floor_s} s before and after"
"$floor_bin" --seconds "$floor_s" --loops 2 > "$out/floor-before.json"

run_pair without "$(pair_domain 150 174)"
wait_pair without

domain=$(pair_domain 175 199)
monitor_start "$out/monitor.log" "$monitor_bin" --domain "$domain" --peer 127.0.0.1 \
  --interface 127.0.0.1 --listen 127.0.0.1:0 || { cat "$out/monitor.log" >&2; exit 1; }
pair_at_exit monitor_stop
port=$MONITOR_PORT
monitor_pid=$MONITOR_PID
mkdir -p "$out/with"
run_pair with "$domain"
"$probe" wait --port "$port" --timeout 60 --expect master.data=true --expect slave.data=true > /dev/null
c0=$(cpu_ticks "$monitor_pid")
t0=$(date +%s.%N)
"$probe" watch --port "$port" --clients "$clients" --seconds $(( duration - 3 )) > "$out/with/watch.json" &
watch_pid=$!
wait_pair with sample_monitor
c1=$(cpu_ticks "$monitor_pid")
t1=$(date +%s.%N)
hwm=$(awk '/^VmHWM:/ { print $2 }' "/proc/$monitor_pid/status")
wait "$watch_pid" || true
monitor_stop

"$floor_bin" --seconds "$floor_s" --loops 2 > "$out/floor-after.json"

IFS=$'\t' read -r fb_p fb_m < <(json_fields "$out/floor-before.json" periods misses)
IFS=$'\t' read -r fa_p fa_m < <(json_fields "$out/floor-after.json" periods misses)
floor_ratio=$(awk -v a="$fb_m" -v b="$fa_m" -v p="$fb_p" -v q="$fa_p" 'BEGIN { printf "%.6g", (a + b) / (p + q) }')
pct() { awk -v r="$1" 'BEGIN { printf "%.3f %%", 100 * r }'; }
echo "  floor: $fb_m of $fb_p periods before, $fa_m of $fa_p after: $(pct "$floor_ratio")"
json_runs=""
for run in without with; do
  line="  $run the monitor:"
  for side in master slave; do
    IFS=$'\t' read -r misses ratio < <(json_fields "$out/$run/$side/side.json" deadline_misses deadline_miss_ratio)
    IFS=$'\t' read -r rms < <(json_fields "$out/$run/$side/metrics.json" rms_error_late_rad)
    vs=$(awk -v r="$ratio" -v f="$floor_ratio" 'BEGIN { if (f > 0) printf "%.2f", r / f; else print "n/a" }')
    line+=" $side misses $misses ($(pct "$ratio"), floor x $vs), rms_error_late $rms rad;"
    json_runs+="  \"${run}_${side}\": {\"deadline_misses\": $misses, \"deadline_miss_ratio\": $ratio, \"over_floor\": $([ "$vs" = n/a ] && echo null || echo "$vs"), \"rms_error_late_rad\": $rms},"$'\n'
  done
  echo "$line"
done
cpu=$(awk -v a="$c0" -v b="$c1" -v hz="$hz" -v t0="$t0" -v t1="$t1" 'BEGIN { printf "%.2f", 100 * (b - a) / hz / (t1 - t0) }')
rss_max=$(sort -n "$out/with/monitor-rss.txt" | tail -n 1)
rss_med=$(sort -n "$out/with/monitor-rss.txt" | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }')
rates=$(grep -o '"rate_hz": [0-9.]*' "$out/with/watch.json" | sed 's/.*: //' | tr '\n' ' ')
echo "  the monitor over the run ($(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s, $clients clients at ${rates}Hz): CPU $cpu % of one core; resident median $rss_med kB, max $rss_max kB (VmHWM $hwm kB)"
{
  echo "{"
  echo "  \"pair_seconds\": $duration, \"floor_seconds\": $floor_s, \"clients\": $clients,"
  echo "  \"floor_miss_ratio\": $floor_ratio,"
  printf '%s' "$json_runs"
  echo "  \"monitor\": {\"cpu_percent_of_one_core\": $cpu, \"rss_kb_median\": $rss_med, \"rss_kb_max\": $rss_max, \"vm_hwm_kb\": $hwm}"
  echo "}"
} > "$out/summary.json"
echo "bench_monitor: files in $out (summary.json)"
