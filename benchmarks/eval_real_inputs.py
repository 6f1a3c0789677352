"""Which inputs and training choices help on real poses: grouped CV inside train. Not a timing.

The fast twin of ``eval_real.py``'s cross-validation, for choices the pipeline
cannot express yet: every pose's normalized features are computed once (the
9 stable keypoints as ``make_robust_pipeline(layout="coco17")`` normalizes them,
keypoints scored below 0.3 missing), and, normalized by the same centre and
scale, optional extra inputs:

- ``face``: nose, eyes and ears (every layout has them);
- ``feet``: heels and big toes (BODY_25 and Halpe-26 have them, COCO-17 does
  not: evidence only, the built-in model reads COCO-17);
- ``stable_c`` / ``face_c``: the keypoints' confidences as inputs (0 where
  the estimator gives none).

Each variant is a :class:`~skcross.PoseMLPClassifier` with the built-in recipe's
settings (the robust pipeline's defaults, ``mirror=0.5``; the mirror also swaps
the extra keypoints' sides) fitted on the features, with the recipe's weights
(every class of each source alike, the synthetic set ``share`` of the total).
It is scored exactly as ``eval_real.py`` scores a recipe: ``StratifiedGroupKFold``
over the train split's videos (3 folds, seed 0), the fits on every 4th frame
for 30 epochs; per pose and smoothed (``CrossingStateFilter``) balanced
accuracy and recall, the OpenPose sample's C recall and the 0054
OpenPose / AlphaPose agreement of each fold model, and their mean (the
selection score). With the stable keypoints alone and no synthetic poses it
gives ``eval_real.py``'s ``real only`` row to the last digit. The val videos
are not read.

Issue 18's ambiguous frames (:data:`AMBIGUOUS`): ``label_paper`` gives a
whole pedestrian one ``motion_direction``, so a LAT walker's frames walking
along the curb are C and a LONG walker's crossing frames are LONG. The
``ambiguous`` variants reweigh those training frames (each class keeping its
total weight), ``auxiliary`` trains the first kind as a class of its own,
merged into C at predict time; every variant is still scored on every
held-out frame by ``label_paper``, and the C and LONG recall is also given
split by JAAD's per-frame ``cross``. ``--replicates N`` fits every variant
with N seeds; with the recipe in the same run, each is paired with it seed by
seed and fold by fold, with a video-clustered bootstrap interval of the pooled
out-of-fold difference (:func:`paired`), and the recipe's out-of-fold C ->
LONG errors are looked at by pedestrian (:func:`c_to_long_by_pedestrian`).

Written to ``benchmarks/results/real_inputs.json``; ``--quick`` (run by
``tests/test_benchmarks.py``) uses the trimmed copies in ``tests/data`` and a
tiny net: it proves the script works, its figures mean nothing.
"""

import sys
import time
import warnings

import numpy as np
from _bench import (
    REPO_ROOT,
    base_parser,
    environment,
    jaad_alphapose_path,
    jaad_sample_root,
    pin_threads,
    write_json,
)
from eval_real import LABELS, SELECTION  # the classes and the selection score's four figures

DEFAULT_JSON = REPO_ROOT / "benchmarks" / "results" / "real_inputs.json"
MIN_CONFIDENCE = 0.3  # the built-in recipe's
FACE = ("nose", "r_eye", "l_eye", "r_ear", "l_ear")
FEET = ("r_heel", "l_heel", "r_big_toe", "l_big_toe")
# the confidences of the stable keypoints (COCO-17 has no neck: its own is the
# shoulders' midpoint), then the face's (padded to an even count: x, y pairs)
#: JAAD's per-frame fields and boxes kept beside each real pose (the ambiguous
#: frames' weights and the per-pedestrian look read them)
FRAME_FIELDS = ("cross", "look", "occlusion", "xtl", "ytl", "xbr", "ybr")
STABLE_C = ("l_shoulder", "r_shoulder", "r_hip", "l_hip", "r_knee", "l_knee", "r_ankle", "l_ankle")

