#!/usr/bin/env bash
# The MCAP files of teleop::mcap::Writer read by code we did not write (tests/npm/read_mcap.mjs):
# installs npm's @mcap/core, @mcap/nodejs and protobufjs once into BUILD_DIR/npm-tools (pinned
# versions; reused while they stay the same), writes the file with teleop-mcap-npm-writer and
# reads it with node.
# usage: run_mcap_npm.sh WRITER_BIN SOURCE_DIR BUILD_DIR
# Exit 0 when the readers agree, 1 otherwise, 77 (skip) without node/npm or a reachable registry.
set -euo pipefail
writer=$1 src=$2 build=$3
out=$build/test-out/mcap-npm

source "$(dirname "$0")/npm_tools.sh"

rm -rf "$out"
mkdir -p "$out"
"$writer" "$out"
node "$src/read_mcap.mjs" "$prefix" "$out" "$writer"
