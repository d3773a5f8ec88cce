# Sourced by the tests/npm scripts: installs the npm packages $packages (pinned versions; default
# npm's @mcap/core, @mcap/nodejs and protobufjs) once into $prefix (default $build/npm-tools),
# reused while they stay the same; exits 77 (skip) without node/npm or a reachable registry.
# Expects $build; messages begin with $me (default mcap_npm).
me=${me:-mcap_npm}
if [ -z "${packages+set}" ]; then packages=(@mcap/core@2.2.2 @mcap/nodejs@1.0.2 protobufjs@8.8.1); fi
prefix=${prefix:-$build/npm-tools}
for tool in node npm; do
  if ! command -v $tool >/dev/null 2>&1; then
    echo "$me: skipped: $tool is not installed (deploy/bootstrap.sh --for test)"
    exit 77
  fi
done

mkdir -p "$prefix"
stamp="$prefix/installed-$(echo "${packages[*]}" | tr ' /@' '+__')"
exec 9>"$prefix/.lock"
flock 9  # one install at a time
if [ ! -f "$stamp" ]; then
  echo "$me: npm install ${packages[*]} into $prefix"
  if ! npm install --prefer-offline --no-save --no-audit --no-fund --prefix "$prefix" "${packages[@]}" \
      >"$prefix/install.log" 2>&1; then
    tail -5 "$prefix/install.log"
    if ! timeout 30 npm ping >/dev/null 2>&1; then
      echo "$me: skipped: npm cannot reach its registry ($(npm config get registry))"
      exit 77
    fi
    echo "$me: npm install failed although the registry answers (see $prefix/install.log)"
    exit 1
  fi
  rm -f "$prefix"/installed-*
  touch "$stamp"
fi
flock -u 9