#: The candidates, by name: inputs (``blocks``), the synthetic share, the
#: frame step and epochs of the CV fits, PoseMLPClassifier parameters, and the
#: seeds whose probabilities are averaged (an ensemble), and ``balance``: the
#: power of the recipe's per-class weights (1: every class of a source weighs
#: alike; 0: every pose alike; the sources keep their shares).
VARIANTS = {
    "recipe (stable keypoints, synthetic 1/4)": {},
    "stable conf inputs": {"blocks": ["stable", "stable_c"]},
    "face": {"blocks": ["stable", "face"]},
    "face + face conf": {"blocks": ["stable", "face", "face_c"]},
    "real only (share 0)": {"share": 0.0},
    "face, share 0": {"blocks": ["stable", "face"], "share": 0.0},
    "feet (evidence), share 0": {"blocks": ["stable", "feet"], "share": 0.0},
    "share 0.5": {"share": 0.5},
    "step 2 (every 2nd frame)": {"step": 2},
    "epochs 80": {"epochs": 80},
    "depth 3 (256x3)": {"params": {"hidden_layer_sizes": [256, 256, 256]}},
    "depth 3, epochs 80": {"epochs": 80, "params": {"hidden_layer_sizes": [256, 256, 256]}},
    "dropout 0.4": {"params": {"dropout": 0.4}},
    "scale 0.1 + noise 0.02": {"params": {"scale_jitter": 0.1, "keypoint_noise": 0.02}},
    "kp dropout 0.15, occlusion 0.3": {
        "params": {"keypoint_dropout": 0.15, "occlusion_dropout": 0.3}
    },
    "no kp dropout": {"params": {"keypoint_dropout": 0.0, "occlusion_dropout": 0.0}},
    "ensemble of 3 seeds": {"seeds": [0, 1, 2]},
    "class balance sqrt": {"balance": 0.5},
    "no class balance": {"balance": 0.0},
    # issue 18's ambiguous frames of the paper's mapping (see AMBIGUOUS)
    "C not crossing x0": {"ambiguous": {"c_not_crossing": 0.0}},
    "C not crossing x0.25": {"ambiguous": {"c_not_crossing": 0.25}},
    "C not crossing x0.5": {"ambiguous": {"c_not_crossing": 0.5}},
    "LONG crossing x0": {"ambiguous": {"long_crossing": 0.0}},
    "LONG crossing x0.25": {"ambiguous": {"long_crossing": 0.25}},
    "LONG crossing x0.5": {"ambiguous": {"long_crossing": 0.5}},
    "both x0": {"ambiguous": {"c_not_crossing": 0.0, "long_crossing": 0.0}},
    "both x0.25": {"ambiguous": {"c_not_crossing": 0.25, "long_crossing": 0.25}},
    "C not crossing as auxiliary class": {"auxiliary": True},
}

#: The frames whose ``label_paper`` their own frame does not support:
#: ``label_paper`` reads a pedestrian's one ``motion_direction``, so a LAT
#: walker's walk along the curb before or after crossing is C
#: (``c_not_crossing``) and a LONG walker's crossing is LONG
#: (``long_crossing``). A variant's ``ambiguous`` factors multiply these real
#: frames' weights; each class of the real source then keeps its total weight
#: (the other frames of the class gain), so the class prior is the recipe's.
#: ``auxiliary``: the ``c_not_crossing`` frames train as their own class
#: (:data:`AUXILIARY`, weighed as the C frames they are) whose probability is
#: added to C's at predict time. The scores always read ``label_paper``.
AMBIGUOUS = {
    "c_not_crossing": ("C", "not-crossing"),
    "long_crossing": ("LONG", "crossing"),
}
AUXILIARY = {"C walking not crossing": "C"}


def _extra_xy(frame, names):
    """``x, y`` of ``names`` in ``frame`` (NaN where absent, scored below the
    threshold or at (0, 0)) and their confidences (NaN where absent)."""
    xy = np.full((len(frame), len(names), 2), np.nan)
    confidence = np.full((len(frame), len(names)), np.nan)
    for k, name in enumerate(names):
        if f"{name}_x" not in frame:
            continue
        x, y = frame[f"{name}_x"].to_numpy(float), frame[f"{name}_y"].to_numpy(float)
        c = frame[f"{name}_c"].to_numpy(float) if f"{name}_c" in frame else np.ones(len(frame))
        missing = ~(c >= MIN_CONFIDENCE) | ((x == 0) & (y == 0)) | ~np.isfinite(x + y)
        xy[~missing, k, 0], xy[~missing, k, 1] = x[~missing], y[~missing]
        confidence[:, k] = c
    return xy, confidence


def features(coco, source=None):
    """The blocks of every pose of ``coco`` (a COCO-17 table; ``source``: the same
    poses in their own layout, for the feet), normalized as the robust pipeline
    normalizes the stable keypoints."""
    from skcross.pose._rules import HIPS, TORSO_OFFSET, body_scale, unusable_reason
    from skcross.pose._selection import StablePoseSelector

    selector = StablePoseSelector(layout="coco17", min_confidence=MIN_CONFIDENCE).fit(coco)
    xy = selector.transform(coco).reshape(len(coco), -1, 2)
    size = body_scale(xy)  # PoseNormalizer(scale="body", center="neck_or_hips")
    centre = xy[:, 0, :].copy()
    hips = 0.5 * (xy[:, HIPS[0]] + xy[:, HIPS[1]])
    hips[:, 1] -= TORSO_OFFSET * size
    centre = np.where(np.isnan(centre).any(axis=1, keepdims=True), hips, centre)
    usable = unusable_reason(xy, centre, size) == 0
    scale = np.where(usable, size, 1.0)[:, None, None]

    def normalized(points):
        out = (points - centre[:, None, :]) / scale
        out[~usable] = np.nan
        return out.reshape(len(points), -1)

    face, face_c = _extra_xy(coco, FACE)
    _, stable_c = _extra_xy(coco, STABLE_C)
    feet, _ = _extra_xy(coco if source is None else source, FEET)
    return {
        "stable": normalized(xy),
        "face": normalized(face),
        "feet": normalized(feet),
        "stable_c": np.nan_to_num(stable_c, nan=0.0),
        "face_c": np.column_stack([np.nan_to_num(face_c, nan=0.0), np.zeros(len(coco))]),
        "usable": usable,
    }


