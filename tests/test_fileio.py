"""fileio: typed YAML reads that fail in one line naming the file and the field."""

import pytest

from w2s_drake.datasets.demo_run import DemoRunConfig
from w2s_drake.fileio import load_yaml_typed


@pytest.mark.parametrize(
    "text, message",
    [
        # __post_init__ runs again on the values read, nested configs included.
        ("episodes: 0\n", "DemoRunConfig.episodes: must be >= 1"),
        ("executor: {workers: 0}\n", "ExecutorConfig.workers: must be >= 1"),
        ("executor: {workers: many}\n", "DemoRunConfig.executor.workers"),
        ("executr: {workers: 2}\n", "executr"),
        ("# nothing\n", "empty"),
        ("episodes: [1\n", "not valid YAML: .* \\(line 2, column 1\\)"),
    ],
)
def test_load_yaml_typed_names_the_file_and_field(tmp_path, text, message):
    path = tmp_path / "run_config.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=message) as e:
        load_yaml_typed(DemoRunConfig, path=path)
    assert str(e.value).startswith(str(path)) and "\n" not in str(e.value)


def test_load_yaml_typed_reads_a_good_file(tmp_path):
    path = tmp_path / "run_config.yaml"
    path.write_text("episodes: 7\nexecutor: {workers: 2}\n")
    config = load_yaml_typed(DemoRunConfig, path=path)
    assert config.episodes == 7 and config.executor.workers == 2
    with pytest.raises(ValueError, match="cannot read"):
        load_yaml_typed(DemoRunConfig, path=tmp_path / "missing.yaml")
