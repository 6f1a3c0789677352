"""The paper's Table I, confusion matrices and a plot of models' fold scores."""

import numpy as np
import pandas as pd
from sklearn.metrics import ConfusionMatrixDisplay

from .._classes import CLASSES
from .._docstrings import fill_doc
from ._tte_plots import _new_axes

__all__ = [
    "CLASSES",
    "format_per_class_report",
    "per_class_report",
    "plot_confusion_matrix",
    "plot_fold_scores",
]


def per_class_report(y_true, y_pred, *, labels=CLASSES):
    """The paper's Table I: poses, correct predictions and accuracy per class.

    Accuracy is ``correct / total`` (the paper's ``AC = C / T``): per class
    it is the recall of that class, and on the ``ALL`` row the overall
    accuracy. On imbalanced data (73 % of the real JAAD poses are C) the
    overall accuracy hides a weak class: the headline is the balanced
    accuracy, the mean of the class rows' recalls, which
    :func:`format_per_class_report` prints under the table and
    ``report.attrs["balanced_accuracy"]`` holds.

    Parameters
    ----------
    y_true : array-like of shape (n_samples,)
        True states.
    y_pred : array-like of shape (n_samples,)
        Predicted states; a prediction outside ``labels`` counts as wrong.
    labels : sequence of str, default=("C", "NC", "LONG")
        Classes, in row order.

    Returns
    -------
    report : DataFrame
        Columns ``Class``, ``Total``, ``Correct``, ``Accuracy`` (a fraction;
        NaN for a class with no poses), one row per class and an ``ALL`` row.
        :func:`format_per_class_report` renders it as text.

    Raises
    ------
    ValueError
        If the lengths differ, or ``y_true`` holds a label outside ``labels``.

    Examples
    --------
    >>> from skcross.metrics import per_class_report, format_per_class_report
    >>> y_true = ["C", "C", "NC", "LONG", "LONG"]
    >>> y_pred = ["C", "NC", "NC", "LONG", "C"]
    >>> report = per_class_report(y_true, y_pred)
    >>> report["Correct"].tolist()
    [1, 1, 1, 3]
    >>> print(format_per_class_report(report))
    Class  Total  Correct  Accuracy
        C      2        1    50.00%
       NC      1        1   100.00%
     LONG      2        1    50.00%
      ALL      5        3    60.00%
    balanced accuracy (mean class recall): 66.67%
    """
    y_true = np.asarray(y_true, dtype=object)
    y_pred = np.asarray(y_pred, dtype=object)
    if y_true.shape != y_pred.shape or y_true.ndim != 1:
        raise ValueError(
            "y_true and y_pred must be 1-D and of the same length; got shapes "
            f"{y_true.shape} and {y_pred.shape}."
        )
    labels = list(labels)
    unknown = sorted(set(y_true.tolist()) - set(labels), key=str)
    if unknown:
        raise ValueError(
            f"y_true holds labels {unknown} that are not in labels={labels}; "
            "pass labels= with every class."
        )
    correct = y_true == y_pred
    rows = []
    for label in labels:
        of_class = y_true == label
        rows.append((label, int(of_class.sum()), int(correct[of_class].sum())))
    rows.append(("ALL", len(y_true), int(correct.sum())))
    report = pd.DataFrame(rows, columns=["Class", "Total", "Correct"])
    totals = report["Total"].to_numpy(dtype=float)
    with np.errstate(invalid="ignore", divide="ignore"):  # empty class -> NaN
        report["Accuracy"] = np.where(totals > 0, report["Correct"] / totals, np.nan)
    report.attrs["balanced_accuracy"] = _balanced_accuracy(report)
    return report


def _balanced_accuracy(report):
    """The mean of the class rows' recalls (a class without poses has none)."""
    recalls = report.loc[report["Class"] != "ALL", "Accuracy"]
    return float(recalls.mean()) if recalls.notna().any() else np.nan


