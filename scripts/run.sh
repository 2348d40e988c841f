#!/usr/bin/env bash
# Installs what is missing, builds, and starts the dashboard server (Ctrl-C stops it).
# Extra arguments go to `quadlab serve`, e.g. scripts/run.sh --port 9090.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh"
exec "$ROOT/build/quadlab" serve --web-root "$ROOT/web" "$@"
