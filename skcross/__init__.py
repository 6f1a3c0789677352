"""skcross: pedestrian crossing states (C / NC / LONG) from a single 2D pose.

Implements Wang & Papanikolopoulos, "Estimating Pedestrian Crossing States
Based on Single 2D Body Pose", as scikit-learn estimators.
"""

from ._baselines import make_logreg_baseline, make_svm_baseline
from ._convert import convert_layout
from ._export import export_onnx
from ._fang import FangFeatures
from ._inference import CompiledPipeline, compile_pipeline
from ._layouts import (
    STABLE_KEYPOINTS,
    KeypointLayout,
    available_layouts,
    get_layout,
    keypoint_columns,
)
from ._mlp import PoseMLP, PoseMLPClassifier
from ._models import available_models, default_param_grid, make_model
from ._normalization import InvalidPoseWarning, PoseNormalizer, normalize_poses
from ._persistence import InconsistentSkcrossVersionWarning
from ._pipeline import make_paper_pipeline
from ._selection import StablePoseSelector
from ._version import __version__

__all__ = [
    "STABLE_KEYPOINTS",
    "CompiledPipeline",
    "FangFeatures",
    "InconsistentSkcrossVersionWarning",
    "InvalidPoseWarning",
    "KeypointLayout",
    "PoseMLP",
    "PoseMLPClassifier",
    "PoseNormalizer",
    "StablePoseSelector",
    "__version__",
    "available_layouts",
    "available_models",
    "compile_pipeline",
    "convert_layout",
    "default_param_grid",
    "export_onnx",
    "get_layout",
    "keypoint_columns",
    "make_logreg_baseline",
    "make_model",
    "make_paper_pipeline",
    "make_svm_baseline",
    "normalize_poses",
]
