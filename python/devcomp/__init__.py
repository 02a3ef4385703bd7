"""devcomp: developmental compression against catastrophic forgetting (Beaulieu, Kriegman, Bongard, GECCO 2018)."""
from importlib.metadata import PackageNotFoundError, version as _version

from . import evolution
from .evolution import PRESETS, RunDirError, load_champion, load_table
from .sim import (
    ENVIRONMENTS,
    BatchResult,
    Environment,
    Evaluation,
    SimConfig,
    evaluate,
    evaluate_batch,
)

try:
    __version__ = _version("devcomp")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"

from .treatments import TREATMENTS, make_treatment

__all__ = [
    "ENVIRONMENTS",
    "PRESETS",
    "RunDirError",
    "TREATMENTS",
    "evolution",
    "load_champion",
    "load_table",
    "make_treatment",
    "BatchResult",
    "Environment",
    "Evaluation",
    "SimConfig",
    "evaluate",
    "evaluate_batch",
    "__version__",
]
