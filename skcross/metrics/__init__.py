"""Evaluation: the paper's per-class table, confusion matrices, the TTE test."""

from ._reports import (
    CLASSES,
    format_per_class_report,
    per_class_report,
    plot_confusion_matrix,
    plot_fold_scores,
)

__all__ = [
    "CLASSES",
    "format_per_class_report",
    "per_class_report",
    "plot_confusion_matrix",
    "plot_fold_scores",
]
