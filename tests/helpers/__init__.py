"""Helpers shared by the tests: pose sets and small fitted pipelines.

Tests import from here (``from helpers import ...``), never from another
test module.
"""

from .harness_poses import crossing_poses, write_poses_csv
from .raw_poses import LABELS, PIPELINE_CONFIGS, fit_pipeline, make_raw_poses
from .toy_poses import make_toy_poses

__all__ = [
    "LABELS",
    "PIPELINE_CONFIGS",
    "crossing_poses",
    "fit_pipeline",
    "make_raw_poses",
    "make_toy_poses",
    "write_poses_csv",
]
