#!/usr/bin/env bash
# Reproduces the built-in phone models (the acoustic models of transcript mode, `sync --dialog`):
#   1. the train-split models: train speakers only, dev speakers' train/ sentences for
#      validation (the models transcript-mode figures on dev are quoted from);
#   2. the shipped models: the same recipe on every shared speaker (as the corpus README
#      allows), written to models/ and embedded by the next build.
# The recipe is `offline` (bidirectional: files have no latency limit) with phone targets
# (40 classes: silence + CMUdict's 39 phones, from the TextGrids' phones tiers).
#
#   tools/train-phone-model.sh           the built-in ensemble (since 2026-12-24): seeds 1 and 2
#                                        (256 units) on the train split, then four students of
#                                        160 units (seeds 3–6) taught by both (knowledge
#                                        distillation: half of each target is their mean), on
#                                        the train split and on every speaker; the four
#                                        every-speaker students are models/phones.safetensors,
#                                        phones-2, phones-3 and phones-4 (the aligner reads the
#                                        mean of their probabilities)
#   tools/train-phone-model.sh taught    seeds 1 and 2, then seed 3 (256 units) taught by both,
#                                        each step on the train split and then on every speaker;
#                                        the taught model alone to models/ (the built-in model
#                                        from 2026-12-18 to 2026-12-24)
#   tools/train-phone-model.sh single    seed 1 alone, written to models/ (the built-in model
#                                        until 2026-12-18)
# (docs/transcript.md, "Phone-model seeds, ensembles and a taught phone model" and "Four small
# students"). Steps with the same teachers are independent: run by hand, two may train at once.
# Needs ../shared (VCC2016, research licence: the corpus stays out of the repository).
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-ensemble}
case $mode in
  ensemble | single | taught) ;;
  *) echo "usage: $0 [ensemble|single|taught]" >&2; exit 2 ;;
esac
# shellcheck source=tools/training-env.sh
source tools/training-env.sh target/phone-model
# phone_loss=0: the offline recipe's auxiliary phone loss is for viseme models; here the phones
# are the targets themselves.
recipe=(--recipe offline --set phone_loss=0 --targets phones --cache "$out/cache")
split=(--speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2)

# train_split NAME SEED [ARGS...]: NAME-trainsplit.safetensors in $out, taught by TEACHERS'
# train-split models.
train_split() {
  local name=$1 seed=$2 args=("${@:3}") teachers=()
  for teacher in "${TEACHERS[@]}"; do teachers+=(--teacher "$out/$teacher-trainsplit.safetensors"); done
  time $mp train "$corpus/train" "${split[@]}" "${recipe[@]}" --seed "$seed" "${args[@]}" \
    "${teachers[@]}" -o "$out/$name-trainsplit.safetensors" --force
}

# train_all NAME SEED TEACHER_SPLIT [ARGS...]: NAME-all.safetensors in $out, on every speaker,
# taught by TEACHERS' TEACHER_SPLIT (trainsplit or all) models.
train_all() {
  local name=$1 seed=$2 teacher_split=$3 args=("${@:4}") teachers=()
  for teacher in "${TEACHERS[@]}"; do teachers+=(--teacher "$out/$teacher-$teacher_split.safetensors"); done
  time $mp train "$corpus" "${recipe[@]}" --seed "$seed" "${args[@]}" \
    "${teachers[@]}" -o "$out/$name-all.safetensors" --force
}

TEACHERS=()
# A single built-in model must not keep an earlier ensemble's other members (build.rs embeds
# phones-2, phones-3, … while they exist).
[[ $mode == ensemble ]] || rm -f models/phones-[0-9]*.safetensors
train_split seed1 1
if [[ $mode == single ]]; then
  train_all seed1 1 all
  cp "$out/seed1-all.safetensors" models/phones.safetensors
elif [[ $mode == taught ]]; then
  train_all seed1 1 all
  train_split seed2 2
  train_all seed2 2 all
  TEACHERS=(seed1 seed2)
  train_split taught 3 --set distill=0.5
  train_all taught 3 all --set distill=0.5
  cp "$out/taught-all.safetensors" models/phones.safetensors
else
  train_split seed2 2
  # The students learn from the train-split teachers on every speaker too: one pair of
  # teachers for both steps.
  TEACHERS=(seed1 seed2)
  student=(--set hidden=160 --set distill=0.5)
  for seed in 3 4 5 6; do
    train_split "student$seed" "$seed" "${student[@]}"
    train_all "student$seed" "$seed" trainsplit "${student[@]}"
  done
  cp "$out/student3-all.safetensors" models/phones.safetensors
  for k in 2 3 4; do
    cp "$out/student$((k + 2))-all.safetensors" "models/phones-$k.safetensors"
  done
fi
echo "models/phones*.safetensors updated ($mode); rebuild to embed them"
