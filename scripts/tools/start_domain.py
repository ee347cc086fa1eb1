"""Measure a skill's start domain from its demonstrations and write start_domain.json
into the skill's checkpoint directory (skills/start_sampler.py reads it).

Run: ``python scripts/tools/start_domain.py --data ~/w2s_data/grasp_train_v3
--out models/skills/grasp_cpu [--episodes 300]``
"""

import argparse
from itertools import islice
from pathlib import Path

from w2s_drake.datasets.demo_dataset import DemoDataset
from w2s_drake.skills.start_sampler import START_DOMAIN, StartDomain


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, type=Path, help="a demo dataset")
    parser.add_argument("--out", required=True, type=Path, help="skill directory")
    parser.add_argument("--episodes", type=int, default=300, help="demos read")
    args = parser.parse_args()
    dataset = DemoDataset(args.data)
    source = str(args.data).replace(str(Path.home()), "~")
    domain = StartDomain.from_records(islice(dataset, args.episodes))
    domain.source = f"the first {domain.episodes} demos of {source}"
    domain.save(args.out / START_DOMAIN)
    print(domain)


if __name__ == "__main__":
    main()
