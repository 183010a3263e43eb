#!/usr/bin/env bash
# Experiment 1 of docs/experiments.md (the paper's Fig. 6): accuracy against the number of
# "hand-labelled" batches, with and without DTW augmentation.
# "Hand-labelled" = one recording per train sentence, from a fixed reference speaker per gender
# (SF1 for even-numbered sentences, SM1 for odd ones), the 162 sentences cut into 6 batches of 27.
# For k = 1..6 batches and every seed:
#   refs   trains on the k batches' reference recordings alone;
#   aug    trains on them plus their tracks carried by `mouthpiece augment` (DTW) onto the other
#          train speakers of the same gender (SF2 TF1, TM1 TM2);
#   own    (k = 6 only) the same recordings as aug, each with its own labels: the bound DTW
#          transfer could at best reach.
# The lookahead experiment's centred d = 6 runs are every train recording with its own labels
# (all 972, cross-gender ones included), the "full" line. Small sets get more epochs (as many as
# keep the updates of a 12-epoch run on all 972 recordings, at most MAX_EPOCHS), validation on the
# dev speakers' train sentences, scoring on their eval sentences.
#   $OUT/batches.tsv   condition k recordings minutes epochs seed acc12 mouth transitions
#   $OUT/summary.tsv, $OUT/batches.png
#   tools/experiments/batches.sh       (env: SHARED, OUT, SEEDS, MAX_EPOCHS, BASELINE, MP; jq)
source "$(dirname "$0")/common.sh" batches
max_epochs=${MAX_EPOCHS:-20}
baseline=${BASELINE:-$(dirname "$out")/lookahead}
runs=$out/batches.tsv
[ -f "$runs" ] ||
  printf 'condition\tk\trecordings\tminutes\tepochs\tseed\tacc12\tmouth\ttransitions\n' > "$runs"
train_speakers=SF1,SF2,TF1,SM1,TM1,TM2

# The references of batches 1..k, one corpus-relative recording per line.
mapfile -t sentences < <(ls "$corpus/train/SF1" | sed -n 's/\.flac$//p' | sort)
references() { # references K
  local i
  for ((i = 0; i < 27 * $1; i++)); do
    if ((i % 2 == 0)); then echo "SF1/${sentences[i]}"; else echo "SM1/${sentences[i]}"; fi
  done
}

augmented() { # augmented K: the folder of batches 1..k's references and their carried tracks
  local dir=$out/aug-k$1
  if [ ! -f "$dir/augment-report.json" ]; then
    references "$1" > "$out/references-k$1.txt"
    $mp augment "$corpus/train" --references "@$out/references-k$1.txt" --include-references \
      -o "$dir" --force --json > "$out/augment-k$1.json"
  fi
  echo "$dir"
}

# The audio files a training run on folder DIR (only the train speakers) uses.
audio_in() { find "$1" -name '*.flac' | grep -E "/($(echo "$train_speakers" | tr , '|'))/" | sort; }

run() { # run CONDITION K SEED
  local condition=$1 k=$2 seed=$3 dir files run_epochs
  grep -q "^$condition	$k	[^	]*	[^	]*	[^	]*	$seed	" "$runs" && return
  dir=$(augmented "$k")
  local model=$out/$condition-k$k-s$seed.safetensors data=()
  case $condition in
    refs) data=("$dir" --speakers SF1,SM1) ;;
    aug) data=("$dir" --speakers "$train_speakers") ;;
    own) # The same recordings from the corpus, with their own phone labels.
      mapfile -t data < <(audio_in "$dir" | sed "s|^$dir/|$corpus/train/|") ;;
  esac
  # As many epochs as keep the updates of a 12-epoch run on all 972 recordings.
  if [ "$condition" = refs ]; then files=$((27 * k)); else files=$(audio_in "$dir" | wc -l); fi
  run_epochs=$(( (12 * 972 + files - 1) / files ))
  ((run_epochs > max_epochs)) && run_epochs=$max_epochs
  $mp train "${data[@]}" --val "$corpus/train" --val-speakers TF2,SM2 "${recipe[@]}" \
    --epochs "$run_epochs" --seed "$seed" --cache "$out/cache" -o "$model" --force --quiet \
    > "$model.log"
  score "$model" dev
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$condition" "$k" "$(trained_on "$model")" "$run_epochs" \
    "$seed" "$(score_line "$model.dev.json")" >> "$runs"
}

for seed in $seeds; do
  for k in 1 2 3 4 5 6; do
    run refs "$k" "$seed"
    run aug "$k" "$seed"
  done
  run own 6 "$seed"
done

spread "$runs" 2 > "$out/summary.tsv"
column -t -s$'\t' "$out/summary.tsv"
full=$(awk -F'\t' '$1 == "centred" && $2 == 6' "$baseline/lookahead.tsv" 2>/dev/null |
  awk -F'\t' '{ a += $6; n++ } END { if (n) printf "%.2f", a / n }')
awk -F'\t' -v full="$full" 'NR == 1 {
    for (i = 1; i <= NF; i++) col[$i] = i; print "series\tx\ty\tlow\thigh"; next }
  { name = $1 == "refs" ? "references alone" : $1 == "aug" ? "with DTW" : "own labels, 453"
    print name "\t" $2 "\t" $col["mouth"] "\t" $col["mouth_min"] "\t" $col["mouth_max"] }
  END { if (full != "") { print "own labels, all 972\t1\t" full "\t\t"
                          print "own labels, all 972\t6\t" full "\t\t" } }' \
  "$out/summary.tsv" > "$out/plot.tsv"
$mp plot "$out/plot.tsv" -o "$out/batches.png" --force \
  --title "Mouth-class accuracy against labelled batches (VCC2016 dev)" \
  --x-label "labelled batches" --y-label "mouth-class accuracy (%)"
