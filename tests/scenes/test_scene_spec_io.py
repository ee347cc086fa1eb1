"""Scene YAML from other tools: hand-written primitive scenes, malformed input."""

from __future__ import annotations

import textwrap

import pytest
from pydrake.common.schema import Transform

from w2s_drake.fileio import home_as_tilde
from w2s_drake.scenes import scene_file
from w2s_drake.scenes import spec as sp
from w2s_drake.scenes.validation import validate_scene

HAND_WRITTEN = textwrap.dedent(
    """\
    env_type: 1
    seed: 0
    task: grasp
    target:
      name: target
      shape: !Box {size: [0.05, 0.05, 0.12]}
      X_WO: {translation: [0.55, 0.0, 0.06]}
    obstacles:
    - name: can
      shape: !Cylinder {radius: 0.04, length: 0.15}
      X_WO: {translation: [0.5, 0.2, 0.075], rotation: !Rpy {deg: [0, 0, 30]}}
    - name: ball
      shape: !Sphere {radius: 0.03}
      X_WO: {translation: [0.6, -0.2, 0.03]}
    structure:
    - name: wall
      shape: !Box {size: [0.02, 0.5, 0.3]}
      X_WO: {translation: [0.75, 0.0, 0.15]}
      fixed: true
    """
)


def test_hand_written_primitive_yaml_loads_and_is_valid(tmp_path):
    path = tmp_path / "scene.yaml"
    path.write_text(HAND_WRITTEN)
    scene = scene_file.load_scene(path)
    assert [o.name for o in scene.all_objects()] == ["target", "can", "ball", "wall"]
    assert isinstance(scene.obstacles[0].shape, sp.Cylinder)
    report = validate_scene(scene)
    assert report.ok, report.problems()
    # Round trip through our own writer.
    sp.save_scene(scene, tmp_path / "again.yaml")
    assert sp.scene_to_yaml(
        scene_file.load_scene(tmp_path / "again.yaml")
    ) == sp.scene_to_yaml(scene)


def test_validation_reports_overlap_and_unreachable_targets():
    scene = scene_file.scene_from_yaml(HAND_WRITTEN)
    scene.obstacles[1].X_WO.translation = [0.55, 0.04, 0.06]  # into the target
    scene.target.X_WO.translation = [1.05, 0.0, 0.06]  # beyond the arm's reach
    scene.obstacles[1].X_WO.translation = [1.05, 0.04, 0.06]
    report = validate_scene(scene)
    assert not report.ok and not report.reachable
    assert any("ball and target interpenetrate" in line for line in report.problems())
    assert any("unreachable" in line for line in report.problems())


@pytest.mark.parametrize(
    "text, field",
    [
        ("env_type: 1\ntarget:\n  nmae: target\n", "nmae"),
        (
            "env_type: 1\ntarget:\n  shape: !Box {size: [0.05, 0.05]}\n",
            "target.shape.size",
        ),
        ("env_type: 9\n", "env_type"),
        ("task: push\n", "task"),
        ("obstacles:\n- name: a\n  mass: 0\n", r"obstacles\[0\].mass"),
        ("obstacles:\n- name: target\n", r"obstacles\[0\].name"),
        ("target:\n  shape: !Mesh {path: /no/such.obj}\n", "target.shape.path"),
        ("task: place\n", "container"),
        ("target:\n  shape: !Pyramid {size: 1}\n", "Pyramid"),
    ],
)
def test_malformed_yaml_names_the_field(text, field):
    with pytest.raises(sp.SceneSpecError, match=field):
        scene_file.scene_from_yaml(text)


def test_missing_scene_file(tmp_path):
    with pytest.raises(sp.SceneSpecError, match="does not exist"):
        scene_file.load_scene(tmp_path / "nope.yaml")


