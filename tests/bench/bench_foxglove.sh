#!/usr/bin/env bash
# What a Foxglove client of teleop-monitor costs the pair (docs/monitor.md#foxglove-and-lichtblick):
# the same Case 1 pair (paper jitter, two 1 kHz processes on loopback) for PAIR_SECONDS with
# teleop-monitor attached in every run, without and with npm's @foxglove/ws-protocol client
# (tests/npm/foxglove_client.mjs) subscribed to every channel all along (about 2 100 messages a
# second), in the order without, with, with, without (ABBA: a load that drifts during the bench
# falls on both alike); the pair's deadline misses in each, against the machine's floor
# (rt_floor: two bare 1 kHz SCHED_FIFO loops, FLOOR_SECONDS before and after), the monitor's CPU
# (utime + stime from /proc/PID/stat over the run) and the client's figures. Needs the npm
# packages that tests/npm/run_foxglove_live.sh installs into BUILD_DIR/npm-foxglove (run
# `ctest -R monitor_foxglove` once). Prints the figures and writes OUT_DIR/summary.json. A
# benchmark: nothing is asserted.
#
#   bash tests/bench/bench_foxglove.sh [BUILD_DIR [OUT_DIR]]   (defaults: build, out/bench/foxglove)
#
# Environment: PAIR_SECONDS (default 20), FLOOR_SECONDS (default 10).
set -euo pipefail
build=${1:-build}
out=${2:-out/bench/foxglove}
duration=${PAIR_SECONDS:-20}
floor_s=${FLOOR_SECONDS:-10}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$here/../../deploy/lib/pair.sh"     # pair_start, pair_wait, pair_domain; traps
source "$here/../stress/json.sh"            # json_fields
source "$here/../../deploy/lib/monitor.sh"  # monitor_start, monitor_stop
floor_bin="$build/tests/bench/rt_floor"
monitor_bin="$build/common/tools/teleop-monitor"
probe="$build/tests/system/teleop-ws-probe"
prefix="$build/npm-foxglove"
for f in "$build/master/teleop-master" "$build/slave/teleop-slave" "$floor_bin" "$monitor_bin" "$probe"; do
  [ -x "$f" ] || { echo "bench_foxglove: missing $f (build first: make build)" >&2; exit 2; }
done
[ -d "$prefix/node_modules/@foxglove/ws-protocol" ] ||
  { echo "bench_foxglove: no npm packages in $prefix (run ctest -R monitor_foxglove once)" >&2; exit 2; }
rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)
hz=$(getconf CLK_TCK)
pair_at_exit monitor_stop
cpu_ticks() { awk '{ sub(/.*\) /, ""); print $12 + $13 }' "/proc/$1/stat"; }  # utime + stime

