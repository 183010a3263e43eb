#!/usr/bin/env bash
# Writes the bad-input corpus fixtures/bad/ (audio, label and model files that are empty,
# truncated, corrupt, oddly formatted or just unusual), from nothing: every signal is synthetic
# (tones with a syllable-rate envelope), so the corpus contains no third-party material.
#
# Usage: tools/make_bad_inputs.sh            (from anywhere inside the repository)
#
# What each file is and what Mouthpiece must do with it: fixtures/README.md and
# docs/reliability.md ("Bad input"); the checks are the tests `bad_inputs` of mouthpiece-io
# and `bad_inputs_cli` of mouthpiece. Inputs too big for git (hours of audio) are written by
# those tests at run time.
#
# Deterministic: no dither, fixed pseudo-random seeds and Ogg serial numbers; MP3 and Vorbis
# bytes may still differ between encoder versions (lame 3.100, vorbis-tools 1.4.2, flac 1.4.2
# made the committed ones), and the tests rely on properties, never on exact bytes.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="$root/fixtures/bad"

"$root/tools/install-encoders.sh"

rm -rf "$out"
mkdir -p "$out/audio" "$out/labels" "$out/models"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT

# 1. Everything that is easiest to write byte by byte: WAV variants, labels, models, and the
#    synthetic sources the encoders below start from.
python3 - "$out" "$tmp" "$root/models/default.safetensors" <<'EOF'
import json, math, os, random, struct, sys

out, tmp, default_model = sys.argv[1], sys.argv[2], sys.argv[3]
A, L, M = f"{out}/audio", f"{out}/labels", f"{out}/models"


def voice(n, rate, amp=0.5, breath=0.0, seed=1):
    """A speech-like synthetic signal: a 140 Hz tone with harmonics, 4 Hz syllable envelope,
    and optionally some noise (which makes compressed files realistically large)."""
    noise = random.Random(seed)
    s = []
    for k in range(n):
        t = k / rate
        env = max(0.0, math.sin(2 * math.pi * 2 * t)) ** 0.5
        x = sum(math.sin(2 * math.pi * 140 * h * t) / h for h in (1, 2, 3, 5))
        s.append(amp * env * x / 1.9 + breath * noise.uniform(-1, 1))
    return s


def chunk(cid, data):
    pad = b"\0" if len(data) % 2 else b""
    return cid + struct.pack("<I", len(data)) + data + pad


def wav_bytes(frames, rate, channels, fmt="s16", tag=None, data_size=None, extra=b""):
    """frames: list of per-frame tuples of floats in [-1, 1] (or raw values for floats)."""
    width = {"u8": 1, "s16": 2, "s24": 3, "s32": 4, "f32": 4, "f64": 8}[fmt]
    payload = bytearray()
    for fr in frames:
        for x in fr:
            if fmt == "u8":
                payload += bytes([max(0, min(255, round(128 + x * 127)))])
            elif fmt == "s16":
                payload += struct.pack("<h", max(-32768, min(32767, round(x * 32767))))
            elif fmt == "s24":
                payload += struct.pack("<i", max(-(1 << 23), min((1 << 23) - 1, round(x * 8388607))))[:3]
            elif fmt == "s32":
                payload += struct.pack("<i", max(-(1 << 31), min((1 << 31) - 1, round(x * 2147483647))))
            elif fmt == "f32":
                payload += struct.pack("<f", x)
            else:
                payload += struct.pack("<d", x)
    if tag is None:
        tag = 3 if fmt.startswith("f") else 1
    block = channels * width
    if channels > 2 or fmt == "s24":
        # WAVE_FORMAT_EXTENSIBLE, as recorders write for more than two channels.
        sub = (b"\x03" if fmt.startswith("f") else b"\x01") + b"\0\0\0\0\0\x10\0\x80\0\0\xaa\0\x38\x9b\x71"
        mask = (1 << channels) - 1
        fmt_chunk = struct.pack("<HHIIHHHHI", 0xFFFE, channels, rate, rate * block, block,
                                width * 8, 22, width * 8, mask) + sub
    else:
        fmt_chunk = struct.pack("<HHIIHH", tag, channels, rate, (rate * block) & 0xFFFFFFFF,
                                block, width * 8)
    size = len(payload) if data_size is None else data_size
    body = b"WAVE" + chunk(b"fmt ", fmt_chunk) + extra + b"data" + struct.pack("<I", size) + bytes(payload)
    return b"RIFF" + struct.pack("<I", (4 + len(body)) & 0xFFFFFFFF) + body


