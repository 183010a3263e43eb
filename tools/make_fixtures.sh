#!/usr/bin/env bash
# Regenerates the derived audio fixtures in fixtures/audio/ from the LibriVox clip
# fixtures/librivox/austen-0870.flac (BSD-2, see fixtures/librivox/COPYRIGHT).
#
# Usage: tools/make_fixtures.sh            (from anywhere inside the repository)
#
# The encoders' output is deterministic for a given tool version (dither is disabled), but MP3
# and Vorbis bytes may differ between encoder versions; the tests only rely on properties (rate,
# length, correlation with clip-16k.wav), never on exact bytes of lossy files.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
src="$root/fixtures/librivox/austen-0870.flac"
out="$root/fixtures/audio"

"$root/tools/install-encoders.sh"

[[ -f $src ]] || { echo "missing $src (copy fixtures/librivox/ first)" >&2; exit 1; }
mkdir -p "$out"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# -D: no dither, so re-running the script gives the same PCM bytes.
sox -D "$src" -b 16 "$out/clip-16k.wav"
flac --silent --force --best -o "$out/clip.flac" "$out/clip-16k.wav"
# Left = clip, right = half the clip: a correct downmix (average) gives 0.75 x clip, which the
# tests check to catch "first channel only" or "sum" downmix bugs.
sox -D "$out/clip-16k.wav" -b 16 -r 44100 -c 2 "$out/clip-44k-stereo.wav" remix 1 1v0.5 rate -v
# lame writes a LAME/Xing tag with the encoder delay and padding, which the decoder uses to trim.
lame --quiet -b 48 "$out/clip-16k.wav" "$out/clip.mp3"
# -t: no Xing/LAME tag, as from encoders or tools that drop it (the delay is then unknown).
lame --quiet -t -b 48 "$out/clip-16k.wav" "$out/clip-notag.mp3"
# The fixed Ogg serial number keeps the bytes reproducible.
oggenc --quiet -q 4 --serial 1 -o "$out/clip.ogg" "$out/clip-16k.wav"
sox -D "$out/clip-16k.wav" -b 24 "$out/clip-24bit.wav" trim 0 2
sox -D "$out/clip-16k.wav" -b 8 -e unsigned-integer "$out/clip-8bit.wav" trim 0 2
sox -D -n -r 16000 -c 1 -b 16 "$out/silence.wav" trim 0 1
# A codec the decoder does not support (symphonia is built without ADPCM).
sox -D "$out/clip-16k.wav" -e ms-adpcm "$out/adpcm.wav" trim 0 0.5

python3 - "$out" <<'EOF'
import math, struct, sys, wave

out = sys.argv[1]

# Header only: a valid RIFF/WAVE with an empty data chunk.
with wave.open(f"{out}/empty.wav", "wb") as w:
    w.setnchannels(1)
    w.setsampwidth(2)
    w.setframerate(16000)

# Header promises the whole clip, but only the first 1.5 s of sample data is present.
with open(f"{out}/clip-16k.wav", "rb") as f:
    data = f.read()
pos = data.index(b"data") + 8
keep = pos + int(1.5 * 16000) * 2
with open(f"{out}/truncated.wav", "wb") as f:
    f.write(data[:keep])

with open(f"{out}/not-audio.wav", "w") as f:
    f.write("This is a text file with a .wav extension, not audio.\n")

# 32-bit float WAV (WAVE_FORMAT_IEEE_FLOAT), 0.5 s of a 440 Hz tone, NaN at sample 4000 (0.25 s).
rate, n = 16000, 8000
samples = [0.5 * math.sin(2 * math.pi * 440 * k / rate) for k in range(n)]
samples[4000] = float("nan")
payload = struct.pack(f"<{n}f", *samples)
fmt = struct.pack("<HHIIHH", 3, 1, rate, rate * 4, 4, 32)
fact = struct.pack("<I", n)
body = (b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt
        + b"fact" + struct.pack("<I", len(fact)) + fact
        + b"data" + struct.pack("<I", len(payload)) + payload)
with open(f"{out}/nan.wav", "wb") as f:
    f.write(b"RIFF" + struct.pack("<I", len(body)) + body)
EOF

ls -l "$out"
du -sh "$root/fixtures"
