"""Atomic, durable file writes and typed YAML reads that fail in one line.

``atomic_write`` leaves either the old file or the complete new one, even across a
kill -9 or a power cut: the new file is fsynced before the rename and its directory
after it. ``load_yaml_typed`` reads a dataclass from YAML and turns every way a file
can be wrong (unparseable, empty, an unknown key, a value of the wrong type, a value
its ``__post_init__`` refuses) into a one-line ValueError naming the file.
"""

from __future__ import annotations

import dataclasses as dc
import errno
import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path


def _fsync_path(path: Path, *, directory: bool = False) -> None:
    fd = os.open(path, os.O_RDONLY | (os.O_DIRECTORY if directory else 0))
    try:
        os.fsync(fd)
    except OSError as e:
        # Some file systems cannot fsync a directory; the rename still is atomic.
        if not directory or e.errno not in (errno.EINVAL, errno.ENOTSUP):
            raise
    finally:
        os.close(fd)


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Calls ``write(tmp)`` on a temporary path beside ``path``, then renames it over.

    The temporary file is fsynced before the rename and the directory after it, so
    once this returns the new contents are on disk; the rename is atomic on POSIX,
    so readers (and a crash at any point) see either the old file or the new one.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}"
    )
    os.close(fd)
    tmp_path = Path(tmp)
    # mkstemp makes the file owner-only; give it the permissions open() would.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_path, 0o666 & ~umask)
    try:
        write(tmp_path)
        _fsync_path(tmp_path)
        os.replace(tmp_path, path)
        _fsync_path(path.parent, directory=True)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def atomic_write_text(path: Path, text: str) -> None:
    """Writes text atomically."""
    atomic_write(path, lambda tmp: tmp.write_text(text))


def atomic_write_json(path: Path, obj: object) -> None:
    """Writes an indented JSON document atomically."""
    atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=True) + "\n")


def output_directory(path: Path | str, what: str = "--out") -> Path:
    """``path`` as a directory to write into, created if missing.

    Raises:
        ValueError: ``path`` exists and is not a directory (names ``what``).
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{what} {str(path)!r}: is a file, not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:  # a parent is a file, no permission, ...
        raise ValueError(f"{what} {str(path)!r}: cannot create ({e})") from None
    return path


def home_as_tilde(text: str) -> str:
    """``text`` with every path under the home directory written from ``~``: what
    the repository's files and datasets record names no machine's home."""
    return text.replace(str(Path.home()) + "/", "~/")


def one_line(text: str) -> str:
    """``text`` with its lines joined by "; " (for one-line error messages)."""
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip())


def _yaml_problem(e: Exception) -> str:
    """A parser error's problem and where it is, in one line."""
    mark = getattr(e, "problem_mark", None)
    problem = getattr(e, "problem", None) or getattr(e, "context", None)
    if mark is not None and problem:
        where = f"line {mark.line + 1}, column {mark.column + 1}"
        return f"not valid YAML: {problem} ({where})"
    return f"not valid YAML: {one_line(e)}"


def _yaml_field(e: BaseException) -> str:
    """The dotted field Drake's YAML reader was reading when ``e`` was raised ("" if
    unknown): the ``name`` of each of its merge frames on the traceback."""
    names: list[str] = []
    tb = e.__traceback__
    while tb is not None:
        frame = tb.tb_frame
        if frame.f_code.co_name == "_merge_yaml_dict_item_into_target":
            name = frame.f_locals.get("name")
            if isinstance(name, str) and (not names or names[-1] != name):
                names.append(name)
        tb = tb.tb_next
    return ".".join(names)


def revalidate(obj: object) -> None:
    """Runs ``__post_init__`` of ``obj`` and of every dataclass nested in it.

    ``yaml_load_typed`` builds the default object first and then sets the fields it
    read, so the checks in ``__post_init__`` never saw the file's values.
    """
    if dc.is_dataclass(obj) and not isinstance(obj, type):
        for field in dc.fields(obj):
            value = getattr(obj, field.name)
            for item in value if isinstance(value, list) else [value]:
                revalidate(item)
        post_init = getattr(obj, "__post_init__", None)
        if post_init is not None:
            post_init()


def load_yaml_typed(
    schema: type,
    *,
    path: Path | str | None = None,
    text: str | None = None,
    where: str | None = None,
):
    """A ``schema`` dataclass read from the YAML file ``path`` (or ``text``), checked.

    Raises:
        ValueError: one line, starting with ``where`` (default: the file, or "YAML
            text"): the file is missing,
            empty, not YAML, has a key ``schema`` does not know or a value of the
            wrong type, or a value ``__post_init__`` refuses.
    """
    import yaml
    from pydrake.common.yaml import yaml_load_typed

    if where is None:
        where = "YAML text" if path is None else str(path)
    if path is not None:
        try:
            text = Path(path).read_text()
        except (OSError, UnicodeDecodeError) as e:
            raise ValueError(f"{where}: cannot read ({e})") from None
    try:
        empty = yaml.safe_load(text) is None
    except yaml.constructor.ConstructorError:
        empty = False  # a !Tag of the schema (scene shapes): Drake's reader knows it
    except yaml.YAMLError as e:
        raise ValueError(f"{where}: {_yaml_problem(e)}") from None
    if empty:
        raise ValueError(f"{where}: empty; need a {schema.__name__} mapping")
    try:
        value = yaml_load_typed(schema=schema, data=text)
    except yaml.YAMLError as e:
        raise ValueError(f"{where}: {_yaml_problem(e)}") from None
    except (RuntimeError, TypeError, AttributeError, ValueError) as e:
        # Drake's reader names the unknown key, not always the field it was in.
        field = _yaml_field(e)
        at = f"{schema.__name__}.{field}" if field else schema.__name__
        raise ValueError(f"{where}: {at}: {one_line(e)}") from None
    try:
        revalidate(value)
    except ValueError as e:
        raise ValueError(f"{where}: {one_line(e)}") from None
    return value
