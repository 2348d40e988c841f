#!/usr/bin/env bash
# Regenerates the paper's figures 3-10 (docs/figures/fig*.png) and the claim measurements
# (docs/figures/claims.md) from real runs of build/quadlab: paper-4.1 and paper-4.2, PID/ADRC
# and SMC side by side under the very same disturbance realisation (seed 1).
# Needs Debian's python3-matplotlib (installed here if missing).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
"$ROOT/scripts/setup.sh"
if ! /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  SUDO=""; [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq python3-matplotlib
fi
OUT=build/paper
mkdir -p "$OUT"
for s in paper-4.1 paper-4.2; do
  build/quadlab run --scenario "$s" --controllers pid-adrc,smc --duration 20 --seed 1 \
                    --format csv --out "$OUT/$s.csv" > "$OUT/$s.metrics.txt"
done
/usr/bin/python3 scripts/paper_figures.py --dir "$OUT" --out docs/figures
echo "figures in docs/figures/"
