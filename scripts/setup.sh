#!/usr/bin/env bash
# Installs whatever is missing (Debian packages, npm packages) and builds QuadLab in build/.
# Idempotent and quick when everything is already there.
#   scripts/setup.sh            runtime + build dependencies
#   scripts/setup.sh --test     also the test dependencies (Chromium, playwright-core, clang)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

WITH_TEST=0
[[ "${1:-}" == "--test" ]] && WITH_TEST=1

PKGS=(cmake make g++ pkg-config libeigen3-dev nlohmann-json3-dev libcpp-httplib-dev
      libgtest-dev libbenchmark-dev libsqlite3-dev libcli11-dev)
if [[ $WITH_TEST == 1 ]]; then
  PKGS+=(chromium clang libclang-rt-14-dev python3)
fi
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || PKGS+=(nodejs npm)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# npm packages from the committed lock files; reinstalled only when the lock file changed.
npm_install() {
  local dir="$1"
  [[ -f "$dir/package-lock.json" ]] || return 0
  if [[ ! -f "$dir/node_modules/.package-lock.json" ||
        "$dir/package-lock.json" -nt "$dir/node_modules/.package-lock.json" ]]; then
    echo "setup: npm ci in $dir"
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
  fi
}
npm_install web
[[ $WITH_TEST == 1 ]] && npm_install tests/browser

# The dashboard binary only: scripts/test.sh builds the tests and benchmarks it runs.
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j2 --target quadlab
