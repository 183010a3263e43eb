#!/usr/bin/env bash
# Experiment 2 of docs/experiments.md: accuracy against algorithmic latency.
# Trains the train split (no signal augmentation, at most EPOCHS epochs) with temporal shift
# d in DS and seeds in SEEDS, plus d = 0 with past-only feature derivatives (no lookahead at
# all), scores each on the dev speakers' eval sentences, and writes
#   $OUT/lookahead.tsv   one row per run: variant d latency_ms seed acc12 mouth transitions
#   $OUT/summary.tsv     per variant: mean, min and max over seeds (the table and the plot)
#   $OUT/lookahead.png   mouth-class and 12-set accuracy against latency (mouthpiece plot)
#   tools/experiments/lookahead.sh        (env: SHARED, OUT, DS, SEEDS, EPOCHS)
source "$(dirname "$0")/common.sh" lookahead
ds=${DS:-"0 2 4 6 8 10"}
runs=$out/lookahead.tsv
[ -f "$runs" ] || printf 'variant\td\tlatency_ms\tseed\tacc12\tmouth\ttransitions\n' > "$runs"

run() { # run VARIANT D SEED [TRAIN FLAGS...]
  local variant=$1 d=$2 seed=$3; shift 3
  local model=$out/$variant-d$d-s$seed.safetensors
  if grep -q "^$variant	$d	[^	]*	$seed	" "$runs"; then return; fi
  $mp train "$corpus/train" --speakers SF1,SF2,TF1,SM1,TM1,TM2 --val-speakers TF2,SM2 \
    --augment none --epochs "$epochs" --seed "$seed" --set shift="$d" "$@" \
    --cache "$out/cache" -o "$model" --force --quiet > "$model.log"
  local latency
  latency=$($mp info --model "$model" | awk '$1 == "latency:" { print $2 }')
  $mp eval --model "$model" "$corpus/eval" --speakers TF2,SM2 --quiet |
    awk -v v="$variant" -v d="$d" -v l="$latency" -v s="$seed" \
      '$1 == "overall" { gsub("%", ""); print v "\t" d "\t" l "\t" s "\t" $5 "\t" $6 "\t" $8 }' >> "$runs"
}

for seed in $seeds; do
  run past-only 0 "$seed" --past-only-deltas
  for d in $ds; do run centred "$d" "$seed"; done
done

# Mean, min and max over seeds per variant and d.
awk -F'\t' 'NR > 1 {
    k = $1 "\t" $2 "\t" $3; n[k]++; a[k] += $5; m[k] += $6
    if (!(k in a_lo) || $5 < a_lo[k]) a_lo[k] = $5; if (!(k in a_hi) || $5 > a_hi[k]) a_hi[k] = $5
    if (!(k in m_lo) || $6 < m_lo[k]) m_lo[k] = $6; if (!(k in m_hi) || $6 > m_hi[k]) m_hi[k] = $6
  } END {
    print "variant\td\tlatency_ms\tseeds\tacc12\tacc12_min\tacc12_max\tmouth\tmouth_min\tmouth_max"
    for (k in n) printf "%s\t%d\t%.1f\t%.1f\t%.1f\t%.1f\t%.1f\t%.1f\n", k, n[k], a[k] / n[k], a_lo[k], a_hi[k], m[k] / n[k], m_lo[k], m_hi[k]
  }' "$runs" | sort -t$'\t' -k3,3n > "$out/summary.tsv"
column -t -s$'\t' "$out/summary.tsv"

# The plot: one series per accuracy, x = latency, error bars min..max over seeds.
awk -F'\t' 'NR == 1 { print "series\tx\ty\tlow\thigh"; next }
  { p = ($1 == "past-only") ? ", past-only" : ""
    print "mouth class" p "\t" $3 "\t" $8 "\t" $9 "\t" $10
    print "12-set" p "\t" $3 "\t" $5 "\t" $6 "\t" $7 }' "$out/summary.tsv" > "$out/plot.tsv"
if $mp plot --help > /dev/null 2>&1; then
  $mp plot "$out/plot.tsv" -o "$out/lookahead.png" --force --title "Accuracy against latency (VCC2016 dev)" \
    --x-label "algorithmic latency (ms)" --y-label "accuracy (%)"
fi
