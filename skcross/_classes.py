"""The crossing states a pose is labelled with (C, NC and LONG), and the rule labels follow.

A module of its own below every layer that names them (data sets, models,
deploy, tracking, metrics, model selection), so none imports another for
them. Not under :mod:`skcross.pose`: the pose layer reads keypoints and
never labels.
"""

import numpy as np
import pandas as pd

from .pose._validation import format_rows

__all__ = ["CLASSES", "check_labels", "check_no_missing"]

#: The three crossing states, in the order of the paper's Table I.
CLASSES = ("C", "NC", "LONG")


def check_labels(y, labels):
    """``labels`` as a tuple, if ``y`` holds every one of them and nothing else.

    The one label rule of :func:`compare_models` and
    :func:`skcross.models.train_model` (``skcross compare`` / ``skcross train
    --labels``): at least 2 distinct classes, each present in ``y``, and no
    other label in ``y``; no missing label. Raises ValueError naming the classes
    found.
    """
    check_no_missing("y", y)
    labels = tuple(labels)
    present = pd.Series(y).value_counts()
    found = ", ".join(f"{label}: {count}" for label, count in present.items()) or "no poses"
    if len(set(labels)) < len(labels):
        twice = sorted({str(label) for label in labels if labels.count(label) > 1})
        raise ValueError(f"labels={labels} names {twice} twice.")
    if len(set(labels)) < 2:
        raise ValueError(
            f"labels={labels}: a classifier needs at least 2 distinct classes (y holds {found})."
        )
    missing = [label for label in labels if label not in present.index]
    if missing:
        raise ValueError(
            f"y has no poses of class {missing}; every class of labels={labels} "
            f"must be present (found {found}). Use data with all classes, or pass labels= "
            "(skcross train --labels, skcross compare --labels) with the classes you have."
        )
    unknown = [label for label in present.index if label not in labels]
    if unknown:
        raise ValueError(
            f"y holds labels {unknown} outside labels={labels}; map them to the "
            "crossing states first, or pass labels= (skcross train --labels, skcross "
            "compare --labels) with every class."
        )
    return labels


def check_no_missing(name, values):
    """Missing labels or pedestrian ids would crash deep inside the splitters."""
    rows = np.flatnonzero(pd.isna(values))
    if rows.size:
        raise ValueError(
            f"{name} has {rows.size} missing value(s) (NaN/None) at row(s) "
            f"{format_rows(rows)}; "
            "drop those poses or fill them in first."
        )
