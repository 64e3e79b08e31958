#!/usr/bin/env bash
# The whole test suite, set-up included: installs dependencies, builds in
# release mode (the tests map real data), runs every crate's tests.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --release --workspace "$@"
