"""The crossing states a pose is labelled with (C, NC and LONG), and the rule labels follow.

A module of its own below every layer that names them (data sets, models,
deploy, tracking, metrics, model selection), so none imports another for
them; below :mod:`skcross.pose` too, whose selector checks the labels given
to ``fit`` by :func:`check_class_labels`. :func:`format_rows` lists the rows
of every such message.
"""

import math

import numpy as np

__all__ = [
    "CLASSES",
    "check_class_groups",
    "check_class_labels",
    "check_groups",
    "check_labels",
    "check_no_missing",
    "format_names",
    "format_rows",
    "labelled",
    "labels_of",
    "trusted_states",
    "usable_rows",
]

#: The three crossing states, in the order of the paper's Table I.
CLASSES = ("C", "NC", "LONG")


def format_rows(rows, limit=20):
    """``"3, 8, 12 and 5 more"``: the first ``limit`` row labels, for error messages."""
    rows = list(rows)
    more = len(rows) - limit
    return ", ".join(map(str, rows[:limit])) + (f" and {more} more" if more > 0 else "")


def labelled(labels):
    """Which rows of ``labels`` (a Series) have a label: not missing, not empty
    text (JAAD's mappings leave the rows they do not label empty)."""
    text = labels.astype(str).str.strip()
    return (labels.notna() & (text != "")).to_numpy()


def trusted_states(result):
    """The per-pose ``state`` column of a predict result as a list, None where the
    pose is not usable (``usable`` not True, NA too: the model still answers, its
    answer is not to be trusted) when the rows say so: what the summary line and the
    pictures count as a state."""
    states = result["state"].tolist()
    usable = usable_rows(result)
    if usable is None:
        return states
    return [s if ok else None for s, ok in zip(states, usable, strict=True)]


def usable_rows(result):
    """``result``'s ``usable`` column as a bool array (True only where it holds
    True: NA, NaN or text are not usable), or None without the column."""
    if "usable" not in result.columns:
        return None
    return result["usable"].eq(True).fillna(False).to_numpy(dtype=bool)


def labels_of(scores, classes, cause=""):
    """``classes`` at each row's highest score; a row with a NaN score is an error
    naming it (argmax would call it ``classes[0]``), ``cause`` ending the message."""
    if math.isnan(scores.max()):
        rows = np.flatnonzero(np.isnan(scores).any(axis=1))
        raise ValueError(
            f"{len(rows)} pose(s) have NaN probabilities, at row(s) "
            f"{format_rows(rows)}; no label can be given{cause}."
        )
    return classes[scores.argmax(axis=1)]


def format_names(names, limit=6):
    """``"['a_x', 'b_x'] ..."``: the first ``limit`` names as a list, for error messages."""
    names = list(names)
    return f"{names[:limit]}{' ...' if len(names) > limit else ''}"


def check_class_labels(y, name="y"):
    """Class labels a classifier can sort: none missing (None, NaN, ``pd.NA``), and
    all text or all not text (``"C"`` and ``1`` cannot be ordered). The one rule
    of every skcross ``fit`` (the pipelines' first step and
    :class:`~skcross.PoseMLPClassifier`); raises ValueError naming rows.

    Examples
    --------
    >>> from skcross._classes import check_class_labels
    >>> check_class_labels(["C", 1, "NC"])
    Traceback (most recent call last):
    ...
    ValueError: y mixes text and other labels ('C' at row 0, 1 at row 1); ...
    """
    if y is None:  # no labels at all: scikit-learn's validation says so
        return
    values = (y if isinstance(y, np.ndarray) else np.asarray(y, dtype=object)).reshape(-1)
    check_no_missing(name, values)
    if values.dtype.kind != "O":  # numbers, or numpy text: one kind
        return
    text = np.fromiter((isinstance(v, str) for v in values), dtype=bool, count=len(values))
    if text.any() and not text.all():
        i, j = int(np.flatnonzero(text)[0]), int(np.flatnonzero(~text)[0])
        raise ValueError(
            f"{name} mixes text and other labels ({values[i]!r} at row {i}, {values[j]!r} "
            f"at row {j}); labels must all be text (such as 'C') or all numbers."
        )


def check_no_missing(name, values):
    """Missing labels or pedestrian ids would crash deep inside the splitters."""
    import pandas as pd  # lazy: the pose layer, and a model file's predictor, load without it

    rows = np.flatnonzero(pd.isna(values))
    if rows.size:
        raise ValueError(
            f"{name} has {rows.size} missing value(s) (NaN/None) at row(s) "
            f"{format_rows(rows)}; "
            "drop those poses or fill them in first."
        )


