# deploy/lib/pair.sh: start a teleop-master + teleop-slave pair from a bash script and stop it
# cleanly, whatever happens to the script. Sourced by every script that starts a pair
# (deploy/demo.sh, deploy/netns/run-pair.sh, tests/bench/bench_pair.sh, tests/stress/run.sh,
# tests/stress/soak.sh). Needs bash 5.1 or newer (wait -n -p).
#
#   source deploy/lib/pair.sh          # installs the EXIT, INT and TERM traps (below)
#   pair_start slave  LOG CMD [ARG...]  # CMD in the background, stdout and stderr into LOG
#   pair_start master LOG CMD [ARG...]  #   (LOG "-": the script's own); PID in PAIR_PID[side]
#   pair_wait [--timeout S] [--tick FUNC] [--keep-going]
#                                       # until both have exited; exit codes in PAIR_RC[master],
#                                       # PAIR_RC[slave]
#   pair_stop [REASON]                  # SIGTERM to the sides still running, PAIR_GRACE_S
#                                       # (default 15) to finish their files, then SIGKILL; reaps
#   pair_at_exit CMD [ARG...]           # run at exit, after both sides have been stopped and reaped
#   pair_domain LO HI                   # a DDS domain in [LO, HI] from this script's PID
#
# pair_wait returns 0 when both sides exited 0; otherwise the first failing side's code (that side
# in PAIR_FAILED), or 124 when --timeout S seconds passed (PAIR_TIMED_OUT=1; the sides are stopped
# as by pair_stop). A
# side that fails makes pair_wait stop the other (it would only wait for its peer), unless
# --keep-going. --tick FUNC calls FUNC about once a second while the pair runs (sampling, say).
#
# Traps: INT and TERM stop both sides (pair_stop) and exit 130 and 143; EXIT (set -e, an error,
# a plain exit) stops whatever still runs, then runs the pair_at_exit commands, then exits with the
# script's status. Nothing here deletes anything, and a script must not remove a directory a side
# writes into before pair_wait or pair_stop has returned: put such clean-up in pair_at_exit.
# A script that sources this sets no EXIT, INT or TERM trap of its own (it would replace these).
#
# Note: a script started with `&` from another non-interactive script ignores SIGINT (bash sets
# that before the script runs and then refuses to trap it); run it from a terminal, or with job
# control on (set -m) in the caller, for SIGINT to reach these traps. SIGTERM always does.

if [ -z "${BASH_VERSINFO:-}" ] || [ "${BASH_VERSINFO[0]}" -lt 5 ] ||
   { [ "${BASH_VERSINFO[0]}" -eq 5 ] && [ "${BASH_VERSINFO[1]}" -lt 1 ]; }; then
  echo "pair.sh: needs bash 5.1 or newer (this is ${BASH_VERSION:-not bash})" >&2
  exit 2
fi

declare -gA PAIR_PID=() PAIR_RC=()
declare -ga _PAIR_AT_EXIT=()
PAIR_TIMED_OUT=0
PAIR_FAILED=
PAIR_GRACE_S=${PAIR_GRACE_S:-15}
_PAIR_STOPPING=0

pair_domain() {  # LO HI
  echo $(( $1 + $$ % ($2 - $1 + 1) ))
}

# A child that has exited but is not reaped yet still answers kill -0: look at its state.
_pair_alive() {
  local _p_st
  _p_st=$(sed 's/.*) //' "/proc/$1/stat" 2>/dev/null | cut -d' ' -f1) || return 1
  [ -n "$_p_st" ] && [ "$_p_st" != Z ]
}

# The sides started and not reaped yet.
_pair_running() {
  local _p_side
  for _p_side in master slave; do
    if [ -n "${PAIR_PID[$_p_side]:-}" ] && [ -z "${PAIR_RC[$_p_side]:-}" ]; then echo "$_p_side"; fi
  done
}

pair_start() {  # SIDE LOG CMD [ARG...]
  local _p_side=$1 _p_log=$2
  shift 2
  case $_p_side in
    master|slave) ;;
    *) echo "pair_start: side '$_p_side': expected master or slave" >&2; return 2 ;;
  esac
  if [ -n "${PAIR_PID[$_p_side]:-}" ] && [ -z "${PAIR_RC[$_p_side]:-}" ]; then
    echo "pair_start: the $_p_side runs already (PID ${PAIR_PID[$_p_side]})" >&2
    return 2
  fi
  if [ "$_p_log" = - ]; then
    "$@" &
  else
    "$@" >"$_p_log" 2>&1 &
  fi
  PAIR_PID[$_p_side]=$!
  PAIR_RC[$_p_side]=
}

