#!/usr/bin/env bash
# The two processes at 1 kHz on this host: a 60 s Case 1 run with the paper's jitter (deadline
# misses, loop lateness, CPU and memory per process) and a 20 s run at zero shim delay (end-to-end
# sample latency, to compare with bench_shim's raw Fast DDS one-way latency). Prints the figures.
#
#   bash tests/bench/bench_pair.sh [BUILD_DIR [OUT_DIR]]    (defaults: build, out/bench/pair)
#
# The deadline misses are set against the machine's floor, measured in the same window: rt_floor
# (two bare 1 kHz SCHED_FIFO loops with absolute clock_nanosleep, nothing else) for FLOOR_SECONDS
# just before the 60 s run and again just after it. Printed: each side's miss ratio, the floor's
# (before and after pooled) and their ratio. Environment: PAIR_SECONDS (default 60),
# FLOOR_SECONDS (default 20). Every file stays in OUT_DIR (the sides' directories, their logs,
# floor-before.json, floor-after.json, summary.json); OUT_DIR is emptied only before anything runs.
set -euo pipefail
build=${1:-build}
out=${2:-out/bench/pair}
duration=${PAIR_SECONDS:-60}
floor_s=${FLOOR_SECONDS:-20}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
source "$here/../../deploy/lib/pair.sh"  # pair_start, pair_wait, pair_domain; traps
source "$here/../stress/json.sh"         # json_fields
floor_bin="$build/tests/bench/rt_floor"
for f in "$build/master/teleop-master" "$build/slave/teleop-slave" "$floor_bin"; do
  [ -x "$f" ] || { echo "bench_pair: missing $f (build first: make build)" >&2; exit 2; }
done

rm -rf "$out"  # nothing runs yet
mkdir -p "$out"
out=$(cd "$out" && pwd)

run_pair() {  # scenario name duration domain
  local common=(--scenario "$1" --duration "$3" --domain "$4" --peer 127.0.0.1
                --interface 127.0.0.1 --quiet)
  mkdir -p "$out/$2"
  pair_start slave "$out/$2/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$out/$2/slave"
  pair_start master "$out/$2/master.log" "$build/master/teleop-master" "${common[@]}" --out "$out/$2/master"
  local rc=0
  pair_wait --timeout $(( $3 + 120 )) || rc=$?
  if [ "$rc" != 0 ]; then
    echo "bench_pair: the $2 run failed: master exit ${PAIR_RC[master]}, slave exit ${PAIR_RC[slave]} (logs in $out/$2)" >&2
    exit 1
  fi
}
floor() {  # before|after
  "$floor_bin" --seconds "$floor_s" --loops 2 > "$out/floor-$1.json"
}

echo "machine floor: rt_floor, 2 bare 1 kHz SCHED_FIFO loops, ${floor_s} s before and ${floor_s} s after the run"
floor before
run_pair deploy/scenarios/case1_free_motion.pbtxt jitter "$duration" "$(pair_domain 150 199)"
floor after

IFS=$'\t' read -r fb_p fb_m fb_50 fb_99 fb_max < <(json_fields "$out/floor-before.json" periods misses lateness_us.p50 lateness_us.p99 lateness_us.max)
IFS=$'\t' read -r fa_p fa_m fa_50 fa_99 fa_max < <(json_fields "$out/floor-after.json" periods misses lateness_us.p50 lateness_us.p99 lateness_us.max)
floor_ratio=$(awk -v a="$fb_m" -v b="$fa_m" -v p="$fb_p" -v q="$fa_p" 'BEGIN { printf "%.6g", (a + b) / (p + q) }')
for w in before after; do
  if [ "$w" = before ]; then p=$fb_p m=$fb_m l50=$fb_50 l99=$fb_99 lmax=$fb_max; else p=$fa_p m=$fa_m l50=$fa_50 l99=$fa_99 lmax=$fa_max; fi
  echo "  floor $w: $m misses in $p periods ($(awk -v m="$m" -v p="$p" 'BEGIN { printf "%.4f %%", 100 * m / p }')), lateness p50 $l50 us, p99 $l99 us, max $lmax us"
done
echo "  floor, pooled: $(awk -v r="$floor_ratio" 'BEGIN { printf "%.4f %%", 100 * r }')"

echo "two processes, Case 1 with the paper's jitter, ${duration} s at 1 kHz:"
summary_sides=""
for side in master slave; do
  f="$out/jitter/$side/side.json"
  IFS=$'\t' read -r misses ratio l50 l99 lmax cpu_u cpu_s rss0 rss1 < <(json_fields "$f" deadline_misses deadline_miss_ratio loop_lateness_us.p50 loop_lateness_us.p99 loop_lateness_us.max cpu_user_s cpu_system_s resident_kb.start resident_kb.end)
  vs=$(awk -v r="$ratio" -v f="$floor_ratio" 'BEGIN { if (f > 0) printf "%.2f", r / f; else print "n/a" }')
  echo "  $side: deadline misses $misses ($(awk -v r="$ratio" 'BEGIN { printf "%.4f %%", 100 * r }')), against the floor x $vs;"\
       "loop lateness p50 $l50 us, p99 $l99 us, max $lmax us;"
  echo "          CPU user $cpu_u s + system $cpu_s s, resident $rss0 kB at the start, $rss1 kB at the end"
  summary_sides+="  \"$side\": {\"deadline_misses\": $misses, \"deadline_miss_ratio\": $ratio, \"over_floor\": $([ "$vs" = n/a ] && echo null || echo "$vs")},"$'\n'
done
if [ "$fb_m" = 0 ] && [ "$fa_m" = 0 ]; then
  echo "  (the floor missed none of its $((fb_p + fa_p)) periods: no ratio)"
fi
{
  echo "{"
  echo "  \"pair_seconds\": $duration,"
  echo "  \"floor_seconds\": $floor_s,"
  echo "  \"floor_before\": {\"periods\": $fb_p, \"misses\": $fb_m, \"lateness_us\": {\"p50\": $fb_50, \"p99\": $fb_99, \"max\": $fb_max}},"
  echo "  \"floor_after\": {\"periods\": $fa_p, \"misses\": $fa_m, \"lateness_us\": {\"p50\": $fa_50, \"p99\": $fa_99, \"max\": $fa_max}},"
  echo "  \"floor_miss_ratio\": $floor_ratio,"
  printf '%s' "$summary_sides"
  echo "  \"definition\": \"a miss: a period woken more than 1 ms after its deadline (the sides and rt_floor alike); over_floor: the side's miss ratio over floor_miss_ratio (before and after pooled)\""
  echo "}"
} > "$out/summary.json"

run_pair deploy/scenarios/zero_delay.pbtxt zero 20 "$(pair_domain 100 149)"
echo "end-to-end sample latency at zero shim delay (send stamp to the listener's take, one host):"
for side in master slave; do
  IFS=$'\t' read -r p50 p99 < <(json_fields "$out/zero/$side/side.json" delay_est_ms.p50 delay_est_ms.p99)
  echo "  into the $side: p50 $p50 ms, p99 $p99 ms"
done
echo "bench_pair: files in $out (summary.json: the misses against the floor)"
