#!/usr/bin/env bash
# The doc test (docs/design.md#tests): every ```sh block of README.md, docs/*.md and
# docs/controllers/*.md is run as printed, so a
# recipe that does not work as printed fails `make test`.
#
#   tests/docs/doc_test.sh SRC BUILD WORK [--list] [--only FILE[:LINE]]...
#
# A block runs in SRC (the commands say build/, deploy/, out/), with bash -e -o pipefail, in a
# process group of its own that is killed when the block ends; the blocks of one file run in
# order, so a later block may use what an earlier one made (out/pki, ...). A comment on the line
# just before a block's opening fence changes what happens to it:
#
#   <!-- doc-test: skip REASON -->        not run; the reason is printed (only `make test`, which
#                                         is what runs this test, should need it)
#   <!-- doc-test: needs docker -->       run where a Docker engine can be had (deploy/docker/
#                                         engine.sh); otherwise skipped with its reason. An engine
#                                         this test started is stopped at its end.
#   <!-- doc-test: needs root -->         a recipe that says "as root": run as printed when this
#                                         test runs as root, otherwise skipped with its reason
#   <!-- doc-test: hosts -->              a two-host recipe: the lines after `# host B` run in one
#                                         network namespace (10.0.0.2), those after `# host A` in
#                                         another (10.0.0.1), both at once; a section whose header
#                                         says `afterwards` waits for the others. Each host's
#                                         working directory is HOME/teleop (build/ and deploy/
#                                         linked to this checkout, out/ its own). Root only.
#   <!-- doc-test: file PATH -->          (any fence) the block must be PATH's text, exactly
#   <!-- doc-test: serve HOST:PORT -->    a server: it must answer an HTTP GET / at HOST:PORT
#                                         with 200 within 30 s; then it is stopped (SIGTERM)
#
# One stand-in, on PATH for the blocks only: `scp`, which copies HOST:PATH from that host's home
# directory here (the "hosts" are directories of one machine; no ssh server runs). There is no
# `sudo` stand-in: a recipe that needs root says "as root" and runs as printed, so a block that
# calls sudo fails here as it fails for a root user on Debian 12, where sudo is not installed.
#
# Exit: 0 when every block that ran passed, 1 otherwise, 2 on bad usage, 77 when the recipes
# cannot be run as printed here (BUILD is not SRC/build).
set -euo pipefail
me=doc_test
usage() { echo "usage: $0 SRC BUILD WORK [--list] [--only FILE[:LINE]]..." >&2; }
if [ $# -lt 3 ]; then usage; exit 2; fi
src=$(cd "$1" && pwd)
build=$(cd "$2" && pwd)
work=$3
shift 3
list=0
only=()
while [ $# -gt 0 ]; do
  case $1 in
    --list) list=1; shift ;;
    --only) only+=("${2:?--only FILE[:LINE]}"); shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) usage; exit 2 ;;
  esac
done
block_timeout=${DOC_TEST_BLOCK_TIMEOUT:-600}

if [ "$build" != "$src/build" ]; then
  echo "$me: skipped: the recipes say build/; they run as printed only when the build directory" \
       "is SRC/build (here $build)"
  exit 77
fi
rm -rf "$work"
mkdir -p "$work/blocks" "$work/logs" "$work/shims"
work=$(cd "$work" && pwd)

