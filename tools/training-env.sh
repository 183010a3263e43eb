# Sourced by the training scripts (train-default-model.sh, train-phone-model.sh) from the
# repository root, with the default output folder as its argument: sets `shared` and `corpus`
# (VCC2016 in ../shared or $SHARED), `out` ($OUT or the default, created) and `mp`, a freshly
# built release binary.
shared=${SHARED:-../shared}
corpus=$shared/corpora/vcc2016
out=${OUT:-$1}
mkdir -p "$out"
cargo build --release -p mouthpiece
mp=target/release/mouthpiece
