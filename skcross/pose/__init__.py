"""Pose input layer: keypoint layouts, input conventions, conversion, selection, normalization.

Its public names are also re-exported by :mod:`skcross` (``skcross.get_layout``
is ``skcross.pose.get_layout``).
"""

import lazy_loader as _lazy

# names load on first use (PEP 562), so the command line stays cheap
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_convert": ["convert_layout"],
        "_coordinates": ["to_pixels"],
        "_layouts": [
            "STABLE_KEYPOINTS",
            "KeypointLayout",
            "available_layouts",
            "get_layout",
            "keypoint_columns",
        ],
        "_normalization": ["InvalidPoseWarning", "PoseNormalizer", "normalize_poses"],
        "_selection": ["StablePoseSelector"],
        "_usable": ["usable_mask"],
    },
)

__all__ = [
    "STABLE_KEYPOINTS",
    "InvalidPoseWarning",
    "KeypointLayout",
    "PoseNormalizer",
    "StablePoseSelector",
    "available_layouts",
    "convert_layout",
    "get_layout",
    "keypoint_columns",
    "normalize_poses",
    "to_pixels",
    "usable_mask",
]
