#!/usr/bin/env bash
# Reproduces the built-in phone model (the acoustic model of transcript mode, `sync --dialog`):
#   1. the train-split phone model: train speakers only, dev speakers' train/ sentences for
#      validation (the model transcript-mode figures on dev are quoted from);
#   2. the shipped model: the same recipe on every shared speaker (as the corpus README allows),
#      written to models/phones.safetensors and embedded by the next build.
# The recipe is `offline` (bidirectional: files have no latency limit) with phone targets
# (40 classes: silence + CMUdict's 39 phones, from the TextGrids' phones tiers); it classifies
# 75.9% of the validation steps where the unidirectional model with a 12-step shift managed 69.2%.
#
#   tools/train-phone-model.sh          seeds 1 and 2, then seed 3 taught by both (knowledge
#                                       distillation: half of each target is their mean), each
#                                       step on the train split and then on every speaker; the
#                                       taught model is the built-in one, written to models/
#   tools/train-phone-model.sh single   seed 1 alone, written to models/ (the built-in model
#                                       until 2026-12-18)
# (docs/transcript.md, "Phone-model seeds, ensembles and a taught phone model"). The steps are
# independent but for the taught one's teachers: run by hand, the two seeds may train at once.
# Needs ../shared (VCC2016, research licence: the corpus stays out of the repository).
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-taught}
case $mode in
  single | taught) ;;
  *) echo "usage: $0 [single|taught]" >&2; exit 2 ;;
esac
# shellcheck source=tools/training-env.sh
source tools/training-env.sh target/phone-model
# phone_loss=0: the offline recipe's auxiliary phone loss is for viseme models; here the phones
# are the targets themselves.
recipe=(--recipe offline --set phone_loss=0 --targets phones --cache "$out/cache")
split=(--speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2)

# train NAME SEED [ARGS...]: NAME-trainsplit and NAME-all.safetensors in $out.
train() {
  local name=$1 seed=$2 args=("${@:3}") teachers_split=() teachers_all=()
  for teacher in "${TEACHERS[@]}"; do
    teachers_split+=(--teacher "$out/$teacher-trainsplit.safetensors")
    teachers_all+=(--teacher "$out/$teacher-all.safetensors")
  done
  time $mp train "$corpus/train" "${split[@]}" "${recipe[@]}" --seed "$seed" "${args[@]}" \
    "${teachers_split[@]}" -o "$out/$name-trainsplit.safetensors" --force
  time $mp train "$corpus" "${recipe[@]}" --seed "$seed" "${args[@]}" \
    "${teachers_all[@]}" -o "$out/$name-all.safetensors" --force
}

TEACHERS=()
train seed1 1
shipped=seed1
if [[ $mode == taught ]]; then
  train seed2 2
  TEACHERS=(seed1 seed2)
  train taught 3 --set distill=0.5
  shipped=taught
fi
cp "$out/$shipped-all.safetensors" models/phones.safetensors
echo "models/phones.safetensors updated ($shipped); rebuild to embed it"
