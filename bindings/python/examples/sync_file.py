"""Lip-syncs an audio file and writes Rhubarb's JSON next to it (or prints TSV).

    python sync_file.py clip.flac            # TSV cues on stdout
    python sync_file.py clip.flac clip.json  # Rhubarb JSON, for its integrations
"""

import os
import sys

import mouthpiece


def main() -> int:
    if len(sys.argv) not in (2, 3):
        print(__doc__, file=sys.stderr)
        return 2
    audio = sys.argv[1]
    try:
        cues = mouthpiece.sync(audio, fps=24, viseme_set="rhubarb")
    except mouthpiece.MouthpieceError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    if len(sys.argv) == 2:
        sys.stdout.write(mouthpiece.to_tsv(cues))
        return 0
    out = sys.argv[2]
    if os.path.exists(out):
        print(f"error: {out} exists; not overwriting it", file=sys.stderr)
        return 1
    with open(out, "w", encoding="utf-8") as f:
        f.write(mouthpiece.to_json(cues, sound_file=os.path.basename(audio)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
