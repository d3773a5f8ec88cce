#!/usr/bin/env bash
# The soak: teleop-slave + teleop-master on 127.0.0.1 for M minutes (Case 1, the paper's jitter,
# 5 % Bernoulli loss both ways), both processes' resident memory sampled every 10 s; fails when
# memory grew after the warm-up. The deadline misses are set against the machine's floor
# (rt_floor before and after the run). Not in CI. See tests/stress/README.md.
set -euo pipefail

usage() {
  cat <<'EOF'
Usage: bash tests/stress/soak.sh [--build DIR] [--out DIR] [--minutes M] [--max-growth-mb X]
                                 [--domain N] [--floor-seconds S] [--help]

Runs teleop-slave and teleop-master on 127.0.0.1 through the netem shims for M minutes (Case 1
with the paper's jitter and 5 % Bernoulli loss in both directions), samples each process's
VmRSS (/proc/PID/status) every 10 s into OUT/rss.csv, and writes OUT/soak.md: RSS after the
30 s warm-up, at the reference point and at the end per side, the growth, deadline misses and
steps from each side's side.json, and the run's metrics (teleop-report). The network is Case 1's
with loss, given to both sides as OUT/soak-network.pbtxt (--network). Before and after the run,
rt_floor (two bare 1 kHz SCHED_FIFO loops, absolute clock_nanosleep) measures the machine's floor
for S seconds each (OUT/floor-before.json, OUT/floor-after.json); soak.md sets each side's
deadline-miss ratio against it.

  --build DIR         the build tree (default: build)
  --out DIR           output directory (default: out/soak)
  --minutes M         run length in minutes (default: 10)
  --max-growth-mb X   allowed RSS growth from the reference point to the end, per side
                      (default: 5). Reference: the 60 s sample, or the 30 s one for runs
                      shorter than 2 minutes.
  --domain N          DDS domain (default: 60 + PID % 40)
  --floor-seconds S   rt_floor before and after the run, S seconds each (default: 30; 0: none)
  --help              this text

Exit status: 0 when both sides ran and neither grew more than X MB; 1 when a side failed or
memory grew; 2 on bad usage; 130 (143) when interrupted by SIGINT (SIGTERM): both sides are
stopped first (SIGTERM, then SIGKILL after 15 s) and their files are kept.
EOF
}

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=build
out=out/soak
minutes=10
max_growth_mb=5
domain=$(( 60 + $$ % 40 ))
floor_s=30

while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=${2:?--build needs a directory}; shift 2 ;;
    --out) out=${2:?--out needs a directory}; shift 2 ;;
    --minutes) minutes=${2:?--minutes needs a number}; shift 2 ;;
    --max-growth-mb) max_growth_mb=${2:?--max-growth-mb needs a number}; shift 2 ;;
    --domain) domain=${2:?--domain needs a number}; shift 2 ;;
    --floor-seconds) floor_s=${2:?--floor-seconds needs a number}; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "soak.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
isnum() { awk -v v="$1" 'BEGIN { exit !(v ~ /^[0-9]+(\.[0-9]+)?$/ && v > 0) }'; }
isnum "$minutes" || { echo "soak.sh: --minutes $minutes: expected a positive number" >&2; exit 2; }
isnum "$max_growth_mb" || { echo "soak.sh: --max-growth-mb $max_growth_mb: expected a positive number" >&2; exit 2; }
[[ "$domain" =~ ^[0-9]+$ ]] && [ "$domain" -le 232 ] || { echo "soak.sh: --domain $domain: expected 0..232" >&2; exit 2; }
[[ "$floor_s" =~ ^[0-9]+$ ]] || { echo "soak.sh: --floor-seconds $floor_s: expected whole seconds" >&2; exit 2; }

build=$(cd "$build" 2>/dev/null && pwd) || { echo "soak.sh: --build: no such directory" >&2; exit 2; }
master_bin="$build/master/teleop-master"
slave_bin="$build/slave/teleop-slave"
report_bin="$build/common/tools/teleop-report"
floor_bin="$build/tests/bench/rt_floor"
base="$repo/deploy/scenarios/case1_free_motion.pbtxt"
for f in "$master_bin" "$slave_bin" "$report_bin" "$floor_bin" "$base"; do
  [ -e "$f" ] || { echo "soak.sh: missing $f (build first: make build)" >&2; exit 2; }
