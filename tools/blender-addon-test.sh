#!/usr/bin/env bash
# Runs the Blender add-on "Rhubarb Lipsync NG" 1.8.1 (../shared/third-party) with Mouthpiece's
# `rhubarb` as its executable, in Blender run headless: the add-on's own tests that drive the
# executable, and an end-to-end scene (tools/blender_addon_test.py says which and how).
#
#   tools/blender-addon-test.sh [RHUBARB]     (default: target/release/rhubarb)
#
# Needs `blender` and python3-numpy (tools/deps.sh installs them) and ../shared. The add-on is
# copied to a temporary folder (../shared is read-only), and "drop-in" is literal: our
# executable goes where the add-on ships Rhubarb's, rhubarb_lipsync/bin/rhubarb.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
rhubarb="$(realpath "${1:-$root/target/release/rhubarb}")"
addon_src="$root/../shared/third-party/blender_rhubarb_lipsync_ng-1.8.1"
[ -x "$rhubarb" ] || { echo "no rhubarb executable at $rhubarb" >&2; exit 2; }
[ -d "$addon_src" ] || { echo "the add-on is missing: $addon_src" >&2; exit 2; }
command -v blender >/dev/null || { echo "blender is not installed (tools/deps.sh)" >&2; exit 2; }

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp -r "$addon_src" "$work/addon"
chmod -R u+w "$work/addon"
mkdir -p "$work/addon/rhubarb_lipsync/bin"
cp "$rhubarb" "$work/addon/rhubarb_lipsync/bin/rhubarb"
# A private Blender profile, so the user's add-ons and preferences stay out of it.
export HOME="$work/home" BLENDER_USER_CONFIG="$work/home/config" BLENDER_USER_SCRIPTS="$work/home/scripts"
mkdir -p "$BLENDER_USER_CONFIG" "$BLENDER_USER_SCRIPTS"
cd "$work"
blender -b --factory-startup -noaudio --python-exit-code 1 \
  --python "$root/tools/blender_addon_test.py" -- "$work/addon"
