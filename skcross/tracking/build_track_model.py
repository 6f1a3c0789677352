"""Rebuild the built-in track model: ``python -m skcross.tracking.build_track_model``.

Reads the real JAAD AlphaPose tracks (``../shared/data/jaad-alphapose``,
``split == "train"`` only, labels ``label_paper``), gives every pose the
per-pose probabilities of the built-in per-pose model, chooses the track
model's parameters by grouped cross-validation by video (:data:`GRID`),
fits :class:`TrackStateClassifier` on all train tracks and writes
``skcross/tracking/builtin/track_model.json`` (about a minute on one core).

The training probabilities must not come from a per-pose model fitted on the
same tracks (they would be over-confident). ``--per-pose auto`` (the default)
reads the built-in model's metadata: a model trained on synthetic data only
gives its probabilities as they are; any other is re-fitted per fold of a
grouped-by-video split of the train videos (``--folds``, a clone of the
built-in pipeline with its parameters) and every train pose gets the
probabilities of the fold that did not see its video (out-of-fold).

Re-run it after the built-in per-pose model changes.
"""

import argparse
import sys
import time
from itertools import product
from pathlib import Path

import numpy as np
import pandas as pd

from .._classes import labelled

__all__ = [
    "GRID",
    "MARGIN_GRID",
    "SWITCH_GRID",
    "frame_scores",
    "grouped_cv_scores",
    "jaad_track_table",
    "main",
    "select_params",
]

DEFAULT_DATA = (
    Path(__file__).resolve().parents[2].parent / "shared/data/jaad-alphapose/poses.parquet"
)
#: The track model's parameters tried by grouped CV inside the train split: the
#: features and regularisation first (with no filter), then the switch probability
#: of the filter on its output (:data:`SWITCH_GRID`) and the decision margin
#: (:data:`MARGIN_GRID`) with the best of them. (The box's position in the image,
#: splines, boosted trees and an MLP lost to these by grouped CV; see
#: ``benchmarks/eval_track_model.py --designs``; a calibrated HMM, the HMM's belief
#: as features and a small GRU did not beat them either:
#: ``benchmarks/eval_track_variants.py``.)
GRID = {
    "box": [("xtl", "ytl", "xbr", "ybr"), None],
    "aspect": [True, False],
    "half_lives": [(1, 4, 16), (1, 4, 16, 64)],
    "C": [0.01, 0.1],
}
SWITCH_GRID = [None, 0.005, 0.02]
MARGIN_GRID = [0.0, 0.1, 0.2, 0.3]
_KEEP = ["video", "ped_id", "frame", "split", "xtl", "ytl", "xbr", "ybr"]


def _per_pose_mode(metadata):
    description = str(metadata.get("data", {}).get("description", "")).lower()
    return "builtin" if description.startswith("synthetic") else "oof"


