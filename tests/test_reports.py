"""Table I, its text, the figures, and the paper's ordered split."""

import numpy as np
import pandas as pd
import pytest

from skcross.metrics import (
    format_per_class_report,
    per_class_report,
    plot_confusion_matrix,
    plot_fold_scores,
)
from skcross.model_selection import PaperSplit, paper_split

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _paper_predictions():
    """Predictions with the counts of the paper's Table I."""
    parts = []
    for label, total, correct, wrong_as in (
        ("C", 626, 439, "NC"),
        ("NC", 862, 797, "C"),
        ("LONG", 724, 561, "NC"),
    ):
        parts.append(([label] * total, [label] * correct + [wrong_as] * (total - correct)))
    y_true = sum((t for t, _ in parts), [])
    y_pred = sum((p for _, p in parts), [])
    return y_true, y_pred


def test_per_class_report_reproduces_the_papers_table():
    report = per_class_report(*_paper_predictions())
    assert report["Class"].tolist() == ["C", "NC", "LONG", "ALL"]
    assert report["Total"].tolist() == [626, 862, 724, 2212]
    assert report["Correct"].tolist() == [439, 797, 561, 1797]
    rows = [line.split() for line in format_per_class_report(report).splitlines()]
    # the paper prints 77.48% and 81.23% for 561/724 = 0.77486 and
    # 1797/2212 = 0.81239: it truncates there, and rounds elsewhere
    assert rows == [
        ["Class", "Total", "Correct", "Accuracy"],
        ["C", "626", "439", "70.13%"],
        ["NC", "862", "797", "92.46%"],
        ["LONG", "724", "561", "77.49%"],
        ["ALL", "2212", "1797", "81.24%"],
        # the headline: the mean of the class recalls, which C-heavy data cannot inflate
        ["balanced", "accuracy", "(mean", "class", "recall):", "80.02%"],
    ]
    assert report.attrs["balanced_accuracy"] == pytest.approx(
        (439 / 626 + 797 / 862 + 561 / 724) / 3
    )


def test_per_class_report_edge_cases():
    report = per_class_report(["C", "NC"], ["C", "walking"])
    assert report.set_index("Class").loc["LONG", "Total"] == 0
    assert np.isnan(report.set_index("Class").loc["LONG", "Accuracy"])
    assert report.iloc[-1]["Accuracy"] == 0.5  # an unknown prediction is wrong
    with pytest.raises(ValueError, match=r"labels \['walking'\] that are not in labels"):
        per_class_report(["walking"], ["C"])
    with pytest.raises(ValueError, match="same length"):
        per_class_report(["C", "C"], ["C"])


def test_confusion_matrix_figure_saves_as_png(tmp_path):
    display = plot_confusion_matrix(*_paper_predictions(), title="paper")
    assert display.confusion_matrix[0].tolist() == [439, 187, 0]  # C row
    path = tmp_path / "confusion.png"
    display.figure_.savefig(path)
    assert path.read_bytes()[:8] == PNG_MAGIC


def test_fold_scores_plot_pairs_the_folds(tmp_path):
    scores = pd.DataFrame(
        {
            "model": ["mlp"] * 3 + ["svm"] * 3,
            "fold": [0, 1, 2] * 2,
            "metric": "accuracy",
            "value": [0.8, 0.82, 0.79, 0.7, 0.75, 0.72],
        }
    )
    ax = plot_fold_scores(scores)
    assert [t.get_text() for t in ax.get_xticklabels()] == ["mlp", "svm"]
    fold_lines = [line for line in ax.get_lines() if len(line.get_xdata()) == 2]
    pairs = [tuple(line.get_ydata()) for line in fold_lines][:3]
    assert pairs == [(0.8, 0.7), (0.82, 0.75), (0.79, 0.72)]
    ax.figure.savefig(tmp_path / "folds.png")
    with pytest.raises(ValueError, match="No 'f1' scores; the metrics are"):
        plot_fold_scores(scores, "f1")


def test_paper_split_keeps_order():
    X = np.arange(100).reshape(50, 2)
    y = np.array(["C"] * 50)
    X_train, X_test, y_train, y_test = paper_split(X, y)
    assert len(X_test) == 8 and len(X_train) == 42  # ceil(0.16 * 50)
    assert X_train[:, 0].tolist() == list(range(0, 84, 2))
    assert X_test[0, 0] == 84
    frame = pd.DataFrame(X)
    train, test = paper_split(frame, test_size=10)
    assert test.index.tolist() == list(range(40, 50))
    # the paper's own counts on its 12,756 poses
    train, test = next(PaperSplit(test_size=2212).split(np.zeros(12756)))
    assert (len(train), len(test)) == (10544, 2212)


@pytest.mark.parametrize("test_size", [0.0, 1.0, 50, -3, "half"])
def test_paper_split_rejects_sizes_that_leave_a_side_empty(test_size):
    with pytest.raises(ValueError, match="test_size"):
        paper_split(np.zeros((50, 2)), test_size=test_size)
