"""The options for a user's own meshes, shared by the verbs that take them (``w2s
scene``, ``w2s eval-skill``; ``w2s run`` to come)::

    --target-mesh FILE [--target-mesh-scale S | SX,SY,SZ] [--target-pose POSE]
    --container-mesh FILE [--container-mesh-scale ...] [--container-pose POSE]
    --units mm|cm|m  --decomposition-timeout S

Parsing stays free of Drake (``w2s --help`` is fast); ``user_object`` builds the
scenes.user_object.UserObject a verb passes on, ``describe`` prints what the intake
did.
"""

import argparse
import os

ROLES = ("target", "container")
UNITS = ("m", "cm", "mm")
POSES = "auto (default), stable, stable:K, file, or R,P,Y degrees"


def add_mesh_arguments(
    parser: argparse.ArgumentParser, roles: tuple[str, ...] = ROLES
) -> None:
    """Adds the mesh options for ``roles`` ("target", "container")."""
    for role in roles:
        parser.add_argument(
            f"--{role}-mesh",
            default="",
            metavar="FILE",
            help=f"your own mesh (OBJ, STL, PLY) as the {role}",
        )
        parser.add_argument(
            f"--{role}-mesh-scale",
            default="1",
            metavar="S|SX,SY,SZ",
            help=f"scale of the {role} mesh: one factor or three per axis",
        )
        parser.add_argument(
            f"--{role}-pose",
            default="auto",
            metavar="POSE",
            help=f"how the {role} rests: {POSES}",
        )
    parser.add_argument(
        "--units",
        default="m",
        choices=UNITS,
        help="length unit of the mesh files (default m)",
    )
    parser.add_argument(
        "--decomposition-timeout",
        type=float,
        default=None,
        metavar="S",
        help="seconds coacd may take per mesh before a fallback (default 120)",
    )


def parse_scale(text: str, flag: str) -> list[float]:
    """[s] or [sx, sy, sz] from "s" or "sx,sy,sz"; ValueError naming ``flag``."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (1, 3) or not all(v > 0 and v < float("inf") for v in values):
        raise ValueError(f"{flag} {text!r}: need one factor or three (SX,SY,SZ) > 0")
    return values


def user_object(args: argparse.Namespace, role: str):
    """The UserObject of ``--{role}-mesh`` and its options, or None without one."""
    path = getattr(args, f"{role}_mesh")
    if not path:
        return None
    from w2s_drake.scenes.user_object import UserObject

    return UserObject(
        path=path,
        scale=parse_scale(getattr(args, f"{role}_mesh_scale"), f"--{role}-mesh-scale"),
        units=args.units,
        pose=getattr(args, f"{role}_pose"),
    )


def apply_decomposition_timeout(args: argparse.Namespace) -> None:
    """Makes ``--decomposition-timeout`` the default of every DecompositionConfig in
    this process and the workers it starts ($W2S_DECOMPOSITION_TIMEOUT)."""
    timeout = args.decomposition_timeout
    if timeout is None:
        return
    if not timeout > 0:
        raise ValueError(f"--decomposition-timeout {timeout}: must be > 0 seconds")
    os.environ["W2S_DECOMPOSITION_TIMEOUT"] = repr(float(timeout))


def describe(prepared, flag: str) -> None:
    """Prints what the intake made of a user's mesh, one line each."""
    for line in prepared.describe():
        print(f"{flag}: {line}")