def column_names(blocks):
    names = {"stable": None, "face": FACE, "feet": FEET}
    from skcross import STABLE_KEYPOINTS

    names["stable"] = STABLE_KEYPOINTS
    columns = []
    for block in blocks:
        if block in names:
            columns += [f"{n}_{axis}" for n in names[block] for axis in "xy"]
        elif block == "stable_c":
            columns += [f"{n}_c" for n in STABLE_C]
        else:  # face_c
            columns += [f"{n}_c" for n in FACE] + ["pad_c"]
    return columns


def _mirrored(name):
    return {"r": "l", "l": "r"}[name[0]] + name[1:] if name[:2] in ("r_", "l_") else name


def wide_classifier(columns, **params):
    """PoseMLPClassifier on ``columns``: its mirror swaps every right / left column
    (x negated), not only the stable keypoints' (the evidence harness's one change)."""
    import torch

    from skcross.estimators import _mlp

    class Wide(_mlp.PoseMLPClassifier):
        def _check_missing_params(self, n_features):
            pass  # the 18-column checks: the columns here are known x, y pairs

        def _augmentation(self, rng):
            augment = super()._augmentation(rng)
            steps = augment.steps if isinstance(augment, _mlp._Augment) else [augment]
            for step in steps:
                if isinstance(step, _mlp._PoseJitter):
                    step._mirrored = torch.tensor([columns.index(_mirrored(n)) for n in columns])
                    step._sign = torch.tensor([-1.0 if n.endswith("_x") else 1.0 for n in columns])
            return augment

    return Wide(**params)


def inputs(blocks, part):
    """The feature matrix of ``blocks`` (unusable poses all NaN)."""
    X = np.column_stack([part[block] for block in blocks]).astype(np.float32)
    X[~part["usable"]] = np.nan
    return X


def load(quick):
    """The real poses (their blocks and columns), the synthetic set's, the OpenPose
    sample's, and the 0054 pairs (OpenPose row, AlphaPose row)."""
    import pandas as pd

    from skcross.datasets import load_jaad, load_synthetic, read_openpose
    from skcross.models._builtin import keypoints_in_layout, read_real_poses

    table, _ = read_real_poses(jaad_alphapose_path(quick=quick))
    real = features(keypoints_in_layout(table, "coco17").reset_index(drop=True), table)
    from eval_calibration import pose_features  # issue 18's widths over the torso height

    meta = table[["video", "frame", "ped_id", "label_paper", "split", *FRAME_FIELDS]]
    meta = meta.reset_index(drop=True)
    meta["shoulder_width"] = pose_features(table)[0]["shoulder_width"].to_numpy()
    synthetic = load_synthetic(as_frame=True, random_state=0, layout="coco17")
    syn = features(synthetic.data.reset_index(drop=True))
    syn["y"] = synthetic.target.to_numpy(dtype=object)
    syn["groups"] = synthetic.groups.astype(str).to_numpy()
    root = jaad_sample_root(quick=quick)
    body25 = load_jaad(
        root,
        read_openpose(root / "openpose"),
        layout="body25",
        min_keypoint_confidence=None,
        min_mean_confidence=None,
    ).reset_index(drop=True)
    coco = keypoints_in_layout(body25, "coco17", source="body25").reset_index(drop=True)
    openpose = features(coco, body25)
    openpose["label"] = body25["label"].to_numpy(dtype=object)
    keys = ["video", "frame", "ped_id"]
    pairs = pd.DataFrame({k: body25[k].to_numpy() for k in keys}).reset_index()
    pairs = pairs.merge(meta[keys].reset_index().rename(columns={"index": "real"}), on=keys)
    return real, meta, syn, openpose, pairs[["index", "real"]].to_numpy()


def _ba_recall(y, predicted):
    from sklearn.metrics import balanced_accuracy_score, recall_score

    recall = recall_score(y, predicted, labels=list(LABELS), average=None, zero_division=np.nan)
    return float(balanced_accuracy_score(y, predicted)), [float(r) for r in recall]


def balanced_weights(y, source, share, power):
    """The recipe's weights (:func:`skcross.models._builtin.source_weights`) with
    their per-class factors raised to ``power``, each source keeping its share."""
    from skcross.models._builtin import source_weights

    weights = source_weights(y, source, share)
    if power == 1.0:
        return weights
    for name in np.unique(source):
        rows = source == name
        total = weights[rows].sum()
        weights[rows] = weights[rows] ** power
        weights[rows] *= total / weights[rows].sum()
    return weights


