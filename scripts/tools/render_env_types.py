"""Renders one generated scene per environment type into docs/images/.

    python scripts/tools/render_env_types.py                # grasp and place, seed 0
    python scripts/tools/render_env_types.py --tasks grasp --seed 3 --out /tmp/pictures

Writes ``env{K}_{task}.png`` (640 x 480) and the scene YAML beside it, so the picture
can be regenerated or inspected (``w2s scene --in docs/images/env3_grasp.yaml``), and
``overview.png``: the first task's type-5 scene with the Panda, from a wide camera.
Meshes are decomposed into the default cache on first use (minutes when cold).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from w2s_drake.fileio import atomic_write_text
from w2s_drake.scenes.generator import generate_scene
from w2s_drake.scenes.render import RenderConfig, save_render
from w2s_drake.scenes.spec import save_scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tasks", default="grasp,place")
    parser.add_argument("--out", default=str(Path(__file__).parents[2] / "docs/images"))
    args = parser.parse_args()
    out = Path(args.out)
    config = RenderConfig(width=640, height=480)
    for task in args.tasks.split(","):
        for env_type in range(1, 7):
            start = time.perf_counter()
            scene = generate_scene(env_type=env_type, seed=args.seed, task=task)
            stem = out / f"env{env_type}_{task}"
            # The YAML names library meshes in the local cache, written as ~/...
            # (shipped files name no home directory); their provenance (``source``)
            # regenerates them elsewhere.
            yaml_path = stem.with_suffix(".yaml")
            save_scene(scene, yaml_path)
            text = yaml_path.read_text().replace(str(Path.home()), "~")
            atomic_write_text(yaml_path, text)
            save_render(scene, stem.with_suffix(".png"), config=config)
            seconds = time.perf_counter() - start
            print(f"{stem.with_suffix('.png')}  ({seconds:.1f} s)", flush=True)
            if env_type == 5 and task == args.tasks.split(",")[0]:
                wide = RenderConfig(width=640, height=480, robot=True)
                save_render(scene, out / "overview.png", config=wide)


if __name__ == "__main__":
    main()
