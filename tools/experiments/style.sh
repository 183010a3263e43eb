#!/usr/bin/env bash
# Experiment 4 of docs/experiments.md: matching animator styles. Trains the train split on the
# rule animator's `default` and `smooth` styles (no signal augmentation, at most EPOCHS epochs,
# seeds SEEDS) and scores every model against both styles' references on the dev speakers:
#   $OUT/style.tsv        trained_on scored_against seed acc12 mouth transitions
#   $OUT/summary.tsv      per trained_on and scored_against: mean, min and max over seeds
#   $OUT/usage.tsv        viseme usage (% of frames) of each style's references and models
#   $OUT/transitions.tsv  changes per second of each style's references and models
#   $OUT/usage.png, $OUT/transitions.png   the paper's Fig. 5 for our two styles
# The `default` style with d = 6 is the lookahead experiment's `centred` d = 6 run (same flags):
# its models are reused from $BASELINE (default: the lookahead experiment's folder) when there.
#   tools/experiments/style.sh        (env: SHARED, OUT, SEEDS, EPOCHS, BASELINE, MP; needs jq)
source "$(dirname "$0")/common.sh" style
baseline=${BASELINE:-$(dirname "$out")/lookahead}
table=$out/style.tsv
[ -f "$table" ] || printf 'trained_on\tscored_against\tseed\tacc12\tmouth\ttransitions\n' > "$table"

score_both() { # score_both STYLE SEED: the model against both styles' references
  local style=$1 seed=$2 model=$out/$1-s$2.safetensors against
  for against in default smooth; do
    score "$model" "$against" --style "$against"
    printf '%s\t%s\t%s\t%s\n' "$style" "$against" "$seed" \
      "$(score_line "$model.$against.json")" >> "$table"
  done
}

for style in smooth default; do
  for seed in $seeds; do
    grep -q "^$style	[a-z]*	$seed	" "$table" && continue
    model=$out/$style-s$seed.safetensors
    if [ "$style" = default ] && [ -f "$baseline/centred-d6-s$seed.safetensors" ]; then
      cp "$baseline/centred-d6-s$seed.safetensors" "$model"
    else
      $mp train "$corpus/train" --speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2 \
        "${recipe[@]}" --epochs "$epochs" --seed "$seed" --style "$style" \
        --cache "$out/cache" -o "$model" --force --quiet > "$model.log"
    fi
    score_both "$style" "$seed"
  done
done

spread "$table" 2 > "$out/summary.tsv"
column -t -s$'\t' "$out/summary.tsv"

# Fig. 5 from each model's own-style scoring: the confusion matrix's rows are the references'
# viseme usage, its columns the model's; the references are the same for every seed.
names='["Neutral","Ah","D","Ee","F","L","M","Oh","R","S","Uh","W-Oo"]'
printf 'series\tx\ty\tlow\thigh\n' > "$out/usage.tsv"
printf 'series\tx\ty\tlow\thigh\n' > "$out/transitions.tsv"
for style in default smooth; do
  jsons=()
  for seed in $seeds; do jsons+=("$out/$style-s$seed.safetensors.$style.json"); done
  jq -rs --arg style "$style" --argjson names "$names" '
    def pct(row): row | (add) as $n | map(100 * . / $n);
    def spread(f): map(f) | [add / length, min, max];
    (map(.systems[0].overall.counts.confusion12) ) as $m |
    ($m[0] | map(add)) as $ref |
    ($m | map(transpose | map(add))) as $pred |
    range(12) as $i |
    [$style + " references", $names[$i], pct($ref)[$i], "", ""],
    ([$style + " model", $names[$i]] + ($pred | spread(pct(.)[$i]))) |
    map(if type == "number" then (. * 10 | round / 10) else . end) | @tsv' "${jsons[@]}" \
    >> "$out/usage.tsv"
  jq -rs --arg style "$style" '
    map(.systems[0].overall) as $o |
    ["references", $style, $o[0].gt_changes_per_s, "", ""],
    ["models", $style] + ($o | map(.pred_changes_per_s) | [add / length, min, max]) |
    map(if type == "number" then (. * 100 | round / 100) else . end) | @tsv' "${jsons[@]}" \
    >> "$out/transitions.tsv"
done
$mp plot "$out/usage.tsv" --bars -o "$out/usage.png" --force \
  --title "Viseme usage by style (VCC2016 dev, eval sentences)" --y-label "% of frames"
$mp plot "$out/transitions.tsv" --bars -o "$out/transitions.png" --force \
  --title "Viseme changes per second by style" --y-label "changes per second"