def ambiguous_rows(rows):
    """Masks of ``rows`` (real frames with ``label_paper`` and ``cross``) for
    each kind of :data:`AMBIGUOUS` frame."""
    label = rows["label_paper"].to_numpy(dtype=object)
    cross = rows["cross"].to_numpy(dtype=object)
    return {
        kind: (label == wanted) & (cross == frame) for kind, (wanted, frame) in AMBIGUOUS.items()
    }


def reweighted(weights, y, factors, masks):
    """``weights`` of real frames with each ``masks[kind]``'s rows times
    ``factors[kind]``, every class of ``y`` keeping its total weight."""
    weights = weights.copy()
    before = {label: weights[y == label].sum() for label in np.unique(y)}
    for kind, factor in factors.items():
        if kind not in masks:
            raise ValueError(f"unknown ambiguous frames {kind!r}; known: {list(AMBIGUOUS)}")
        weights[masks[kind]] *= factor
    for label, total in before.items():
        rows = y == label
        if weights[rows].sum() <= 0:
            raise ValueError(f"every {label} frame weighs 0: nothing would teach {label}")
        weights[rows] *= total / weights[rows].sum()
    return weights


def fit_set(real, synthetic, *, step, share, balance=1.0, ambiguous=None, auxiliary=False):
    """A fold's training poses, labels and weights: every ``step``-th frame of
    each pedestrian of ``real`` (its rows, the feature matrix and labels they
    index), then the ``synthetic`` poses and labels if ``share`` > 0, weighed by
    :func:`balanced_weights`; ``ambiguous`` (factors by kind of
    :data:`AMBIGUOUS` frame) reweighs those real frames, ``auxiliary`` gives the
    ``c_not_crossing`` ones the :data:`AUXILIARY` label (after the weights)."""
    from skcross.models._builtin import _every_nth

    (fit, X, y), (X_syn, y_syn) = real, synthetic
    fit = fit.sort_values(["ped_id", "frame"], kind="stable")
    kept = _every_nth(fit["ped_id"].to_numpy(), step)
    order = fit.index.to_numpy()[kept]
    masks = ambiguous_rows(fit[kept]) if (ambiguous or auxiliary) else {}
    X_fit, y_fit = X[order], y[order]
    source = np.full(len(y_fit), "real", dtype=object)
    if share > 0:
        X_fit = np.vstack([X_fit, X_syn])
        y_fit = np.concatenate([y_fit, y_syn])
        source = np.concatenate([source, np.full(len(y_syn), "synthetic")])
    weights = balanced_weights(y_fit, source, share, balance)
    pad = np.zeros(len(y_fit) - len(order), dtype=bool)  # the synthetic rows
    masks = {kind: np.concatenate([mask, pad]) for kind, mask in masks.items()}
    if ambiguous:
        real_rows = source == "real"
        weights[real_rows] = reweighted(
            weights[real_rows],
            y_fit[real_rows],
            ambiguous,
            {kind: mask[real_rows] for kind, mask in masks.items()},
        )
    if auxiliary:
        y_fit = y_fit.copy()
        (name,) = AUXILIARY
        y_fit[masks["c_not_crossing"]] = name
    return X_fit, y_fit, weights


def merged(proba, classes):
    """``proba`` over ``classes`` with each :data:`AUXILIARY` class's column added
    to its class's: ``(proba, classes)`` over the scored classes."""
    classes = np.asarray(classes, dtype=object)
    target = np.array([AUXILIARY.get(c, c) for c in classes], dtype=object)
    out_classes = np.array(sorted(set(target)), dtype=object)
    out = np.zeros((len(proba), len(out_classes)))
    for k, name in enumerate(out_classes):
        out[:, k] = proba[:, target == name].sum(axis=1)
    return out, out_classes


def recall_by_cross(y, predicted, cross):
    """The recall of C and of LONG among ``y``'s frames of each JAAD ``cross``
    value (``predicted``: None where no state; those rows are left out)."""
    out = {}
    for label in ("C", "LONG"):
        for frame in ("crossing", "not-crossing"):
            rows = (y == label) & (cross == frame) & (predicted != None)  # noqa: E711
            value = np.mean(predicted[rows] == label) if rows.any() else np.nan
            out[f"{label} {frame}"] = float(value)
    return out


