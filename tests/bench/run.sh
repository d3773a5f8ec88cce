#!/usr/bin/env bash
# Runs the benchmarks and prints their figures. Not part of make test (no pass/fail).
set -euo pipefail
build=${1:-build}
echo "== control path (Google Benchmark, median of 5) =="
"$build/tests/bench/bench_control" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_format=console 2>&1 | grep -E "median|Benchmark|----"
echo
echo "== netem shim on real Fast DDS traffic =="
"$build/tests/bench/bench_shim" "${SHIM_SAMPLES:-10000}"
echo; echo "== master and slave processes =="; bash tests/bench/bench_pair.sh "$build"