run() {  # NAME with|without DOMAIN
  local name=$1 kind=$2 domain=$3 rc=0 c0 c1 t0 t1 node_pid=
  run_dir=$out/$name
  mkdir -p "$run_dir"
  monitor_start "$run_dir/monitor.log" "$monitor_bin" --domain "$domain" --peer 127.0.0.1 \
    --interface 127.0.0.1 --listen 127.0.0.1:0 || { cat "$run_dir/monitor.log" >&2; exit 1; }
  local common=(--scenario deploy/scenarios/case1_free_motion.pbtxt --duration "$duration"
                --domain "$domain" --peer 127.0.0.1 --interface 127.0.0.1 --quiet)
  pair_start slave "$run_dir/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$run_dir/slave"
  pair_start master "$run_dir/master.log" "$build/master/teleop-master" "${common[@]}" --out "$run_dir/master"
  "$probe" wait --port "$MONITOR_PORT" --timeout 60 --expect master.data=true \
    --expect slave.data=true > /dev/null
  c0=$(cpu_ticks "$MONITOR_PID")
  t0=$(date +%s.%N)
  if [ "$kind" = with ]; then
    node "$here/../npm/foxglove_client.mjs" "$prefix" "ws://127.0.0.1:$MONITOR_PORT" \
      $(( duration - 4 )) "$run_dir/client" > /dev/null 2> "$run_dir/client.err" &
    node_pid=$!
    wait "$node_pid" || true
  else
    sleep $(( duration - 4 ))
  fi
  c1=$(cpu_ticks "$MONITOR_PID")
  t1=$(date +%s.%N)
  "$probe" get --port "$MONITOR_PORT" > "$run_dir/frame-end.json" || true
  pair_wait --timeout $(( duration + 120 )) || rc=$?
  monitor_stop
  if [ "$rc" != 0 ]; then
    echo "bench_foxglove: the $name run failed: master exit ${PAIR_RC[master]}, slave exit ${PAIR_RC[slave]}" >&2
    exit 1
  fi
  cpu=$(awk -v a="$c0" -v b="$c1" -v hz="$hz" -v t0="$t0" -v t1="$t1" 'BEGIN { printf "%.2f", 100 * (b - a) / hz / (t1 - t0) }')
  echo "$cpu" > "$run_dir/monitor-cpu.txt"
  local extra=""
  if [ "$kind" = with ]; then
    extra=$(node -e 'const j = JSON.parse(require("fs").readFileSync(process.argv[1]));
      console.log(j.channels.map((c) => `${c.topic} ${c.rate_hz.toFixed(1)}/s`).join(", ") +
        `; the client (node) CPU ${j.client_cpu_percent_of_one_core.toFixed(1)} % of one core`);' \
      "$run_dir/client/client.json" 2>/dev/null || echo "no client summary")
  fi
  echo "  $name: monitor CPU $cpu % of one core${extra:+; client: $extra}"
}

echo "machine floor: rt_floor, 2 bare 1 kHz SCHED_FIFO loops, ${floor_s} s before and after"
"$floor_bin" --seconds "$floor_s" --loops 2 > "$out/floor-before.json"
runs=(without-1 with-1 with-2 without-2)
run without-1 without "$(pair_domain 220 224)"
run with-1 with "$(pair_domain 225 229)"
run with-2 with "$(pair_domain 220 224)"
run without-2 without "$(pair_domain 225 229)"
"$floor_bin" --seconds "$floor_s" --loops 2 > "$out/floor-after.json"

IFS=$'\t' read -r fb_p fb_m < <(json_fields "$out/floor-before.json" periods misses)
IFS=$'\t' read -r fa_p fa_m < <(json_fields "$out/floor-after.json" periods misses)
floor_ratio=$(awk -v a="$fb_m" -v b="$fa_m" -v p="$fb_p" -v q="$fa_p" 'BEGIN { printf "%.6g", (a + b) / (p + q) }')
pct() { awk -v r="$1" 'BEGIN { printf "%.3f %%", 100 * r }'; }
echo "  floor: $fb_m of $fb_p periods before, $fa_m of $fa_p after: $(pct "$floor_ratio")"
json_runs=""
declare -A sum_misses=() sum_steps=()
for name in "${runs[@]}"; do
  kind=${name%-*}
  line="  $name:"
  for side in master slave; do
    IFS=$'\t' read -r misses ratio steps < <(json_fields "$out/$name/$side/side.json" deadline_misses deadline_miss_ratio steps)
    vs=$(awk -v r="$ratio" -v f="$floor_ratio" 'BEGIN { if (f > 0) printf "%.2f", r / f; else print "n/a" }')
    line+=" $side misses $misses ($(pct "$ratio"), floor x $vs);"
    json_runs+="  \"${name}_${side}\": {\"deadline_misses\": $misses, \"deadline_miss_ratio\": $ratio, \"over_floor\": $([ "$vs" = n/a ] && echo null || echo "$vs")},"$'\n'
    sum_misses[$kind]=$(( ${sum_misses[$kind]:-0} + misses ))
    sum_steps[$kind]=$(( ${sum_steps[$kind]:-0} + steps ))
  done
  line+=" monitor CPU $(cat "$out/$name/monitor-cpu.txt") %"
  json_runs+="  \"${name}_monitor_cpu_percent\": $(cat "$out/$name/monitor-cpu.txt"),"$'\n'
  echo "$line"
done
for kind in without with; do
  r=$(awk -v m="${sum_misses[$kind]}" -v s="${sum_steps[$kind]}" 'BEGIN { printf "%.6g", m / s }')
  echo "  $kind the Foxglove client, both runs and both sides pooled: ${sum_misses[$kind]} of ${sum_steps[$kind]} steps, $(pct "$r"), floor x $(awk -v r="$r" -v f="$floor_ratio" 'BEGIN { if (f > 0) printf "%.2f", r / f; else print "n/a" }')"
  json_runs+="  \"${kind}_pooled_miss_ratio\": $r,"$'\n'
done
{
  echo "{"
  echo "  \"pair_seconds\": $duration, \"floor_seconds\": $floor_s,"
  printf '%s' "$json_runs"
  echo "  \"floor_miss_ratio\": $floor_ratio"
  echo "}"
} > "$out/summary.json"
echo "bench_foxglove: files in $out (summary.json)"
