#!/usr/bin/env python3
"""Helpers of tools/experiments/pulse-path.sh (standard library only; 16 kHz mono 16-bit audio).

  pulse_path.py wav RAW OUT.wav             raw s16le (pacat) to WAV, trailing silence dropped
  pulse_path.py align ORIG.wav REC.wav OUT.wav
      REC aligned to ORIG (whole delay by cross-correlation, the fraction by a parabola through
      the peak); prints delay, gain, residual SNR and the top band's level (second difference)
  pulse_path.py differ A.tsv B.tsv          frames (24 fps) whose shapes differ
  pulse_path.py perturb ORIG.wav delay:D|gain:G OUT.wav
"""
import array
import math
import sys
import wave

RATE = 16000


def read(path):
    w = wave.open(path)
    assert w.getframerate() == RATE and w.getnchannels() == 1 and w.getsampwidth() == 2, path
    return [v / 32768.0 for v in array.array("h", w.readframes(w.getnframes()))]


def write(path, x):
    o = wave.open(path, "wb")
    o.setnchannels(1)
    o.setsampwidth(2)
    o.setframerate(RATE)
    o.writeframes(array.array("h", [max(-32768, min(32767, round(v * 32768))) for v in x]).tobytes())
    o.close()


def wav(raw, out):
    a = array.array("h", open(raw, "rb").read())
    end = len(a)
    while end > 0 and a[end - 1] == 0:
        end -= 1
    write(out, [v / 32768.0 for v in a[:end]])


def align(orig_path, rec_path, out):
    orig, rec = read(orig_path), read(rec_path)
    # Padded at both ends, so that the peak has neighbours even at no delay.
    pad = 16
    rec = [0.0] * pad + rec + [0.0] * max(0, len(orig) + 400 - len(rec))

    def xc(lag):
        if lag < 0:
            return 0.0
        return sum(a * b for a, b in zip(orig, rec[lag : lag + len(orig)]))

    env = lambda x: [sum(v * v for v in x[i : i + 160]) for i in range(0, len(x) - 160, 160)]
    eo, er = env(orig), env(rec)
    coarse = max(range(0, max(1, len(er) - len(eo))), key=lambda l: sum(a * b for a, b in zip(eo, er[l:])))
    vals = {l: xc(l) for l in range(max(0, coarse * 160 - 320), coarse * 160 + 320)}
    lag = max(vals, key=vals.get)
    ym, y0, yp = vals.get(lag - 1), vals[lag], vals.get(lag + 1)
    frac = 0.0
    if ym is not None and yp is not None and ym - 2 * y0 + yp != 0:
        frac = 0.5 * (ym - yp) / (ym - 2 * y0 + yp)
    seg = rec[lag : lag + len(orig)]
    lag -= pad
    gain = sum(a * b for a, b in zip(orig, seg)) / sum(a * a for a in orig)
    residual = sum((b - gain * a) ** 2 for a, b in zip(orig, seg))
    snr = 10 * math.log10(sum((gain * a) ** 2 for a in orig) / max(1e-20, residual))
    hp = lambda x: [x[i + 1] - 2 * x[i] + x[i - 1] for i in range(1, len(x) - 1)]
    top = 10 * math.log10(sum(v * v for v in hp(seg)) / sum((gain * v) ** 2 for v in hp(orig)))
    write(out, seg)
    return (
        f"delay {lag + frac:.2f} samples, gain {20 * math.log10(gain):+.2f} dB, residual SNR "
        f"{snr:.1f} dB, top band {top:+.2f} dB"
    )


def track(path, fps=24):
    cues = [(float(t), s) for t, s in (l.split("\t") for l in open(path).read().splitlines() if l)]
    out, k = [], 0
    while (k + 0.5) / fps < cues[-1][0]:
        out.append([s for t, s in cues if t <= (k + 0.5) / fps][-1])
        k += 1
    return out


def differ(a_path, b_path):
    a, b = track(a_path), track(b_path)
    n = min(len(a), len(b))
    return f"{sum(1 for i in range(n) if a[i] != b[i])} of {n} frames differ"


def delay(x, d, half=32):
    whole, frac = int(math.floor(d)), d - math.floor(d)
    kernel = []
    for k in range(-half, half + 1):
        t = k - frac
        sinc = 1.0 if t == 0 else math.sin(math.pi * t) / (math.pi * t)
        kernel.append(sinc * (0.5 + 0.5 * math.cos(math.pi * t / (half + 1))))
    y = []
    for n in range(len(x)):
        c = n - whole
        y.append(sum(kernel[k + half] * x[c - k] for k in range(-half, half + 1) if 0 <= c - k < len(x)))
    return y


def perturb(orig_path, change, out):
    x = read(orig_path)
    kind, value = change.split(":")
    write(out, delay(x, float(value)) if kind == "delay" else [float(value) * v for v in x])


if __name__ == "__main__":
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == "wav":
        wav(*args)
    elif cmd == "align":
        print(align(*args))
    elif cmd == "differ":
        print(differ(*args))
    elif cmd == "perturb":
        perturb(*args)
    else:
        sys.exit(__doc__)
