#!/usr/bin/env bash
# Installs the encoders and tools the fixture scripts (make_fixtures.sh, make_bad_inputs.sh)
# run, if missing: sox, flac, lame, oggenc and python3.
set -euo pipefail
need=()
command -v sox >/dev/null || need+=(sox)
command -v flac >/dev/null || need+=(flac)
command -v lame >/dev/null || need+=(lame)
command -v oggenc >/dev/null || need+=(vorbis-tools)
command -v python3 >/dev/null || need+=(python3)
if ((${#need[@]})); then
    echo "installing: ${need[*]}" >&2
    sudo_cmd=()
    [[ $(id -u) -ne 0 ]] && sudo_cmd=(sudo)
    "${sudo_cmd[@]}" apt-get update -qq
    "${sudo_cmd[@]}" apt-get install -y -qq "${need[@]}"
fi
