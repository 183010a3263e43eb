#!/usr/bin/env bash
# Streaming cost through Python against the Rust engine, per 10 ms hop of one stream, built-in
# model size (256 hidden units): the Rust figure is criterion's "one 10 ms hop (256 hidden)"
# (cargo bench -p mouthpiece-core --bench engine), the Python one tools/bench_python_stream.py
# (LipSync.push of 10 ms numpy blocks of the bundled clip). Run on an otherwise idle machine;
# needs the virtualenv and wheel of tools/test-bindings.sh (run that first).
set -euo pipefail
cd "$(dirname "$0")/.."
target=${CARGO_TARGET_DIR:-target}
venv=$target/bindings-venv
[ -x "$venv/bin/python" ] || { echo "no $venv: run tools/test-bindings.sh first" >&2; exit 1; }
criterion=$(mktemp)
trap 'rm -f "$criterion"' EXIT
cargo bench -p mouthpiece-core --bench engine -- 'one 10 ms hop \(256 hidden\)' >"$criterion" 2>/dev/null
"$venv/bin/python" tools/bench_python_stream.py fixtures/librivox/austen-0870.flac "$criterion"
