#!/usr/bin/env bash
# Experiment 5 of docs/experiments.md (the paper's future work): fine-tuning for a new style.
# Starting from the default recipe's train-split model ($INIT, rule style `default`), fine-tunes
# (`mouthpiece train --init`) on MINUTES minutes of `smooth`-style tracks (a seeded random draw
# of train-speaker recordings per seed), and, for comparison, trains from scratch on the same
# recordings; every model is scored against the smooth style's references on the dev speakers.
# The target is the style experiment's smooth model, trained from scratch on all 57 minutes
# ($STYLE_OUT). Small sets get more epochs (the updates of a 12-epoch run on all the data, at
# most MAX_EPOCHS); no signal augmentation; validation on the dev speakers' train sentences.
#   $OUT/finetune.tsv   start minutes files epochs seed acc12 mouth transitions
#   $OUT/summary.tsv, $OUT/finetune.png
#   tools/experiments/finetune.sh     (env: SHARED, OUT, INIT, MINUTES, SEEDS, MAX_EPOCHS,
#                                      STYLE_OUT, MP; needs jq)
source "$(dirname "$0")/common.sh" finetune
init=${INIT:-target/default-model/trainsplit.safetensors}
[ -f "$init" ] || { echo "no $init: make it with tools/train-default-model.sh" >&2; exit 1; }
minutes_list=${MINUTES:-"1 2 5 10 20"}
max_epochs=${MAX_EPOCHS:-20}
style_out=${STYLE_OUT:-$(dirname "$out")/style}
runs=$out/finetune.tsv
[ -f "$runs" ] ||
  printf 'start\tminutes\tfiles\tepochs\tseed\tacc12\tmouth\ttransitions\n' > "$runs"

# Every train-speaker recording with its duration in seconds (the TextGrid's xmax).
durations=$out/durations.tsv
for f in "$corpus"/train/{SF1,SF2,TF1,SM1,TM1,TM2}/*.TextGrid; do
  awk -v f="${f%.TextGrid}.flac" '/^xmax/ { print f "\t" $3; exit }' "$f"
done > "$durations"
total=$(awk '{ s += $2 } END { printf "%.0f", s / 60 }' "$durations")

draw() { # draw MINUTES SEED: recordings in a seeded random order until MINUTES are reached
  shuf --random-source=<(yes "$2") "$durations" |
    awk -v limit="$(($1 * 60))" '{ print $1; s += $2; if (s >= limit) exit }'
}

run() { # run START MINUTES SEED
  local start=$1 minutes=$2 seed=$3 files epochs from=()
  grep -q "^$start	$minutes	[^	]*	[^	]*	$seed	" "$runs" && return
  local model=$out/$start-${minutes}min-s$seed.safetensors
  mapfile -t files < <(draw "$minutes" "$seed")
  epochs=$(( (12 * total + minutes - 1) / minutes ))
  ((epochs > max_epochs)) && epochs=$max_epochs
  [ "$start" = default ] && from=(--init "$init")
  $mp train "${files[@]}" "${from[@]}" --style smooth --val "$corpus/train" \
    --val-speakers TF2,SM2 "${recipe[@]}" --epochs "$epochs" --seed "$seed" \
    --cache "$out/cache" -o "$model" --force --quiet > "$model.log"
  score "$model" smooth --style smooth
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$start" "$minutes" "${#files[@]}" "$epochs" "$seed" \
    "$(score_line "$model.smooth.json")" >> "$runs"
}

if ! grep -q "^default	0	" "$runs"; then # the starting point itself, before fine-tuning
  score "$init" smooth --style smooth
  printf 'default\t0\t0\t0\t-\t%s\n' "$(score_line "$init.smooth.json")" >> "$runs"
fi
for seed in $seeds; do
  for minutes in $minutes_list; do
    run default "$minutes" "$seed"
    run scratch "$minutes" "$seed"
  done
done

spread "$runs" 2 > "$out/summary.tsv"
column -t -s$'\t' "$out/summary.tsv"
target=$(awk -F'\t' '$1 == "smooth" && $2 == "smooth" { a += $5; n++ }
  END { if (n) printf "%.2f", a / n }' "$style_out/style.tsv" 2>/dev/null || true)
awk -F'\t' -v target="$target" -v total="$total" 'NR == 1 {
    for (i = 1; i <= NF; i++) col[$i] = i; print "series\tx\ty\tlow\thigh"; next }
  { name = $1 == "default" ? "fine-tuned" : "from scratch"
    print name "\t" $2 "\t" $col["mouth"] "\t" $col["mouth_min"] "\t" $col["mouth_max"] }
  END { if (target != "") { print "scratch, all " total " min\t0\t" target "\t\t"
                            print "scratch, all " total " min\t20\t" target "\t\t" } }' \
  "$out/summary.tsv" > "$out/plot.tsv"
$mp plot "$out/plot.tsv" -o "$out/finetune.png" --force \
  --title "Fine-tuning for the smooth style (VCC2016 dev)" \
  --x-label "minutes of smooth-style tracks" --y-label "mouth-class accuracy (%)"
