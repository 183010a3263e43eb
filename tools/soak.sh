#!/usr/bin/env bash
# Soak test of the live pipeline: fixtures/librivox/austen-0870.flac looped as one endless
# recording, paced in real time through the ring buffer, the engine and the --serve WebSocket to
# a client, for MINUTES (default 60). Prints RSS, CPU and the frame clock's drift against the
# audio and wall clocks each minute; exits 1 if a frame was lost, repeated or reordered, or if the
# frame count is not exactly floor(samples * fps / rate). It uses little CPU (a few % of a core).
# Other options go to the example: e.g. `tools/soak.sh 10 --input talk.wav --report-every 30`.
set -euo pipefail
cd "$(dirname "$0")/.."
minutes=${1:-60}
shift || true
exec cargo run --quiet --release -j2 -p mouthpiece-live --example soak -- --minutes "$minutes" "$@"
