#!/usr/bin/env bash
# Installs mocarc's build and test dependencies from Debian 12 packages. Safe to run twice.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libsqlite3-dev libeigen3-dev libzstd-dev libxxhash-dev libcli11-dev libgtest-dev
  nlohmann-json3-dev libboost-dev libssl-dev zlib1g-dev libbrotli-dev
  python3-numpy wrk
  clang-14 libclang-rt-14-dev  # the fuzz targets (scripts/fuzz.sh): libFuzzer, ASan, UBSan
  postgresql-15 libpq-dev  # the PostgreSQL backend, and the tests' cluster (scripts/pg_cluster.sh)
  # the browser test (tests/web): Debian's chromium, driven by chromedriver from Debian's python
  chromium chromium-driver python3-selenium
)
# The machine image ships Node 20 with its npm (Debian's npm conflicts with it); Debian's only
# where there is none.
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo_cmd=""
  [ "$(id -u)" -ne 0 ] && sudo_cmd="sudo"
  $sudo_cmd apt-get update -q
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -q "${missing[@]}"
fi

# The web page's packages (three, esbuild), pinned by web/package-lock.json; CMake bundles the
# page with this esbuild. Reinstalled only when the lock file changed.
web="$(dirname "$0")/../web"
if [ ! -f "$web/node_modules/.package-lock.json" ] ||
   [ "$web/package-lock.json" -nt "$web/node_modules/.package-lock.json" ]; then
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
fi