# 1. The blocks: NNN.sh (the text), NNN.meta (file, line of the fence, annotation).
cd "$src"
docs=(README.md)
for f in docs/*.md docs/controllers/*.md; do [ -e "$f" ] && docs+=("$f"); done
awk -v dir="$work/blocks" '
  FNR == 1 { prev = ""; inblock = 0 }
  !inblock && /^```/ {
    lang = substr($0, 4); sub(/[ \t].*/, "", lang)
    note = ""
    if (match(prev, /^<!-- doc-test: .* -->$/)) { note = substr(prev, 16, length(prev) - 19) }
    if (lang == "sh" || note ~ /^file /) {
      n++; name = sprintf("%s/%03d", dir, n); body = name ".sh"
      printf "%s\t%d\t%s\t%s\n", FILENAME, FNR, (lang == "" ? "-" : lang), note > (name ".meta")
      close(name ".meta"); printf "" > body; inblock = 1
    } else { inblock = 2 }
    prev = $0; next
  }
  inblock && /^```/ { if (inblock == 1) close(body); inblock = 0; prev = $0; next }
  inblock == 1 { print > body }
  { prev = $0 }
' "${docs[@]}"

selected() {  # FILE LINE
  [ ${#only[@]} -eq 0 ] && return 0
  local o
  for o in "${only[@]}"; do
    if [ "$o" = "$1" ] || [ "$o" = "$1:$2" ]; then return 0; fi
  done
  return 1
}

# 2. The stand-in.
cat >"$work/shims/scp" <<EOF
#!/usr/bin/env bash
# doc_test's scp: HOST:PATH is PATH under $work/hosts/HOST's home (host A or host B).
args=()
for a in "\$@"; do
  case \$a in
    hostA:*|hostB:*) h=\${a%%:*}; args+=("$work/hosts/\${h#host}/\${a#*:}") ;;
    -r) args+=(-r) ;;
    -*) ;;
    *) args+=("\$a") ;;
  esac
done
exec cp "\${args[@]}"
EOF
chmod +x "$work/shims/scp"

# The two hosts' homes, for scp and the two-host blocks.
for h in A B; do
  mkdir -p "$work/hosts/$h/teleop/out"
  ln -s "$build" "$work/hosts/$h/teleop/build"
  ln -s "$src/deploy" "$work/hosts/$h/teleop/deploy"
done

# 3. What the annotations need: an engine, two namespaces.
engine_state=unknown  # unknown, ok, or the reason it cannot be had
engine_started=
need_engine() {
  if [ "$engine_state" = unknown ]; then
    local state rc=0 log=$work/logs/engine.log
    state=$(mktemp)
    bash "$src/deploy/docker/engine.sh" --state "$state" >"$log" 2>&1 || rc=$?
    engine_started=$(sed -n 's/^started_pid=//p' "$state")
    rm -f "$state"
    case $rc in
      0) engine_state=ok ;;
      77) engine_state="no Docker engine can be had here: $(tail -n 1 "$log")" ;;
      *) engine_state="deploy/docker/engine.sh exited $rc: $(tail -n 1 "$log")" ;;
    esac
  fi
  [ "$engine_state" = ok ]
}
ns_state=unknown
ns_a=dtA-$$
ns_b=dtB-$$
source "$src/deploy/lib/netns.sh"
need_hosts() {
  if [ "$ns_state" = unknown ]; then
    if [ "$(id -u)" -ne 0 ]; then
      ns_state="network namespaces need root (uid $(id -u))"
    elif (netns_pair_up "$ns_a" "vdA-$$" 10.0.0.1 "$ns_b" "vdB-$$" 10.0.0.2) \
           >"$work/logs/netns.log" 2>&1; then
      NETNS_MADE=("$ns_a" "$ns_b")
      ns_state=ok
    else
      NETNS_MADE=("$ns_a" "$ns_b")
      ns_state="the namespaces could not be made: $(tail -n 1 "$work/logs/netns.log")"
    fi
  fi
  [ "$ns_state" = ok ]
}
cleanup() {
  local rc=$?
  if [ ${#NETNS_MADE[@]} -gt 0 ]; then netns_remove "${NETNS_MADE[@]}" 2>/dev/null || true; fi
  if [ -n "$engine_started" ]; then
    echo "$me: stopping the dockerd this test started (pid $engine_started)"
    kill -TERM "$engine_started" 2>/dev/null || true
    for _ in $(seq 60); do kill -0 "$engine_started" 2>/dev/null || break; sleep 0.5; done
  fi
  exit "$rc"
}
trap cleanup EXIT

# run_script SCRIPT LOG DIR [NETNS HOME]: the script with bash -e -o pipefail in DIR, in a
# process group of its own that is killed when it ends, bounded by block_timeout.
run_script() {
  local script=$1 log=$2 dir=$3 ns=${4:-} home=${5:-$HOME} pre=()
  if [ -n "$ns" ]; then pre=(ip netns exec "$ns"); fi
  # shellcheck disable=SC2016  # the inner script's own variables
  "${pre[@]}" env HOME="$home" PATH="$work/shims:$PATH" setsid bash -c '
    cd "$1" || exit 1
    rc=0
    timeout -k 10 "$3" bash -e -o pipefail "$2" || rc=$?
    trap "" TERM
    kill -TERM 0 2>/dev/null   # what the block left running in its process group
    exit $rc' _ "$dir" "$script" "$block_timeout" >"$log" 2>&1 </dev/null
}

# A server block: run in the background until HOST:PORT answers GET / with 200 (bounded), then
# stopped with the block's process group.
run_serve() {  # BLOCK LOG HOST:PORT
  local blk=$1 log=$2 host=${3%:*} port=${3##*:} pid status='' _
  run_script "$blk" "$log" "$src" &
  pid=$!
  for _ in $(seq 60); do
    if status=$( (exec 3<>"/dev/tcp/$host/$port" &&
                  printf 'GET / HTTP/1.0\r\nHost: %s\r\n\r\n' "$host" >&3 &&
                  head -n 1 <&3) 2>/dev/null) && [ -n "$status" ]; then
      break
    fi
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.5
  done
  echo "doc_test: GET http://$host:$port/: ${status:-no answer}" >>"$log.serve"
  pkill -TERM -f -- "$blk" 2>/dev/null || true
  # The block's process group: its wrapper is the setsid bash whose arguments name the block.
  local pg
  for pg in $(pgrep -f -- "$blk" 2>/dev/null); do kill -TERM -- "-$pg" 2>/dev/null || true; done
  wait "$pid" 2>/dev/null || true
  cat "$log.serve" >>"$log"
  case $status in *" 200"*) return 0 ;; *) return 1 ;; esac
}

# A two-host block: its sections (`# host A`, `# host B`) as scripts; those before an
# `afterwards` header run at once, each in its namespace.
run_hosts() {  # BLOCK LOG
  local blk=$1 log=$2 i=0 n h pids=() rc=0 p
  : >"$log"
  awk -v base="${blk%.sh}" '
    /^#+ *host [AB]/ { n++; h = $0; sub(/^#+ *host /, "", h); host = substr(h, 1, 1)
                       after = ($0 ~ /afterwards/) ? 1 : 0
                       f = sprintf("%s.part%d", base, n); print host, after, f; printf "" > f; next }
    n { print >> f }
  ' "$blk" >"${blk%.sh}.parts"
  if [ ! -s "${blk%.sh}.parts" ]; then echo "no '# host A' / '# host B' sections" >>"$log"; return 1; fi
  while read -r h after part; do
    i=$((i + 1))
    if [ "$after" = 1 ]; then
      for p in "${pids[@]}"; do wait "$p" || rc=1; done
      pids=()
    fi
    if [ "$h" = A ]; then n=$ns_a; else n=$ns_b; fi
    run_script "$part" "$log.$i" "$work/hosts/$h/teleop" "$n" "$work/hosts/$h" &
    pids+=($!)
    if [ "$after" = 1 ]; then wait "${pids[-1]}" || rc=1; pids=(); fi
  done <"${blk%.sh}.parts"
  for p in "${pids[@]}"; do wait "$p" || rc=1; done
  for p in "$log".*; do { echo "--- ${p##*.}: host section"; cat "$p"; } >>"$log"; done
  return $rc
}