done

source "$repo/deploy/lib/pair.sh"  # pair_start, pair_wait; INT/TERM stop both sides and exit
source "$here/json.sh"              # json_fields (as run.sh)

mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -rf "$out/run" "$out/report" "$out"/floor-*.json  # before anything runs
mkdir -p "$out/run"
duration=$(awk -v m="$minutes" 'BEGIN { printf "%g", m * 60 }')

# Case 1 with the paper's jitter (as in the file) plus 5 % Bernoulli loss, packet channel.
cat > "$out/soak-network.pbtxt" <<'NET'
# tests/stress/soak.sh: Case 1's paper jitter with 5 % Bernoulli loss both ways (--network).
network {
  forward  { paper_jitter { base_s: 0.4 amplitude_s: 0.3 omega_rad_s: 2 } seed: 1 loss { bernoulli: 0.05 } }
  backward { paper_jitter { base_s: 0.3 amplitude_s: 0.2 omega_rad_s: 3 } seed: 2 loss { bernoulli: 0.05 } }
  channel: PACKET
}
NET

floor() {  # before|after
  [ "$floor_s" -gt 0 ] || return 0
  echo "soak: machine floor $1 the run: rt_floor, 2 loops, $floor_s s" >&2
  "$floor_bin" --seconds "$floor_s" --loops 2 > "$out/floor-$1.json" || echo "soak: rt_floor failed" >&2
}

rss_kb() { awk '/^VmRSS:/ { print $2; found = 1 } END { if (!found) print "" }' "/proc/$1/status" 2>/dev/null || true; }

floor before
common=(--scenario "$base" --network "$out/soak-network.pbtxt" --domain "$domain"
        --peer 127.0.0.1 --interface 127.0.0.1 --duration "$duration" --quiet --wait-timeout 30)
echo "soak: $minutes min ($duration s) on 127.0.0.1, DDS domain $domain, into $out" >&2
pair_start slave "$out/run/slave.log" "$slave_bin" "${common[@]}" --out "$out/run/slave"
pair_start master "$out/run/master.log" "$master_bin" "${common[@]}" --out "$out/run/master"

# Sample every 10 s while either runs; stop both (SIGTERM, they write complete files) when the
# run overstays by 90 s (wait-timeout 30 s plus the start handshake and the final flush).
echo "t_s,master_rss_kb,slave_rss_kb" > "$out/rss.csv"
t0=$(date +%s)
limit=$(awk -v d="$duration" 'BEGIN { printf "%d", d + 90 }')
next_sample=0
sample_rss() {  # pair_wait's tick, about once a second
  local now m s
  now=$(( $(date +%s) - t0 ))
  [ "$now" -ge "$next_sample" ] || return 0
  m=$(rss_kb "${PAIR_PID[master]}"); s=$(rss_kb "${PAIR_PID[slave]}")
  echo "$now,${m:-},${s:-}" >> "$out/rss.csv"
  if [ $((next_sample % 60)) -eq 0 ]; then
    echo "soak: t=${now} s RSS master ${m:-gone} kB, slave ${s:-gone} kB" >&2
  fi
  next_sample=$((next_sample + 10))
}
sample_rss
pair_wait --timeout "$limit" --tick sample_rss || true  # a failing side stops the other
killed=$PAIR_TIMED_OUT
rm_=${PAIR_RC[master]} rs_=${PAIR_RC[slave]}
wall=$(( $(date +%s) - t0 ))
echo "soak: master exit $rm_, slave exit $rs_, $wall s" >&2
floor after

rr=0
if [ "$rm_" = 0 ] && [ "$rs_" = 0 ]; then
  "$report_bin" "$out/run" --out "$out/report" --label soak \
    --title "soak: Case 1, paper jitter, 5 % loss, $minutes min" > "$out/report.log" 2>&1 || rr=$?
fi

