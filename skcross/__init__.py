"""skcross: pedestrian crossing states (C / NC / LONG) from a single 2D pose.

Implements Wang & Papanikolopoulos, "Estimating Pedestrian Crossing States
Based on Single 2D Body Pose", as scikit-learn estimators.

The public names below load on first use (PEP 562, via ``lazy_loader``), so
``import skcross`` and ``skcross --version`` do not import torch or skorch.
"""

import lazy_loader as _lazy

from ._version import __version__

# public name -> the private module (relative to this package) that defines it
_SUBMODULE_ATTRS = {
    "_version": ["InconsistentSkcrossVersionWarning"],
    "_pipelines": [
        "available_models",
        "default_param_grid",
        "make_logreg_baseline",
        "make_model",
        "make_paper_pipeline",
        "make_robust_pipeline",
        "make_svm_baseline",
    ],
    "deploy._compiled": ["CompiledPipeline", "compile_pipeline"],
    "deploy._onnx": ["export_onnx"],
    "deploy._predict_to_file": ["predict_to_file"],
    "estimators._fang": ["FangFeatures"],
    "estimators._mlp": ["PoseMLP", "PoseMLPClassifier"],
    "models._files": ["load_model", "read_model_metadata", "save_model"],
    "pose._convert": ["convert_layout"],
    "pose._coordinates": ["to_pixels"],
    "pose._layouts": [
        "STABLE_KEYPOINTS",
        "KeypointLayout",
        "available_layouts",
        "get_layout",
        "keypoint_columns",
    ],
    "pose._normalization": ["InvalidPoseWarning", "PoseNormalizer", "normalize_poses"],
    "pose._selection": ["StablePoseSelector"],
    "pose._usable": ["usable_mask"],
}

__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submodules=["datasets", "metrics", "model_selection", "models", "tracking"],
    submod_attrs=_SUBMODULE_ATTRS,
)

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
    "load_model",
    "make_logreg_baseline",
    "make_model",
    "make_paper_pipeline",
    "make_robust_pipeline",
    "make_svm_baseline",
    "normalize_poses",
    "predict_to_file",
    "read_model_metadata",
    "save_model",
    "to_pixels",
    "usable_mask",
]
