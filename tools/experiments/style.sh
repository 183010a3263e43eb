#!/usr/bin/env bash
# Experiment 4 of docs/experiments.md: matching animator styles. Trains the train split on the
# rule animator's `default` and `smooth` styles (no signal augmentation, at most EPOCHS epochs,
# seeds SEEDS) and scores every model against both styles' references on the dev speakers:
#   $OUT/style.tsv   trained_on scored_against seed acc12 mouth transitions
#   tools/experiments/style.sh        (env: SHARED, OUT, SEEDS, EPOCHS)
source "$(dirname "$0")/common.sh" style
table=$out/style.tsv
[ -f "$table" ] || printf 'trained_on\tscored_against\tseed\tacc12\tmouth\ttransitions\n' > "$table"
for seed in $seeds; do
  for style in default smooth; do
    model=$out/$style-s$seed.safetensors
    grep -q "^$style	[a-z]*	$seed	" "$table" && continue
    $mp train "$corpus/train" --speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2 \
      --augment none --epochs "$epochs" --seed "$seed" --style "$style" \
      --cache "$out/cache" -o "$model" --force --quiet > "$model.log"
    for against in default smooth; do
      $mp eval --model "$model" "$corpus/eval" --speakers TF2,SM2 --style "$against" --quiet |
        awk -v t="$style" -v a="$against" -v s="$seed" \
          '$1 == "overall" { gsub("%", ""); print t "\t" a "\t" s "\t" $5 "\t" $6 "\t" $8 }' >> "$table"
    done
  done
done
column -t -s$'\t' "$table"
