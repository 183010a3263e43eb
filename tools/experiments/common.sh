# Sourced by the experiment scripts: the repository root as working directory, the corpus, the
# output folder out=${OUT:-target/experiments/NAME}, the seeds and epoch limit, and a fresh
# release build of the binary in $mp (or the binary $MP, unbuilt: a copy keeps long runs on one
# build while the tree changes).   Usage: source tools/experiments/common.sh NAME
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
shared=${SHARED:-../shared}
corpus=$shared/corpora/vcc2016
out=${OUT:-target/experiments/$1}
seeds=${SEEDS:-"1 2 3"}
epochs=${EPOCHS:-12}
mkdir -p "$out"
# The recipe of every experiment run: the `default` recipe's optimiser on whole sentences with
# 200 hidden units, without signal augmentation or weight averaging, as it was when
# docs/experiments.md's runs were made (a later --set, e.g. context.sh's chunk_steps, overrides
# these).
recipe=(--augment none --set weight_average=null --set chunk_steps=null --set hidden=200)
if [ -n "${MP:-}" ]; then
  mp=$MP
else
  cargo build --release -p mouthpiece
  mp=target/release/mouthpiece
fi

# score MODEL NAME [EVAL FLAGS...]: the full engine on the dev speakers' eval sentences, the
# report kept as MODEL.NAME.json.
score() {
  local model=$1 name=$2
  shift 2
  $mp eval --model "$model" "$corpus/eval" --speakers TF2,SM2 --quiet --json "$@" \
    > "$model.$name.json"
}

# score_line JSON: "acc12<TAB>mouth<TAB>transition ratio" of an eval report, in percent.
score_line() {
  jq -r '.systems[0].overall | [.acc12, .acc_mouth_class, .transition_ratio] | @tsv' "$1" |
    awk '{ printf "%.1f\t%.1f\t%.2f\n", 100 * $1, 100 * $2, $3 }'
}

# trained_on MODEL: "files<TAB>minutes" of the data MODEL was trained on (its provenance).
trained_on() {
  $mp info --model "$1" | sed -n 's/^provenance: *data: //p' | jq -r '[.files, .minutes] | @tsv'
}

# spread TABLE NKEYS: one line per distinct value of the first NKEYS columns (first-seen order)
# with the number of runs and the mean, min and max of every later column but `seed`.
spread() {
  awk -F'\t' -v nk="$2" '
    NR == 1 { for (i = 1; i <= NF; i++) name[i] = $i; nf = NF; next }
    { k = $1; for (i = 2; i <= nk; i++) k = k "\t" $i
      if (!(k in n)) order[++keys] = k
      n[k]++
      for (i = nk + 1; i <= nf; i++) {
        if (name[i] == "seed") continue
        sum[k, i] += $i
        if (n[k] == 1 || $i + 0 < lo[k, i]) lo[k, i] = $i + 0
        if (n[k] == 1 || $i + 0 > hi[k, i]) hi[k, i] = $i + 0
      } }
    END {
      head = name[1]; for (i = 2; i <= nk; i++) head = head "\t" name[i]
      head = head "\truns"
      for (i = nk + 1; i <= nf; i++) if (name[i] != "seed") head = head "\t" name[i] "\t" name[i] "_min\t" name[i] "_max"
      print head
      for (j = 1; j <= keys; j++) {
        k = order[j]; line = k "\t" n[k]
        for (i = nk + 1; i <= nf; i++) if (name[i] != "seed")
          line = line sprintf("\t%.2f\t%g\t%g", sum[k, i] / n[k], lo[k, i], hi[k, i])
        print line
      } }' "$1"
}
