#!/usr/bin/env bash
# Installs the Debian packages that building and testing Mouthpiece need, if missing:
# ALSA headers for cpal's microphone capture, pkg-config to find them, Chromium for the
# OBS page test (which skips without it), and Blender with NumPy (for its `aud` module) for
# the Blender add-on test (tools/blender-addon-test.sh; skips without them), and PulseAudio with
# its utilities and ALSA's pulse plugin for the sound-server tests (tools/pulse-harness.sh). apt's
# output goes to stderr: stdout stays for what the callers print.
# tools/test-bindings.sh (the C library and the Python package) needs valgrind and
# python3-venv; its abi3 wheel needs no Python headers.
set -euo pipefail
command -v cargo >/dev/null || { echo "Rust (cargo) is required: https://rustup.rs" >&2; exit 1; }
packages=(pkg-config libasound2-dev chromium valgrind python3-venv)
# A private sound server for `live` (crates/mouthpiece/tests/pulse_cli.rs).
packages+=(pulseaudio pulseaudio-utils libasound2-plugins)
# Blender's recommended packages are not needed headless.
no_recommends=(blender python3-numpy)
missing() {
  local p
  for p in "$@"; do
    dpkg -s "$p" >/dev/null 2>&1 || echo "$p"
  done
}
mapfile -t need < <(missing "${packages[@]}")
mapfile -t need_bare < <(missing "${no_recommends[@]}")
if [ $((${#need[@]} + ${#need_bare[@]})) -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq >&2
  if [ ${#need[@]} -gt 0 ]; then
    $SUDO apt-get install -y -qq "${need[@]}" >&2
  fi
  if [ ${#need_bare[@]} -gt 0 ]; then
    $SUDO apt-get install -y -qq --no-install-recommends "${need_bare[@]}" >&2
  fi
fi
