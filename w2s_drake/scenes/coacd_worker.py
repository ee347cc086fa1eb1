"""Runs coacd on one mesh in its own process (coacd can abort the whole process).

Usage: ``python -m w2s_drake.scenes.coacd_worker IN.obj OUT.npz PARAMS_JSON``. Writes
``OUT.npz`` with ``vertices_<i>`` and ``faces_<i>`` for each convex piece; exits 0 on
success. decomposition.py is its only caller.
"""

from __future__ import annotations

import json
import sys

import numpy as np


def main(argv: list[str]) -> int:
    in_path, out_path, params = argv[0], argv[1], json.loads(argv[2])
    import coacd
    import trimesh

    coacd.set_log_level("error")
    mesh = trimesh.load(in_path, force="mesh", process=False)
    parts = coacd.run_coacd(coacd.Mesh(mesh.vertices, mesh.faces), **params)
    arrays = {}
    for i, (vertices, faces) in enumerate(parts):
        arrays[f"vertices_{i}"] = np.asarray(vertices, dtype=np.float64)
        arrays[f"faces_{i}"] = np.asarray(faces, dtype=np.int64)
    with open(out_path, "wb") as f:
        np.savez(f, **arrays)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
