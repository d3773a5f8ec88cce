# deploy/lib/monitor.sh: start teleop-monitor from a bash script and learn its address. Sourced by
# deploy/demo.sh, tests/system/monitor_test.sh and tests/bench/bench_monitor.sh.
#
#   monitor_start LOG BIN [ARG...]  # BIN ARG... in the background, stdout and stderr into LOG;
#                                   # waits (up to 10 s) for its start-up line, which names the
#                                   # bound port (--listen ...:0 picks one); sets MONITOR_PID,
#                                   # MONITOR_URL (http://HOST:PORT/), MONITOR_PORT. Returns 1 (and
#                                   # reaps it) if it exited or said nothing in time.
#   monitor_stop                    # SIGTERM and wait; its exit code in MONITOR_RC
#
# A script that uses pair.sh stops it at exit with `pair_at_exit monitor_stop`.

MONITOR_PID=
MONITOR_URL=
MONITOR_PORT=
MONITOR_RC=

monitor_start() {  # LOG BIN [ARG...]
  local _m_log=$1 _m_i
  shift
  "$@" >"$_m_log" 2>&1 &
  MONITOR_PID=$!
  MONITOR_URL=
  for ((_m_i = 0; _m_i < 100; ++_m_i)); do
    MONITOR_URL=$(sed -n 's|^teleop-monitor: \(http://[^ ]*/\) .*|\1|p' "$_m_log")
    [ -n "$MONITOR_URL" ] && break
    kill -0 "$MONITOR_PID" 2>/dev/null || break
    sleep 0.1
  done
  if [ -z "$MONITOR_URL" ]; then
    kill -TERM "$MONITOR_PID" 2>/dev/null || true
    wait "$MONITOR_PID" 2>/dev/null || true
    MONITOR_PID=
    return 1
  fi
  MONITOR_PORT=${MONITOR_URL##*:}
  MONITOR_PORT=${MONITOR_PORT%/}
}

monitor_stop() {
  [ -n "$MONITOR_PID" ] || return 0
  kill -TERM "$MONITOR_PID" 2>/dev/null || true
  MONITOR_RC=0
  wait "$MONITOR_PID" 2>/dev/null || MONITOR_RC=$?
  MONITOR_PID=
}
