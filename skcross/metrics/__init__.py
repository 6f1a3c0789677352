"""Evaluation: the paper's per-class table, confusion matrices, robustness to
missing keypoints, the TTE test, and pictures of predicted states."""

import lazy_loader as _lazy

# names load on first use (PEP 562), so the command line stays cheap
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_reports": [
            "CLASSES",
            "format_per_class_report",
            "frame_image_path",
            "per_class_report",
            "plot_confusion_matrix",
            "plot_fold_scores",
        ],
        "_robustness": [
            "JOINT_GROUPS",
            "missing_stable_keypoints",
            "plot_robustness",
            "robustness_report",
        ],
        "_state_plots": [
            "frame_image_path",
            "plot_skeleton",
            "plot_state_summary",
            "plot_track",
            "plot_track_states",
        ],
        "_tte": ["TTEReport", "find_transitions", "response_frame", "tte_report"],
        "_tte_plots": ["plot_rf_histogram", "plot_tte_sequence", "state_colors"],
    },
)

__all__ = [
    "CLASSES",
    "JOINT_GROUPS",
    "TTEReport",
    "find_transitions",
    "format_per_class_report",
    "frame_image_path",
    "missing_stable_keypoints",
    "per_class_report",
    "plot_confusion_matrix",
    "plot_fold_scores",
    "plot_rf_histogram",
    "plot_robustness",
    "plot_skeleton",
    "plot_state_summary",
    "plot_track",
    "plot_track_states",
    "plot_tte_sequence",
    "response_frame",
    "robustness_report",
    "state_colors",
    "tte_report",
]
