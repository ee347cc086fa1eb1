"""What every dataset directory has: a JSON manifest of a named format and version,
and a writer lock; and the errors that name what is wrong with them."""

import json
import os
from pathlib import Path

MANIFEST = "manifest.json"
LOCK = ".writer.lock"


class DatasetLayoutError(ValueError):
    """A dataset directory does not have the documented layout; says what is wrong."""


def failure_category(reason: str) -> str:
    """The part of a failure reason before its first ':' ("collision", "dropped")."""
    return reason.split(":", 1)[0].strip() or "unknown"


def read_json_manifest(
    root: Path, *, format: str, version: int, keys: tuple[str, ...]
) -> dict | None:
    """The manifest in ``root``, or None if there is none.

    Raises:
        DatasetLayoutError: it exists but is not valid JSON, not of ``format`` and
            ``version``, or lacks one of ``keys``.
    """
    path = Path(root) / MANIFEST
    if not path.exists():
        return None
    try:
        manifest = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise DatasetLayoutError(f"{path}: not valid JSON ({e})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != format:
        raise DatasetLayoutError(f"{path}: not a {format} manifest")
    if manifest.get("format_version") != version:
        raise DatasetLayoutError(
            f"{path}: format_version {manifest.get('format_version')!r}, this reader "
            f"reads {version}"
        )
    for key in keys:
        if key not in manifest:
            raise DatasetLayoutError(f"{path}: has no {key!r}")
    return manifest


def lock_directory(root: Path) -> int:
    """Takes the directory's writer lock and returns its file descriptor (close it to
    release). One writer per directory: an exclusive lock the OS drops when the
    process ends, however it ends, so a kill -9 leaves no stale lock.

    Raises:
        ValueError: another process holds it.
    """
    import fcntl

    fd = os.open(Path(root) / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise ValueError(f"{root}: another run is writing this dataset") from None
    return fd


class DirectoryWriter:
    """Base of the dataset writers: holds the directory's writer lock (taken with
    ``self._lock = lock_directory(root)``) and releases it on close, at the end of a
    ``with`` block, or when the writer is collected."""

    _lock = -1

    def close(self) -> None:
        """Releases the directory (anything not yet written stays unwritten)."""
        if self._lock >= 0:
            os.close(self._lock)
            self._lock = -1

    def __enter__(self):
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        self.close()
