#!/usr/bin/env bash
# Experiment 3 of docs/experiments.md: how much context the LSTM uses. Trains the train split
# (no signal augmentation, at most EPOCHS epochs) on pieces of CHUNKS ten-millisecond steps
# (default 200, 400, 600, 800 and 1000 ms; each piece starts from a zeroed LSTM state), and
# scores each with the full streaming engine on the dev speakers' eval sentences, where the
# state runs through the whole file. Whole sentences (3.5 s on average) are the lookahead
# experiment's centred d = 6 runs (same flags), read from $BASELINE.
#   $OUT/context.tsv   chunk_ms seed acc12 mouth transitions
#   $OUT/summary.tsv, $OUT/context.png
#   tools/experiments/context.sh       (env: SHARED, OUT, CHUNKS, SEEDS, EPOCHS, BASELINE, MP; jq)
source "$(dirname "$0")/common.sh" context
chunks=${CHUNKS:-"20 40 60 80 100"}
baseline=${BASELINE:-$(dirname "$out")/lookahead}
runs=$out/context.tsv
[ -f "$runs" ] || printf 'chunk_ms\tseed\tacc12\tmouth\ttransitions\n' > "$runs"

for seed in $seeds; do
  for chunk in $chunks; do
    grep -q "^$((10 * chunk))	$seed	" "$runs" && continue
    model=$out/chunk$chunk-s$seed.safetensors
    $mp train "$corpus/train" --speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2 \
      "${recipe[@]}" --epochs "$epochs" --seed "$seed" --set chunk_steps="$chunk" \
      --cache "$out/cache" -o "$model" --force --quiet > "$model.log"
    score "$model" dev
    printf '%s\t%s\t%s\n' "$((10 * chunk))" "$seed" "$(score_line "$model.dev.json")" >> "$runs"
  done
done

spread "$runs" 1 > "$out/summary.tsv"
column -t -s$'\t' "$out/summary.tsv"
whole=$(awk -F'\t' '$1 == "centred" && $2 == 6 { a += $6; b += $5; n++ }
  END { if (n) printf "%.2f\t%.2f", a / n, b / n }' "$baseline/lookahead.tsv" 2>/dev/null || true)
awk -F'\t' -v whole="$whole" 'NR == 1 {
    for (i = 1; i <= NF; i++) col[$i] = i; print "series\tx\ty\tlow\thigh"; next }
  { print "mouth class\t" $1 "\t" $col["mouth"] "\t" $col["mouth_min"] "\t" $col["mouth_max"]
    print "12-set\t" $1 "\t" $col["acc12"] "\t" $col["acc12_min"] "\t" $col["acc12_max"] }
  END { if (whole != "") { split(whole, w, "\t")
    print "mouth, sentences\t200\t" w[1] "\t\t"; print "mouth, sentences\t1000\t" w[1] "\t\t"
    print "12-set, sentences\t200\t" w[2] "\t\t"; print "12-set, sentences\t1000\t" w[2] "\t\t" } }' \
  "$out/summary.tsv" > "$out/plot.tsv"
$mp plot "$out/plot.tsv" -o "$out/context.png" --force \
  --title "Accuracy against training context (VCC2016 dev)" \
  --x-label "training chunk (ms)" --y-label "accuracy (%)"
