#!/usr/bin/env bash
# Memory of `mouthpiece live` (docs/live.md, "Memory"), two measurements:
#   file:   peak resident size of `live --input` on a MINUTES-long file (the fixture clip looped),
#           --fast, JSON to /dev/null: the file is streamed, so it does not grow with the length;
#   device: resident size while live captures from a private PulseAudio source
#           (tools/pulse-harness.sh) with the clip looping into it, sampled every 30 s for
#           SECONDS, with the growth per minute between the first and the last sample.
#   tools/live-memory.sh file [MINUTES]      (default 28)
#   tools/live-memory.sh device [SECONDS]    (default 600)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p mouthpiece
mp=$PWD/target/release/mouthpiece
clip=$PWD/fixtures/audio/clip-16k.wav
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# The clip (16 kHz mono 16-bit WAV) looped to SECONDS of audio, written as it goes.
loop_clip() {
  python3 - "$clip" "$1" "$2" <<'PY'
import sys, wave
src, out, seconds = sys.argv[1], sys.argv[2], float(sys.argv[3])
w = wave.open(src)
frames = w.readframes(w.getnframes())
o = wave.open(out, "wb")
o.setnchannels(1); o.setsampwidth(2); o.setframerate(w.getframerate())
left = int(seconds * w.getframerate()) * 2
while left > 0:
    o.writeframes(frames[:left]); left -= len(frames)
o.close()
PY
}

rss_kib() { awk '/^VmRSS/ {print $2}' "/proc/$1/status"; }

case "${1:-}" in
  file)
    minutes=${2:-28}
    loop_clip "$tmp/long.wav" $((minutes * 60))
    /usr/bin/time -f "%M" -o "$tmp/peak" "$mp" live --input "$tmp/long.wav" --fast --json --quiet >/dev/null
    echo "live --input of a $minutes-minute file (--fast): peak resident size $(($(cat "$tmp/peak") / 1024)) MiB"
    ;;
  device)
    seconds=${2:-600}
    loop_clip "$tmp/loop.wav" 60
    export mp tmp seconds
    tools/pulse-harness.sh run 48000 2 -- bash -c '
      ( while :; do paplay --device=mouthpiece_test "$tmp/loop.wav" || exit; done ) & player=$!
      "$mp" live --quiet --json >/dev/null & live=$!
      sleep 5
      first=$(awk "/^VmRSS/ {print \$2}" /proc/$live/status); echo "t=0 s: $((first / 1024)) MiB ($first KiB)"
      last=$first
      for ((t = 30; t <= seconds; t += 30)); do
        sleep 30
        last=$(awk "/^VmRSS/ {print \$2}" /proc/$live/status); echo "t=$t s: $((last / 1024)) MiB ($last KiB)"
      done
      kill -INT $live; wait $live || true
      kill $player 2>/dev/null; wait $player 2>/dev/null || true
      echo "live from a device for $seconds s: resident $((last / 1024)) MiB; growth $(( (last - first) * 60 / seconds )) KiB per minute"
    '
    ;;
  *)
    echo "usage: $0 file [MINUTES] | device [SECONDS]" >&2
    exit 2
    ;;
esac
