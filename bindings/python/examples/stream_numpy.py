"""Streams audio from a numpy array in 10 ms blocks, as a microphone callback would, and prints
each change of mouth shape as it happens, with the engine's latency.

    python stream_numpy.py clip.flac
"""

import sys

import mouthpiece


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    samples, rate = mouthpiece.load_audio(sys.argv[1])  # float32 at 16 kHz; any array works
    stream = mouthpiece.LipSync(sample_rate=rate, fps=24)
    print(f"latency {stream.latency_ms:.1f} ms", file=sys.stderr)
    block = rate // 100  # 10 ms
    shown = None

    def show(events):
        nonlocal shown
        for event in events:
            if event.viseme != shown:
                shown = event.viseme
                print(f"{event.time:7.3f} s  {event.viseme:8} ({event.shape('rhubarb')})")

    for start in range(0, len(samples), block):
        show(stream.push(samples[start : start + block]))
    show(stream.finish())
    return 0


if __name__ == "__main__":
    sys.exit(main())
