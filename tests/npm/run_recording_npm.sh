#!/usr/bin/env bash
# Real recordings read by code we did not write (tests/npm/read_recording.mjs: npm's @mcap/core
# and protobufjs): a teleop-sim run of Case 1 (3 s), checked complete (CRCs, summary) and against
# its trajectory.csv; a copy of it cut inside a chunk (as a SIGKILL leaves it), read by the stream
# reader; the 3-DOF experiment (3 s); and a networked pair of its own (8 s), whose slave is killed
# with SIGKILL at t = 4 s: the master's complete file against the report's merged trajectory.csv,
# the slave's cut one read by the stream reader up to its last complete chunk.
# usage: run_recording_npm.sh TELEOP_SIM SOURCE_DIR BUILD_DIR
# Exit 0 when every file reads and agrees, 1 otherwise, 77 (skip) without node/npm or a registry.
set -euo pipefail
sim=$1 src=$2 build=$3
root=$(cd "$src/../.." && pwd)
out=$build/test-out/recording-npm

me=recording_npm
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

# The 3-DOF experiment in teleop-sim (3 s): three joints per side, the 3-link frames.
"$sim" --scenario "$root/deploy/scenarios/experiment_3dof.pbtxt" --duration 3 --out "$out/sim3" -q
node "$src/read_recording.mjs" "$prefix" "$out/sim3/recording.mcap" --csv "$out/sim3/trajectory.csv" \
  --expect "$topics" --json "$out/sim3.json"

# A networked pair of its own: Case 1 on loopback through the shims for 8 s, the slave killed with
# SIGKILL at about t = 4 s. The master's file is complete (it holds to its end and closes it), the
# slave's ends where the kill left it. teleop-report merges the two into trajectory.csv.
source "$root/deploy/lib/pair.sh"
domain=$(pair_domain 225 232)
common=(--scenario "$root/deploy/scenarios/case1_free_motion.pbtxt" --domain "$domain"
        --peer 127.0.0.1 --interface 127.0.0.1 --duration 8 --wait-timeout 30)
mkdir -p "$out/pair"
pair_start slave "$out/pair/slave.log" "$build/slave/teleop-slave" "${common[@]}" --out "$out/pair/slave"
pair_start master "$out/pair/master.log" "$build/master/teleop-master" "${common[@]}" \
  --out "$out/pair/master" -q
for _ in $(seq 1 600); do  # the slave's status line passes t = 4 s (60 s at most)
  grep -Eq 't= *([4-9]|[1-9][0-9])\.[0-9]+/' "$out/pair/slave.log" && break
  sleep 0.1
done
kill -KILL "${PAIR_PID[slave]}"
rc=0
pair_wait --keep-going --timeout 90 || rc=$?
echo "recording_npm: the pair: master exit ${PAIR_RC[master]}, slave exit ${PAIR_RC[slave]} (SIGKILL: 137)"
[ "${PAIR_RC[master]}" = 0 ] && [ "${PAIR_RC[slave]}" = 137 ] || { cat "$out/pair/master.log" >&2; exit 1; }
"$(dirname "$sim")/teleop-report" "$out/pair" --out "$out/pair/report" > "$out/pair/report.log" 2>&1 ||
  { cat "$out/pair/report.log" >&2; exit 1; }
node "$src/read_recording.mjs" "$prefix" "$out/pair/master/recording.mcap" \
  --csv "$out/pair/report/aftc-networked/trajectory.csv" \
  --expect /session/header,/master/step,/master/state,/master/tf,/master/safety,/master/external,/link/backward \
  --json "$out/networked-master.json"
node "$src/read_recording.mjs" "$prefix" "$out/pair/slave/recording.mcap" --cut \
  --csv "$out/pair/report/aftc-networked/trajectory.csv" --json "$out/sigkill-slave.json"
