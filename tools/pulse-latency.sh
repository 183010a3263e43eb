#!/usr/bin/env bash
# Latency through a sound server (docs/live.md, "Through a sound server"): speech onsets played
# into a private PulseAudio sink (48 kHz stereo, like a desktop's) to the first viseme event on
# `live --serve`'s WebSocket. Builds the release binary first.
#   tools/pulse-latency.sh [ROUNDS [LIVE ARGS...]]     e.g. tools/pulse-latency.sh 20 --buffer-frames 160
# Not a test: timings need an otherwise idle machine (say how loaded it was: `uptime`).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds=${1:-20}
shift || true
cargo build --release -q -p mouthpiece
uptime >&2
exec tools/pulse-harness.sh run 48000 2 -- \
  python3 tools/pulse_latency.py target/release/mouthpiece fixtures/audio/clip-16k.wav "$rounds" "$@"
