"""What the repository ships names no machine's directories: paths are repo-relative
or ``~/...``, so MODEL.md commands and recorded configs mean the same on any machine."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# An absolute home directory: /root/... or /home/<user>/...
HOME_PATH = re.compile(r"(?<![\w~.])/(?:root|home/[\w.-]+)/")
TEXT = {".md", ".json", ".yaml", ".yml", ".csv", ".txt", ".log", ".urdf", ".xml"}


def shipped_text_files():
    for top in ("models", "docs"):
        for path in sorted((ROOT / top).rglob("*")):
            if path.is_file() and path.suffix in TEXT:
                yield path
    yield ROOT / "README.md"


def test_the_pattern_finds_home_directories():
    assert HOME_PATH.search("--out /root/w2s_data/x")
    assert HOME_PATH.search("data: [/home/alice/w2s_data]")
    assert not HOME_PATH.search("--out ~/w2s_data/x and models/skills/grasp_cpu")


def test_no_shipped_file_names_a_home_directory():
    files = list(shipped_text_files())
    assert any(p.parent.name == "grasp_cpu" for p in files)
    offenders = [
        f"{p.relative_to(ROOT)}:{i + 1}"
        for p in files
        for i, line in enumerate(p.read_text(errors="replace").splitlines())
        if HOME_PATH.search(line)
    ]
    assert offenders == []