def format_per_class_report(report):
    """Plain-text rendering of :func:`per_class_report`, accuracy in percent.

    Parameters
    ----------
    report : DataFrame
        As returned by :func:`per_class_report`.

    Returns
    -------
    str
        The table, one line per row of ``report``, then the balanced
        accuracy (the mean of the class rows' recalls; the headline score).

    Examples
    --------
    >>> from skcross.metrics import per_class_report, format_per_class_report
    >>> report = per_class_report(["C", "NC", "NC", "LONG"], ["C", "NC", "C", "LONG"])
    >>> print(format_per_class_report(report).splitlines()[2])
       NC      2        1    50.00%
    """
    table = report.to_string(
        index=False, formatters={"Accuracy": lambda value: f"{100 * value:.2f}%"}
    )
    balanced = _balanced_accuracy(report)
    return f"{table}\nbalanced accuracy (mean class recall): {100 * balanced:.2f}%"


def plot_confusion_matrix(y_true, y_pred, *, labels=CLASSES, normalize=None, ax=None, title=None):
    """Confusion matrix of crossing states, via scikit-learn's ``ConfusionMatrixDisplay``.

    Parameters
    ----------
    y_true, y_pred : array-like of shape (n_samples,)
        True and predicted states.
    labels : sequence of str, default=("C", "NC", "LONG")
        Row and column order.
    normalize : {"true", "pred", "all"} or None, default=None
        As in :func:`sklearn.metrics.confusion_matrix`; None shows counts.
    ax : matplotlib Axes, optional
        Where to draw; by default a new figure (not registered with pyplot,
        so nothing pops up: save it with ``display.figure_.savefig(path)``).
    title : str, optional
        Axes title.

    Returns
    -------
    display : sklearn.metrics.ConfusionMatrixDisplay
        The drawn display; ``display.ax_`` holds the axes.

    Examples
    --------
    >>> from skcross.metrics import plot_confusion_matrix
    >>> display = plot_confusion_matrix(["C", "NC", "LONG"], ["C", "C", "LONG"])
    >>> display.confusion_matrix.tolist()
    [[1, 0, 0], [1, 0, 0], [0, 0, 1]]
    """
    ax = _new_axes(ax, (4.2, 3.8))
    display = ConfusionMatrixDisplay.from_predictions(
        y_true,
        y_pred,
        labels=list(labels),
        normalize=normalize,
        ax=ax,
        colorbar=False,
        cmap="Blues",
        values_format=None if normalize is None else ".2f",
    )
    if title:
        ax.set_title(title)
    return display


@fill_doc
def plot_fold_scores(scores, metric="accuracy", *, ax=None):
    """Each model's score on each outer fold, with the folds paired by lines.

    Parameters
    ----------
    scores : DataFrame
        Tidy scores with columns ``model``, ``fold``, ``metric``, ``value``
        (:attr:`skcross.model_selection.ComparisonResult.scores`).
    metric : str, default="accuracy"
        Which metric to plot (:meth:`ComparisonResult.plot` defaults to the
        headline, ``"balanced_accuracy"``).
    %(ax)s

    %(returns_ax)s

    Examples
    --------
    >>> import pandas as pd
    >>> from skcross.metrics import plot_fold_scores
    >>> scores = pd.DataFrame({"model": ["a", "a", "b", "b"], "fold": [0, 1, 0, 1],
    ...                        "metric": "accuracy", "value": [0.8, 0.7, 0.6, 0.65]})
    >>> plot_fold_scores(scores).get_ylabel()
    'accuracy'
    """
    chosen = scores[scores["metric"] == metric]
    if chosen.empty:
        raise ValueError(
            f"No {metric!r} scores; the metrics are {sorted(scores['metric'].unique())}."
        )
    table = chosen.pivot(index="fold", columns="model", values="value")
    table = table[list(dict.fromkeys(chosen["model"]))]  # models in given order
    ax = _new_axes(ax, (1.6 + 1.3 * table.shape[1], 3.6))
    positions = np.arange(table.shape[1])
    for _, row in table.iterrows():  # one line per fold: paired differences
        ax.plot(positions, row.to_numpy(), color="0.75", marker="o", zorder=1)
    ax.errorbar(
        positions,
        table.mean().to_numpy(),
        yerr=table.std(ddof=1).fillna(0).to_numpy(),
        fmt="D",
        color="C3",
        capsize=6,
        zorder=2,
        label="mean ± std over folds",
    )
    ax.set_xticks(positions, table.columns)
    ax.set_xlim(-0.5, table.shape[1] - 0.5)
    ax.set_ylabel(metric)
    ax.set_title(f"{metric} per outer fold ({len(table)} folds)")
    ax.legend(loc="best", fontsize="small")
    return ax
