"""``w2s scene`` end to end, and the offscreen render."""

from __future__ import annotations

import json

import imageio.v3 as iio
import numpy as np

from w2s_drake.cli.main import main
from w2s_drake.scenes import scene_file
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.render import RenderConfig, render_scene


def _args(decomposition, *extra):
    # Convex library categories only (no coacd), as in conftest's generator_config.
    categories = "box,cube,cylinder,sphere,cone,frustum,pyramid"
    return [
        "scene",
        "--cache-dir",
        decomposition.cache_dir,
        "--categories",
        categories,
        *extra,
    ]


def test_generate_render_validate(tmp_path, decomposition, capsys):
    out, png = tmp_path / "s.yaml", tmp_path / "s.png"
    argv = _args(decomposition, "--env-type", "4", "--seed", "3", "--out", str(out))
    code = main(argv + ["--render", str(png), "--validate", "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["env_type"] == 4 and summary["validation"]["ok"]
    scene = scene_file.load_scene(out)
    assert scene.env_type == 4 and len(scene.structure) == 4
    image = iio.imread(png)
    assert image.shape == (600, 800, 3)
    # Loading the written YAML and validating it agrees.
    assert main(_args(decomposition, "--in", str(out), "--validate")) == 0


def test_validate_flags_a_bad_scene(tmp_path, decomposition, capsys):
    scene = sp.SceneSpec()
    scene.target.shape = sp.Box(size=[0.05, 0.05, 0.1])
    scene.target.X_WO.translation = [0.55, 0.0, 0.02]  # 3 cm into the table
    sp.save_scene(scene, tmp_path / "bad.yaml")
    assert (
        main(_args(decomposition, "--in", str(tmp_path / "bad.yaml"), "--validate"))
        == 1
    )
    assert "table and target interpenetrate by 30.0 mm" in capsys.readouterr().err


def test_bad_input_is_a_one_line_error(tmp_path, decomposition, capsys):
    assert main(_args(decomposition, "--env-type", "7")) == 2
    assert "env_type: 7" in capsys.readouterr().err
    bad = tmp_path / "bad.yaml"
    bad.write_text("target:\n  shape: !Mesh {path: missing.obj}\n")
    assert main(_args(decomposition, "--in", str(bad))) == 2
    err = capsys.readouterr().err
    assert "target.shape.path" in err and len(err.strip().splitlines()) == 1


def test_render_shows_the_target(generator_config):
    from w2s_drake.scenes.generator import generate_scene

    scene = generate_scene(env_type=3, seed=0, config=generator_config)
    config = RenderConfig(width=320, height=240)
    rgb = render_scene(
        scene, config=config, decomposition=generator_config.decomposition
    )
    assert rgb.shape == (240, 320, 3) and rgb.dtype == np.uint8
    r, g, b = (rgb[..., i].astype(int) for i in range(3))
    green = (g > r + 60) & (g > b + 60)  # the target's colour
    assert green.sum() > 30
    # The target is near the image centre (the camera looks at it).
    rows, cols = np.nonzero(green)
    assert abs(rows.mean() - 120) < 60 and abs(cols.mean() - 160) < 80


def test_verbose_counts_the_rejections_and_a_raising_oracle_is_one_line(
    decomposition, capsys, monkeypatch
):
    from w2s_drake import api
    from w2s_drake.scenes.generator import OracleVerdict

    # w2s scene --oracle asks the API for the task's oracle (api.generate_scene).
    verdicts = iter([OracleVerdict(False, "no reachable start")] * 2 + [True])
    monkeypatch.setattr(
        api, "scene_oracle", lambda task, config: lambda s: next(verdicts)
    )
    argv = _args(decomposition, "--env-type", "1", "--oracle", "--verbose")
    assert main(argv) == 0
    err = capsys.readouterr().err
    reason = "the oracle failed in the scene: no reachable start"
    assert f"attempt 1: rejected: {reason}" in err
    assert "rejected attempts: 2" in err
    assert f"     2  {reason}" in err

    def broken(scene):
        raise RuntimeError("annotation cache unreadable")

    monkeypatch.setattr(api, "scene_oracle", lambda task, config: broken)
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("w2s scene: error: env type 1, seed 0, task grasp, ")
    assert "the oracle hook broken raised RuntimeError: annotation cache" in err[0]
    assert "Traceback" not in "\n".join(err)
