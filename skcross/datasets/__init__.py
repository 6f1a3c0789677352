"""Pose data: synthetic generator, JAAD annotations, pose-estimator readers.

The readers (``read_openpose``, ``read_alphapose``, ``read_mmpose``,
``read_ultralytics``, and ``read_poses``, which detects the format) return
tidy tables: ``video``, ``frame``, ``person``, the box when known, then
``<kp>_x, <kp>_y[, <kp>_c]`` columns with the layout in ``attrs["layout"]``.
"""

import lazy_loader as _lazy

# names load on first use (PEP 562), so the command line stays cheap
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_simulator._estimator_noise": ["ESTIMATOR_PRESETS", "EstimatorErrorModel"],
        "_formats": ["POSE_FORMATS", "detect_pose_format", "read_poses"],
        "_filters": ["FilterReport", "filter_poses"],
        "_jaad": ["MAPPINGS", "load_jaad", "load_jaad_boxes"],
        "_pose_table": ["load_pose_table"],
        "_mmpose": ["read_mmpose"],
        "_readers": ["read_alphapose", "read_openpose"],
        "_simulator._sequences": ["TRANSITIONS", "make_crossing_sequences"],
        "_simulator._synthetic": ["PAPER_CLASS_COUNTS", "load_synthetic", "make_crossing_poses"],
        "_ultralytics": ["read_ultralytics"],
    },
)

__all__ = [
    "ESTIMATOR_PRESETS",
    "EstimatorErrorModel",
    "FilterReport",
    "MAPPINGS",
    "PAPER_CLASS_COUNTS",
    "POSE_FORMATS",
    "TRANSITIONS",
    "detect_pose_format",
    "filter_poses",
    "load_jaad",
    "load_jaad_boxes",
    "load_pose_table",
    "load_synthetic",
    "make_crossing_poses",
    "make_crossing_sequences",
    "read_alphapose",
    "read_mmpose",
    "read_openpose",
    "read_poses",
    "read_ultralytics",
]
