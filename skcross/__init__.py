"""skcross: pedestrian crossing states (C / NC / LONG) from a single 2D pose.

Implements Wang & Papanikolopoulos, "Estimating Pedestrian Crossing States
Based on Single 2D Body Pose", as scikit-learn estimators.
"""

from ._fang import FangFeatures
from ._layouts import (
    STABLE_KEYPOINTS,
    KeypointLayout,
    available_layouts,
    get_layout,
    keypoint_columns,
)
from ._mlp import PoseMLP, PoseMLPClassifier
from ._normalization import InvalidPoseWarning, PoseNormalizer, normalize_poses
from ._pipeline import make_paper_pipeline
from ._selection import StablePoseSelector
from ._version import __version__

__all__ = [
    "STABLE_KEYPOINTS",
    "FangFeatures",
    "InvalidPoseWarning",
    "KeypointLayout",
    "PoseMLP",
    "PoseMLPClassifier",
    "PoseNormalizer",
    "StablePoseSelector",
    "__version__",
    "available_layouts",
    "get_layout",
    "keypoint_columns",
    "make_paper_pipeline",
    "normalize_poses",
]