def test_library_mesh_is_rebuilt_from_its_source(tmp_path, monkeypatch):
    """A scene from another machine names a library OBJ that is not here."""
    monkeypatch.setenv("W2S_DRAKE_CACHE", str(tmp_path / "cache"))
    text = HAND_WRITTEN.replace(
        "  shape: !Box {size: [0.05, 0.05, 0.12]}\n",
        "  shape: !Mesh {path: /elsewhere/v1_bottle_2_5.obj}\n  source: bottle/2/5\n",
        1,
    )
    scene = scene_file.scene_from_yaml(text)
    assert scene.target.shape.path.startswith(str(tmp_path / "cache"))
    assert scene.target.shape.path.endswith("v1_bottle_2_5.obj")


def test_a_mesh_path_under_home_reads_as_written_in_shipped_files(
    tmp_path, monkeypatch
):
    import trimesh

    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    mesh = tmp_path / "home" / "meshes" / "cube.obj"
    mesh.parent.mkdir(parents=True)
    trimesh.creation.box([0.05, 0.05, 0.12]).export(mesh)
    text = HAND_WRITTEN.replace(
        "shape: !Box {size: [0.05, 0.05, 0.12]}",
        "shape: !Mesh {path: ~/meshes/cube.obj}",
        1,
    )
    assert "~/meshes" in text
    scene = scene_file.scene_from_yaml(text, base_dir=tmp_path / "elsewhere")
    assert scene.target.shape.path == str(mesh)
    # Written back from ~ (datasets record scenes: no machine's home in them), and
    # read on a machine with another home the path follows that home.
    written = sp.scene_to_yaml(scene)
    assert "path: ~/meshes/cube.obj" in written and str(tmp_path) not in written
    other = tmp_path / "other"
    (other / "meshes").mkdir(parents=True)
    trimesh.creation.box([0.05, 0.05, 0.12]).export(other / "meshes" / "cube.obj")
    monkeypatch.setenv("HOME", str(other))
    again = scene_file.scene_from_yaml(written)
    assert again.target.shape.path == str(other / "meshes" / "cube.obj")
    # A path outside the home directory is written as it is.
    assert home_as_tilde(str(mesh)) == str(mesh)
    assert home_as_tilde(str(other) + "x/a.obj") == str(other) + "x/a.obj"


def test_every_shape_is_written_with_its_tag():
    scene = scene_file.scene_from_yaml(HAND_WRITTEN)
    scene.obstacles.append(
        sp.SceneObject(
            name="crate",
            shape=sp.Box(size=[0.1, 0.2, 0.3]),
            X_WO=Transform(translation=[0.4, -0.3, 0.15]),
            mass=0.5,
        )
    )
    text = sp.scene_to_yaml(scene)
    # The target, the wall and the crate are boxes; the can a cylinder.
    assert text.count("!Box") == 3 and text.count("!Cylinder") == 1
    assert text.count("!Sphere") == 1
    again = scene_file.scene_from_yaml(text)
    assert sp.scene_to_yaml(again) == text
    assert again.obstacles[-1].shape == sp.Box(size=[0.1, 0.2, 0.3])
    assert again.obstacles[0].shape == sp.Cylinder(radius=0.04, length=0.15)


def test_scene_without_table_or_target_round_trips():
    text = textwrap.dedent(
        """\
        table: null
        target: null
        obstacles:
        - name: can
          shape: !Cylinder {radius: 0.04, length: 0.15}
          X_WO: {translation: [0.5, 0.2, 0.075]}
        """
    )
    scene = scene_file.scene_from_yaml(text)
    assert scene.table is None and scene.target is None
    assert [o.name for o in scene.all_objects()] == ["can"]
    again = scene_file.scene_from_yaml(sp.scene_to_yaml(scene))
    assert again.table is None and again.target is None
    # Nothing to reach is not a problem; skills refuse such a scene by name.
    report = validate_scene(scene)
    assert report.ok and report.reachable is None
    with pytest.raises(sp.SceneSpecError, match="target: a skill episode needs"):
        scene.require_target("a skill episode")
    # The place task needs its held object.
    with pytest.raises(sp.SceneSpecError, match="target: the place task"):
        scene_file.scene_from_yaml(text + "task: place\ncontainer:\n  name: bin\n")
