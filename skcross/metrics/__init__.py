"""Evaluation: the paper's per-class table, confusion matrices, the TTE test."""

from ._tte import TTEReport, find_transitions, response_frame, tte_report

__all__ = [
    "TTEReport",
    "find_transitions",
    "response_frame",
    "tte_report",
]