def jaad_track_table(poses, *, model=None, per_pose="auto", folds=5, label="label_paper"):
    """A JAAD pose table as a track table: ``track``, ``frame``, ``p_*``, box, label.

    Parameters
    ----------
    poses : DataFrame
        The JAAD AlphaPose table (``video``, ``ped_id``, ``frame``, ``split``,
        the JAAD box, ``halpe26`` keypoint columns, ``label``).
    model : Pipeline, optional
        The per-pose model; default the built-in one.
    per_pose : {"auto", "builtin", "oof"}, default="auto"
        ``"builtin"``: the model's probabilities as they are; ``"oof"``: the
        train videos' probabilities out-of-fold (``folds`` grouped-by-video
        folds of a clone of ``model``; of the built-in model's recipe, with its
        weights and synthetic share, when ``model`` is the built-in one trained on
        real poses), the other videos' from ``model``;
        ``"auto"``: ``"builtin"`` for a model trained on synthetic data only
        (by its metadata), else ``"oof"``.
    folds : int, default=5
        Folds of ``"oof"``.
    label : str, default="label_paper"
        Label column; its empty values become NaN (context-only rows).

    Returns
    -------
    table : DataFrame
        One row per pose, in the order of ``poses``: ``track``
        (``video/ped_id``), the ``_KEEP`` columns, ``p_C``, ``p_NC``,
        ``p_LONG``, ``usable``, ``label``; ``attrs["per_pose"]`` says how the
        probabilities were made.
    """
    from sklearn.base import clone
    from sklearn.model_selection import GroupKFold

    from ..models._builtin import fit_recipe
    from ..models._files import load_model, read_model_metadata
    from ..pose._convert import in_model_layout
    from ..pose._layouts import layout_columns
    from ..pose._usable import usable_mask

    recipe = None
    if model is None:
        model = load_model(kind="pipeline")
        metadata = read_model_metadata()
        mode = _per_pose_mode(metadata) if per_pose == "auto" else per_pose
        # the built-in model's own recipe (its real-data weights, synthetic share, mirror
        # flips) for the folds, so that the out-of-fold probabilities are the shipped model's kind
        recipe = metadata.get("recipe") if "real" in metadata.get("recipe", {}) else None
    else:
        mode = "builtin" if per_pose == "auto" else per_pose
    poses = poses.reset_index(drop=True)
    # the model's input: the poses in its layout (its fitted selector's, resolved), by name
    resolved = layout_columns("halpe26"), model.named_steps["select"].layout_columns_
    X = in_model_layout(poses, *resolved, source="poses").loc[:, model.feature_names_in_]
    labels = poses[label].where(labelled(poses[label]))  # NaN: no label, as load_pose_table
    classes = ["C", "NC", "LONG"]
    proba = np.full((len(poses), len(classes)), np.nan)

    def fill(fitted, rows):
        usable = rows[usable_mask(fitted, X.iloc[rows])]
        p = fitted.predict_proba(X.iloc[usable])
        proba[usable] = p[:, [list(fitted.classes_).index(c) for c in classes]]

    train = np.flatnonzero((poses["split"] == "train").to_numpy())
    if mode == "oof":  # each train video from the fold that did not see it
        for fit_rows, held in GroupKFold(folds).split(train, groups=poses["video"].iloc[train]):
            fit_rows = train[fit_rows]
            fit_rows = fit_rows[labels.iloc[fit_rows].notna().to_numpy()]
            if recipe is not None:
                fold = fit_recipe(recipe, poses.iloc[fit_rows])
            else:
                fold = clone(model).fit(
                    X.iloc[fit_rows], labels.iloc[fit_rows].to_numpy(dtype=object)
                )
            fill(fold, train[held])
        fill(model, np.flatnonzero((poses["split"] != "train").to_numpy()))
    else:
        fill(model, np.arange(len(poses)))
    table = poses[_KEEP].copy()
    table.insert(0, "track", poses["video"].astype(str) + "/" + poses["ped_id"].astype(str))
    for i, c in enumerate(classes):
        table[f"p_{c}"] = proba[:, i]
    table["usable"] = np.isfinite(proba).all(axis=1)
    table["label"] = labels.to_numpy(dtype=object)
    table.attrs["per_pose"] = mode
    return table


def grouped_cv_scores(table, params, *, folds=5):
    """Per-frame balanced accuracy and per-class recall by grouped CV by video.

    Parameters
    ----------
    table : DataFrame
        Train rows of :func:`jaad_track_table`.
    params : dict
        :class:`TrackStateClassifier` parameters.
    folds : int, default=5
        Folds of the split by video.

    Returns
    -------
    dict
        ``balanced_accuracy``, ``recall`` (by class), ``n_rows`` scored.
    """
    from sklearn.model_selection import GroupKFold

    from ._track_model import TrackStateClassifier

    predicted = np.full(len(table), None, dtype=object)
    for fit_rows, held in GroupKFold(folds).split(table, groups=table["video"]):
        model = TrackStateClassifier(**params).fit(
            table.iloc[fit_rows], table["label"].iloc[fit_rows]
        )
        predicted[held] = model.predict(table.iloc[held])
    return frame_scores(table["label"].to_numpy(dtype=object), predicted)


def frame_scores(labels, predicted, classes=("C", "NC", "LONG")):
    """Balanced accuracy and recall per class of labelled rows; a row without a
    prediction (None: no state) counts as wrong."""
    from sklearn.metrics import balanced_accuracy_score, recall_score

    known = ~pd.isna(labels)
    y = labels[known].astype(str)
    p = np.array(["none" if v is None else str(v) for v in predicted[known]])
    recall = recall_score(y, p, labels=list(classes), average=None, zero_division=0)
    return {
        "balanced_accuracy": float(balanced_accuracy_score(y, p)) if len(y) else float("nan"),
        "recall": dict(zip(classes, map(float, recall), strict=True)),
        "n_rows": int(known.sum()),
        "n_no_state": int(sum(v is None for v in predicted[known])),
    }


