#!/usr/bin/env bash
# Two "hosts" on one machine (docs/design.md#deployment): two network namespaces joined by a veth pair,
# each with its own address in a private /24, teleop-slave in one and teleop-master in the other,
# talking Fast DDS over UDPv4 (unicast discovery through --peer; no multicast needed). Used by the
# system test tests/system/netns_pair_test.sh; the docker-compose services run the same entry
# points with the same arguments.
#
#   deploy/netns/run-pair.sh BUILD_DIR OUT_DIR [ARGS for both sides, e.g. --duration 20]
#
# Writes OUT_DIR/master/ and OUT_DIR/slave/ (recording.mcap, metrics.json, side.json,
# packets_in.csv), each side's stderr into OUT_DIR/master.log and OUT_DIR/slave.log, and the
# namespaces' names, addresses and veth/loopback packet counters into OUT_DIR/netns.txt (also when
# the run is interrupted: run=stopped there, run=finished after a normal end); then
# `teleop-report OUT_DIR --out REPORT_DIR` merges them.
#
# Environment: SCENARIO (default deploy/scenarios/case1_free_motion.pbtxt), RUN_PAIR_TIMEOUT
# (seconds before both sides are stopped, default 600). --scenario or --domain among ARGS replace
# the script's defaults.
#
# Exit: 0 when both sides exited 0, else the failing side's code (the first to fail); 1 on the
# timeout; 2 on bad usage; 77 (skip) when not root or when `ip netns` does not work here; 130 / 143
# on SIGINT / SIGTERM. Whatever happens, both sides are stopped (deploy/lib/pair.sh: SIGTERM, a
# bounded wait, SIGKILL) and then the namespaces and anything left in them are removed.
set -euo pipefail

me=run-pair
usage() {
  echo "usage: $0 BUILD_DIR OUT_DIR [args passed to both sides, e.g. --duration 20]" >&2
}
if [ $# -lt 2 ]; then usage; exit 2; fi
case $1 in -h|--help) usage; exit 0 ;; esac
build=$1
out=$2
shift 2
extra=("$@")

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
source "$repo/deploy/lib/pair.sh"  # pair_start, pair_wait, pair_at_exit; the EXIT/INT/TERM traps
source "$repo/deploy/lib/netns.sh"  # netns_pair_up, netns_remove
master_bin=$build/master/teleop-master
slave_bin=$build/slave/teleop-slave
for b in "$master_bin" "$slave_bin"; do
  if [ ! -x "$b" ]; then
    echo "$me: $b: not found or not executable (build first: cmake --build $build)" >&2
    exit 2
  fi
done
master_bin=$(cd "$(dirname "$master_bin")" && pwd)/teleop-master
slave_bin=$(cd "$(dirname "$slave_bin")" && pwd)/teleop-slave

# Defaults that ARGS may replace (CLI11 refuses a single-valued option given twice).
have_scenario=0
have_domain=0
for a in "${extra[@]}"; do
  case $a in
    --scenario|--scenario=*) have_scenario=1 ;;
    --domain|--domain=*) have_domain=1 ;;
  esac
done
defaults=()
if [ $have_scenario -eq 0 ]; then
  scenario=${SCENARIO:-$repo/deploy/scenarios/case1_free_motion.pbtxt}
  if [ ! -r "$scenario" ]; then echo "$me: scenario $scenario: not readable" >&2; exit 2; fi
  defaults+=(--scenario "$scenario")
fi
if [ $have_domain -eq 0 ]; then defaults+=(--domain "$(pair_domain 100 199)"); fi
limit=${RUN_PAIR_TIMEOUT:-600}
case $limit in ''|*[!0-9]*) echo "$me: RUN_PAIR_TIMEOUT=$limit: expected whole seconds" >&2; exit 2 ;; esac

# Refuse politely where namespaces cannot be made.
if [ "$(id -u)" -ne 0 ]; then
  echo "$me: skipped: creating network namespaces needs root (running as uid $(id -u))" >&2
  exit 77
fi
if ! command -v ip >/dev/null 2>&1; then
  echo "$me: skipped: the 'ip' command (iproute2) is not installed" >&2
  exit 77
fi

