#!/usr/bin/env bash
# QuadLab's mutation check (docs/testing.md): applies each mutation of scripts/mutants.py to a
# scratch copy of the tree, rebuilds incrementally in build-mutants/, runs the tests that guard
# it, restores. Fails unless every mutation is killed.
#   scripts/mutants.sh            all mutations (about 20 min on 2 cores)
#   scripts/mutants.sh --ci       the CI subset (not in scripts/test.sh: see docs/testing.md)
#   scripts/mutants.sh --list | --check | --only id1,id2
set -euo pipefail
exec python3 "$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/mutants.py" "$@"
