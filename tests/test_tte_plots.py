"""TTE figures: what they draw, checked on reports with known answers."""

import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_hex

from skcross import keypoint_columns
from skcross.metrics import plot_rf_histogram, plot_tte_sequence, state_colors, tte_report

LABELS = ["NC"] * 10 + ["C"] * 40


def frames_with(rfs, poses=False):
    rng = np.random.default_rng(0)
    parts = []
    for ped, rf in enumerate(rfs):
        pred = list(LABELS)
        if rf is None:
            pred = ["NC"] * len(LABELS)
        elif rf < 0:
            pred[10 + rf : 10] = ["C"] * -rf
        else:
            pred[10 : 10 + rf] = ["NC"] * rf
        part = pd.DataFrame({"ped_id": ped, "frame": range(50), "label": LABELS, "pred": pred})
        if poses:
            columns = keypoint_columns("coco18", confidence=True)
            pose = np.c_[rng.uniform(100, 140, 18), np.linspace(50, 250, 18), np.ones(18)]
            part[columns] = np.tile(pose.ravel(), (50, 1))
        parts.append(part)
    return pd.concat(parts, ignore_index=True)


def bar_heights(ax):
    bars = [p for container in ax.containers for p in container]
    return {round(p.get_x() + p.get_width() / 2): p.get_height() for p in bars}


def test_histogram_counts_every_response():
    report = tte_report(None, frames_with([-3, -3, 0, 4, 19, None]), predictions="pred")
    ax = plot_rf_histogram(report)
    heights = bar_heights(ax)
    assert set(heights) == set(range(-5, 20))  # one bar per RF from -before to the latest
    assert {rf: h for rf, h in heights.items() if h} == {-3: 2, 0: 1, 4: 1, 19: 1}
    within, late = ({to_hex(p.get_facecolor()) for p in c if p.get_height()} for c in ax.containers)
    assert len(late) == len(within) == 1 and late != within
    assert "1 without response" in ax.get_title()
    assert bar_heights(report.plot_histogram()) == heights  # the method draws the same


def test_sequence_strip_shows_truth_and_prediction_per_frame():
    report = tte_report(None, frames_with([4, -5, -3]), predictions="pred")
    ax = plot_tte_sequence(report, 0, show_poses=False)
    colors = state_colors(["C", "NC"])
    cells = [p for p in ax.patches if p.get_fill()]
    assert len(cells) == 2 * 20  # the 20-frame window, two rows
    truth = [to_hex(p.get_facecolor()) for p in cells[0::2]]
    pred = [to_hex(p.get_facecolor()) for p in cells[1::2]]
    assert truth == [colors["NC"]] * 5 + [colors["C"]] * 15
    assert pred == [colors["NC"]] * 9 + [colors["C"]] * 11  # RF = 4
    assert "RF = 4" in ax.get_title()
    # the default is the transition answered before its TTEF (not merely from the window's
    # first frame on), as in the paper's figure
    assert "RF = -3" in plot_tte_sequence(report, show_poses=False).get_title()


def test_late_response_extends_the_strip_and_poses_are_drawn():
    report = tte_report(None, frames_with([22], poses=True), predictions="pred")
    ax = report.plot_sequence(0)
    cells = [p for p in ax.patches if p.get_fill()]
    assert len(cells) == 2 * (5 + 22 + 9)  # up to the end of the late CE
    figures = ax.child_axes
    assert len(figures) == 36 and all(len(f.lines) == 9 + 1 for f in figures)  # limbs, joints
    assert not plot_tte_sequence(report, 0, show_poses=False).child_axes


def test_sequence_plot_refuses_bad_choices():
    frames = frames_with([0])
    report = tte_report(None, frames.iloc[7:], predictions="pred")  # 3 frames before the TTEF
    with pytest.raises(ValueError, match="skipped by the TTE test"):
        plot_tte_sequence(report, 0)
    with pytest.raises(ValueError, match="no evaluated transition"):
        plot_tte_sequence(report)
    report = tte_report(None, frames, predictions="pred")
    with pytest.raises(ValueError, match="lack the 'coco18' keypoint columns"):
        plot_tte_sequence(report, 0, show_poses=True)
