#!/usr/bin/env bash
# Runs the seeded mutation tests of every reader ("fuzzing", tests/fuzz.rs of
# mlmap-datasets, octomap-bridge and mlmap) with many more mutants than the
# normal test suite's 300, and prints each reader's summary line.
#   scripts/fuzz.sh [CASES] [SEED]     default: 20000 mutants per reader, seed = the time
# A rerun with the same CASES and SEED makes the same mutants.
set -euo pipefail
cd "$(dirname "$0")/.."
export MLMAP_FUZZ_CASES="${1:-20000}"
export MLMAP_FUZZ_SEED="${2:-$(date +%s)}"
MLMAP_FUZZ_LOG="$(mktemp)"
export MLMAP_FUZZ_LOG
trap 'rm -f "$MLMAP_FUZZ_LOG"' EXIT

echo "fuzzing: $MLMAP_FUZZ_CASES mutants per reader, seed $MLMAP_FUZZ_SEED" >&2
status=0
cargo test --release --no-fail-fast -p mlmap-datasets -p octomap-bridge -p mlmap --test fuzz || status=$?

echo
echo "summary (seed $MLMAP_FUZZ_SEED):"
sort "$MLMAP_FUZZ_LOG"
if [ "$status" -ne 0 ]; then
  cat >&2 <<MSG

A reader failed. Each failing input was saved where the test output says
(target/tmp/fuzz-found/<reader>/<hash>.bin; after an abort, the case that was
running is target/tmp/fuzz-found/<reader>/in-flight.bin). To keep one as a
regression case, fix the reader, then copy the input to
tests/fuzz-cases/<reader>/<short-name>.bin: every run reads the kept cases first.
Rerun these mutants with: scripts/fuzz.sh $MLMAP_FUZZ_CASES $MLMAP_FUZZ_SEED
MSG
fi
exit "$status"
