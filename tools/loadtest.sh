#!/usr/bin/env bash
# Load test of the --serve WebSocket: a server process publishing a synthetic stream at 24 fps to
# 200 viewers on loopback that read every event, plus 4 that never read, for MINUTES (default 10;
# `tools/loadtest.sh short` runs 30 s). Prints events/s, the delivery delay (p50/p99/max), the
# server's RSS over time and its CPU use, and what the never-reading viewers got; exits 1 if a
# healthy viewer missed, repeated or reordered an event. Other options go to the example:
# e.g. `tools/loadtest.sh 2 --viewers 500 --slow 10`.
set -euo pipefail
cd "$(dirname "$0")/.."
case "${1:-10}" in
  short) args=(--seconds 30) ;;
  *) args=(--minutes "${1:-10}") ;;
esac
shift || true
exec cargo run --quiet --release -j2 -p mouthpiece-live --example loadtest -- "${args[@]}" "$@"