def check_labels(y, labels, *, y_name="y", option="labels"):
    """``labels`` as a tuple, if ``y`` holds every one of them and nothing else.

    The one label rule of :func:`compare_models` and
    :func:`skcross.models.train_model` (``skcross compare`` / ``skcross train
    --labels``): at least 2 distinct classes, each present in ``y``, and no
    other label in ``y``; no missing label. Raises ValueError naming the classes
    found.

    Parameters
    ----------
    y : array-like
        The labels.
    labels : sequence
        The classes.
    y_name : str, default="y"
        How the messages name ``y`` (the command line: the label column).
    option : str, default="labels"
        How the messages name ``labels``: a parameter (``labels=...``), or a
        command-line option (``"--labels"``: ``--labels C,NC``).
    """
    check_no_missing(y_name, y)
    labels = tuple(labels)
    import pandas as pd  # lazy: the pose layer, and a model file's predictor, load without it

    present = pd.Series(y).value_counts()
    found = ", ".join(f"{label}: {count}" for label, count in present.items()) or "no poses"
    if option.startswith("--"):
        given = f"{option} {','.join(map(str, labels))}"
        retry = f"pass {option}"
    else:
        given = f"{option}={labels}"
        retry = f"pass {option}= (skcross train --labels, skcross compare --labels)"
    if len(set(labels)) < len(labels):
        twice = sorted({str(label) for label in labels if labels.count(label) > 1})
        raise ValueError(f"{given} names {twice} twice.")
    if len(set(labels)) < 2:
        raise ValueError(
            f"{given}: a classifier needs at least 2 distinct classes ({y_name} holds {found})."
        )
    unknown = [label for label in present.index if label not in labels]
    if unknown:
        raise ValueError(
            f"{y_name} holds labels {unknown} outside {given}; map them to the "
            f"crossing states first, or {retry} with every class."
        )
    missing = [label for label in labels if label not in present.index]
    if missing:
        raise ValueError(
            f"{y_name} has no poses of class {missing}; every class of {given} "
            f"must be present (found {found}). Use data with all classes, or {retry} "
            "with the classes you have."
        )
    return labels


def check_groups(groups, name="groups"):
    """Pedestrian ids with one on every pose: none missing (NaN, None, ``pd.NA``)
    and none blank text (an empty CSV cell read as text, ``" "``), which would
    make one pedestrian of all the poses without an id. The one rule of
    :func:`compare_models`, :func:`skcross.models.train_model` and ``skcross
    train`` / ``compare --data``; raises ValueError naming rows."""
    values = np.asarray(groups, dtype=object).reshape(-1)
    check_no_missing(name, values)
    blank = np.fromiter(
        (isinstance(v, str) and not v.strip() for v in values), dtype=bool, count=len(values)
    )
    if blank.any():
        rows = np.flatnonzero(blank)
        raise ValueError(
            f"{name} has {rows.size} blank id(s) at row(s) {format_rows(rows)}; every pose "
            "needs its pedestrian: drop those poses or fill them in first."
        )


def check_class_groups(y, groups, *, group_name="pedestrian", option=None):
    """Refuse a grouped split of ``y`` in which a class has fewer than two pedestrians.

    A grouped split keeps each pedestrian on one side, so a class whose poses
    all come from one pedestrian is never both learned and scored: its recall
    on held-out pedestrians means nothing. The one rule of
    :func:`skcross.models.train_model` and
    :func:`~skcross.model_selection.compare_models` (with ``groups``).

    Parameters
    ----------
    y : array-like
        The labels.
    groups : array-like
        The pedestrian of each label.
    group_name : str, default="pedestrian"
        How the message names a group.
    option : str, optional
        The option or parameter that sets the classes, named in the advice.

    Examples
    --------
    >>> from skcross._classes import check_class_groups
    >>> check_class_groups(["C", "C", "NC", "NC"], [1, 2, 3, 3])
    Traceback (most recent call last):
    ...
    ValueError: A grouped split needs every class's poses from at least 2 pedestrians, ...
    """
    y = np.asarray(y, dtype=object)
    groups = np.asarray(groups, dtype=object)
    import pandas as pd  # lazy: the pose layer, and a model file's predictor, load without it

    frame = pd.DataFrame({"y": y, "g": groups})
    counts = frame.groupby("y", sort=False)["g"].nunique()
    short = counts[counts < 2]
    if short.empty:
        return
    found = ", ".join(
        f"{label} has {n} {group_name}{'s' if n != 1 else ''} "
        f"({', '.join(map(repr, frame.loc[frame.y == label, 'g'].unique()[:3].tolist()))}, "
        f"{int((y == label).sum())} poses)"
        for label, n in short.items()
    )
    retry = f", or leave the class out ({option})" if option else ""
    raise ValueError(
        f"A grouped split needs every class's poses from at least 2 {group_name}s, one on "
        f"each side, or the class is never both learned and scored; {found}. Add "
        f"{group_name}s of that class{retry}."
    )
