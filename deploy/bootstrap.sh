#!/usr/bin/env bash
# Installs, idempotently, every Debian package the project needs (DESIGN.md section 3).
# Nothing is downloaded at configure or build time; this script is the only set-up step.
#
#   deploy/bootstrap.sh                 everything below (a developer's or CI's machine)
#   deploy/bootstrap.sh --only build    the build only: what the image's build stage needs to
#                                       build the sides and the tools without the tests
#                                       (deploy/docker/Dockerfile)
set -euo pipefail

# The build of teleop-master, teleop-slave and the tools.
build=(
  build-essential cmake pkg-config
  libeigen3-dev
  libboost-dev libboost-math-dev libboost-system-dev libasio-dev
  libprotobuf-dev protobuf-compiler
  libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless
  libspdlog-dev libfmt-dev libcli11-dev
)
# The tests, the benchmarks, the reports and the system tests' hosts.
tests=(
  libgtest-dev libgmock-dev libbenchmark-dev
  gnuplot-nox
  jq
  iproute2
  chromium  # headless, for the monitor's page test (tests/system/monitor_test.sh browser)
)
# The docker-compose demo (docs/compose.md): an engine, compose, and debootstrap for the base
# image where no registry is reachable (deploy/docker/engine.sh starts the engine). A machine that
# has an engine or compose already (Docker's own packages, say) keeps them: Debian's docker.io
# would conflict with them.
compose=(debootstrap)
command -v dockerd >/dev/null 2>&1 || compose+=(docker.io)
if ! command -v docker-compose >/dev/null 2>&1 && ! docker compose version >/dev/null 2>&1; then
  compose+=(docker-compose)
fi

case "${1:-}" in
  '') packages=("${build[@]}" "${tests[@]}" "${compose[@]}") ;;
  --only)
    case "${2:-}" in
      build) packages=("${build[@]}") ;;
      *) echo "bootstrap: --only build (got '${2:-}')" >&2; exit 2 ;;
    esac ;;
  *) echo "usage: $0 [--only build]" >&2; exit 2 ;;
esac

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