def write(path, data):
    with open(path, "wb") as f:
        f.write(data)


def mono(samples):
    return [(x,) for x in samples]


rng = random.Random(6)
R = 16000
half = voice(R // 2, R)  # 0.5 s

# --- Sources for the encoders (not part of the corpus).
write(f"{tmp}/voice-3s.wav", wav_bytes(mono(voice(3 * R, R, breath=0.05)), R, 1))
with open(f"{tmp}/voice-half.raw", "wb") as f:
    f.write(wav_bytes(mono(half), R, 1)[44:])
write(f"{tmp}/voice-22k.wav", wav_bytes(mono(voice(22050 // 2, 22050)), 22050, 1))
write(f"{tmp}/voice-500k.wav", wav_bytes(mono(voice(5000, 500000)), 500000, 1))

# --- Empty and truncated.
for ext in ("wav", "flac", "mp3", "ogg"):
    write(f"{A}/zero-bytes.{ext}", b"")
write(f"{A}/header-only.wav", wav_bytes([], R, 1))
good = wav_bytes(mono(half), R, 1)
write(f"{A}/truncated-header.wav", good[:20])
write(f"{A}/truncated-data.wav", good[: 44 + 4000])  # header promises 0.5 s, 0.125 s there
write(f"{A}/odd-byte-count.wav", good[:-1])  # the last sample is half there

# --- Wrong headers.
write(f"{A}/riff-not-wave.wav", good[:8] + b"AVI " + good[12:])
no_fmt = b"WAVE" + chunk(b"data", bytes(2 * 800))
write(f"{A}/no-fmt-chunk.wav", b"RIFF" + struct.pack("<I", len(no_fmt)) + no_fmt)
write(f"{A}/zero-channels.wav", wav_bytes([()] * 100, R, 0))
bad_bits = bytearray(good)
bad_bits[34:36] = struct.pack("<H", 12)  # 12 bits per sample in a 16-bit block
write(f"{A}/bits-12.wav", bytes(bad_bits))
write(f"{A}/wma-in-wav.wav", wav_bytes(mono(half[:800]), R, 1, tag=0x161))
# Length fields that are placeholders: as ffmpeg writes to a pipe (both 0xFFFFFFFF), and as a
# recorder leaves them when it stops before finishing the header (both 0).
ffmpeg = bytearray(wav_bytes(mono(half), R, 1, data_size=0xFFFFFFFF))
ffmpeg[4:8] = b"\xff\xff\xff\xff"
write(f"{A}/unknown-length-ffmpeg.wav", bytes(ffmpeg))
unfinished = bytearray(wav_bytes(mono(half), R, 1, data_size=0))
unfinished[4:8] = bytes(4)
write(f"{A}/unfinished-header.wav", bytes(unfinished))
write(f"{A}/data-size-too-big.wav", wav_bytes(mono(half), R, 1, data_size=len(half) * 2 * 10))
# Extra chunks before the data, one of odd length (RIFF pads it to even).
extra = chunk(b"LIST", b"INFOISFT\x05\0\0\0mout\0\0") + chunk(b"junk", b"abc")
write(f"{A}/extra-chunks.wav", wav_bytes(mono(half), R, 1, extra=extra))

# --- Sample rates.
for rate in (0, 1, 3999, 384001, 4294967295):
    write(f"{A}/rate-{rate}hz.wav", wav_bytes(mono(half[:1600]), rate, 1))
for rate in (4000, 384000):
    write(f"{A}/rate-{rate}hz.wav", wav_bytes(mono(voice(rate // 10, rate)), rate, 1))

# --- Channels 1 to 8: the voice on channel 0, the others silent.
tenth = voice(R // 10, R)
for ch in range(1, 9):
    frames = [(x,) + (0.0,) * (ch - 1) for x in tenth]
    write(f"{A}/channels-{ch}.wav", wav_bytes(frames, R, ch))

# --- Sample formats.
for fmt in ("u8", "s16", "s24", "s32", "f32", "f64"):
    write(f"{A}/format-{fmt}.wav", wav_bytes(mono(half), R, 1, fmt))

# --- Non-finite samples.
def with_value(index, value, fmt, channels=1, channel=0):
    frames = [[x] + [0.0] * (channels - 1) for x in half]
    frames[index][channel] = value
    return wav_bytes([tuple(f) for f in frames], R, channels, fmt)

write(f"{A}/nan-f32.wav", with_value(4000, float("nan"), "f32"))
write(f"{A}/inf-f32.wav", with_value(100, float("inf"), "f32"))
write(f"{A}/neg-inf-f64.wav", with_value(7999, float("-inf"), "f64"))
write(f"{A}/nan-stereo-right.wav", with_value(1234, float("nan"), "f32", channels=2, channel=1))
# Finite but absurd: 1e30 in a float file (far beyond full scale).
write(f"{A}/huge-f32.wav", with_value(2000, 1e30, "f32"))

# --- Levels.
write(f"{A}/dc-offset.wav", wav_bytes(mono([0.4 + 0.5 * x for x in half]), R, 1))
write(f"{A}/dc-full-scale.wav", wav_bytes(mono([1.0] * (R // 2)), R, 1))
write(f"{A}/clipped.wav", wav_bytes(mono([max(-1.0, min(1.0, 4 * x)) for x in half]), R, 1))
write(f"{A}/float-over-full-scale.wav", wav_bytes(mono([3 * x for x in half]), R, 1, "f32"))
write(f"{A}/silence.wav", wav_bytes(mono([0.0] * (R // 2)), R, 1))
write(f"{A}/near-silence.wav",
      wav_bytes(mono([rng.uniform(-1, 1) * 10 ** (-70 / 20) for _ in range(R // 2)]), R, 1, "f32"))
write(f"{A}/one-sample.wav", wav_bytes(mono(half[:1]), R, 1))

# --- Not audio.
write(f"{A}/text.wav", b"This is a text file with a .wav extension, not audio.\n")
write(f"{A}/random.mp3", bytes(rng.getrandbits(8) for _ in range(4096)))
write(f"{A}/random.ogg", bytes(rng.getrandbits(8) for _ in range(4096)))
write(f"{A}/png-image.flac", b"\x89PNG\r\n\x1a\n" + bytes(rng.getrandbits(8) for _ in range(512)))
write(f"{A}/zip-archive.wav", b"PK\x03\x04" + bytes(26) + bytes(rng.getrandbits(8) for _ in range(256)))
write(f"{A}/elf-binary.mp3", b"\x7fELF\x02\x01\x01" + bytes(9) + bytes(rng.getrandbits(8) for _ in range(512)))
write(f"{A}/utf16-text.ogg", "Not audio either.\n".encode("utf-16"))

# --- Labels (phones are CMU ARPAbet, the table of shared/reference/visemes.md).
def textgrid(intervals, xmax=1.0, tier="phones"):
    lines = ['File type = "ooTextFile"', 'Object class = "TextGrid"', "", "xmin = 0",
             f"xmax = {xmax}", "tiers? <exists>", "size = 1", "item []:", "    item [1]:",
             '        class = "IntervalTier"', f'        name = "{tier}"', "        xmin = 0",
             f"        xmax = {xmax}", f"        intervals: size = {len(intervals)}"]
    for i, (a, b, text) in enumerate(intervals, 1):
        lines += [f"        intervals [{i}]:", f"            xmin = {a}", f"            xmax = {b}",
                  f'            text = "{text}"']
    return "\n".join(lines) + "\n"

ok_phones = [(0, 0.2, ""), (0.2, 0.5, "HH"), (0.5, 0.8, "AY1"), (0.8, 1.0, "")]
labels = {
    "good.TextGrid": textgrid(ok_phones),
    "unknown-phone.TextGrid": textgrid([(0, 0.2, ""), (0.2, 0.5, "QX"), (0.5, 1.0, "")]),
    "overlapping.TextGrid": textgrid([(0, 0.5, ""), (0.4, 0.8, "AY1"), (0.8, 1.0, "")]),
    "unsorted.TextGrid": textgrid([(0.5, 1.0, "AY1"), (0, 0.5, "HH")]),
    "end-before-start.TextGrid": textgrid([(0, 0.6, ""), (0.6, 0.5, "AY1"), (0.5, 1.0, "")]),
    "outside-tier.TextGrid": textgrid([(0, 0.5, ""), (0.5, 1.5, "AY1")]),
    "no-phones-tier.TextGrid": textgrid(ok_phones, tier="words"),
    "truncated.TextGrid": textgrid(ok_phones)[:300],
    "binary.TextGrid": 'File type = "ooBinaryFile"\nObject class = "TextGrid"\n',
    "empty.TextGrid": "",
    "good.tsv": "0.00\tX\n0.20\tB\n0.50\tD\n0.80\tX\n1.00\tX\n",
    "unknown-shape.tsv": "0.00\tX\n0.20\tQ\n0.50\tD\n1.00\tX\n",
    "mixed-charts.tsv": "0.00\tX\n0.20\tAh\n0.50\tD\n1.00\tX\n",
    "unsorted.tsv": "0.00\tX\n0.50\tB\n0.20\tD\n1.00\tX\n",
    "negative-time.tsv": "-0.10\tX\n0.20\tB\n1.00\tX\n",
    "nan-time.tsv": "0.00\tX\nNaN\tB\n1.00\tX\n",
    "no-tab.tsv": "0.00 X\n1.00 X\n",
    "empty.tsv": "",
    "unknown-shape.json": '{\n  "metadata": { "soundFile": "x.wav", "duration": 1.00 },\n  "mouthCues": [\n'
                          '    { "start": 0.00, "end": 0.50, "value": "X" },\n'
                          '    { "start": 0.50, "end": 1.00, "value": "Q" }\n  ]\n}\n',
    "overlapping.json": '{\n  "metadata": { "soundFile": "x.wav", "duration": 1.00 },\n  "mouthCues": [\n'
                        '    { "start": 0.00, "end": 0.60, "value": "X" },\n'
                        '    { "start": 0.50, "end": 1.00, "value": "B" }\n  ]\n}\n',
    "unsorted.json": '{\n  "metadata": { "soundFile": "x.wav", "duration": 1.00 },\n  "mouthCues": [\n'
                     '    { "start": 0.50, "end": 1.00, "value": "B" },\n'
                     '    { "start": 0.00, "end": 0.50, "value": "X" }\n  ]\n}\n',
    "truncated.json": '{\n  "metadata": { "soundFile": "x.wav", "duration": 1.00 },\n  "mouthCues": [\n'
                      '    { "start": 0.00, "end": 0.50,',
    "unknown-shape.xml": '<?xml version="1.0" encoding="utf-8"?>\n<rhubarbResult>\n  <metadata>\n'
                         '    <soundFile>x.wav</soundFile>\n    <duration>1.00</duration>\n  </metadata>\n'
                         '  <mouthCues>\n    <mouthCue start="0.00" end="0.50">X</mouthCue>\n'
                         '    <mouthCue start="0.50" end="1.00">Q</mouthCue>\n  </mouthCues>\n</rhubarbResult>\n',
    "overlapping.xml": '<?xml version="1.0" encoding="utf-8"?>\n<rhubarbResult>\n  <metadata>\n'
                       '    <soundFile>x.wav</soundFile>\n    <duration>1.00</duration>\n  </metadata>\n'
                       '  <mouthCues>\n    <mouthCue start="0.00" end="0.60">X</mouthCue>\n'
                       '    <mouthCue start="0.50" end="1.00">B</mouthCue>\n  </mouthCues>\n</rhubarbResult>\n',
    "unclosed.xml": '<?xml version="1.0" encoding="utf-8"?>\n<rhubarbResult>\n  <mouthCues>\n'
                    '    <mouthCue start="0.00" end="0.50">X</mouthCue>\n',
    "unknown-shape.dat": "MohoSwitch1\n1 X\n6 Q\n25 X\n",
    "unsorted.dat": "MohoSwitch1\n1 X\n12 B\n6 D\n25 X\n",
    "no-header.dat": "1 X\n25 X\n",
    "frame-zero.dat": "MohoSwitch1\n0 X\n25 X\n",
    "good.pgo": "lipsync version 1\nx.wav\n24\n24\n1\n\tVoice 1\n\thi\n\t1\n\t\thi\n\t\t4\n\t\t16\n\t\t1\n"
                "\t\t\thi 4 16 2\n\t\t\t\t4 etc\n\t\t\t\t8 AI\n",
    "unknown-phoneme.pgo": "lipsync version 1\nx.wav\n24\n24\n1\n\tVoice 1\n\thi\n\t1\n\t\thi\n\t\t4\n\t\t16\n"
                           "\t\t1\n\t\t\thi 4 16 2\n\t\t\t\t4 etc\n\t\t\t\t8 ZZ\n",
    "unsorted.pgo": "lipsync version 1\nx.wav\n24\n24\n1\n\tVoice 1\n\thi\n\t1\n\t\thi\n\t\t4\n\t\t16\n"
                    "\t\t1\n\t\t\thi 4 16 2\n\t\t\t\t8 etc\n\t\t\t\t4 AI\n",
    "no-voice.pgo": "lipsync version 1\nx.wav\n24\n24\n0\n",
    "zero-fps.pgo": "lipsync version 1\nx.wav\n0\n24\n0\n",
    "not-papagayo.pgo": "hello\n",
}
# An XML depth bomb (20 000 nested elements overflowed a recursive reader's stack), and a long
# Rhubarb file (20 000 cues, 1 MB) whose last cue overlaps: its error must name the right line
# without the reader rescanning the file for every tag.
labels["deep-nesting.xml"] = ('<?xml version="1.0" encoding="utf-8"?>\n<rhubarbResult>\n'
                              + "<m>" * 20000 + "\n")
labels["large-overlap-at-end.xml"] = (
    '<?xml version="1.0" encoding="utf-8"?>\n<rhubarbResult>\n  <metadata>\n'
    '    <soundFile>x.wav</soundFile>\n    <duration>1000.00</duration>\n  </metadata>\n'
    "  <mouthCues>\n"
    + "".join(f'    <mouthCue start="{k * 5 // 100}.{k * 5 % 100:02d}" end="{(k + 1) * 5 // 100}.'
              f'{(k + 1) * 5 % 100:02d}">{"X" if k % 2 else "B"}</mouthCue>\n' for k in range(19999))
    + '    <mouthCue start="999.90" end="1000.00">X</mouthCue>\n  </mouthCues>\n</rhubarbResult>\n')
for name, text in labels.items():
    write(f"{L}/{name}", text.encode())
write(f"{L}/not-utf8.tsv", b"0.00\tX\n0.50\t\xff\xfe\n1.00\tX\n")

# --- Models: tiny (2 hidden units) safetensors files with the built-in model's feature
#     settings, one thing wrong in each.
with open(default_model, "rb") as f:
    raw = f.read()
header = json.loads(raw[8 : 8 + struct.unpack("<Q", raw[:8])[0]])
# Only what describes the file and its features: the built-in network's own settings (its
# layers, its closed-lips bias) are not the tiny one-layer network's.
TINY_KEYS = ("format", "format_version", "features", "viseme_set", "visemes", "hidden", "shift")
meta = {k: v for k, v in json.loads(header["__metadata__"]["mouthpiece"]).items() if k in TINY_KEYS}
meta["hidden"] = 2
meta["provenance"] = {"description": "tiny test model written by tools/make_bad_inputs.sh"}
F, H, C = 2 * (meta["features"]["n_mfcc"] + 1), 2, 12


def tensors(hidden=H):
    t = {
        "norm.mean": ([F], [0.0] * F),
        "norm.std": ([F], [1.0] * F),
        "lstm.weight_ih": ([4 * hidden, F], [0.01 * ((k % 7) - 3) for k in range(4 * hidden * F)]),
        "lstm.weight_hh": ([4 * hidden, hidden], [0.02] * (4 * hidden * hidden)),
        "lstm.bias_ih": ([4 * hidden], [0.0] * (4 * hidden)),
        "lstm.bias_hh": ([4 * hidden], [0.0] * (4 * hidden)),
        "output.weight": ([C, hidden], [0.1 * ((k % 5) - 2) for k in range(C * hidden)]),
        "output.bias": ([C], [0.5] + [0.0] * (C - 1)),
    }
    return {k: ["F32", s, v] for k, (s, v) in t.items()}


def safetensors(ts, metadata):
    """metadata: a dict (written as JSON), a string (written as is) or None (left out)."""
    head, data = {}, b""
    for name in sorted(ts):
        dtype, shape, values = ts[name]
        if dtype == "F32":
            blob = struct.pack(f"<{len(values)}f", *values)
        else:  # F16
            blob = struct.pack(f"<{len(values)}e", *values)
        head[name] = {"dtype": dtype, "shape": shape, "data_offsets": [len(data), len(data) + len(blob)]}
        data += blob
    if metadata is not None:
        text = metadata if isinstance(metadata, str) else json.dumps(metadata)
        head["__metadata__"] = {"mouthpiece": text}
    h = json.dumps(head).encode()
    h += b" " * (-len(h) % 8)
    return struct.pack("<Q", len(h)) + h + data


def variant(change_meta=None, change_tensors=None, metadata=True):
    m = json.loads(json.dumps(meta))
    t = tensors()
    if change_meta:
        change_meta(m)
    if change_tensors:
        change_tensors(t)
    return safetensors(t, m if metadata else None)


ok = variant()
write(f"{M}/tiny-ok.safetensors", ok)
write(f"{M}/empty.safetensors", b"")
write(f"{M}/text.safetensors", b"not a model\n")
write(f"{M}/truncated.safetensors", ok[: len(ok) // 2])
write(f"{M}/no-metadata.safetensors", variant(metadata=False))
write(f"{M}/version-99.safetensors", variant(lambda m: m.update(format_version=99)))
write(f"{M}/other-format.safetensors", variant(lambda m: m.update(format="keras")))
write(f"{M}/bad-metadata-json.safetensors", safetensors(tensors(), "{format: oops"))


def wrong_shape(t):
    t["lstm.weight_hh"][1] = [4 * H, H + 1]
    t["lstm.weight_hh"][2] = [0.02] * (4 * H * (H + 1))


write(f"{M}/wrong-shape.safetensors", variant(change_tensors=wrong_shape))
write(f"{M}/hidden-mismatch.safetensors", variant(lambda m: m.update(hidden=3)))
write(f"{M}/missing-tensor.safetensors", variant(change_tensors=lambda t: t.pop("output.bias")))
write(f"{M}/f16-tensor.safetensors",
      variant(change_tensors=lambda t: t["output.bias"].__setitem__(0, "F16")))
write(f"{M}/nan-weight.safetensors",
      variant(change_tensors=lambda t: t["lstm.bias_ih"][2].__setitem__(3, float("nan"))))
write(f"{M}/zero-std.safetensors",
      variant(change_tensors=lambda t: t["norm.std"][2].__setitem__(5, 0.0)))
write(f"{M}/rhubarb-visemes.safetensors", variant(lambda m: m.update(viseme_set="rhubarb")))
write(f"{M}/layers-million.safetensors", variant(lambda m: m.update(layers=1000000)))
EOF

# 2. Compressed formats, from the synthetic 3 s source (no FLAC padding block, so that the
#    middle of the file is audio).
src="$tmp/voice-3s.wav"
flac --silent --force --best --no-padding -o "$tmp/voice.flac" "$src"
lame --quiet -b 48 "$src" "$tmp/voice.mp3"
oggenc --quiet -q 4 --serial 6 -o "$tmp/voice.ogg" "$src"

python3 - "$out/audio" "$tmp" <<'EOF'
import random, sys

out, tmp = sys.argv[1], sys.argv[2]
rng = random.Random(66)
for ext in ("flac", "mp3", "ogg"):
    data = open(f"{tmp}/voice.{ext}", "rb").read()
    # Cut at three quarters, well past the headers (Vorbis's take a few kB).
    open(f"{out}/truncated.{ext}", "wb").write(data[: len(data) * 3 // 4])
    # 512 bytes of noise at two thirds of the stream.
    mid = len(data) * 2 // 3
    corrupt = bytearray(data)
    corrupt[mid : mid + 512] = bytes(rng.getrandbits(8) for _ in range(512))
    open(f"{out}/corrupt-middle.{ext}", "wb").write(bytes(corrupt))
    # Cut inside the container's header.
    open(f"{out}/truncated-header.{ext}", "wb").write(data[:30])
    # The container's header and nothing else decodable.
    head = {"flac": 42, "mp3": 420, "ogg": 200}[ext]
    open(f"{out}/header-then-garbage.{ext}", "wb").write(
        data[:head] + bytes(rng.getrandbits(8) for _ in range(8192)))
# A FLAC file named .mp3 and an Ogg file named .wav: the content decides.
open(f"{out}/flac-named.mp3", "wb").write(open(f"{tmp}/voice.flac", "rb").read())
open(f"{out}/ogg-named.wav", "wb").write(open(f"{tmp}/voice.ogg", "rb").read())
EOF

# 3. Unusual but valid compressed files.
# An MP3 whose sample rate changes mid-stream (16 kHz frames, then 22.05 kHz frames).
lame --quiet -t -b 48 "$tmp/voice-22k.wav" "$tmp/voice-22k.mp3"
lame --quiet -t -b 48 "$src" "$tmp/voice-notag.mp3"
cat "$tmp/voice-notag.mp3" "$tmp/voice-22k.mp3" > "$out/audio/rate-change.mp3"
# sox writing to a pipe from a pipe: placeholder lengths (0x7FFFF000) in a consistent header.
# (Through pipes on both sides: with a file on either side sox finds the length.)
cat "$tmp/voice-half.raw" | sox -D -t raw -r 16000 -e signed -b 16 -c 1 - -t wav - 2>/dev/null |
    cat > "$out/audio/unknown-length-sox.wav"
# FLAC at 500 kHz (valid FLAC, beyond the rates speech analysis accepts).
flac --silent --force --lax -o "$out/audio/rate-500khz.flac" "$tmp/voice-500k.wav" 2>/dev/null ||
    flac --silent --force -o "$out/audio/rate-500khz.flac" "$tmp/voice-500k.wav"
# 24-bit, 6-channel FLAC.
sox -D -M "$src" "$src" "$src" "$src" "$src" "$src" -b 24 "$tmp/six.wav" trim 0 0.5
flac --silent --force -o "$out/audio/channels-6-24bit.flac" "$tmp/six.wav"
# Two hours of digital silence: FLAC stores constant blocks in a few bytes.
sox -D -n -r 16000 -c 1 -b 16 "$tmp/silence-2h.wav" trim 0 7200
flac --silent --force --lax -b 65535 -o "$out/audio/silence-2h.flac" "$tmp/silence-2h.wav"

ls -l "$out"/*
du -sh "$out"
