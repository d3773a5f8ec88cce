#!/usr/bin/env bash
# Real recordings read by code we did not write (tests/npm/read_recording.mjs: npm's @mcap/core
# and protobufjs): a teleop-sim run of Case 1 (3 s), checked complete (CRCs, summary) and against
# its trajectory.csv; a copy of it cut inside a chunk (as a SIGKILL leaves it), read by the stream
# reader; and, when the system tests have left them in BUILD_DIR/test-out/faults, a networked
# side's recording (Recording.SigtermClosesTheFileComplete's slave) and a SIGKILLed side's
# (Recording.SigkillLosesAtMost100MsAndTheTailIsReported's slave).
# usage: run_recording_npm.sh TELEOP_SIM SOURCE_DIR BUILD_DIR
# Exit 0 when every file reads and agrees, 1 otherwise, 77 (skip) without node/npm or a registry.
set -euo pipefail
sim=$1 src=$2 build=$3
root=$(cd "$src/../.." && pwd)
out=$build/test-out/recording-npm

source "$(dirname "$0")/npm_tools.sh"

rm -rf "$out"
mkdir -p "$out"
"$sim" --scenario "$root/deploy/scenarios/case1_free_motion.pbtxt" --duration 3 --out "$out/sim" -q
topics=/session/header,/master/step,/slave/step,/master/state,/slave/state,/master/tf,/slave/tf
topics=$topics,/master/safety,/slave/safety,/master/external,/link/forward,/link/backward
node "$src/read_recording.mjs" "$prefix" "$out/sim/recording.mcap" --csv "$out/sim/trajectory.csv" \
  --expect "$topics" --json "$out/sim.json"
# Cut at 60 %: inside a chunk, as a writer killed there leaves it.
size=$(stat -c %s "$out/sim/recording.mcap")
head -c $((size * 6 / 10)) "$out/sim/recording.mcap" >"$out/cut.mcap"
node "$src/read_recording.mjs" "$prefix" "$out/cut.mcap" --cut --csv "$out/sim/trajectory.csv" \
  --json "$out/cut.json"

sys=$build/test-out/faults
if [ -f "$sys/sigterm/slave/recording.mcap" ]; then
  node "$src/read_recording.mjs" "$prefix" "$sys/sigterm/slave/recording.mcap" \
    --expect /session/header,/slave/step,/slave/state,/slave/tf,/slave/safety,/link/forward \
    --json "$out/networked-slave.json"
else
  echo "recording_npm: no networked side's recording in $sys/sigterm (run Recording.Sigterm* first)"
fi
if [ -f "$sys/sigkill/slave/recording.mcap" ]; then
  node "$src/read_recording.mjs" "$prefix" "$sys/sigkill/slave/recording.mcap" --cut \
    --json "$out/sigkill-slave.json"
else
  echo "recording_npm: no SIGKILLed side's recording in $sys/sigkill (run Recording.Sigkill* first)"
fi
