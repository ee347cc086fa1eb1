"""w2s_drake: transferring simple skills to complex environments, on Drake.

The public Python API (w2s_drake/api.py, docs/api.md) is importable from here,
``w2s_drake.generate_scene`` and so on; it is loaded on first use, so that
``import w2s_drake`` (and ``w2s --help``) import neither Drake nor torch.
"""

from pathlib import Path

__version__ = "0.1.0"

#: The repository's models/ directory (Drake package ``w2s_drake_models``).
MODELS_DIR = Path(__file__).resolve().parent.parent / "models"


def shipped_path(path: str) -> str:
    """``path`` as given where it exists (or is absolute); else, for a relative path
    that names something in this repository (the defaults and diagrams/ say
    "models/skills/grasp_cpu"), that file: so the shipped models are found from any
    working directory."""
    given = Path(path).expanduser()
    if given.is_absolute() or given.exists():
        return str(given)
    in_repo = MODELS_DIR.parent / given
    return str(in_repo) if in_repo.exists() else str(given)


# w2s_drake.api.__all__ (a test keeps them equal; listed here so that dir() and
# the lazy lookup work without importing the API).
API = (
    "AffordanceModel",
    "Q_HOME",
    "SceneObservation",
    "SolveStartConfiguration",
    "StartOptimiserConfig",
    "observe_scene",
    "BCSkillPolicy",
    "Box",
    "Cylinder",
    "DecompositionConfig",
    "EpisodeRecord",
    "GenerationError",
    "GeneratorConfig",
    "HeldInHand",
    "KinematicView",
    "MakeStation",
    "Mesh",
    "NoStartError",
    "OracleHookError",
    "OracleStart",
    "OracleVerdict",
    "PipelineConfig",
    "PipelineResult",
    "PipelineScenario",
    "SamplingReport",
    "SceneObject",
    "SceneSpec",
    "SceneSpecError",
    "SkillEpisodeRunner",
    "Sphere",
    "StartDomain",
    "StartSample",
    "StartSampler",
    "StartSamplerConfig",
    "Station",
    "StationConfig",
    "UserObject",
    "Visibility",
    "build_station",
    "generate_scene",
    "load_policy",
    "load_scenario",
    "load_scene",
    "oracle_start",
    "run_episode",
    "run_pipeline_episode",
    "sample_starts",
    "save_scene",
    "scenario_place_scene",
    "scenario_scene",
    "scene_from_yaml",
    "target_visibility",
)


def __getattr__(name: str):
    """``w2s_drake.<API name>``: imports w2s_drake.api on first use (PEP 562)."""
    if name in API:
        from w2s_drake import api

        return getattr(api, name)
    raise AttributeError(f"module 'w2s_drake' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *API})
