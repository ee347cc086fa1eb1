"""Write a contact sheet (a row of evenly spaced frames) of a video as a PNG.

Run: ``python scripts/tools/contact_sheet.py VIDEO.mp4 OUT.png [--frames 5]
[--scale 0.5]``
"""

import argparse

import imageio.v2 as imageio
import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("video")
    parser.add_argument("out")
    parser.add_argument("--frames", type=int, default=5)
    parser.add_argument("--scale", type=float, default=0.5)
    args = parser.parse_args()
    # Iterate: the reader reports an infinite length, so list(reader) fails.
    frames = [frame for frame in imageio.get_reader(args.video)]
    if not frames:
        raise SystemExit(f"{args.video}: no frames")
    picks = np.linspace(0, len(frames) - 1, args.frames).round().astype(int)
    step = max(1, round(1 / args.scale))
    sheet = np.concatenate([frames[i][::step, ::step] for i in picks], axis=1)
    imageio.imwrite(args.out, sheet)
    print(f"wrote {args.out}: frames {picks.tolist()} of {len(frames)}")


if __name__ == "__main__":
    main()
