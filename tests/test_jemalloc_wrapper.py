"""scripts/tools/with_jemalloc.sh: the library is preloaded for the command and its
children, and a missing library is a one-line refusal (CI has no jemalloc)."""

import os
import subprocess
from pathlib import Path

WRAPPER = Path(__file__).resolve().parents[1] / "scripts" / "tools" / "with_jemalloc.sh"


def run(lib: Path, *command: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "W2S_JEMALLOC": str(lib), "LD_PRELOAD": ""}
    return subprocess.run(
        [str(WRAPPER), *command], env=env, capture_output=True, text=True, check=False
    )


def test_the_library_is_preloaded_for_the_command_and_its_children(tmp_path):
    # Any file stands for the library: the loader ignores one it cannot load.
    lib = tmp_path / "libfake.so"
    lib.write_bytes(b"")
    done = run(lib, "sh", "-c", 'sh -c "echo \\$LD_PRELOAD"')
    assert done.returncode == 0 and done.stdout.strip() == str(lib)


def test_a_missing_library_is_refused(tmp_path):
    done = run(tmp_path / "none.so", "true")
    assert done.returncode == 2
    assert "none.so" in done.stderr and len(done.stderr.splitlines()) == 1
