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
}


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
    meta = table[["video", "frame", "ped_id", "label_paper", "split"]].reset_index(drop=True)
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


def fit_set(real, synthetic, *, step, share, balance=1.0):
    """A fold's training poses, labels and weights: every ``step``-th frame of
    each pedestrian of ``real`` (its rows, the feature matrix and labels they
    index), then the ``synthetic`` poses and labels if ``share`` > 0, weighed by
    :func:`balanced_weights`."""
    from skcross.models._builtin import _every_nth

    (fit, X, y), (X_syn, y_syn) = real, synthetic
    fit = fit.sort_values(["ped_id", "frame"], kind="stable")
    order = fit.index.to_numpy()[_every_nth(fit["ped_id"].to_numpy(), step)]
    X_fit, y_fit = X[order], y[order]
    source = np.full(len(y_fit), "real", dtype=object)
    if share > 0:
        X_fit = np.vstack([X_fit, X_syn])
        y_fit = np.concatenate([y_fit, y_syn])
        source = np.concatenate([source, np.full(len(y_syn), "synthetic")])
    return X_fit, y_fit, balanced_weights(y_fit, source, share, balance)


def fold_scores(probas, y_test, test, classes, data):
    """The four figures of one fold from its model's ``probas``: of the held-out
    poses (``y_test``; ``test``: their video, ped_id and frame), of the OpenPose
    sample and of the 0054 pairs' AlphaPose poses (NaN rows: unusable poses)."""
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
    return scores


def mean_scores(per_fold):
    """The folds' mean of each figure and of the recalls, and the selection score."""
    mean = {k: float(np.nanmean([f[k] for f in per_fold])) for k in SELECTION}
    for k in ("per_pose_recall", "smoothed_recall"):
        mean[k] = dict(
            zip(LABELS, np.nanmean([f[k] for f in per_fold], axis=0).tolist(), strict=True)
        )
    mean["selection_score"] = float(np.mean([mean[k] for k in SELECTION]))
    return mean


def cross_validate(spec, data, *, folds, frame_step, epochs, quick):
    """One variant's grouped CV inside train: per-fold and mean scores."""
    from sklearn.model_selection import StratifiedGroupKFold

    from skcross._pipelines import ROBUST_MLP_DEFAULTS
    from skcross.models._builtin import _every_nth

    real, meta, syn, openpose, pairs = data
    blocks, share = spec.get("blocks", ["stable"]), spec.get("share", 0.25)
    step, seeds = spec.get("step", frame_step), spec.get("seeds", [0])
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
    for fit_rows, test_rows in splitter.split(np.zeros(len(y)), y, rows["video"].to_numpy()):
        X_fit, y_fit, weights = fit_set(
            (rows.iloc[fit_rows], X, y),
            (X_syn[keep_syn], syn["y"][keep_syn]),
            step=step,
            share=share,
            balance=spec.get("balance", 1.0),
        )
        probas = [[], [], []]
        for seed in seeds:
            model = wide_classifier(columns, **params, random_state=seed)
            model.fit(X_fit, y_fit, sample_weight=weights)
            for out, part in zip(probas, (X[test_rows], X_op, X_real[pairs[:, 1]]), strict=True):
                out.append(model.predict_proba(part))
        proba, proba_op, proba_pairs = (np.mean(p, axis=0) for p in probas)
        classes = model.classes_
        proba[~usable[test_rows]] = np.nan
        proba_op[~openpose["usable"]] = np.nan
        proba_pairs[~real["usable"][pairs[:, 1]]] = np.nan
        per_fold.append(
            fold_scores(
                (proba, proba_op, proba_pairs), y[test_rows], rows.iloc[test_rows], classes, data
            )
        )
    mean = mean_scores(per_fold)
    return {"spec": spec, "folds": per_fold, "mean": mean}


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", default=None, help="run only these variants")
    parser.add_argument("--folds", type=int, default=None, help="CV folds (default 3)")
    parser.add_argument("--cv-frame-step", type=int, default=4, help="default 4, as eval_real")
    parser.add_argument("--cv-epochs", type=int, default=30, help="default 30, as eval_real")
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    warnings.simplefilter("ignore")  # InvalidPoseWarning: the usable poses are counted
    started = time.perf_counter()
    data = load(args.quick)
    names = args.only or (list(VARIANTS)[:2] if args.quick else list(VARIANTS))
    unknown = sorted(set(names) - set(VARIANTS))
    if unknown:
        parser.error(f"unknown variants {unknown}; known: {list(VARIANTS)}")
    folds = args.folds or (2 if args.quick else 3)
    print(f"eval_real_inputs: {threads}; grouped CV by video inside train, {folds} folds")
    print(
        f"  {'variant':40s} per pose BA  recall C / NC / LONG   smoothed BA  OpenPose C  "
        "0054 agree  mean of four"
    )
    results = {}
    for name in names:
        began = time.perf_counter()
        results[name] = cross_validate(
            VARIANTS[name],
            data,
            folds=folds,
            frame_step=args.cv_frame_step,
            epochs=args.cv_epochs,
            quick=args.quick,
        )
        results[name]["seconds"] = time.perf_counter() - began
        m = results[name]["mean"]
        recall = " / ".join(f"{v:.2f}" for v in m["per_pose_recall"].values())
        print(
            f"  {name:40s} {m['per_pose_ba']:.3f}        {recall:20s}  {m['smoothed_ba']:.3f}"
            f"        {m['openpose_c_recall']:.3f}       {m['agreement_0054']:.3f}       "
            f"{m['selection_score']:.3f}  ({results[name]['seconds']:.0f} s)",
            flush=True,
        )
    payload = {
        "quick": args.quick,
        "environment": environment(threads),
        "config": {
            "data": str(jaad_alphapose_path(quick=args.quick).relative_to(REPO_ROOT.parent)),
            "openpose_sample": str(
                jaad_sample_root(quick=args.quick).relative_to(REPO_ROOT.parent)
            ),
            "folds": folds,
            "cv": "StratifiedGroupKFold by video inside the train split, shuffle, seed 0",
            "cv_fit": f"frame_step {args.cv_frame_step}, max_epochs {args.cv_epochs}",
            "min_confidence": MIN_CONFIDENCE,
        },
        "variants": results,
        "seconds": time.perf_counter() - started,
    }
    write_json(args.json or DEFAULT_JSON, payload)
    return 0


if __name__ == "__main__":
    sys.exit(main())
