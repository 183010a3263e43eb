#!/usr/bin/env bash
# Experiment 2 of docs/experiments.md: accuracy against algorithmic latency.
# Trains the train split (no signal augmentation, at most EPOCHS epochs) with temporal shift
# d in DS and seeds in SEEDS, plus d = 0 with past-only feature derivatives (no lookahead at
# all), scores each on the dev speakers' eval sentences, and writes
#   $OUT/lookahead.tsv   one row per run: variant d latency_ms seed acc12 mouth transitions
#   $OUT/summary.tsv     per variant: mean, min and max over seeds (the table and the plot)
#   $OUT/lookahead.png   mouth-class and 12-set accuracy against latency (mouthpiece plot)
#   tools/experiments/lookahead.sh        (env: SHARED, OUT, DS, SEEDS, EPOCHS, MP; needs jq)
source "$(dirname "$0")/common.sh" lookahead
ds=${DS:-"0 2 4 6 8 10"}
runs=$out/lookahead.tsv
[ -f "$runs" ] || printf 'variant\td\tlatency_ms\tseed\tacc12\tmouth\ttransitions\n' > "$runs"

run() { # run VARIANT D SEED [TRAIN FLAGS...]
  local variant=$1 d=$2 seed=$3; shift 3
  local model=$out/$variant-d$d-s$seed.safetensors
  if grep -q "^$variant	$d	[^	]*	$seed	" "$runs"; then return; fi
  $mp train "$corpus/train" --speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2 \
    "${recipe[@]}" --epochs "$epochs" --seed "$seed" --set shift="$d" "$@" \
    --cache "$out/cache" -o "$model" --force --quiet > "$model.log"
  local latency
  latency=$($mp info --model "$model" | awk '$1 == "latency:" { print $2 }')
  score "$model" dev
  printf '%s\t%s\t%s\t%s\t%s\n' "$variant" "$d" "$latency" "$seed" \
    "$(score_line "$model.dev.json")" >> "$runs"
}

for seed in $seeds; do
  run past-only 0 "$seed" --past-only-deltas
  for d in $ds; do run centred "$d" "$seed"; done
done

# Mean, min and max over seeds per variant and d.
spread "$runs" 3 | sort -t$'\t' -k3,3n > "$out/summary.tsv"
column -t -s$'\t' "$out/summary.tsv"

# The plot: one series per accuracy, x = latency, error bars min..max over seeds.
awk -F'\t' 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; print "series\tx\ty\tlow\thigh"; next }
  { p = ($1 == "past-only") ? ", past-only" : ""; m = ($1 == "past-only") ? "mouth" : "mouth class"
    print m p "\t" $3 "\t" $col["mouth"] "\t" $col["mouth_min"] "\t" $col["mouth_max"]
    print "12-set" p "\t" $3 "\t" $col["acc12"] "\t" $col["acc12_min"] "\t" $col["acc12_max"] }' \
  "$out/summary.tsv" > "$out/plot.tsv"
$mp plot "$out/plot.tsv" -o "$out/lookahead.png" --force --title "Accuracy against latency (VCC2016 dev)" \
  --x-label "algorithmic latency (ms)" --y-label "accuracy (%)"
