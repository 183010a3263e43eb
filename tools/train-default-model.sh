#!/usr/bin/env bash
# Reproduces a lip-sync model of models/ and the figures quoted for it in the README:
#   tools/train-default-model.sh           the live model, built in (recipe default -> models/default.safetensors)
#   tools/train-default-model.sh offline   the offline model, the live one's teacher, not embedded
#                                          (recipe offline -> models/offline.safetensors)
#   1. the train-split model: train speakers only, dev speakers' train/ sentences for validation;
#   2. its dev figures next to Rhubarb 1.14's on the same 108 files (dev speakers' eval/);
#   3. the shipped model: the same recipe retrained on every shared speaker (as the corpus README
#      allows), written to models/ (the live model is embedded by the next build).
# The live model learns from the offline one too (knowledge distillation, --teacher): step 1
# from the offline train-split model (run `tools/train-default-model.sh offline` first; TEACHER=
# names it when that run's OUT= moved it), step 3 from models/offline.safetensors.
# Step 3 of both learns from 261 LibriSpeech voices nobody labelled too, read by the built-in
# phone models (`mouthpiece label`); step 1 of the live model from the same voices read by the
# train-split phone models of seeds 1 and 2 (run `tools/train-phone-model.sh` first; PHONES=
# names their folder), step 1 of the offline model from the train speakers alone.
# Needs ../shared (VCC2016, research licence: the corpus stays out of the repository;
# librispeech-voices, CC BY 4.0: the models' metadata credit it).
set -euo pipefail
cd "$(dirname "$0")/.."
recipe=${1:-default}
# The built-in live model keeps the default recipe's long schedule of session 19 (up to 30
# epochs, early stopping, the mean of the last ten), which showed 2.8 points more closed lips on
# the dev speakers than the recipe's nine epochs (README, "Training time").
case $recipe in
  default) model=default
    teacher=${TEACHER:-target/offline-model/trainsplit.safetensors}
    split_teacher=(--teacher "$teacher")
    all_teacher=(--teacher models/offline.safetensors)
    schedule=(--set max_epochs=30 --set patience=8 --set epoch_average=10)
    split_hears_libri=true ;;
  # The live model's train-split teacher is the offline recipe on the train speakers alone:
  # one that heard the new voices taught worse (docs/robustness.md, session 15), and the README's
  # train-split figures are taught by it. The built-in offline model of session 13 heard them.
  offline) model=offline split_teacher=() all_teacher=() schedule=() split_hears_libri=false ;;
  *) echo "usage: $0 [default|offline]" >&2; exit 2 ;;
esac
missing() {
  echo "$0: $1 is missing: $2" >&2
  exit 2
}
if [[ $recipe == default && ! -f $teacher ]]; then
  missing "the live model's teacher $teacher" "run $0 offline first (or name it with TEACHER=)"
fi
phones=${PHONES:-target/phone-model}
for seed in 1 2; do
  [[ $split_hears_libri == false || -f $phones/seed$seed-trainsplit.safetensors ]] ||
    missing "the phone model $phones/seed$seed-trainsplit.safetensors" "run tools/train-phone-model.sh first (or name its folder with PHONES=)"
done
# shellcheck source=tools/training-env.sh
source tools/training-env.sh "target/$model-model"
libri=$shared/corpora/librispeech-voices
$mp label "$libri" -o "$out/libri-all" --force -q
speakers=SF1,SF2,TF1,SM1,TM1,TM2
split_libri=()
if [[ $split_hears_libri == true ]]; then
  $mp label "$libri" -o "$out/libri-trainsplit" --force -q \
    --phone-model "$phones/seed1-trainsplit.safetensors" --phone-model "$phones/seed2-trainsplit.safetensors"
  split_libri=("$out/libri-trainsplit")
  # The new voices' speakers are their folders' names (the train-clean-100 ones share one).
  speakers+=,$(find "$out/libri-trainsplit" -name '*.TextGrid' -printf '%h\n' | xargs -n1 basename | sort -u | paste -sd,)
fi

time $mp train "$corpus/train" "${split_libri[@]}" --recipe "$recipe" "${schedule[@]}" --speakers "$speakers" \
  --val-speakers TF2,SM2 --seed 1 "${split_teacher[@]}" --cache "$out/cache" \
  -o "$out/trainsplit.safetensors" --force
$mp eval --model "$out/trainsplit.safetensors" "$corpus/eval" --speakers TF2,SM2 \
  --compare "$shared/reference/rhubarb/vcc2016/sphinx/eval" \
  --compare "$shared/reference/rhubarb/vcc2016/dialog/eval" \
  --compare "$shared/reference/rhubarb/vcc2016/phonetic/eval" | tee "$out/trainsplit-eval.txt"

time $mp train "$corpus" "$out/libri-all" --recipe "$recipe" "${schedule[@]}" --seed 1 "${all_teacher[@]}" --cache "$out/cache" \
  -o "$out/all.safetensors" --force
cp "$out/all.safetensors" "models/$model.safetensors"
case $model in
  default) echo "models/$model.safetensors updated; rebuild to embed it" ;;
  *) echo "models/$model.safetensors updated: it teaches the next live model (rerun $0)" ;;
esac
