#!/usr/bin/env bash
# A private PulseAudio server for testing `mouthpiece live` on a real sound stack, without a
# desktop session (it runs as root in CI): a null sink whose monitor is the default source, and
# an ALSA configuration of its own that routes ALSA's `default` (cpal's ALSA host) to it through
# libasound2-plugins' `pulse` PCM. Nothing of the system's or the user's PulseAudio or ALSA setup
# is read or changed: everything lives in DIR.
#
#   tools/pulse-harness.sh start DIR [RATE [CHANNELS [RESAMPLE_METHOD]]]   (default 48000 2)
#   tools/pulse-harness.sh env DIR            the variables a client needs, as `export` lines
#   tools/pulse-harness.sh play DIR FILE      paplay FILE into the sink (waits until it is played)
#   tools/pulse-harness.sh unload-source DIR  remove the sink and its monitor (a device unplugged)
#   tools/pulse-harness.sh load-source DIR    put them back, with the same settings
#   tools/pulse-harness.sh stop DIR           stop the server and delete DIR
#   tools/pulse-harness.sh run [RATE [CHANNELS]] -- CMD...   all of it around CMD, cleaned up on exit
#
# `pulseaudio`, `pulseaudio-utils` and `libasound2-plugins` are installed by tools/deps.sh.
set -euo pipefail

SINK=mouthpiece_test

die() {
  echo "pulse-harness: $*" >&2
  exit 1
}

env_of() {
  local dir=$1
  cat <<EOF
export PULSE_SERVER=unix:$dir/native
export PULSE_CLIENTCONFIG=$dir/client.conf
export PULSE_RUNTIME_PATH=$dir/runtime
export PULSE_STATE_PATH=$dir/state
export PULSE_COOKIE=$dir/cookie
export ALSA_CONFIG_PATH=/usr/share/alsa/alsa.conf:$dir/asound.conf
EOF
}

# Loads the environment of DIR into this shell.
use_env() {
  [ -S "$1/native" ] || die "no server running in $1 (start it first)"
  eval "$(env_of "$1")"
}

sink_args() {
  local dir=$1
  echo "sink_name=$SINK rate=$(cat "$dir/rate") channels=$(cat "$dir/channels") sink_properties=device.description=Mouthpiece-test"
}

start() {
  local dir=$1 rate=${2:-48000} channels=${3:-2} method=${4:-}
  command -v pulseaudio >/dev/null || die "pulseaudio is not installed (tools/deps.sh installs it)"
  [ -f /usr/lib/x86_64-linux-gnu/alsa-lib/libasound_module_pcm_pulse.so ] \
    || compgen -G "/usr/lib/*/alsa-lib/libasound_module_pcm_pulse.so" >/dev/null \
    || die "ALSA's pulse plugin is missing (libasound2-plugins; tools/deps.sh installs it)"
  mkdir -p "$dir/runtime" "$dir/state"
  dir=$(cd "$dir" && pwd)
  echo "$rate" >"$dir/rate"
  echo "$channels" >"$dir/channels"
  echo "autospawn = no" >"$dir/client.conf"
  # alsa.conf reads this file after the system's: `default` becomes the private server.
  cat >"$dir/asound.conf" <<EOF
pcm.!default { type pulse server "unix:$dir/native" }
ctl.!default { type pulse server "unix:$dir/native" }
EOF
  cat >"$dir/server.pa" <<EOF
load-module module-native-protocol-unix auth-anonymous=1 socket=$dir/native
load-module module-null-sink $(sink_args "$dir")
set-default-sink $SINK
set-default-source $SINK.monitor
EOF
  local extra=()
  [ -n "$method" ] && extra+=("--resample-method=$method")
  # -n: none of the system's startup script; as root without --system PulseAudio only warns.
  # It exits by itself once idle for 2 minutes, should whoever started it die without `stop`.
  (
    eval "$(env_of "$dir")"
    HOME=$dir exec pulseaudio -n -F "$dir/server.pa" --daemonize=no --exit-idle-time=120 \
      --use-pid-file=no --disable-shm=yes --log-target=file:"$dir/server.log" "${extra[@]}" \
      </dev/null >/dev/null 2>&1
  ) &
  echo $! >"$dir/pid"
  local i
  for i in $(seq 100); do
    if [ -S "$dir/native" ] && (use_env "$dir" && pactl info >/dev/null 2>&1); then
      (use_env "$dir" && pactl list short modules | awk '/module-null-sink/ {print $1}') >"$dir/sink.module"
      return 0
    fi
    kill -0 "$(cat "$dir/pid")" 2>/dev/null || die "pulseaudio exited at start: $(tail -5 "$dir/server.log" 2>/dev/null)"
    sleep 0.1
  done
  die "pulseaudio did not answer within 10 s"
}

stop() {
  local dir=$1
  [ -f "$dir/pid" ] || return 0
  local pid
  pid=$(cat "$dir/pid")
  kill "$pid" 2>/dev/null || true
  for _ in $(seq 50); do
    kill -0 "$pid" 2>/dev/null || break
    sleep 0.1
  done
  kill -9 "$pid" 2>/dev/null || true
  rm -rf "$dir"
}

play() {
  local dir=$1 file=$2
  use_env "$dir"
  paplay --device="$SINK" "$file"
}

unload_source() {
  local dir=$1
  use_env "$dir"
  pactl unload-module "$(cat "$dir/sink.module")"
}

load_source() {
  local dir=$1
  use_env "$dir"
  # shellcheck disable=SC2046 # the arguments are words on purpose
  pactl load-module module-null-sink $(sink_args "$dir") >"$dir/sink.module"
  pactl set-default-sink "$SINK"
  pactl set-default-source "$SINK.monitor"
}

run() {
  local rate=48000 channels=2
  [ "${1:-}" != "--" ] && { rate=$1; shift; }
  [ "${1:-}" != "--" ] && { channels=$1; shift; }
  [ "${1:-}" = "--" ] || die "usage: run [RATE [CHANNELS]] -- CMD..."
  shift
  # Global: the EXIT trap runs after this function has returned.
  run_dir=$(mktemp -d "${TMPDIR:-/tmp}/pulse-harness.XXXXXX")
  trap 'stop "$run_dir"' EXIT
  trap 'exit 130' INT TERM
  start "$run_dir" "$rate" "$channels"
  eval "$(env_of "$run_dir")"
  export PULSE_HARNESS_DIR=$run_dir
  "$@"
}

cmd=${1:-}
shift || true
case "$cmd" in
  start) start "$@" ;;
  env) env_of "$(cd "$1" && pwd)" ;;
  play) play "$@" ;;
  unload-source) unload_source "$@" ;;
  load-source) load_source "$@" ;;
  stop) stop "$@" ;;
  run) run "$@" ;;
  *) die "usage: $0 start|env|play|unload-source|load-source|stop|run (see the script's header)" ;;
esac
