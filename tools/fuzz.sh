#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 30), seeding its corpus from the repository's
# fixtures; long runs use e.g. `tools/fuzz.sh 3600`. `tools/fuzz.sh smoke` (what CI runs) makes a
# fixed number of runs from a fixed seed instead, so that it explores the same inputs every time
# and CI cannot fail by chance.
# Crashes are left in fuzz/artifacts/<target>/ and make the script fail.
# cargo-fuzz needs nightly features; RUSTC_BOOTSTRAP lets the stable toolchain provide them.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-30}
if [ "$seconds" = smoke ]; then
  limit=(-runs=3000 -seed=1); what="3000 runs, seed 1"
else
  limit=(-max_total_time="$seconds"); what="${seconds}s"
fi
export RUSTC_BOOTSTRAP=1
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked --version 0.13.2

seed() { # seed TARGET SELECTOR FILE...: copies files into the corpus with a selector byte first
  local target=$1 selector=$2; shift 2
  mkdir -p "fuzz/corpus/$target"
  for f in "$@"; do
    { printf "\\x$(printf %02x "$selector")"; cat "$f"; } > "fuzz/corpus/$target/seed-$selector-$(basename "$f")"
  done
}
seed audio_decode 0 fixtures/audio/*
seed cue_files 0 crates/mouthpiece-io/tests/data/rhubarb/*.tsv
seed cue_files 1 crates/mouthpiece-io/tests/data/rhubarb/*.json
seed cue_files 2 crates/mouthpiece-io/tests/data/rhubarb/*.xml fixtures/bad/labels/*.xml
seed cue_files 3 crates/mouthpiece-io/tests/data/rhubarb/*.dat
mkdir -p fuzz/corpus/textgrid fuzz/corpus/papagayo fuzz/corpus/model_file fuzz/corpus/engine_push
cp fixtures/librivox/*.TextGrid fuzz/corpus/textgrid/
cp crates/mouthpiece-io/tests/data/papagayo/*.pgo fuzz/corpus/papagayo/
head -c 4000 fixtures/audio/clip-16k.wav > fuzz/corpus/engine_push/seed-wav-bytes
# ws_message: a page's report (0), a handshake's Host, Origin, Authorization and query split at
# 0xFF (1), an event's bytes (2).
mkdir -p fuzz/corpus/ws_message
printf '\x00{"type":"report","displayed":[{"frame":0,"viseme":"Ah"}]}' > fuzz/corpus/ws_message/seed-report
printf '\x01127.0.0.1:7890\xffhttp://localhost:7890\xffBearer fuzz-token+1/%%\xffsize=3&token=fuzz-token%%2B1/%%25' \
  > fuzz/corpus/ws_message/seed-handshake
{ printf '\x02'; head -c 80 fixtures/audio/clip-16k.wav; } > fuzz/corpus/ws_message/seed-event

mkdir -p fuzz/corpus/script_align
cp fixtures/librivox/*.txt fuzz/corpus/script_align/
printf 'In 1984 [laughs] Zorbane said \xe2\x80\x9cdon\xe2\x80\x99t\xe2\x80\x9d (aside {beat]) 3.5%% 21st' > fuzz/corpus/script_align/seed-odd

targets=(audio_decode cue_files textgrid papagayo model_file engine_push ws_message script_align)
(cd fuzz && cargo fuzz build -O)
failed=0
for t in "${targets[@]}"; do
  log="fuzz/$t.log"
  if (cd fuzz && cargo fuzz run -O "$t" -- "${limit[@]}" -rss_limit_mb=2048 -timeout=20) >"$log" 2>&1; then
    echo "fuzz $t: ok, $(grep -Eo '^#[0-9]+' "$log" | tail -n 1 | tr -d '#') executions ($what)"
  else
    echo "fuzz $t: FAILED (see $log and fuzz/artifacts/$t/)"; tail -n 30 "$log"; failed=1
  fi
done
exit $failed
