#!/usr/bin/env bash
# The image's entry point (installed as /usr/local/bin/teleop-entrypoint): runs COMMAND [ARGS],
# e.g. teleop-master --scenario ... --out out/compose/master, with three additions:
#
# - TELEOP_UID / TELEOP_GID (non-zero): the command runs as that user and group, so its files on
#   a mounted directory belong to the invoking user, not root. CAP_SYS_NICE and CAP_IPC_LOCK, when
#   the container has them (docker-compose.yml's cap_add), are kept as ambient capabilities
#   across the change of user: SCHED_FIFO and mlockall work as they would for root (they exempt
#   the process from RLIMIT_RTPRIO and RLIMIT_MEMLOCK, which the engine may be unable to raise).
# - A container started again (docker start after a kill, or docker-compose up on the stopped
#   containers) writes to OUT-restartN instead of OUT: the first run's files are kept, as a
#   restarted process would in tests/system/test_faults. `docker-compose down` starts afresh.
# - TELEOP_SECURITY_DIR: appends --security-dir DIR (docker-compose.secure.yml mounts the side's
#   own credentials there, read-only). TELEOP_EXTRA_ARGS: more arguments, split on blanks
#   (e.g. "--duration 20").
set -euo pipefail

if [ $# -eq 0 ]; then set -- teleop-master --help; fi
args=("$@")
if [ -n "${TELEOP_SECURITY_DIR:-}" ]; then args+=(--security-dir "$TELEOP_SECURITY_DIR"); fi
if [ -n "${TELEOP_EXTRA_ARGS:-}" ]; then
  read -r -a extra <<<"$TELEOP_EXTRA_ARGS"
  args+=("${extra[@]}")
fi

# The container's own file system survives docker stop/start, not docker-compose down.
marker=/var/tmp/teleop-starts
starts=0
if [ -f "$marker" ]; then starts=$(cat "$marker"); fi
if [ -w /var/tmp ]; then echo $((starts + 1)) >"$marker"; fi
if [ "$starts" -gt 0 ]; then
  for i in "${!args[@]}"; do
    if [ "${args[$i]}" = --out ] && [ $((i + 1)) -lt ${#args[@]} ]; then
      args[i + 1]="${args[$((i + 1))]}-restart$starts"
      echo "teleop-entrypoint: started again (start $((starts + 1))): --out ${args[$((i + 1))]}" >&2
    fi
  done
fi

uid=${TELEOP_UID:-0}
gid=${TELEOP_GID:-0}
if [ "$uid" = 0 ] || [ "$(id -u)" -ne 0 ]; then exec "${args[@]}"; fi

# The capabilities to keep: those of SYS_NICE (23) and IPC_LOCK (14) in the bounding set.
bnd=$((16#$(awk '/^CapBnd:/ { print $2 }' /proc/self/status)))
caps=()
if (( (bnd >> 23) & 1 )); then caps+=(+sys_nice); fi
if (( (bnd >> 14) & 1 )); then caps+=(+ipc_lock); fi
keep=()
if [ ${#caps[@]} -gt 0 ]; then
  list=$(IFS=,; echo "${caps[*]}")
  keep=(--inh-caps "$list" --ambient-caps "$list")
fi
export HOME=/tmp
exec setpriv --reuid "$uid" --regid "$gid" --clear-groups "${keep[@]}" -- "${args[@]}"
