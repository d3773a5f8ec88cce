#!/usr/bin/env bash
# Installs, idempotently, every Debian package the project needs (DESIGN.md section 3).
# Nothing is downloaded at configure or build time; this script is the only set-up step.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev
  libboost-dev libboost-math-dev libboost-system-dev libasio-dev
  libprotobuf-dev protobuf-compiler
  libfastrtps-dev libfastcdr-dev fastddsgen default-jre-headless
  libgtest-dev libgmock-dev libbenchmark-dev
  libspdlog-dev libfmt-dev libcli11-dev
  gnuplot-nox
  jq
  iproute2 docker-compose
)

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
