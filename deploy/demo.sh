#!/usr/bin/env bash
# The main job until the networked demo exists: Case 1 in teleop-sim for both controllers, the
# settling-time bounds, and the report (plots, metrics.json, report.md) in out/demo/.
set -euo pipefail
build=${1:-build}
bin="$build/common/tools"
out=out/demo
scenario=deploy/scenarios/case1_free_motion.pbtxt

rm -rf "$out"
mkdir -p "$out/runs"
for c in aftc ftc; do
  "$bin/teleop-sim" --scenario "$scenario" --controller "$c" --seed 1 --out "$out/runs/$c"
done
"$bin/teleop-bounds" --scenario "$scenario" --json > "$out/bounds.json"
"$bin/teleop-bounds" --scenario "$scenario"
"$bin/teleop-report" "$out/runs/aftc" "$out/runs/ftc" --out "$out" \
  --title "Case 1, free motion: AFTC vs FTC under the paper's jittering delays"
echo
echo "demo: report in $out/report.md (figures $out/*.png, metrics $out/aftc/metrics.json, $out/ftc/metrics.json, bounds $out/bounds.json)"
