#!/usr/bin/env bash
# Installs the Debian 12 packages covplan needs to build, test and run, and any packages given
# as arguments (fuzz/run.sh adds clang's). Idempotent: does nothing (and prints nothing) when
# every package is present.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libassimp-dev libexpat1-dev liboctomap-dev libembree-dev librecast-dev libtbb-dev
  libpcl-dev libcli11-dev libspdlog-dev libfmt-dev libpng-dev libssl-dev libsqlite3-dev libcpp-httplib-dev
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc libabsl-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-grpcio python3-protobuf python3-prometheus-client openssl
  "$@"
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
