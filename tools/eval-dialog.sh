#!/usr/bin/env bash
# Transcript mode's figures (issue 12) on the dev set: speakers TF2 and SM2, their eval/
# sentences (108 files), scored against the reference tracks on the same frames as the
# audio-only engine, for three scripts:
#   own      each file's own transcript (the .txt beside it in the corpus);
#   damaged  tools/damage_script.py at 15% (deletions, insertions, substitutions; seed 1);
#   another  each file given another sentence's script (the fallback must hold).
# The sync batch summaries give the speed (one core: RAYON_NUM_THREADS=1; "× real time"
# includes decoding, the engine, the phone model and the alignment).
#   MODEL=VISEME_MODEL tools/eval-dialog.sh [--phone-model FILE]...   (once per model of an ensemble)
# Held-out figures need models trained without the dev speakers: --phone-model a train-split
# phone model; where a script falls back, phone recognition with those models (sync's default),
# or with MODEL= a lip-sync model file (tools/train-default-model.sh writes
# target/default-model/trainsplit.safetensors). Without them the built-in models are used (they
# have heard TF2 and SM2), and eval warns that the speakers overlap.
# Needs ../shared (VCC2016, research licence).
set -euo pipefail
cd "$(dirname "$0")/.."
shared=${SHARED:-../shared}
corpus=$shared/corpora/vcc2016
out=${OUT:-target/eval-dialog}
rm -rf "$out" && mkdir -p "$out"
cargo build --release -p mouthpiece
mp=target/release/mouthpiece
model=()
[ -n "${MODEL:-}" ] && model=(--model "$MODEL")

for spk in TF2 SM2; do
  mkdir -p "$out/own/$spk"
  cp "$corpus/eval/$spk"/*.flac "$corpus/eval/$spk"/*.txt "$out/own/$spk/"
done
python3 tools/damage_script.py "$out/own" "$out/damaged" --rate 0.15 --seed 1
python3 tools/damage_script.py "$out/own" "$out/another" --another

for script in own damaged another; do
  for spk in TF2 SM2; do
    echo "== $script $spk" >&2
    RAYON_NUM_THREADS=1 $mp sync "$out/$script/$spk" --dialog-auto "${model[@]}" "$@" \
      -o "$out/cues-$script/$spk" 2> "$out/sync-$script-$spk.log" || true
    tail -n 1 "$out/sync-$script-$spk.log" >&2
  done
done

# The engine's row is the audio-only baseline on the same files: MODEL, else recognition with
# the same phone models.
engine=("${model[@]}")
[ -z "${MODEL:-}" ] && engine=(--recognition "$@")
$mp eval "$corpus/eval" --speakers TF2,SM2 "${engine[@]}" \
  --compare "$out/cues-own" --compare "$out/cues-damaged" --compare "$out/cues-another" \
  --compare "$shared/reference/rhubarb/vcc2016/dialog/eval" | tee "$out/eval.txt"
