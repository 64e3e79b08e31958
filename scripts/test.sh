#!/usr/bin/env bash
# The whole test suite, set-up included: installs dependencies, builds in
# release mode (the tests map real data), runs every crate's tests, then the
# training package's tests (Debian's PyTorch, onnxruntime from the venv).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
cargo test --release --workspace "$@"
.venv/bin/python -m pytest -q training