pair_stop() {  # [REASON]
  local _p_reason=${1:-} _p_side _p_pid _p_rc _p_i
  local _p_running
  _p_running=$(_pair_running)
  [ -n "$_p_running" ] || return 0
  _PAIR_STOPPING=1
  if [ -n "$_p_reason" ]; then
    echo "pair: $_p_reason: stopping the $(echo $_p_running | sed 's/ / and the /') (SIGTERM)" >&2
  fi
  for _p_side in $_p_running; do kill -TERM "${PAIR_PID[$_p_side]}" 2>/dev/null || true; done
  for _p_side in $_p_running; do
    _p_pid=${PAIR_PID[$_p_side]}
    for ((_p_i = 0; _p_i < PAIR_GRACE_S * 10; ++_p_i)); do _pair_alive "$_p_pid" || break; sleep 0.1; done
    if _pair_alive "$_p_pid"; then
      echo "pair: the $_p_side (PID $_p_pid) did not stop within ${PAIR_GRACE_S} s: SIGKILL" >&2
      kill -KILL "$_p_pid" 2>/dev/null || true
    fi
  done
  for _p_side in $_p_running; do
    _p_rc=0
    wait "${PAIR_PID[$_p_side]}" 2>/dev/null || _p_rc=$?
    PAIR_RC[$_p_side]=$_p_rc
  done
  _PAIR_STOPPING=0
  if [ -n "$_p_reason" ]; then
    echo "pair: stopped: master exit ${PAIR_RC[master]:-not started}, slave exit ${PAIR_RC[slave]:-not started}" >&2
  fi
}

pair_wait() {  # [--timeout S] [--tick FUNC] [--keep-going]
  local _p_timeout=0 _p_tick="" _p_keep_going=0
  while [ $# -gt 0 ]; do
    case $1 in
      --timeout) _p_timeout=$2; shift 2 ;;
      --tick) _p_tick=$2; shift 2 ;;
      --keep-going) _p_keep_going=1; shift ;;
      *) echo "pair_wait: unknown argument '$1'" >&2; return 2 ;;
    esac
  done
  PAIR_TIMED_OUT=0
  PAIR_FAILED=
  local _p_t0=$SECONDS _p_sleeper="" _p_first_fail="" _p_side _p_done_pid _p_rc _p_running _p_waitset
  while _p_running=$(_pair_running) && [ -n "$_p_running" ]; do
    _p_waitset=()
    for _p_side in $_p_running; do _p_waitset+=("${PAIR_PID[$_p_side]}"); done
    if [ -n "$_p_tick" ] || [ "$_p_timeout" != 0 ]; then
      if [ -z "$_p_sleeper" ]; then sleep 1 & _p_sleeper=$!; fi
      _p_waitset+=("$_p_sleeper")
    fi
    _p_rc=0
    _p_done_pid=
    wait -n -p _p_done_pid "${_p_waitset[@]}" || _p_rc=$?
    [ -n "$_p_done_pid" ] || continue  # a trapped signal interrupted the wait (its trap has run)
    if [ "$_p_done_pid" = "$_p_sleeper" ]; then
      _p_sleeper=
      if [ -n "$_p_tick" ]; then "$_p_tick"; fi
      if [ "$_p_timeout" != 0 ] && [ $((SECONDS - _p_t0)) -ge "$_p_timeout" ]; then
        PAIR_TIMED_OUT=1
        pair_stop "still running after ${_p_timeout} s"
        break
      fi
      continue
    fi
    for _p_side in master slave; do
      if [ "${PAIR_PID[$_p_side]:-}" = "$_p_done_pid" ]; then
        PAIR_RC[$_p_side]=$_p_rc
        if [ "$_p_rc" != 0 ] && [ -z "$_p_first_fail" ]; then _p_first_fail=$_p_side; fi
      fi
    done
    if [ -n "$_p_first_fail" ] && [ "$_p_keep_going" = 0 ]; then
      pair_stop "the $_p_first_fail exited ${PAIR_RC[$_p_first_fail]}"
    fi
  done
  if [ -n "$_p_sleeper" ]; then kill "$_p_sleeper" 2>/dev/null || true; wait "$_p_sleeper" 2>/dev/null || true; fi
  PAIR_FAILED=$_p_first_fail
  if [ "$PAIR_TIMED_OUT" = 1 ]; then return 124; fi
  if [ -n "$_p_first_fail" ]; then return "${PAIR_RC[$_p_first_fail]}"; fi
  return 0
}

pair_at_exit() {  # CMD [ARG...]
  _PAIR_AT_EXIT+=("$(printf '%q ' "$@")")
}

_pair_on_signal() {  # NAME STATUS
  trap '' INT TERM  # stopping is bounded (PAIR_GRACE_S): no second stop in the middle of the first
  pair_stop "interrupted by SIG$1"
  exit "$2"
}

_pair_on_exit() {
  local _p_rc=$? _p_cmd
  trap - EXIT
  trap '' INT TERM
  pair_stop "exiting (status $_p_rc)"
  for _p_cmd in "${_PAIR_AT_EXIT[@]}"; do eval "$_p_cmd" || true; done
  exit "$_p_rc"
}

trap '_pair_on_exit' EXIT
trap '_pair_on_signal INT 130' INT
trap '_pair_on_signal TERM 143' TERM
