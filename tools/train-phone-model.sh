#!/usr/bin/env bash
# Reproduces the built-in phone model (the acoustic model of transcript mode, `sync --dialog`):
#   1. the train-split phone model: train speakers only, dev speakers' train/ sentences for
#      validation (the model transcript-mode figures on dev are quoted from);
#   2. the shipped model: the same recipe on every shared speaker (as the corpus README allows),
#      written to models/phones.safetensors and embedded by the next build.
# The recipe is `offline` (bidirectional: files have no latency limit) with phone targets
# (40 classes: silence + CMUdict's 39 phones, from the TextGrids' phones tiers); it classifies
# 75.9% of the validation steps where the unidirectional model with a 12-step shift managed 69.2%.
# Needs ../shared (VCC2016, research licence: the corpus stays out of the repository).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=tools/training-env.sh
source tools/training-env.sh target/phone-model
# phone_loss=0: the offline recipe's auxiliary phone loss is for viseme models; here the phones
# are the targets themselves.
recipe=(--recipe offline --set phone_loss=0 --targets phones --seed 1 --cache "$out/cache")

time $mp train "$corpus/train" --speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2 \
  "${recipe[@]}" -o "$out/trainsplit.safetensors" --force
time $mp train "$corpus" "${recipe[@]}" -o "$out/all.safetensors" --force
cp "$out/all.safetensors" models/phones.safetensors
echo "models/phones.safetensors updated; rebuild to embed it"
