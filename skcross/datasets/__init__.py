"""Pose data: synthetic generator, JAAD annotations, pose-estimator readers."""

from ._estimator_noise import ESTIMATOR_PRESETS, EstimatorErrorModel
from ._jaad import MAPPINGS, FilterReport, load_jaad, load_jaad_boxes
from ._readers import read_alphapose, read_openpose
from ._sequences import TRANSITIONS, make_crossing_sequences
from ._synthetic import PAPER_CLASS_COUNTS, load_synthetic, make_crossing_poses

__all__ = [
    "ESTIMATOR_PRESETS",
    "EstimatorErrorModel",
    "FilterReport",
    "MAPPINGS",
    "PAPER_CLASS_COUNTS",
    "TRANSITIONS",
    "load_jaad",
    "load_jaad_boxes",
    "load_synthetic",
    "make_crossing_poses",
    "make_crossing_sequences",
    "read_alphapose",
    "read_openpose",
]
