#!/usr/bin/env bash
# Sourced by the compose system tests: `compose_engine_up NAME` makes sure a Docker engine answers
# and debian:bookworm exists (deploy/docker/engine.sh), exits 77 with the reason where no engine
# can be had, and stops at exit the dockerd it started (by its process id); an engine that was
# running is left alone.
compose_engine_up() {
  local name=$1 repo state rc=0
  repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
  state=$(mktemp)
  bash "$repo/deploy/docker/engine.sh" --state "$state" || rc=$?
  compose_engine_started=$(sed -n 's/^started_pid=//p' "$state")
  rm -f "$state"
  trap compose_engine_stop EXIT
  if [ $rc -eq 77 ]; then echo "$name: skipped: no Docker engine can be had here (the reason above)"; exit 77; fi
  if [ $rc -ne 0 ]; then echo "$name: FAILED: deploy/docker/engine.sh exited $rc" >&2; exit 1; fi
}
# shellcheck disable=SC2317  # invoked by the EXIT trap
compose_engine_stop() {
  local rc=$? p=${compose_engine_started:-}
  trap - EXIT
  if [ -n "$p" ]; then
    echo "stopping the dockerd this test started (pid $p)"
    kill -TERM "$p" 2>/dev/null || true
    for _ in $(seq 60); do kill -0 "$p" 2>/dev/null || break; sleep 0.5; done
    if kill -0 "$p" 2>/dev/null; then echo "warning: dockerd $p still runs" >&2; fi
  fi
  exit "$rc"
}