def fold_scores(probas, y_test, test, classes, data, predictions=None):
    """The four figures of one fold from its model's ``probas``: of the held-out
    poses (``y_test``; ``test``: their video, ped_id and frame), of the OpenPose
    sample and of the 0054 pairs' AlphaPose poses (NaN rows: unusable poses);
    with a ``cross`` column in ``test``, the recall of C and LONG by ``cross``
    too. ``predictions``: a dict to receive the held-out poses' predicted
    labels, ``"per_pose"`` and ``"smoothed"`` (None where no state)."""
    from skcross.tracking import CrossingStateFilter

    proba, proba_op, proba_pairs = probas
    _, _, _, openpose, pairs = data
    known = np.isfinite(proba).all(axis=1)
    scores = {}
    scores["per_pose_ba"], scores["per_pose_recall"] = _ba_recall(
        y_test[known], classes[proba[known].argmax(axis=1)]
    )
    tracks = (test["video"].astype(str) + "/" + test["ped_id"].astype(str)).to_numpy()
    smoothed = CrossingStateFilter(classes=list(classes)).filter(
        proba, tracks=tracks, frames=test["frame"].to_numpy()
    )
    state = np.isfinite(smoothed).all(axis=1)
    scores["smoothed_ba"], scores["smoothed_recall"] = _ba_recall(
        y_test[state], classes[smoothed[state].argmax(axis=1)]
    )
    usable_op = np.isfinite(proba_op).all(axis=1)
    predicted_op = np.full(len(proba_op), None, dtype=object)
    predicted_op[usable_op] = classes[proba_op[usable_op].argmax(axis=1)]
    scores["openpose_c_recall"] = float(np.mean(predicted_op[openpose["label"] == "C"] == "C"))
    both = usable_op[pairs[:, 0]] & np.isfinite(proba_pairs).all(axis=1)
    same = predicted_op[pairs[:, 0]] == classes[np.nan_to_num(proba_pairs).argmax(axis=1)]
    scores["agreement_0054"] = float(np.mean(same[both])) if both.any() else float("nan")
    labelled = {}
    for name, part, rows in (("per_pose", proba, known), ("smoothed", smoothed, state)):
        labelled[name] = np.full(len(y_test), None, dtype=object)
        labelled[name][rows] = classes[part[rows].argmax(axis=1)]
    if "cross" in test:
        cross = test["cross"].to_numpy(dtype=object)
        scores["recall_by_cross"] = {
            name: recall_by_cross(y_test, labelled[name], cross) for name in labelled
        }
        # the frames whose label their own frame supports (a diagnostic, not the score)
        plain = ~np.any(list(ambiguous_rows(test).values()), axis=0)
        scores["unambiguous_ba"] = {}
        for name, labels in labelled.items():
            rows = plain & (labels != None)  # noqa: E711
            scores["unambiguous_ba"][name] = _ba_recall(y_test[rows], labels[rows])[0]
    if predictions is not None:
        predictions.update(labelled)
    return scores


def mean_scores(per_fold):
    """The folds' mean of each figure and of the recalls, and the selection score."""
    mean = {k: float(np.nanmean([f[k] for f in per_fold])) for k in SELECTION}
    for k in ("per_pose_recall", "smoothed_recall"):
        mean[k] = dict(
            zip(LABELS, np.nanmean([f[k] for f in per_fold], axis=0).tolist(), strict=True)
        )
    mean["selection_score"] = float(np.mean([mean[k] for k in SELECTION]))
    if all("unambiguous_ba" in f for f in per_fold):
        mean["unambiguous_ba"] = {
            name: float(np.mean([f["unambiguous_ba"][name] for f in per_fold]))
            for name in per_fold[0]["unambiguous_ba"]
        }
    if all("recall_by_cross" in f for f in per_fold):
        mean["recall_by_cross"] = {
            name: {
                key: float(np.nanmean([f["recall_by_cross"][name][key] for f in per_fold]))
                for key in per_fold[0]["recall_by_cross"][name]
            }
            for name in per_fold[0]["recall_by_cross"]
        }
    return mean


def cross_validate(spec, data, *, folds, frame_step, epochs, quick, replicate=0):
    """One variant's grouped CV inside train: per-fold and mean scores, and
    (``"oof"``, not for the JSON) the train rows' out-of-fold predicted labels,
    per pose and smoothed. ``replicate`` shifts the MLP seeds (the folds stay)."""
    from sklearn.model_selection import StratifiedGroupKFold

    from skcross._pipelines import ROBUST_MLP_DEFAULTS
    from skcross.models._builtin import _every_nth

    real, meta, syn, openpose, pairs = data
    blocks, share = spec.get("blocks", ["stable"]), spec.get("share", 0.25)
    step, seeds = spec.get("step", frame_step), spec.get("seeds", [0])
    seeds = [seed + replicate for seed in seeds]
    params = {**ROBUST_MLP_DEFAULTS, "mirror": 0.5, "max_epochs": spec.get("epochs", epochs)}
    params.update(spec.get("params", {}))
    params["hidden_layer_sizes"] = tuple(params["hidden_layer_sizes"])
    if quick:
        params.update(hidden_layer_sizes=(16, 16), max_epochs=2)
    columns = column_names(blocks)
    X_real, X_syn, X_op = (inputs(blocks, part) for part in (real, syn, openpose))
    train = np.flatnonzero(meta["split"].to_numpy() == "train")
    rows, X = meta.iloc[train].reset_index(drop=True), X_real[train]
    y, usable = rows["label_paper"].to_numpy(dtype=object), real["usable"][train]
    splitter = StratifiedGroupKFold(n_splits=folds, shuffle=True, random_state=0)
    keep_syn = _every_nth(syn["groups"], step)
    per_fold = []
    oof = {name: np.full(len(y), None, dtype=object) for name in ("per_pose", "smoothed")}
    for fit_rows, test_rows in splitter.split(np.zeros(len(y)), y, rows["video"].to_numpy()):
        X_fit, y_fit, weights = fit_set(
            (rows.iloc[fit_rows], X, y),
            (X_syn[keep_syn], syn["y"][keep_syn]),
            step=step,
            share=share,
            balance=spec.get("balance", 1.0),
            ambiguous=spec.get("ambiguous"),
            auxiliary=spec.get("auxiliary", False),
        )
        probas = [[], [], []]
        for seed in seeds:
            model = wide_classifier(columns, **params, random_state=seed)
            model.fit(X_fit, y_fit, sample_weight=weights)
            for out, part in zip(probas, (X[test_rows], X_op, X_real[pairs[:, 1]]), strict=True):
                out.append(model.predict_proba(part))
        proba, proba_op, proba_pairs = (np.mean(p, axis=0) for p in probas)
        (proba, classes), (proba_op, _), (proba_pairs, _) = (
            merged(p, model.classes_) for p in (proba, proba_op, proba_pairs)
        )
        proba[~usable[test_rows]] = np.nan
        proba_op[~openpose["usable"]] = np.nan
        proba_pairs[~real["usable"][pairs[:, 1]]] = np.nan
        predictions = {}
        per_fold.append(
            fold_scores(
                (proba, proba_op, proba_pairs),
                y[test_rows],
                rows.iloc[test_rows],
                classes,
                data,
                predictions,
            )
        )
        for name, labels in predictions.items():
            oof[name][test_rows] = labels
    mean = mean_scores(per_fold)
    return {"spec": spec, "folds": per_fold, "mean": mean, "oof": oof}