# RSS: after the warm-up (first sample at >= 30 s), the reference (>= 60 s, or the warm-up
# sample for runs shorter than 2 min) and the last sample with both values.
ref_t=60
awk -v d="$duration" 'BEGIN { exit !(d < 120) }' && ref_t=30
read -r w_t w_m w_s r_t r_m r_s e_t e_m e_s < <(awk -F, -v ref="$ref_t" '
  NR > 1 && $2 != "" && $3 != "" {
    if (!w && $1 >= 30) { w = 1; wt = $1; wm = $2; ws = $3 }
    if (!r && $1 >= ref) { r = 1; rt = $1; rm = $2; rs = $3 }
    et = $1; em = $2; es = $3
  }
  END { if (!w || !r) { print "n/a n/a n/a n/a n/a n/a n/a n/a n/a"; exit }
        print wt, wm, ws, rt, rm, rs, et, em, es }' "$out/rss.csv")

verdict=ok
problems=()
[ "$rm_" = 0 ] || problems+=("teleop-master exited $rm_ (see $out/run/master.log)")
[ "$rs_" = 0 ] || problems+=("teleop-slave exited $rs_ (see $out/run/slave.log)")
[ "$killed" = 0 ] || problems+=("the run overstayed and was stopped")
growth() {  # from to -> kB, or n/a
  awk -v a="$1" -v b="$2" 'BEGIN { if (a ~ /^[0-9]+$/ && b ~ /^[0-9]+$/) print b - a; else print "n/a" }'
}
g_m=$(growth "$r_m" "$e_m"); g_s=$(growth "$r_s" "$e_s")
# The growth rate from the reference on (least squares over the samples), kB per minute: a leak
# shows as a steady slope even when the run is too short for the threshold to trip.
slope() {  # column (2 master, 3 slave)
  awk -F, -v c="$1" -v ref="$ref_t" '
    NR > 1 && $1 >= ref && $c != "" { n++; sx += $1; sy += $c; sxx += $1 * $1; sxy += $1 * $c }
    END { d = n * sxx - sx * sx
          if (n < 3 || d == 0) print "n/a"; else printf "%.0f", 60 * (n * sxy - sx * sy) / d }' "$out/rss.csv"
}
k_m=$(slope 2); k_s=$(slope 3)
for side in master slave; do
  g=$g_m; [ "$side" = slave ] && g=$g_s
  if [ "$g" = n/a ]; then
    problems+=("$side: not enough RSS samples (the run ended before $ref_t s)")
  elif awk -v g="$g" -v x="$max_growth_mb" 'BEGIN { exit !(g > x * 1024) }'; then
    problems+=("$side: RSS grew by $g kB from $ref_t s to the end (allowed $max_growth_mb MB)")
  fi
done
[ ${#problems[@]} -eq 0 ] || verdict=FAILED

side_row() {  # side
  local sj="$out/run/$1/side.json"
  if [ -s "$sj" ]; then
    json_fields "$sj" steps deadline_misses deadline_miss_ratio resident_kb.start resident_kb.end \
      resident_kb.max loss_in samples_received shim.datagrams cpu_user_s cpu_system_s
  else
    echo "n/a n/a n/a n/a n/a n/a n/a n/a n/a n/a n/a" | tr ' ' '\t'
  fi
}
IFS=$'\t' read -r -a sm < <(side_row master)
IFS=$'\t' read -r -a ss < <(side_row slave)
mf="$out/report/soak/metrics.json"
met=(n/a n/a n/a n/a)
[ -s "$mf" ] && IFS=$'\t' read -r -a met < <(json_fields "$mf" bounded rms_error_late_rad max_error_late_rad torque_tv_rate_nm_per_s)
mb() { awk -v k="$1" 'BEGIN { if (k ~ /^-?[0-9]+$/) printf "%.1f", k / 1024; else print k }'; }

# The floor: misses and periods before and after, pooled; each side's miss ratio over it.
floor_of() {  # before|after -> "misses periods p99_us"
  local f="$out/floor-$1.json"
  if [ -s "$f" ]; then json_fields "$f" misses periods lateness_us.p99 | tr '\t' ' '; else echo "n/a n/a n/a"; fi
}
read -r fb_m fb_p fb_99 < <(floor_of before)
read -r fa_m fa_p fa_99 < <(floor_of after)
floor_pct() {  # misses periods
  awk -v m="$1" -v p="$2" 'BEGIN { if (m ~ /^[0-9]+$/ && p > 0) printf "%.4f %%", 100 * m / p; else print "n/a" }'
}
floor_ratio=$(awk -v a="$fb_m" -v b="$fa_m" -v p="$fb_p" -v q="$fa_p" '
  BEGIN { if (a ~ /^[0-9]+$/ && b ~ /^[0-9]+$/ && p + q > 0) printf "%.6g", (a + b) / (p + q); else print "n/a" }')
over_floor() {  # side miss ratio -> "x R" or n/a
  awk -v r="$1" -v f="$floor_ratio" 'BEGIN { if (r ~ /^[0-9.eE+-]+$/ && f ~ /^[0-9.eE+-]+$/ && f > 0) printf "%.2f", r / f; else print "n/a" }'
}
pct() { awk -v a="$1" -v g="$2" 'BEGIN { if (a ~ /^[0-9]+$/ && g ~ /^-?[0-9]+$/ && a > 0) printf "%+.2f %%", 100 * g / a; else print "n/a" }'; }

{
  echo "# Soak: $minutes min networked, Case 1, the paper's jitter, 5 % loss"
  echo
  echo "Command: \`bash tests/stress/soak.sh --minutes $minutes\` ($(date -u +%Y-%m-%d), $(git -C "$repo" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$repo" diff --quiet 2>/dev/null || echo "+dirty"));"
  echo "teleop-slave + teleop-master on 127.0.0.1, DDS domain $domain, $duration s each, wall $wall s."
  echo "Verdict: **$verdict** (allowed RSS growth from $ref_t s to the end: $max_growth_mb MB per side)."
  for p in "${problems[@]}"; do echo "- $p"; done
  echo
  echo "| side | RSS after warm-up (${w_t} s) [MB] | RSS at ${r_t} s [MB] | RSS at end (${e_t} s) [MB] | growth from ${r_t} s [MB] | growth [%] | growth rate [kB/min] | side.json resident start / end / max [MB] | steps | deadline misses | miss ratio | loss in | CPU user + sys [s] |"
  echo "|---|---|---|---|---|---|---|---|---|---|---|---|---|"
  echo "| master | $(mb "$w_m") | $(mb "$r_m") | $(mb "$e_m") | $(mb "$g_m") | $(pct "$r_m" "$g_m") | $k_m | $(mb "${sm[3]}") / $(mb "${sm[4]}") / $(mb "${sm[5]}") | ${sm[0]} | ${sm[1]} | ${sm[2]} | ${sm[6]} | ${sm[9]} + ${sm[10]} |"
  echo "| slave | $(mb "$w_s") | $(mb "$r_s") | $(mb "$e_s") | $(mb "$g_s") | $(pct "$r_s" "$g_s") | $k_s | $(mb "${ss[3]}") / $(mb "${ss[4]}") / $(mb "${ss[5]}") | ${ss[0]} | ${ss[1]} | ${ss[2]} | ${ss[6]} | ${ss[9]} + ${ss[10]} |"
  echo
  echo "Deadline misses (a period woken more than 1 ms late) against the machine's floor, rt_floor's two"
  echo "bare 1 kHz SCHED_FIFO loops for $floor_s s just before and just after the run: floor before"
  echo "$(floor_pct "$fb_m" "$fb_p") ($fb_m of $fb_p periods, lateness p99 $fb_99 us), after $(floor_pct "$fa_m" "$fa_p") ($fa_m of $fa_p, p99 $fa_99 us),"
  echo "pooled $(awk -v r="$floor_ratio" 'BEGIN { if (r ~ /^[0-9.eE+-]+$/) printf "%.4f %%", 100 * r; else print "n/a" }'); master ${sm[2]} = $(over_floor "${sm[2]}") x the floor, slave ${ss[2]} = $(over_floor "${ss[2]}") x the floor."
  echo
  echo "RSS is VmRSS from /proc/PID/status every 10 s (mlockall counts every mapped page as resident);"
  echo "side.json's resident_kb is each process's own reading (start: before the run, end: after it)."
  echo
  echo "Closed loop (teleop-report of the merged run): bounded ${met[0]}, late RMS error ${met[1]} rad,"
  echo "late max error ${met[2]} rad, torque TV rate ${met[3]} N m/s$([ "$rr" = 0 ] || echo " (teleop-report exit $rr, see $out/report.log)")."
  echo
  echo "RSS samples (every 10 s): \`$out/rss.csv\`; the sides' files: \`$out/run/master\`, \`$out/run/slave\`."
} > "$out/soak.md"

cat "$out/soak.md" >&2
[ "$verdict" = ok ] || exit 1
exit 0
