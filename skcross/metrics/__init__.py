"""Evaluation: the paper's per-class table, confusion matrices, the TTE test."""

from ._reports import (
    CLASSES,
    format_per_class_report,
    per_class_report,
    plot_confusion_matrix,
    plot_fold_scores,
)
from ._tte import TTEReport, find_transitions, response_frame, tte_report
from ._tte_plots import plot_rf_histogram, plot_tte_sequence, state_colors

__all__ = [
    "CLASSES",
    "TTEReport",
    "find_transitions",
    "format_per_class_report",
    "per_class_report",
    "plot_confusion_matrix",
    "plot_fold_scores",
    "plot_rf_histogram",
    "plot_tte_sequence",
    "response_frame",
    "state_colors",
    "tte_report",
]
