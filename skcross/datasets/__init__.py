"""Pose data: synthetic generator, JAAD annotations, pose-estimator readers."""

import lazy_loader as _lazy

# names load on first use (PEP 562), so the command line stays cheap
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_estimator_noise": ["ESTIMATOR_PRESETS", "EstimatorErrorModel"],
        "_jaad": ["FilterReport", "MAPPINGS", "load_jaad", "load_jaad_boxes"],
        "_readers": ["read_alphapose", "read_openpose"],
        "_sequences": ["TRANSITIONS", "make_crossing_sequences"],
        "_synthetic": ["PAPER_CLASS_COUNTS", "load_synthetic", "make_crossing_poses"],
    },
)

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
