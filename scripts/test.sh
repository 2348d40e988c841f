#!/usr/bin/env bash
# Installs what is missing (including Chromium for the browser tests), builds, and runs every
# test through ctest: core unit tests, server integration tests, browser tests.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" --test
cd "$ROOT"
ctest --test-dir build --output-on-failure --timeout 600
