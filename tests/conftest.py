"""Shared by every test folder: tests/ is importable, so helpers used by more than
one folder (w2s_test_*.py here) are written once."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
