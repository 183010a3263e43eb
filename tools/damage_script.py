#!/usr/bin/env python3
"""Wrong scripts for transcript mode's evaluation (issue 12), seeded and repeatable.

    damage_script.py SRC DST [--rate 0.15] [--seed 1]      damaged scripts
    damage_script.py SRC DST --another                     each file gets another sentence's

Every `.txt` under SRC (the same-stem audio beside it, any of .flac .wav .mp3 .ogg) is
copied to the same path under DST, so that `mouthpiece sync DST --dialog-auto` reads the
new scripts. Damage: each word of a script is, with probability RATE, deleted, replaced by a
word drawn from the other scripts, or followed by such an inserted word (one of the three
chosen evenly), so about RATE of the words are edited (15%: about 5% of each kind). With
--another, the files of each folder take the script of the next file in name order (the last
takes the first's), so no file keeps its own sentence. Standard library only.
"""

import argparse
import random
import shutil
import sys
from pathlib import Path

AUDIO = (".flac", ".wav", ".mp3", ".ogg")


def damage(words, vocabulary, rate, rng):
    """The damaged words and the number of edits made."""
    out, edits = [], 0
    for word in words:
        if rng.random() >= rate:
            out.append(word)
            continue
        edits += 1
        kind = rng.choice(("delete", "substitute", "insert"))
        if kind == "substitute":
            out.append(rng.choice(vocabulary))
        elif kind == "insert":
            out.extend([word, rng.choice(vocabulary)])
    return out, edits


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("src", type=Path)
    ap.add_argument("dst", type=Path)
    ap.add_argument("--rate", type=float, default=0.15)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--another", action="store_true", help="another sentence's script instead")
    args = ap.parse_args()
    if not 0.0 <= args.rate <= 1.0:
        sys.exit(f"--rate {args.rate}: must be between 0 and 1")
    scripts = sorted(args.src.rglob("*.txt"))
    if not scripts:
        sys.exit(f"{args.src}: no .txt scripts in this folder or below it")
    if args.dst.exists() and any(args.dst.iterdir()):
        sys.exit(f"{args.dst} exists and is not empty; name a new folder")
    texts = {p: p.read_text(encoding="utf-8") for p in scripts}
    vocabulary = sorted({w for t in texts.values() for w in t.split()})
    rng = random.Random(args.seed)
    by_folder = {}
    for p in scripts:
        by_folder.setdefault(p.parent, []).append(p)
    edited = total = 0
    for folder, files in sorted(by_folder.items()):
        for i, script in enumerate(files):
            words = texts[script].split()
            if args.another:
                new = texts[files[(i + 1) % len(files)]].split() if len(files) > 1 else []
                edits = len(words)
            else:
                new, edits = damage(words, vocabulary, args.rate, rng)
            total += len(words)
            edited += edits
            rel = script.relative_to(args.src)
            target = args.dst / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(" ".join(new) + "\n", encoding="utf-8")
            for ext in AUDIO:
                audio = script.with_suffix(ext)
                if audio.exists():
                    shutil.copyfile(audio, target.with_suffix(ext))
    how = "another sentence's" if args.another else f"rate {args.rate}, seed {args.seed}"
    print(f"{len(scripts)} scripts ({how}) written to {args.dst}: {edited} of {total} words edited",
          file=sys.stderr)


if __name__ == "__main__":
    main()
