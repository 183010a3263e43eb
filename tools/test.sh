#!/usr/bin/env bash
# The whole test suite: installs what the tests need, then runs every crate's tests.
# Tests that need the shared corpora (../shared) skip with a note when it is absent.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/deps.sh
cargo test --workspace --release "$@"
# The C library and the Python package, built from the same target/ (skips locally without
# its tools; fails under CI).
tools/test-bindings.sh
