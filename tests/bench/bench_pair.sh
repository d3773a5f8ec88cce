#!/usr/bin/env bash
# The two processes at 1 kHz on this host: a 60 s Case 1 run with the paper's jitter (deadline
# misses, loop lateness, CPU and memory per process) and a 20 s run at zero shim delay (end-to-end
# sample latency, to compare with bench_shim's raw Fast DDS one-way latency). Prints the figures.
set -euo pipefail
build=${1:-build}
duration=${PAIR_SECONDS:-60}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
pair() {  # scenario name duration domain
  "$build/slave/teleop-slave" --scenario "$1" --duration "$3" --domain "$4" --peer 127.0.0.1 \
    --interface 127.0.0.1 --quiet --out "$out/$2/slave" &
  local s=$!
  "$build/master/teleop-master" --scenario "$1" --duration "$3" --domain "$4" --peer 127.0.0.1 \
    --interface 127.0.0.1 --quiet --out "$out/$2/master"
  wait $s
}
field() { grep -o "\"$2\": [^,}]*" "$1" | head -1 | sed 's/.*: //'; }
sub() { grep -o "\"$2\": {[^}]*}" "$1" | head -1; }
pair deploy/scenarios/case1_free_motion.pbtxt jitter "$duration" $(( $$ % 50 + 150 ))
echo "two processes, Case 1 with the paper's jitter, ${duration} s at 1 kHz:"
for side in master slave; do
  f="$out/jitter/$side/side.json"
  echo "  $side: deadline misses $(field "$f" deadline_misses) ($(field "$f" deadline_miss_ratio)),"\
       "loop lateness $(sub "$f" loop_lateness_us) us,"
  echo "          CPU user $(field "$f" cpu_user_s) s + system $(field "$f" cpu_system_s) s, resident $(sub "$f" resident_kb) kB"
done
pair deploy/scenarios/zero_delay.pbtxt zero 20 $(( $$ % 50 + 100 ))
echo "end-to-end sample latency at zero shim delay (send stamp to the listener's take, one host):"
for side in master slave; do
  echo "  into the $side: $(sub "$out/zero/$side/side.json" delay_est_ms) ms"
done
