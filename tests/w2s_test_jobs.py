"""Job functions for tests/test_executor.py, imported by name in executor workers."""

import os
from pathlib import Path


def square(x: int) -> int:
    return x * x


def fail_on_three(x: int) -> int:
    """Raises for 3, squares the rest."""
    if x == 3:
        raise ValueError("three is not allowed")
    return x * x


def die_once(item: tuple[int, str]) -> int:
    """Kills its worker process the first time it sees x (a marker file remembers)."""
    x, marker_dir = item
    marker = Path(marker_dir) / f"died_{x}"
    if not marker.exists():
        marker.write_text("")
        os._exit(1)
    return x * x


def die_always(x: int) -> int:
    """Kills its worker process for 2; squares the rest."""
    if x == 2:
        os._exit(1)
    return x * x
