#!/usr/bin/env bash
# What a PulseAudio capture path does to the audio and to the frames (docs/live.md, "The model
# and a sound server"). For one recording (default TF2/200001 of the dev set), through a private
# server (tools/pulse-harness.sh), for each resampler of the server:
#   plays it into a 48 kHz stereo null sink, records the monitor at 16 kHz mono s16 with pacat,
#   aligns the recording to the original (cross-correlation: whole and fractional delay), and
#   prints the level, the residual's SNR, the level of the top band, and how many of the
#   frames `mouthpiece sync` gives differ from those of the original;
# then the same frame count for the original delayed by 1, 0.25 and 0.5 samples and scaled by
# −0.04 dB, without a server. "The original" is the recording through a 16 kHz mono sink with
# resample-method=trivial, which passes samples through untouched (from the first sample the
# monitor delivered).
#   tools/experiments/pulse-path.sh [FILE]          (env: SHARED, OUT; python3, no packages)
source "$(dirname "$0")/common.sh" pulse-path
file=${1:-$corpus/eval/TF2/200001.flac}
here=$PWD/tools/experiments

# record NAME SINK_RATE SINK_CHANNELS METHOD: $out/NAME.wav, FILE as the monitor delivered it.
record() {
  local dir=$out/server-$1
  tools/pulse-harness.sh start "$dir" "$2" "$3" "$4"
  (
    eval "$(tools/pulse-harness.sh env "$dir")"
    pacat --record --raw --device=mouthpiece_test.monitor --rate=16000 --channels=1 \
      --format=s16le --latency-msec=20 >"$out/$1.raw" &
    recorder=$!
    sleep 1
    paplay --device=mouthpiece_test "$file"
    sleep 1
    kill -INT $recorder
    wait $recorder || true
  )
  tools/pulse-harness.sh stop "$dir"
  python3 "$here/pulse_path.py" wav "$out/$1.raw" "$out/$1.wav"
}

frames_differ() {
  "$mp" sync --force "$1" -o "${1%.wav}.tsv" 2>/dev/null
  python3 "$here/pulse_path.py" differ "$out/original.tsv" "${1%.wav}.tsv"
}

record original 16000 1 trivial
"$mp" sync --force "$out/original.wav" -o "$out/original.tsv" 2>/dev/null
for method in trivial speex-float-1 speex-float-10 soxr-vhq; do
  record "$method" 48000 2 "$method"
  echo "$method: $(python3 "$here/pulse_path.py" align "$out/original.wav" "$out/$method.wav" "$out/$method.aligned.wav"); $(frames_differ "$out/$method.aligned.wav")"
done
for change in delay:1 delay:0.25 delay:0.5 gain:0.995; do
  python3 "$here/pulse_path.py" perturb "$out/original.wav" "$change" "$out/$change.wav"
  echo "original, $change: $(frames_differ "$out/$change.wav")"
done
