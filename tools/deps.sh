#!/usr/bin/env bash
# Installs the Debian packages that building and testing Mouthpiece need, if missing:
# ALSA headers for cpal's microphone capture, pkg-config to find them, and Chromium for the
# OBS page test (which skips without it).
set -euo pipefail
command -v cargo >/dev/null || { echo "Rust (cargo) is required: https://rustup.rs" >&2; exit 1; }
packages=(pkg-config libasound2-dev chromium)
need=()
for p in "${packages[@]}"; do
  dpkg -s "$p" >/dev/null 2>&1 || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  if [ "$(id -u)" -eq 0 ]; then SUDO=""; else SUDO="sudo"; fi
  $SUDO apt-get update -qq && $SUDO apt-get install -y -qq "${need[@]}"
fi
