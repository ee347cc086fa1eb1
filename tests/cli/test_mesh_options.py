"""The mesh options of the verbs (cli/mesh_options.py) and w2s scene on a user's
mesh through the command line."""

import argparse

import pytest
import w2s_test_meshes as tm

from w2s_drake.cli import mesh_options as mo
from w2s_drake.cli.main import main


def _args(*argv):
    parser = argparse.ArgumentParser()
    mo.add_mesh_arguments(parser)
    return parser.parse_args(list(argv))


def test_options_make_the_user_object(tmp_path):
    args = _args(
        "--target-mesh",
        "mug.stl",
        "--target-mesh-scale",
        "1,1,2",
        "--units",
        "mm",
        "--target-pose",
        "stable:1",
    )
    obj = mo.user_object(args, "target")
    assert (obj.path, obj.scale, obj.units, obj.pose) == (
        "mug.stl",
        [1.0, 1.0, 2.0],
        "mm",
        "stable:1",
    )
    assert mo.user_object(args, "container") is None
    with pytest.raises(ValueError, match="--target-mesh-scale '1,2': need one"):
        mo.user_object(
            _args("--target-mesh", "a.obj", "--target-mesh-scale", "1,2"), "target"
        )
    with pytest.raises(ValueError, match="pose: 'upside' is not auto"):
        mo.user_object(
            _args("--target-mesh", "a.obj", "--target-pose", "upside"), "target"
        )


def test_the_timeout_reaches_every_decomposition(monkeypatch):
    from w2s_drake.scenes.decomposition import DecompositionConfig

    # Set first, so that monkeypatch restores the variable's absence afterwards
    # (apply_decomposition_timeout writes os.environ itself): a 7.5 s timeout left
    # behind would make every later decomposition in this process fall back.
    monkeypatch.setenv("W2S_DECOMPOSITION_TIMEOUT", "120")
    monkeypatch.delenv("W2S_DECOMPOSITION_TIMEOUT")
    assert DecompositionConfig().timeout_s == 120.0
    mo.apply_decomposition_timeout(_args("--decomposition-timeout", "7.5"))
    assert DecompositionConfig().timeout_s == 7.5
    with pytest.raises(ValueError, match="--decomposition-timeout -1.0: must be > 0"):
        mo.apply_decomposition_timeout(_args("--decomposition-timeout", "-1"))


@pytest.mark.slow
def test_w2s_scene_on_a_tilted_millimetre_mesh(tmp_path, capsys, monkeypatch):
    import trimesh

    monkeypatch.setenv("W2S_DRAKE_CACHE", str(tmp_path / "cache"))
    path = tmp_path / "tilted_mm.stl"
    trimesh.load(tm.flat_object_obj(tmp_path, upright=True)).apply_scale(1000).export(
        path
    )
    out = tmp_path / "scene.yaml"
    code = main(
        [
            "scene",
            "--env-type",
            "1",
            "--target-mesh",
            str(path),
            "--units",
            "mm",
            "--categories",
            "box,cube",
            "--out",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert code == 0, text
    assert "resting on its most probable stable pose" in text
    assert "from above" in text and out.is_file()


def test_w2s_scene_rejects_an_unreadable_mesh_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 1 1\n")
    assert main(["scene", "--target-mesh", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--target-mesh" in err[0] and "Traceback" not in err[0]


def _wide_cube(folder):
    return tm.millimetre_box_obj(folder, size_mm=(150.0, 150.0, 150.0))


# Every mesh class of issue 18 through the command line: (make, options, what the
# output must say). Each loads, is repaired as it needs, rested and decomposed, and a
# scene is generated around it; an object the hand cannot hold is said to be so.
MESH_CLASSES = {
    "zero_area_faces": (tm.capped_tube_stl, [], ["T-junctions"]),
    "internal_face": (tm.box_with_internal_face, [], ["dropped 2 internal faces"]),
    "open_cup": (tm.open_cup_obj, [], ["remeshed into a closed solid"]),
    "multi_shell": (tm.multi_shell_obj, [], ["united 5 overlapping shells"]),
    "millimetres": (tm.millimetre_box_obj, ["--units", "mm"], ["5.0 x 3.0 x 8.0 cm"]),
    "flat": (tm.flat_object_obj, [], ["from above"]),
    "too_wide": (
        _wide_cube,
        ["--units", "mm"],
        ["cannot be grasped by the Panda hand", "cannot grasp it from above"],
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(MESH_CLASSES))
def test_every_mesh_class_goes_through_w2s_scene(name, tmp_path, capsys, monkeypatch):
    make, options, expected = MESH_CLASSES[name]
    monkeypatch.setenv("W2S_DRAKE_CACHE", str(tmp_path / "cache"))
    path = make(tmp_path)
    argv = ["scene", "--env-type", "1", "--target-mesh", str(path), *options]
    code = main([*argv, "--categories", "box,cube", "--out", str(tmp_path / "s.yaml")])
    captured = capsys.readouterr()
    assert code == 0, captured.out + captured.err
    for text in expected:
        assert text in captured.out, captured.out