RECIPE = "recipe (stable keypoints, synthetic 1/4)"
#: the variants the ``--quick`` run covers: the first two and the new hooks
QUICK = [RECIPE, "stable conf inputs", "C not crossing x0", "C not crossing as auxiliary class"]
BOOTSTRAP = 2000  # resamples of the train videos for the paired interval


def _class_counts_by_video(y, predicted, videos):
    """Per video and class: the labelled rows with a state and the correct ones."""
    known = predicted != None  # noqa: E711
    _, video = np.unique(videos, return_inverse=True)
    n = np.zeros((video.max() + 1, len(LABELS)))
    correct = np.zeros_like(n)
    for k, label in enumerate(LABELS):
        rows = known & (y == label)
        np.add.at(n[:, k], video[rows], 1.0)
        np.add.at(correct[:, k], video[rows & (predicted == label)], 1.0)
    return n, correct


def paired_interval(y, videos, base, other, *, resamples=BOOTSTRAP, seed=0):
    """The balanced accuracy of the pooled out-of-fold labels ``other`` minus
    ``base`` (lists of one array per replicate, paired by seed), its mean over
    the replicates, and a 95 % percentile interval from resampling the train
    videos with replacement (the same resample for every replicate and both
    sides: a paired, video-clustered bootstrap)."""
    rng = np.random.default_rng(seed)
    counts = [
        [_class_counts_by_video(y, labels, videos) for labels in side] for side in (base, other)
    ]
    n_videos = counts[0][0][0].shape[0]
    draws = rng.multinomial(n_videos, np.full(n_videos, 1.0 / n_videos), size=resamples)

    def ba(weights, n, correct):
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.nanmean((weights @ correct) / (weights @ n), axis=-1)

    ones = np.ones((1, n_videos))
    point = np.mean([ba(ones, *o)[0] - ba(ones, *b)[0] for b, o in zip(*counts, strict=True)])
    diffs = np.mean([ba(draws, *o) - ba(draws, *b) for b, o in zip(*counts, strict=True)], axis=0)
    low, high = np.percentile(diffs, [2.5, 97.5])
    return {"pooled_diff": float(point), "ci95": [float(low), float(high)]}


def fold_differences(base_folds, other_folds, key):
    """``key``'s differences of ``other_folds`` minus ``base_folds``, paired in
    order: their mean, least and largest, how many gain, how many pairs."""
    diffs = np.array([o[key] - b[key] for b, o in zip(base_folds, other_folds, strict=True)])
    return {
        "mean": float(diffs.mean()),
        "min": float(diffs.min()),
        "max": float(diffs.max()),
        "gains": int((diffs > 0).sum()),
        "pairs": len(diffs),
    }


def paired(results, y, videos):
    """Each variant against the recipe of the same run, seed by seed and fold by
    fold (the per-pose and smoothed balanced accuracy: mean, least and largest
    difference, how many pairs gain), the video-clustered paired interval of
    :func:`paired_interval`, the recipe's seed spread (the range of its
    per-pose score over the replicates) and whether the variant wins: its mean
    difference above the seed spread and the interval above 0."""
    base = results[RECIPE]
    spread = float(np.ptp([r["mean"]["per_pose_ba"] for r in base["replicates"]]))
    out = {"recipe_seed_spread_per_pose_ba": spread}
    for name, entry in results.items():
        if name == RECIPE:
            continue
        row = {}
        for key, oof in (("per_pose_ba", "per_pose"), ("smoothed_ba", "smoothed")):
            row[key] = {
                **fold_differences(base["folds"], entry["folds"], key),
                **paired_interval(y, videos, base["_oof"][oof], entry["_oof"][oof]),
            }
        pose = row["per_pose_ba"]
        row["wins"] = bool(pose["mean"] > spread and pose["ci95"][0] > 0)
        out[name] = row
    return out


