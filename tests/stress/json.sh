# Shared by run.sh and soak.sh (sourced): reading teleop's JSON outputs from bash.

# json_fields FILE KEY... (a.b for one level of nesting): the values, tab-separated; "n/a" when a
# key is missing, "null" when it is null. jq when installed, otherwise awk on teleop's fixed
# layout (one top-level key per line, nested objects on one line). STRESS_NO_JQ=1 forces awk.
json_fields() {
  local file=$1; shift
  if command -v jq >/dev/null 2>&1 && [ -z "${STRESS_NO_JQ:-}" ]; then
    jq -r '[$ARGS.positional[] as $k | ($k | split(".")) as $p
        | if ($p | length) == 1 then (if has($p[0]) then (.[$p[0]] | tostring) else "n/a" end)
          else (if (.[$p[0]] | type) == "object" and (.[$p[0]] | has($p[1]))
                then (.[$p[0]][$p[1]] | tostring) else "n/a" end) end] | @tsv' "$file" --args "$@"
  else
    awk -v keys="$*" '
      { line[NR] = $0 }
      END {
        n = split(keys, K, " ")
        for (i = 1; i <= n; ++i) {
          split(K[i], p, "."); v = "n/a"
          for (r = 1; r <= NR; ++r) {
            s = line[r]
            if (index(s, "  \"" p[1] "\": ") != 1) continue
            s = substr(s, length(p[1]) + 7)
            if (K[i] ~ /\./) {
              k = index(s, "\"" p[2] "\": ")
              if (s !~ /^\{/ || k == 0) break
              s = substr(s, k + length(p[2]) + 4)
            }
            sub(/[,}].*$/, "", s); gsub(/^ +| +$/, "", s)
            v = s; break
          }
          printf "%s%s", v, (i < n ? "\t" : "\n")
        }
      }' "$file"
  fi
}