# 4. Run them.
passed=0
failed=0
skipped=0
failures=()
for meta in "$work"/blocks/*.meta; do
  IFS=$'\t' read -r file line _ note <"$meta" || true
  blk=${meta%.meta}.sh
  selected "$file" "$line" || continue
  first=$(grep -m1 -v '^[[:space:]]*\(#.*\)\?$' "$blk" || true)
  what="$file:$line (${first:0:60})"
  mode=${note%% *}
  if [ $list -eq 1 ]; then echo "$what [${note:-run}]"; continue; fi
  log=$work/logs/$(basename "${blk%.sh}").log
  t0=$(date +%s)
  rc=0
  case $mode in
    skip)
      echo "$me: skip $what: ${note#skip }"
      skipped=$((skipped + 1)); continue ;;
    file)
      path=${note#file }
      if cmp -s "$blk" "$src/$path"; then
        echo "$me: ok   $what: the text of $path"
        passed=$((passed + 1))
      else
        echo "$me: FAILED $what: the block is not the text of $path:"
        diff "$blk" "$src/$path" | head -n 20 || true
        failed=$((failed + 1)); failures+=("$what")
      fi
      continue ;;
    needs)
      case ${note#needs } in
        docker)
          if ! need_engine; then
            echo "$me: skip $what: $engine_state"
            skipped=$((skipped + 1)); continue
          fi ;;
        root)
          if [ "$(id -u)" -ne 0 ]; then
            echo "$me: skip $what: the recipe is run as root (this test runs as uid $(id -u))"
            skipped=$((skipped + 1)); continue
          fi ;;
        *)
          echo "$me: FAILED $what: unknown annotation 'doc-test: $note' (needs docker or root)"
          failed=$((failed + 1)); failures+=("$what"); continue ;;
      esac
      run_script "$blk" "$log" "$src" || rc=$? ;;
    serve)
      run_serve "$blk" "$log" "${note#serve }" || rc=$? ;;
    hosts)
      if ! need_hosts; then
        echo "$me: skip $what: $ns_state"
        skipped=$((skipped + 1)); continue
      fi
      run_hosts "$blk" "$log" || rc=$? ;;
    '')
      run_script "$blk" "$log" "$src" || rc=$? ;;
    *)
      echo "$me: FAILED $what: unknown annotation 'doc-test: $note'"
      failed=$((failed + 1)); failures+=("$what"); continue ;;
  esac
  secs=$(( $(date +%s) - t0 ))
  if [ $rc -eq 0 ]; then
    echo "$me: ok   $what (${secs} s)"
    passed=$((passed + 1))
  else
    echo "$me: FAILED $what: exit $rc after ${secs} s; the block:"
    sed 's/^/    /' "$blk"
    echo "  the end of its output ($log):"
    tail -n 25 "$log" | sed 's/^/    /'
    failed=$((failed + 1)); failures+=("$what")
  fi
done
[ $list -eq 1 ] && exit 0
echo "$me: $passed passed, $failed failed, $skipped skipped (README.md, docs/*.md and docs/controllers/*.md; logs in $work/logs)"
if [ $failed -gt 0 ]; then
  printf '%s: failed: %s\n' "$me" "${failures[@]}"
  exit 1
fi
