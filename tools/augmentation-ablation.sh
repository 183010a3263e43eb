#!/usr/bin/env bash
# Trains the default recipe on the VCC2016 train split with each group of signal perturbations
# and scores every model clean and degraded (tools/eval-conditions.sh): the tables of
# docs/robustness.md. About 10 minutes per configuration on a 2-core machine.
#   tools/augmentation-ablation.sh [CONFIG...]   (default: none speed,vtlp noise,reverb,phone all)
# Needs ../shared (VCC2016).
set -euo pipefail
cd "$(dirname "$0")/.."
shared=${SHARED:-../shared}
out=${OUT:-target/augmentation-ablation}
mkdir -p "$out"
cargo build --release -p mouthpiece
configs=("$@")
[ ${#configs[@]} -gt 0 ] || configs=(none speed,vtlp noise,reverb,phone all)
for config in "${configs[@]}"; do
  list=$config
  [ "$config" = all ] && list=speed,vtlp,noise,reverb,phone
  model="$out/${config//,/-}.safetensors"
  target/release/mouthpiece train "$shared/corpora/vcc2016/train" \
    --speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2 --seed 1 \
    --augment "$list" --cache "$out/cache" -o "$model" --force --quiet
  echo "### --augment $list"
  tools/eval-conditions.sh "$model" "$shared"
done
