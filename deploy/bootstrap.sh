#!/usr/bin/env bash
# Installs, idempotently, the Debian packages one target needs (docs/design.md#deployment).
# Nothing is downloaded at configure or build time; this script is the only set-up step, and
# each `make` target runs it for itself.
#
#   deploy/bootstrap.sh --for build     the build of the sides and the tools, without the tests
#                                       (make build; also --only build, which the image's build
#                                       stage runs: deploy/docker/Dockerfile)
#   deploy/bootstrap.sh --for demo      the build and what deploy/demo.sh runs (make demo, stress,
#                                       soak): gnuplot for teleop-report's figures
#   deploy/bootstrap.sh --for test      the demo's and what `make test` runs: Google Test and
#                                       Benchmark, the system tests' tools, and the compose set
#                                       (make test runs the compose tests)
#   deploy/bootstrap.sh --for compose   what deploy/docker/engine.sh needs (make compose-demo)
#   deploy/bootstrap.sh                 all of the above (a developer's or CI's machine)
#   deploy/bootstrap.sh --list TARGET   prints TARGET's packages, one a line, installs nothing
set -euo pipefail

# The build of teleop-master, teleop-slave and the tools.
build=(
  build-essential cmake pkg-config
  libeigen3-dev
  libboost-dev libboost-math-dev libboost-system-dev libasio-dev
  libprotobuf-dev protobuf-compiler
  libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless
  libcli11-dev libsdl2-dev
)
# What deploy/demo.sh runs besides the build: teleop-report draws its figures with gnuplot.
demo=(gnuplot-nox)
# The tests and the benchmarks: the frameworks; jq for tests/stress (awk otherwise); iproute2
# for the two-host tests' network namespaces; openssl for the DDS-Security credentials
# (deploy/security/make-pki.sh); procps for the tests that look for leftover processes;
# headless Chromium for the monitor's page test (tests/system/monitor_test.sh browser).
tests=(
  libgtest-dev libgmock-dev libbenchmark-dev
  jq
  iproute2
  openssl
  procps
  chromium
)
# node and npm for the MCAP test with npm's readers (tests/npm): Debian's packages where the
# machine has no npm of its own (NodeSource's nodejs carries npm and conflicts with Debian's).
command -v npm >/dev/null 2>&1 || tests+=(nodejs npm)
# The docker-compose demo (docs/compose.md): an engine, compose, and debootstrap for the base
# image where no registry is reachable (deploy/docker/engine.sh starts the engine). A machine that
# has an engine or compose already (Docker's own packages, say) keeps them: Debian's docker.io
# would conflict with them.
compose=(debootstrap)
command -v dockerd >/dev/null 2>&1 || compose+=(docker.io)
if ! command -v docker-compose >/dev/null 2>&1 && ! docker compose version >/dev/null 2>&1; then
  compose+=(docker-compose)
fi

usage() { echo "usage: $0 [--for build|demo|test|compose] [--list build|demo|test|compose]" >&2; }
# The packages of one target.
target_packages() {
  case $1 in
    build) packages=("${build[@]}") ;;
    demo) packages=("${build[@]}" "${demo[@]}") ;;
    test) packages=("${build[@]}" "${demo[@]}" "${tests[@]}" "${compose[@]}") ;;
    compose) packages=("${compose[@]}") ;;
    *) echo "bootstrap: no target '$1' (build, demo, test or compose)" >&2; usage; exit 2 ;;
  esac
}

list=0
case "${1:-}" in
  '') packages=("${build[@]}" "${demo[@]}" "${tests[@]}" "${compose[@]}") ;;
  --for|--only) target_packages "${2:-}" ;;
  --list) list=1; target_packages "${2:-}" ;;
  -h|--help) usage; exit 0 ;;
  *) usage; exit 2 ;;
esac

if [ $list -eq 1 ]; then
  printf '%s\n' "${packages[@]}"
  exit 0
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "bootstrap: installing ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "bootstrap: done" >&2
