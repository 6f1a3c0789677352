"""Helpers shared by the tests: pose sets and small fitted pipelines.

Tests import from here (``from helpers import ...``), never from another
test module.
"""

from .harness_poses import crossing_poses, write_poses_csv
from .imports import heavy_modules_after
from .jaad_files import POSE, jaad_box, tte_frames, write_jaad, write_openpose_frame
from .pose_cases import (
    BOX,
    BOX_CASES,
    CASES,
    PoseCase,
    case_pose,
    expected_normalizable,
    fit_indicator_pipeline,
    with_box,
)
from .raw_poses import LABELS, PIPELINE_CONFIGS, fit_pipeline, make_raw_poses
from .toy_poses import make_toy_poses

__all__ = [
    "BOX",
    "BOX_CASES",
    "CASES",
    "LABELS",
    "PIPELINE_CONFIGS",
    "POSE",
    "PoseCase",
    "case_pose",
    "crossing_poses",
    "expected_normalizable",
    "fit_indicator_pipeline",
    "fit_pipeline",
    "heavy_modules_after",
    "jaad_box",
    "make_raw_poses",
    "make_toy_poses",
    "tte_frames",
    "with_box",
    "write_jaad",
    "write_openpose_frame",
    "write_poses_csv",
]
