#!/usr/bin/env bash
# Installs the Debian 12 packages covplan needs to build, test and run, and any packages given
# as arguments (fuzz/run.sh adds clang's), then the npm packages pinned in package-lock.json
# (web-ifc, the IFC reader; three, the viewer) with `npm ci` when the checkout has a package.json. Idempotent: does
# nothing (and prints nothing) when every package is present.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libassimp-dev libexpat1-dev liboctomap-dev libembree-dev librecast-dev libtbb-dev
  libpcl-dev libboost-dev libre2-dev libcli11-dev libspdlog-dev libfmt-dev libpng-dev libssl-dev libsqlite3-dev libpq-dev libcpp-httplib-dev
  libcairo2-dev fonts-dejavu-core libyaml-cpp-dev
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc libabsl-dev
  libgtest-dev libgmock-dev libbenchmark-dev prometheus-cpp-dev nlohmann-json3-dev coinor-libcbc-dev libtinygltf-dev libproj-dev
  # googleapis' google/rpc/*.proto, the API's error details (only the .proto files are used)
  golang-github-gogo-googleapis-dev
  python3-grpcio python3-protobuf python3-prometheus-client openssl curl
  "$@"
)
# Packages only the tests use: Debian's Chromium runs the viewer's test
# (tests/integration/viewer_test.cc); PostgreSQL's server binaries run the job store's
# PostgreSQL tests, which start their own server (tests/support/postgres_server.h; nothing runs
# it as a service). An image that builds without tests leaves them out with
# COVPLAN_DEPS_BROWSER=0.
[ "${COVPLAN_DEPS_BROWSER:-1}" = 0 ] || PACKAGES+=(chromium postgresql-15)

missing=()
# Node.js runs the IFC reader: Debian's nodejs and npm, unless the machine has node and npm
# already (a NodeSource nodejs bundles npm and conflicts with Debian's npm package).
command -v node >/dev/null || missing+=(nodejs)
command -v npm >/dev/null || missing+=(npm)
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
npm_packages() {
  # web-ifc (the IFC reader), three (the viewer), playwright-core (its test, driving Debian's
  # Chromium; it downloads no browser) and gltf-validator (Khronos', checking plan.glb), as
  # pinned in package.json and package-lock.json (npm ci installs exactly the lock); nothing to
  # do when all are there.
  local root
  root=$(cd "$(dirname "$0")/.." && pwd)
  [ -f "$root/package.json" ] || return 0
  local pkg want have stale=""
  for pkg in web-ifc three playwright-core gltf-validator; do
    want=$(sed -n "s/.*\"$pkg\": *\"\\([^\"]*\\)\".*/\\1/p" "$root/package.json" | head -1)
    have=$(sed -n 's/.*"version": *"\([^"]*\)".*/\1/p' "$root/node_modules/$pkg/package.json" \
      2>/dev/null | head -1 || true)
    [ -n "$want" ] && [ "$want" = "$have" ] || stale+=" $pkg $want"
  done
  [ -z "$stale" ] && return 0
  echo "install-deps: npm ci ($stale )"
  (cd "$root" && npm ci --no-audit --no-fund --loglevel=error >/dev/null)
}

if [ ${#missing[@]} -eq 0 ]; then
  npm_packages
  exit 0
fi

echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install-deps: done"
npm_packages
