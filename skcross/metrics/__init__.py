"""Evaluation: the paper's per-class table, confusion matrices, the TTE test."""

from ._tte import TTEReport, find_transitions, response_frame, tte_report
from ._tte_plots import plot_rf_histogram, plot_tte_sequence, state_colors

__all__ = [
    "TTEReport",
    "find_transitions",
    "plot_rf_histogram",
    "plot_tte_sequence",
    "response_frame",
    "state_colors",
    "tte_report",
]
