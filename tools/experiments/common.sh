# Sourced by the experiment scripts: the repository root as working directory, the corpus, the
# output folder out=${OUT:-target/experiments/NAME}, the seeds and epoch limit, and a fresh
# release build of the binary in $mp.   Usage: source tools/experiments/common.sh NAME
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
shared=${SHARED:-../shared}
corpus=$shared/corpora/vcc2016
out=${OUT:-target/experiments/$1}
seeds=${SEEDS:-"1 2 3"}
epochs=${EPOCHS:-12}
mkdir -p "$out"
cargo build --release -p mouthpiece
mp=target/release/mouthpiece
