#!/usr/bin/env bash
# Tests Mouthpiece's embeddings (run by tools/test.sh):
# - the C library: installs it with tools/install-c.sh into a scratch prefix, compiles the C
#   example (crates/mouthpiece-capi/examples/sync.c) with cc through pkg-config, shared and
#   static, checks that its cues equal `mouthpiece sync --live-model`'s for the bundled clip
#   (and `--dialog`'s with a script: transcript mode; `--recognise` those of `mouthpiece sync`,
#   phone recognition), and runs it under valgrind (create ->
#   push -> finish -> destroy, decoding and writing included; and transcript mode);
# - the Python package: a virtualenv (target/bindings-venv) with the pinned maturin, pytest and
#   NumPy of bindings/python/requirements-test.txt, the wheel built with maturin into the
#   workspace's target/, installed, and its pytest suite.
# Locally a missing tool (cc, pkg-config, valgrind, python3 with venv) skips with a note; under
# CI (.ci/run exports MOUTHPIECE_CI=1, after tools/deps.sh installed them) it fails instead.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
target=${CARGO_TARGET_DIR:-$root/target}
export CARGO_TARGET_DIR=$target
clip=fixtures/librivox/austen-0870.flac
# The clip's script with a word its reader does not say: a stretch falls back (and is named in
# a warning) whatever the phone models.
script=fixtures/dialog/austen-0870-ad-lib.txt

skip() {
  if [ -n "${MOUTHPIECE_CI:-}" ]; then
    echo "test-bindings: $1; CI needs it (tools/deps.sh installs valgrind and python3-venv)" >&2
    exit 1
  fi
  echo "test-bindings: skipped: $1 (tools/deps.sh installs valgrind and python3-venv)" >&2
  exit 0
}
for tool in cc pkg-config valgrind python3; do
  command -v "$tool" >/dev/null || skip "no $tool on PATH"
done
python3 -c 'import venv, ensurepip' 2>/dev/null || skip "python3 cannot make virtualenvs (python3-venv)"

passed=0
failed=0
check() {
  local name=$1
  shift
  if "$@"; then
    passed=$((passed + 1))
    echo "test-bindings: ok: $name"
  else
    failed=$((failed + 1))
    echo "test-bindings: FAILED: $name"
  fi
}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# --- C -------------------------------------------------------------------------------------
cargo build --release -p mouthpiece -p mouthpiece-capi >&2
# The bindings' built-in model is the live one (they stream): compare with sync's live model.
"$target/release/mouthpiece" sync --live-model -q "$clip" >"$work/cli.tsv"
"$target/release/mouthpiece" sync --live-model -q --dialog "$script" "$clip" >"$work/cli-dialog.tsv"
tools/install-c.sh "$work/prefix"
export PKG_CONFIG_PATH="$work/prefix/lib/pkgconfig${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
example=crates/mouthpiece-capi/examples/sync.c
# shellcheck disable=SC2046 # pkg-config's flags are meant to split
cc -std=c99 -Wall -Wextra -Werror "$example" $(pkg-config --cflags --libs mouthpiece) \
  -Wl,-rpath,"$work/prefix/lib" -o "$work/sync"
# Static: the archive itself (pkg-config would pick the shared library) and its Libs.private.
# shellcheck disable=SC2046
cc -std=c99 -Wall -Wextra -Werror "$example" $(pkg-config --cflags mouthpiece) \
  "$work/prefix/lib/libmouthpiece.a" $(pkg-config --static --libs-only-l mouthpiece | sed 's/-lmouthpiece//') \
  -o "$work/sync-static"

