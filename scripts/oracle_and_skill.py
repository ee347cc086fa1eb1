"""The oracle and the learnt grasp skill in one scene, from the same start: generate
an oracle-validated scene (and see why attempts were rejected), take the grasp and
start the oracle completed the task from, and run both policies from there with the
same sensor noise. A scene of your own: ``--scene FILE`` (e.g. from ``w2s scene
--out``) or ``--target-mesh FILE`` (your mesh as the target).

Run: ``python scripts/oracle_and_skill.py [--env-type 1] [--seed 0] [--video out.mp4]``
"""

import argparse
import collections

import numpy as np

import w2s_drake as w2s

SKILL = w2s.MODELS_DIR / "skills" / "grasp_cpu"


def main(args: argparse.Namespace) -> None:
    # 1. The scene: a file, or generated with the oracle's check (every rejected
    # attempt's reason counted).
    if args.scene:
        scene = w2s.load_scene(args.scene)
    else:
        reasons: collections.Counter[str] = collections.Counter()
        target = w2s.UserObject(path=args.target_mesh) if args.target_mesh else None
        scene = w2s.generate_scene(
            env_type=args.env_type,
            seed=args.seed,
            oracle=True,
            target=target,
            rejections=reasons,
        )
        print(f"scene after {sum(reasons.values())} rejected attempts")
        for reason, count in reasons.most_common():
            print(f"  {count}x {reason}")

    # 2. The oracle's grasp and start (the search the generator's check ran).
    start = w2s.oracle_start(scene)
    if not start:
        raise SystemExit(
            f"the oracle cannot complete this scene: {start.verdict.reason}"
        )
    seen = w2s.target_visibility(scene, start.q0)
    print(f"start q0 = {np.round(start.q0, 3)}; the camera sees {seen.pixels} pixels")
    print(f"grasp at {np.round(start.X_WG.translation(), 3)}, width {start.width:.3f}")

    # 3. Both policies from that start, same noise; the learnt skill is filmed.
    skill = w2s.load_policy(SKILL, task="grasp")
    for name, policy, video in (
        ("oracle", start.oracle(), None),
        ("learnt", skill, args.video or None),
    ):
        record = w2s.run_episode(scene, policy, start.q0, video_path=video)
        verdict = "success" if record.success else f"failed: {record.failure_reason}"
        print(f"{name}: {verdict} ({record.num_steps} steps)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env-type", type=int, default=1)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scene", default="", help="a scene YAML instead")
    parser.add_argument("--target-mesh", default="", help="your mesh as the target")
    parser.add_argument("--video", default="", help="film the learnt skill (.mp4)")
    main(parser.parse_args())
