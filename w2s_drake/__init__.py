"""w2s_drake: transferring simple skills to complex environments, on Drake."""

from pathlib import Path

__version__ = "0.1.0"

#: The repository's models/ directory (Drake package ``w2s_drake_models``).
MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
