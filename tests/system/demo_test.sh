#!/usr/bin/env bash
# CTest demo_script: deploy/demo.sh as `make demo` runs it (from the checkout's top directory, the
# scenario's path relative), on Case 3 for 6 s (SCENARIO, DURATION): the pair, the live page, the
# report and the offline replay, whose network block replays the run's packets through a
# trace_file relative to its own directory. Checks: exit 0; nothing says the scenario does not
# load or the windows are not marked; report.md lists the passive contact (2-8 s) for the
# networked run and for the replay and the figures shade it; the last line says the comparison
# in words, with the figures of replay_vs_networked.json (kept as before); the live page's
# address is printed before the run and again among the last lines.
#
#   tests/system/demo_test.sh BUILD_DIR OUT_DIR
#
# Exit 0 when every check holds, 1 otherwise, 2 on bad usage.
set -euo pipefail
me=demo_test
usage="usage: demo_test.sh BUILD_DIR OUT_DIR"
build=$(cd "${1:?$usage}" && pwd)
out=${2:?$usage}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)

rm -rf "$out"
mkdir -p "$out"
out=$(cd "$out" && pwd)
demo=$out/demo

fail=0
check() {  # DESCRIPTION COMMAND...
  local d=$1
  shift
  if "$@"; then echo "$me: ok: $d"; else echo "$me: FAILED: $d" >&2; fail=1; fi
}

rc=0
(cd "$repo" && SCENARIO=deploy/scenarios/case3_environment_contact.pbtxt DURATION=6 OUT="$demo" \
  TELEOP_MONITOR_PORT=0 bash deploy/demo.sh "$build") > "$out/demo.log" 2>&1 || rc=$?
cat "$out/demo.log"
check "deploy/demo.sh exited 0 (exit $rc)" test "$rc" -eq 0
check "nothing says the scenario does not load" \
  bash -c "! grep -q 'does not load' '$out/demo.log'"
check "nothing says the windows are not marked" \
  bash -c "! grep -q 'not marked' '$out/demo.log' '$demo/report.md'"
check "report.md lists the passive contact of the networked run" \
  grep -qF '| networked | contact (passive) | 2 | 8 |' "$demo/report.md"
check "report.md lists the passive contact of the replay" \
  grep -qF '| replay | contact (passive) | 2 | 8 |' "$demo/report.md"
check "the figures shade it" grep -qF "title 'contact (passive)'" "$demo/plots.gp"
last=$(tail -n 1 "$out/demo.log")
check "the last line says the comparison in words: $last" \
  bash -c "[[ '$last' == 'demo: replay differs from the networked run by '*' % of the RMS error (RMS difference '*'; max '*' rows from t = 0 s)' ]]"
check "replay_vs_networked.json holds the figures" \
  grep -q '"rows": [0-9]*, "from_s": 0, "max_diff_rad": .*"rms_diff_over_rms_error": ' \
  "$demo/replay_vs_networked.json"
# The percentage in the sentence is the file's ratio, to 0.1 %.
ratio=$(sed -n 's/.*"rms_diff_over_rms_error": \([-0-9.e+]*\).*/\1/p' "$demo/replay_vs_networked.json")
want=$(awk -v r="$ratio" 'BEGIN { printf "%.1f %%", 100 * r }')
check "the sentence's percentage is the file's ($want)" \
  bash -c "[[ '$last' == *'by $want of the RMS error'* ]]"
url=$(sed -n 's|^demo: live page of the run: \(http://[^ ]*/\) .*|\1|p' "$out/demo.log")
check "the live page's address before the run ($url)" test -n "$url"
check "and again among the last lines" \
  bash -c "tail -n 4 '$out/demo.log' | grep -qF 'demo: the live page of the run was $url'"
exit $fail