def frame_width(meta):
    """Each row's frame width (pixels): 1280 for a video whose boxes all fit
    1280x720 (JAAD's 10 smaller videos), else 1920."""
    fits = meta.groupby("video")[["xbr", "ybr"]].transform("max")
    return np.where((fits["xbr"] <= 1280) & (fits["ybr"] <= 720), 1280.0, 1920.0)


def _describe(frames):
    """What a set of C frames have in common (shares and medians)."""
    height = frames["ybr"] - frames["ytl"]
    centre = 0.5 * (frames["xtl"] + frames["xbr"]) / frames["width"]
    return {
        "frames": len(frames),
        "crossing": float((frames["cross"] == "crossing").mean()),
        "looking": float((frames["look"] == "looking").mean()),
        "occluded": float((frames["occlusion"] != "none").mean()),
        "box_height_px": float(height.median()),
        "box_centre_x": float(centre.median()),
        "shoulder_width": float(frames["shoulder_width"].median()),
    }


def c_to_long_by_pedestrian(meta, oof, *, top=10):
    """Which train pedestrians hold the recipe's out-of-fold C -> LONG errors
    (per pose, summed over the replicates then divided by their count), and
    what their C frames have in common: the ``top`` pedestrians one by one, all
    of them together, the other pedestrians' C frames, and the C frames read C
    and read LONG."""
    train = meta[meta["split"] == "train"].reset_index(drop=True)
    train["width"] = frame_width(train)
    c = train["label_paper"].to_numpy(dtype=object) == "C"
    as_long = np.mean([labels == "LONG" for labels in oof], axis=0)
    as_c = np.mean([labels == "C" for labels in oof], axis=0)
    train["pedestrian"] = train["video"].astype(str) + "/" + train["ped_id"].astype(str)
    frames = train[c].assign(as_long=as_long[c], as_c=as_c[c])
    by = frames.groupby("pedestrian")
    errors = by["as_long"].sum().sort_values(ascending=False, kind="stable")
    holders = list(errors.index[:top])
    out = {
        "c_to_long_errors": float(errors.sum()),
        "c_pedestrians": int(len(errors)),
        "top": top,
        "top_share": float(errors.iloc[:top].sum() / max(errors.sum(), 1e-12)),
        "pedestrians": [],
    }
    for name in holders:
        part = by.get_group(name)
        out["pedestrians"].append(
            {"pedestrian": name, "c_to_long": float(errors[name]), **_describe(part)}
        )
    mine = frames["pedestrian"].isin(holders)
    out["groups"] = {
        f"top {top} holders": {
            "c_to_long": float(errors.iloc[:top].sum()),
            **_describe(frames[mine]),
        },
        "other C pedestrians": {
            "c_to_long": float(errors.iloc[top:].sum()),
            **_describe(frames[~mine]),
        },
        "C frames read C": _describe(frames[frames["as_c"] >= 0.5]),
        "C frames read LONG": _describe(frames[frames["as_long"] >= 0.5]),
    }
    return out


def _print_pedestrians(look):
    print(
        f"\n  recipe's C -> LONG out of fold: {look['c_to_long_errors']:.0f} errors over "
        f"{look['c_pedestrians']} C pedestrians; the top {look['top']} hold "
        f"{look['top_share']:.0%}"
    )
    print(
        f"  {'pedestrian / group':34s} C->LONG  frames  crossing  looking  occluded  "
        "box h px  centre x  shoulder w"
    )
    rows = [(p["pedestrian"], p) for p in look["pedestrians"]] + list(look["groups"].items())
    for name, p in rows:
        errors = f"{p['c_to_long']:7.0f}" if "c_to_long" in p else "      -"
        print(
            f"  {name:34s} {errors}  {p['frames']:6d}  {p['crossing']:8.2f}  {p['looking']:7.2f}"
            f"  {p['occluded']:8.2f}  {p['box_height_px']:8.0f}  {p['box_centre_x']:8.2f}"
            f"  {p['shoulder_width']:10.2f}"
        )


