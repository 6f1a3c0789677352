"""Pose data: synthetic generator, JAAD annotations, pose-estimator readers."""

from ._synthetic import PAPER_CLASS_COUNTS, load_synthetic, make_crossing_poses

__all__ = [
    "PAPER_CLASS_COUNTS",
    "load_synthetic",
    "make_crossing_poses",
]
