#!/usr/bin/env python3
"""Where transcript mode's wrong frames are: near a reference viseme boundary, or not.

    tools/dialog_boundaries.py CUES CORPUS_SET

CUES holds SPK/ID.tsv (cues) and SPK/ID.phones.tsv (aligned phones), as `mouthpiece sync DIR
--dialog-auto -o CUES/SPK --phones tsv` writes them; CORPUS_SET holds SPK/ID.TextGrid with the
reference `phones` tier (e.g. ../shared/corpora/vcc2016/eval). Prints the share of frames whose
mouth class differs from the reference track's, split by how far the frame's centre is from the
nearest reference viseme boundary, and the offsets of the aligned viseme boundaries from the
reference's. Written apart from the Rust scorer on purpose (like golden_features.py), from
../shared/reference/visemes.md: its tables, HH's rule, and the rule animator's steps 1 and 2
(24 fps frame centres; no single-frame viseme).
"""
import glob
import os
import re
import statistics
import sys

VISEMES = {}
for phones, viseme in [("AA AE AW AY EH", "Ah"), ("AH", "Uh"), ("AO OW OY", "Oh"),
                       ("EY IH IY Y", "Ee"), ("UH UW W", "W-Oo"), ("ER R", "R"), ("L", "L"),
                       ("B M P", "M"), ("F V", "F"), ("CH JH S SH Z ZH", "S"),
                       ("D DH G K N NG T TH", "D")]:
    VISEMES.update((p, viseme) for p in phones.split())
MOUTH = {"Neutral": "rest", "Ah": "open", "D": "teeth", "Ee": "teeth", "F": "lipteeth",
         "L": "open", "M": "closed", "Oh": "round", "R": "round", "S": "teeth", "Uh": "open",
         "W-Oo": "round"}
VOWELS = set("AA AE AH AO AW AY EH ER EY IH IY OW OY UH UW".split())
FPS = 24


def visemes(labels):
    """Each phone's viseme; HH takes its next phone's when that is a vowel (HHs skipped), else Uh."""
    bases = [re.sub(r"\d", "", label).upper() for label in labels]
    out = []
    for i, base in enumerate(bases):
        if base == "HH":
            nxt = next((b for b in bases[i + 1:] if b != "HH"), "")
            out.append(VISEMES[nxt] if nxt in VOWELS else "Uh")
        else:
            out.append(VISEMES.get(base, "Neutral"))
    return out


def track(intervals, frames):
    """The rule animator: the viseme at each frame centre, then no run of a single frame."""
    v = visemes([t for _, _, t in intervals])
    shown = [next((v[i] for i, (a, b, _) in enumerate(intervals) if a <= (k + 0.5) / FPS < b),
                  "Neutral") for k in range(frames)]
    runs = []
    for x in shown:
        if runs and runs[-1][0] == x:
            runs[-1][1] += 1
        else:
            runs.append([x, 1])
    for i, run in enumerate(runs):
        if run[1] == 1 and len(runs) > 1:
            run[0] = runs[i - 1][0] if i > 0 else runs[1][0]
    return [x for x, n in runs for _ in range(n)]


def textgrid_phones(path):
    text = open(path, encoding="utf-8").read()
    tier = text.split('name = "phones"')[1]
    return [(float(a), float(b), t) for a, b, t in re.findall(
        r'xmin = ([\d.]+)\s*\n\s*xmax = ([\d.]+)\s*\n\s*text = "(.*)"', tier)]


def tsv_rows(path):
    return [line.rstrip("\n").split("\t") for line in open(path, encoding="utf-8").readlines()[1:]]


def boundaries(intervals):
    """(time, viseme before, viseme after) where the viseme changes."""
    v = visemes([t for _, _, t in intervals])
    return [(intervals[i][0], v[i - 1], v[i]) for i in range(1, len(v)) if v[i - 1] != v[i]]


def main(cues_dir, corpus_set):
    frames = 0
    wrong = {"within one frame": 0, "within two frames": 0, "farther": 0}
    offsets = []
    for phones_tsv in sorted(glob.glob(os.path.join(cues_dir, "*", "*.phones.tsv"))):
        spk = os.path.basename(os.path.dirname(phones_tsv))
        stem = os.path.basename(phones_tsv)[: -len(".phones.tsv")]
        ref = textgrid_phones(os.path.join(corpus_set, spk, stem + ".TextGrid"))
        ours = [(float(r[0]), float(r[1]), r[2]) for r in tsv_rows(phones_tsv)]
        cues = [(float(t), v) for t, v in
                (line.split()[:2] for line in open(phones_tsv.replace(".phones", "")))]
        ref_bounds = boundaries(ref)
        reference = track(ref, int(ref[-1][1] * FPS))
        for k, truth in enumerate(reference):
            centre = (k + 0.5) / FPS
            shown = [v for t, v in cues if t <= centre + 1e-9][-1]
            frames += 1
            if MOUTH[shown] == MOUTH[truth]:
                continue
            near = min((abs(centre - t) for t, _, _ in ref_bounds), default=1e9) * FPS
            wrong["within one frame" if near < 1 else "within two frames" if near < 2
                  else "farther"] += 1
        ours_bounds = boundaries(ours)
        for t, before, after in ref_bounds:
            same = [u for u, b, a in ours_bounds if (b, a) == (before, after) and abs(u - t) < 0.1]
            if same:
                offsets.append(min(same, key=lambda u: abs(u - t)) - t)
    print(f"{frames} frames; mouth class wrong on {100 * sum(wrong.values()) / frames:.1f}%:")
    for where, n in wrong.items():
        print(f"  {where} of a reference viseme boundary: {100 * n / frames:.1f}%")
    print(f"{len(offsets)} reference boundaries matched (same visemes, within 100 ms): offset "
          f"mean {1000 * statistics.mean(offsets):+.1f} ms, median "
          f"{1000 * statistics.median(offsets):+.1f} ms, median absolute "
          f"{1000 * statistics.median(abs(o) for o in offsets):.1f} ms")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(*sys.argv[1:])