def _print_row(name, entry):
    m = entry["mean"]
    recall = " / ".join(f"{v:.2f}" for v in m["per_pose_recall"].values())
    by_cross = m.get("recall_by_cross", {}).get("per_pose", {})
    split = " / ".join(f"{by_cross.get(k, np.nan):.2f}" for k in ("C crossing", "C not-crossing"))
    print(
        f"  {name:40s} {m['per_pose_ba']:.3f}        {recall:20s}  {split:12s}  "
        f"{m['smoothed_ba']:.3f}        {m['openpose_c_recall']:.3f}       "
        f"{m['agreement_0054']:.3f}       {m['selection_score']:.3f}  ({entry['seconds']:.0f} s)",
        flush=True,
    )


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", default=None, help="run only these variants")
    parser.add_argument("--folds", type=int, default=None, help="CV folds (default 3)")
    parser.add_argument("--cv-frame-step", type=int, default=4, help="default 4, as eval_real")
    parser.add_argument("--cv-epochs", type=int, default=30, help="default 30, as eval_real")
    parser.add_argument(
        "--replicates",
        type=int,
        default=None,
        help="fit each variant with seeds 0..N-1 (default 1; --quick 2); with the recipe in the "
        "run, each variant is paired with it seed by seed and fold by fold",
    )
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    warnings.simplefilter("ignore")  # InvalidPoseWarning: the usable poses are counted
    started = time.perf_counter()
    data = load(args.quick)
    names = args.only or (QUICK if args.quick else list(VARIANTS))
    unknown = sorted(set(names) - set(VARIANTS))
    if unknown:
        parser.error(f"unknown variants {unknown}; known: {list(VARIANTS)}")
    folds = args.folds or (2 if args.quick else 3)
    replicates = args.replicates or (2 if args.quick else 1)
    print(
        f"eval_real_inputs: {threads}; grouped CV by video inside train, {folds} folds, "
        f"{replicates} seed(s)"
    )
    print(
        f"  {'variant':40s} per pose BA  recall C / NC / LONG   C recall x/nx  smoothed BA  "
        "OpenPose C  0054 agree  mean of four"
    )
    results = {}
    for name in names:
        began = time.perf_counter()
        runs = [
            cross_validate(
                VARIANTS[name],
                data,
                folds=folds,
                frame_step=args.cv_frame_step,
                epochs=args.cv_epochs,
                quick=args.quick,
                replicate=replicate,
            )
            for replicate in range(replicates)
        ]
        every_fold = [fold for run in runs for fold in run["folds"]]  # seed-major
        results[name] = {
            "spec": VARIANTS[name],
            "folds": every_fold,
            "mean": mean_scores(every_fold),
            "_oof": {key: [run["oof"][key] for run in runs] for key in ("per_pose", "smoothed")},
        }
        if replicates > 1:
            results[name]["replicates"] = [
                {"seed_shift": r, "mean": run["mean"]} for r, run in enumerate(runs)
            ]
        results[name]["seconds"] = time.perf_counter() - began
        _print_row(name, results[name])
    _, meta, *_ = data
    train = meta[meta["split"] == "train"].reset_index(drop=True)
    extra = {}
    if RECIPE in results and replicates > 1 and len(results) > 1:
        extra["paired"] = paired(
            results, train["label_paper"].to_numpy(dtype=object), train["video"].to_numpy()
        )
        print(
            "\n  against the recipe, seed by seed and fold by fold (per pose BA); pooled out of "
            "fold with a 95 % video bootstrap interval; recipe seed spread "
            f"{extra['paired']['recipe_seed_spread_per_pose_ba']:.4f}:"
        )
        for name, row in extra["paired"].items():
            if name.startswith("recipe_"):
                continue
            pose, smooth = row["per_pose_ba"], row["smoothed_ba"]
            print(
                f"  {name:40s} {pose['mean']:+.4f} ({pose['gains']} of {pose['pairs']} gain), "
                f"pooled {pose['pooled_diff']:+.4f} [{pose['ci95'][0]:+.4f}, "
                f"{pose['ci95'][1]:+.4f}]; smoothed {smooth['mean']:+.4f} "
                f"[{smooth['ci95'][0]:+.4f}, {smooth['ci95'][1]:+.4f}]"
                f"{'  WINS' if row['wins'] else ''}"
            )
    if RECIPE in results:
        extra["recipe_c_to_long_by_pedestrian"] = c_to_long_by_pedestrian(
            meta, results[RECIPE]["_oof"]["per_pose"]
        )
        _print_pedestrians(extra["recipe_c_to_long_by_pedestrian"])
    for entry in results.values():
        del entry["_oof"]
    payload = {
        "quick": args.quick,
        "environment": environment(threads),
        "config": {
            "data": str(jaad_alphapose_path(quick=args.quick).relative_to(REPO_ROOT.parent)),
            "openpose_sample": str(
                jaad_sample_root(quick=args.quick).relative_to(REPO_ROOT.parent)
            ),
            "folds": folds,
            "replicates": replicates,
            "cv": "StratifiedGroupKFold by video inside the train split, shuffle, seed 0",
            "cv_fit": f"frame_step {args.cv_frame_step}, max_epochs {args.cv_epochs}",
            "min_confidence": MIN_CONFIDENCE,
            "bootstrap": f"{BOOTSTRAP} resamples of the train videos, seed 0, percentile 95 %",
        },
        "variants": results,
        **extra,
        "seconds": time.perf_counter() - started,
    }
    write_json(args.json or DEFAULT_JSON, payload)
    return 0


if __name__ == "__main__":
    sys.exit(main())
