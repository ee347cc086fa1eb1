"""Packs a demo dataset (datasets/demo_pack.py) and prints the sizes as JSON.

    python scripts/tools/pack_demos.py ~/w2s_data/grasp_train_bands_v2 \
        data/demos/grasp_train_bands_v2
"""

import argparse
import json
import sys
from pathlib import Path

from w2s_drake.datasets.demo_dataset import DatasetLayoutError
from w2s_drake.datasets.demo_pack import pack_demos


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("src", type=Path, help="a demo dataset directory")
    parser.add_argument("dst", type=Path, help="the packed copy (a new directory)")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args()
    try:
        result = pack_demos(args.src, args.dst, progress=not args.no_progress)
    except (DatasetLayoutError, ValueError) as e:
        print(f"pack_demos: {e}", file=sys.stderr)
        return 2
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
