#!/usr/bin/env bash
# Runs the benchmarks and prints their figures (median of repetitions). Not part of make test.
set -euo pipefail
build=${1:-build}
"$build/tests/bench/bench_control" --benchmark_repetitions=5 --benchmark_report_aggregates_only=true \
  --benchmark_format=console "${@:2}"
