"""Cost of streaming through the Python package: 10 ms blocks pushed into mouthpiece.LipSync
(the built-in model, 256 hidden units), as a microphone callback would push them: the median
over 5 runs of the mean time per push, beside the Rust engine's time per hop read from
criterion's output (CRITERION_OUTPUT). Run by tools/bench-python-stream.sh.

    python bench_python_stream.py CLIP CRITERION_OUTPUT
"""

import re
import sys
import time

import numpy as np

import mouthpiece

BLOCKS = 3000  # 30 s of audio per run


def main() -> int:
    samples, rate = mouthpiece.load_audio(sys.argv[1])
    block = rate // 100
    blocks = [samples[i : i + block] for i in range(0, len(samples) - block + 1, block)]
    stream = mouthpiece.LipSync(sample_rate=rate)
    for b in blocks[:100]:  # past the start-up frames, as the Rust benchmark warms up
        stream.push(b)
    runs = []
    for _ in range(5):
        start = time.perf_counter_ns()
        for i in range(BLOCKS):
            stream.push(blocks[i % len(blocks)])
        runs.append((time.perf_counter_ns() - start) / BLOCKS / 1000)
    python = float(np.median(runs))
    with open(sys.argv[2], encoding="utf-8") as f:
        # criterion: "time:   [low unit median unit high unit]"
        value, unit = re.search(r"time:\s*\[\S+ \S+ (\S+) (\S+)", f.read()).groups()
    rust = float(value) * {"ns": 1e-3, "µs": 1.0, "us": 1.0, "ms": 1e3}[unit]
    print(f"Rust engine, one 10 ms hop:        {rust:.1f} µs")
    print(f"Python LipSync.push, 10 ms block:  {python:.1f} µs")
    print(f"ratio:                             {python / rust:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