def select_params(table, *, grid=None, switch_grid=None, margin_grid=None, folds=5):
    """The parameters with the best grouped-CV balanced accuracy; every point's scores.

    Two stages: :data:`GRID` (the filter off), then :data:`SWITCH_GRID` by
    :data:`MARGIN_GRID` with the best of the first stage.

    Parameters
    ----------
    table : DataFrame
        Train rows of :func:`jaad_track_table`.
    grid : dict, optional
        Parameter lists (default :data:`GRID`).
    switch_grid : list, optional
        ``switch_probability`` values (default :data:`SWITCH_GRID`).
    margin_grid : list, optional
        ``decision_margin`` values (default :data:`MARGIN_GRID`).
    folds : int, default=5

    Returns
    -------
    best : dict
    results : list of dict
        ``params`` and the scores of each point.
    """
    grid = GRID if grid is None else grid
    switch_grid = SWITCH_GRID if switch_grid is None else switch_grid
    margin_grid = MARGIN_GRID if margin_grid is None else margin_grid
    results = []
    for values in product(*grid.values()):
        params = {**dict(zip(grid, values, strict=True)), "switch_probability": None}
        if params.get("box", ()) is None and params.get("aspect") is True:
            continue  # the aspect ratio is the box's: the same point as aspect=False
        params.setdefault("decision_margin", 0.0)
        results.append({"params": params, **grouped_cv_scores(table, params, folds=folds)})
    best = max(results, key=_score)["params"]
    for s, margin in product(switch_grid, margin_grid):
        params = {**best, "switch_probability": s, "decision_margin": margin}
        if params != best:
            results.append({"params": params, **grouped_cv_scores(table, params, folds=folds)})
    best = max(results, key=_score)["params"]
    return best, results


def _score(result):
    """The balanced accuracy a choice is made by, to 3 decimals: differences below
    that are rounding (BLAS, load); a tie goes to the larger decision margin (the
    steadier states), then to the point listed first."""
    margin = result["params"].get("decision_margin") or 0.0
    return round(result["balanced_accuracy"], 3), margin


def main(argv=None):
    """Train the built-in track model and write it; returns the exit code."""
    from ._track_files import BUILTIN_TRACK_MODEL, save_track_model
    from ._track_model import TrackStateClassifier

    parser = argparse.ArgumentParser(
        prog="python -m skcross.tracking.build_track_model", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--data", type=Path, default=DEFAULT_DATA, help="the JAAD AlphaPose poses")
    parser.add_argument("--out", type=Path, default=BUILTIN_TRACK_MODEL, help="file to write")
    parser.add_argument("--per-pose", choices=("auto", "builtin", "oof"), default="auto")
    parser.add_argument("--folds", type=int, default=5, help="grouped folds (default 5)")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    poses = pd.read_parquet(args.data)
    table = jaad_track_table(poses, per_pose=args.per_pose, folds=args.folds)
    train = table[table["split"] == "train"].reset_index(drop=True)
    print(f"per-pose probabilities: {table.attrs['per_pose']}", file=sys.stderr)
    best, results = select_params(train, folds=args.folds)
    for r in results:
        print(
            f"  CV balanced accuracy {r['balanced_accuracy']:.3f}: {r['params']}", file=sys.stderr
        )
    model = TrackStateClassifier(**best).fit(train, train["label"])
    cv = next(r for r in results if r["params"] == best)
    metadata = {
        "data": f"{args.data.name}: split == 'train', label_paper",
        "n_train_rows": len(train),
        "n_train_tracks": int(train["track"].nunique()),
        "per_pose": table.attrs["per_pose"],
        "cv": {k: cv[k] for k in ("balanced_accuracy", "recall")},
        "cv_folds": f"GroupKFold({args.folds}) by video",
    }
    path = save_track_model(model, args.out, metadata=metadata)
    print(f"wrote {path} in {time.perf_counter() - started:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