same_cues() { # PROGRAM [ARGS...]: its stdout equals `mouthpiece sync --live-model`'s
  "$@" >"$work/out.tsv" 2>"$work/err.log" || { cat "$work/err.log" >&2; return 1; }
  diff "$work/cli.tsv" "$work/out.tsv" >&2
}
check "C example, streamed in 10 ms blocks, prints mouthpiece sync --live-model's cues" same_cues "$work/sync" "$clip"
check "C example, mp_sync_file, prints mouthpiece sync --live-model's cues" same_cues "$work/sync" --offline "$clip"
check "C example linked statically" same_cues "$work/sync-static" "$clip"
same_recognised_cues() { # the C example's phone recognition prints `mouthpiece sync`'s cues
  "$target/release/mouthpiece" sync -q "$clip" >"$work/cli-recognised.tsv"
  "$work/sync" --recognise "$clip" >"$work/out.tsv" 2>"$work/err.log" || { cat "$work/err.log" >&2; return 1; }
  ! cmp -s "$work/cli.tsv" "$work/cli-recognised.tsv" && diff "$work/cli-recognised.tsv" "$work/out.tsv" >&2
}
check "C example, mp_sync_file_recognised, prints mouthpiece sync's cues" same_recognised_cues
same_dialog_cues() { # [PROGRAM PREFIX...]: the C example's transcript mode prints `mouthpiece sync --dialog`'s cues
  "$@" "$work/sync" --dialog "$script" "$clip" >"$work/out.tsv" 2>"$work/err.log" || { cat "$work/err.log" >&2; return 1; }
  ! cmp -s "$work/cli.tsv" "$work/cli-dialog.tsv" && diff "$work/cli-dialog.tsv" "$work/out.tsv" >&2 &&
    grep -q "does not fit the script" "$work/err.log"
}
check "C example, mp_sync_file_dialog, prints mouthpiece sync --live-model --dialog's cues and warnings" same_dialog_cues
refuses_a_script_not_utf8() {
  printf 'caf\351\n' >"$work/latin1.txt"
  ! "$work/sync" --dialog "$work/latin1.txt" "$clip" >/dev/null 2>"$work/err.log" &&
    grep -q "dialog: the script is not UTF-8 text" "$work/err.log"
}
check "C example reports a script that is not UTF-8" refuses_a_script_not_utf8
header_is_cxx() { # the header compiles as C++ (extern "C"), for C++ hosts
  # shellcheck disable=SC2046
  printf '#include <mouthpiece.h>\nint main() { return mp_version() == nullptr; }\n' |
    c++ -std=c++11 -Wall -Werror -x c++ $(pkg-config --cflags mouthpiece) -fsyntax-only -
}
if command -v c++ >/dev/null; then
  check "the header compiles as C++" header_is_cxx
else
  echo "test-bindings: note: no c++ on PATH; the header's C++ check is left out" >&2
fi
names_the_missing_file() {
  ! "$work/sync" "$work/missing.flac" >/dev/null 2>"$work/err.log" &&
    grep -q "missing.flac: file not found" "$work/err.log"
}
check "C example reports a missing file by name" names_the_missing_file
check "valgrind: no leak or invalid access over load, create, push, finish, write, destroy" \
  same_cues valgrind --leak-check=full --error-exitcode=1 --quiet \
  --suppressions=crates/mouthpiece-capi/valgrind.supp "$work/sync" "$clip"
check "valgrind: no leak or invalid access in transcript mode (script, phone model, alignment, windows)" \
  same_dialog_cues valgrind --leak-check=full --error-exitcode=1 --quiet \
  --suppressions=crates/mouthpiece-capi/valgrind.supp

# --- Python --------------------------------------------------------------------------------
venv=$target/bindings-venv
requirements=bindings/python/requirements-test.txt
if ! cmp -s "$requirements" "$venv/requirements-test.txt"; then
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check -r "$requirements" >&2
  cp "$requirements" "$venv/requirements-test.txt"
fi
cargo fmt --manifest-path bindings/python/Cargo.toml -- --check
PYO3_PYTHON="$venv/bin/python" cargo clippy --manifest-path bindings/python/Cargo.toml \
  --release --locked -- -D warnings 2>&1 | grep -v '^ *\(Compiling\|Checking\)' >&2
(cd bindings/python && "$venv/bin/maturin" build --release --locked --quiet --out "$work/wheels") >&2
"$venv/bin/pip" install --quiet --disable-pip-version-check --force-reinstall --no-deps \
  "$work"/wheels/mouthpiece-*.whl >&2
pytests() {
  MOUTHPIECE_CLI="$target/release/mouthpiece" "$venv/bin/python" -m pytest -q \
    -p no:cacheprovider bindings/python/tests
}
check "Python package: pytest suite" pytests

echo "test-bindings: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
