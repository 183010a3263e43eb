#!/usr/bin/env python3
"""End-to-end latency through a sound server: speech onsets played into the private PulseAudio
sink (tools/pulse-harness.sh) to the first non-rest viseme event read on `live --serve`'s
WebSocket, the server's own buffering included.

Run by tools/pulse-latency.sh inside the harness (PULSE_SERVER etc. set). A burst (the fixture
clip's first 0.6 s of speech) follows 1.5 s of silence, ROUNDS times, written in real time into
`pacat --latency-msec=10`; the time a burst's first sample is handed to pacat is the start, the
time its first non-Neutral event arrives on the socket the end. What it reports: the mean, p50
and max of end - start over the rounds, which include pacat's and the null sink's buffering, the
monitor source, the ALSA pulse plugin, the model's lookahead and the WebSocket.

Usage: pulse_latency.py MOUTHPIECE CLIP ROUNDS [LIVE ARGS...]   (standard library only)
"""
import base64
import json
import os
import socket
import statistics
import struct
import subprocess
import sys
import threading
import time
import wave

RATE = 16000
BLOCK = 160  # 10 ms blocks written to pacat


def websocket(port):
    """A minimal RFC 6455 client: the handshake, then text frames (the server never masks)."""
    s = socket.create_connection(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall(
        (
            f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        ).encode()
    )
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)
    assert b" 101 " in head.split(b"\r\n")[0], head
    f = s.makefile("rb")

    def messages():
        while True:
            b0, b1 = f.read(2)
            n = b1 & 0x7F
            if n == 126:
                n = struct.unpack(">H", f.read(2))[0]
            elif n == 127:
                n = struct.unpack(">Q", f.read(8))[0]
            payload = f.read(n)
            if b0 & 0x0F == 1:
                yield time.monotonic(), json.loads(payload)
            elif b0 & 0x0F == 8:
                return

    return messages()


def main():
    mouthpiece, clip, rounds = sys.argv[1], sys.argv[2], int(sys.argv[3])
    w = wave.open(clip)
    assert w.getframerate() == RATE and w.getnchannels() == 1 and w.getsampwidth() == 2
    burst = w.readframes(int(0.6 * RATE))
    silence = bytes(2 * int(1.5 * RATE))
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    live = subprocess.Popen(
        [mouthpiece, "live", "--quiet", "--serve", f"127.0.0.1:{port}", *sys.argv[4:]],
        stderr=subprocess.PIPE,
        text=True,
    )
    for line in live.stderr:
        if "serving the OBS page" in line:
            break
    threading.Thread(target=lambda: [None for _ in live.stderr], daemon=True).start()
    time.sleep(2)  # the device opens after the server
    events = websocket(port)
    onsets = []
    player = subprocess.Popen(
        ["pacat", "--playback", "--raw", "--rate=16000", "--channels=1", "--format=s16le",
         "--latency-msec=10", "--device=mouthpiece_test"],
        stdin=subprocess.PIPE,
    )

    def play():
        t0 = time.monotonic()
        written = 0
        for _ in range(rounds):
            for chunk, is_burst in ((silence, False), (burst, True)):
                for i in range(0, len(chunk), 2 * BLOCK):
                    # Pace the writes: pacat must not buffer ahead of real time.
                    due = t0 + written / RATE
                    time.sleep(max(0.0, due - time.monotonic()))
                    if is_burst and i == 0:
                        onsets.append(time.monotonic())
                    player.stdin.write(chunk[i : i + 2 * BLOCK])
                    player.stdin.flush()
                    written += len(chunk[i : i + 2 * BLOCK]) // 2
        player.stdin.write(silence)
        player.stdin.close()

    threading.Thread(target=play, daemon=True).start()
    arrivals = []
    speaking = False
    last_voiced = 0
    for at, msg in events:
        if msg.get("type") != "viseme":
            continue
        is_rest = msg["viseme"] == "Neutral"
        if not is_rest and not speaking and len(arrivals) < len(onsets):
            arrivals.append(at)
        # A burst is over once rest has held for half a second (12 frames).
        speaking = not is_rest or (speaking and msg["frame"] - last_voiced < 12)
        if not is_rest:
            last_voiced = msg["frame"]
        if len(arrivals) == rounds:
            break
    player.wait()
    live.send_signal(2)
    live.wait(timeout=30)
    lat = [1000 * (a - o) for a, o in zip(arrivals, onsets)]
    print(f"rounds: {len(lat)} of {rounds}; live {' '.join(sys.argv[4:]) or '(defaults)'}")
    print(
        f"speech onset into the sink -> first viseme on the WebSocket: mean {statistics.mean(lat):.0f} ms, "
        f"p50 {statistics.median(lat):.0f} ms, min {min(lat):.0f} ms, max {max(lat):.0f} ms"
    )


if __name__ == "__main__":
    main()
