#!/usr/bin/env bash
# Scores MODEL on the VCC2016 dev speakers' held-out sentences clean and under the standard
# listening conditions (white and babble noise at 20 dB SNR, a 0.6 s room, the telephone band),
# one markdown table row per condition: condition | 12-set | mouth class | transition ratio.
#   tools/eval-conditions.sh MODEL [SHARED_DIR] [-- EVAL_ARGS...]   (SHARED_DIR defaults to ../shared;
#   EVAL_ARGS go to every `mouthpiece eval`, e.g. `-- --closed-lips 1`)
# MODEL `recognition` scores phone recognition (sync's default) instead of a lip-sync model file:
#   tools/eval-conditions.sh recognition -- --phone-model P1 --phone-model P2
# Uses target/release/mouthpiece (MOUTHPIECE=... to use another binary).
set -euo pipefail
model=${1:?usage: tools/eval-conditions.sh MODEL [SHARED_DIR] [-- EVAL_ARGS...]}
shift
shared=$(dirname "$0")/../../shared
if [[ $# -gt 0 && $1 != -- ]]; then
  shared=$1
  shift
fi
[[ ${1:-} == -- ]] && shift
bin=${MOUTHPIECE:-$(dirname "$0")/../target/release/mouthpiece}
echo "| condition | 12-set | mouth class | transitions |"
echo "|---|---|---|---|"
engine=(--model "$model")
[[ $model == recognition ]] && engine=(--recognition)
for condition in clean white20 babble20 reverb0.6 phone; do
  "$bin" eval "${engine[@]}" "$shared/corpora/vcc2016/eval" --speakers TF2,SM2 \
    --degrade "$condition" --quiet "$@" |
    awk -v c="$condition" '$1 == "overall" { print "| " c " | " $5 " | " $6 " | " $8 " |" }'
done