ns_m=tm-$$
ns_s=ts-$$
veth_m=vm-$$
veth_s=vs-$$
subnet=10.77.$(( (RANDOM % 200) + 20 ))
ip_m=$subnet.1
ip_s=$subnet.2
# What crossed the "wire": the veth and loopback counters of both namespaces, into
# OUT_DIR/netns.txt, once, before the namespaces go: after a normal end (below), or on any
# other exit (Ctrl-C, a failure) as the first pair_at_exit command, with what there is then.
# Each counter is read once; the line printed quotes the file's master_veth_tx_packets and
# master_veth_rx_packets (read twice, they differed when a packet crossed in between).
netns_ready=0
netns_written=0
counter() { ip netns exec "$1" cat "/sys/class/net/$2/statistics/$3" 2>/dev/null || echo 0; }
# shellcheck disable=SC2317  # invoked through pair_at_exit too
write_netns_txt() {  # how the run ended: finished or stopped
  if [ "$netns_ready" -ne 1 ] || [ "$netns_written" -eq 1 ]; then return 0; fi
  netns_written=1
  local c sent received
  {
    echo "run=$1"
    echo "master_ns=$ns_m"
    echo "master_ip=$ip_m"
    echo "slave_ns=$ns_s"
    echo "slave_ip=$ip_s"
    for c in tx_packets rx_packets tx_bytes rx_bytes; do
      echo "master_veth_$c=$(counter "$ns_m" "$veth_m" "$c")"
      echo "slave_veth_$c=$(counter "$ns_s" "$veth_s" "$c")"
      echo "master_lo_$c=$(counter "$ns_m" lo "$c")"
      echo "slave_lo_$c=$(counter "$ns_s" lo "$c")"
    done
  } >"$out/netns.txt"
  sent=$(sed -n 's/^master_veth_tx_packets=//p' "$out/netns.txt")
  received=$(sed -n 's/^master_veth_rx_packets=//p' "$out/netns.txt")
  echo "$me: the master's veth $veth_m sent $sent and received $received packets" \
    "(master_veth_tx_packets, master_veth_rx_packets in $out/netns.txt)"
}
pair_at_exit write_netns_txt stopped

# After pair.sh has stopped and reaped both sides (it runs this last, on any exit).
# shellcheck disable=SC2317  # invoked through pair_at_exit
remove_namespaces() { netns_remove "${NETNS_MADE[@]}"; }
pair_at_exit remove_namespaces
netns_pair_up "$ns_m" "$veth_m" "$ip_m" "$ns_s" "$veth_s" "$ip_s"

mkdir -p "$out"
out=$(cd "$out" && pwd)
netns_ready=1
echo "$me: master in netns $ns_m ($ip_m), slave in netns $ns_s ($ip_s), veth $veth_m<->$veth_s"
echo "$me: logs $out/master.log, $out/slave.log; outputs $out/master, $out/slave"

pair_start slave "$out/slave.log" ip netns exec "$ns_s" "$slave_bin" "${defaults[@]}" \
  --peer "$ip_m" --interface "$ip_s" --out "$out/slave" "${extra[@]}"
pair_start master "$out/master.log" ip netns exec "$ns_m" "$master_bin" "${defaults[@]}" \
  --peer "$ip_s" --interface "$ip_m" --out "$out/master" "${extra[@]}"
# One side failing stops the other (it would only wait for it); the timeout stops both.
pair_wait --timeout "$limit" || true
rc_m=${PAIR_RC[master]} rc_s=${PAIR_RC[slave]}
timed_out=$PAIR_TIMED_OUT
first_fail=$PAIR_FAILED
echo "$me: master exited $rc_m, slave exited $rc_s"

write_netns_txt finished

# Each side's last line says how its run ended; it already begins with the side's name
# ("master: done, ..."), which is then not repeated.
for side in master slave; do
  if [ -s "$out/$side.log" ]; then
    last=$(tail -n 1 "$out/$side.log")
    case $last in
      "$side: "*) echo "$me: $last" ;;
      *) echo "$me: $side's last line: $last" ;;
    esac
  fi
done
if [ $timed_out -eq 1 ]; then
  echo "$me: FAILED: the run did not finish within ${limit}s (RUN_PAIR_TIMEOUT)" >&2
  exit 1
fi
if [ -n "$first_fail" ]; then
  if [ "$first_fail" = master ]; then code=$rc_m; else code=$rc_s; fi
  echo "$me: FAILED: the $first_fail exited $code; the end of its log ($out/$first_fail.log):" >&2
  tail -n 15 "$out/$first_fail.log" >&2 || true
  exit "$code"
fi
echo "$me: both sides exited 0"
exit 0
