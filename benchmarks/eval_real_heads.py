"""Decision offsets, mirror averaging and other heads on real poses: grouped CV inside train.

Issue 18's untried recipe ideas, in ``eval_real_inputs.py``'s framework (its
cached features, the same ``StratifiedGroupKFold`` by video over the train
split, 3 folds, seed 0, fits on every 4th frame for 30 epochs, the same four
figures and their mean, the selection score). Every head is fitted once per
fold; its out-of-fold probabilities then give each contender:

- ``mlp seed N``: the built-in recipe's :class:`~skcross.PoseMLPClassifier`
  (stable keypoints, synthetic share 1/4, class-balanced), seeds 0-3: the seed
  noise, beside the fold spread;
- ``+ mirror``: test-time mirror averaging, the mean of the probabilities of
  the pose and of its left-right mirror (the class is mirror-invariant);
- ``hgb``: :class:`~sklearn.ensemble.HistGradientBoostingClassifier` on the
  normalized coordinates and the engineered features below;
- ``logreg`` / ``svm``: a logistic regression on splines of, and an RBF SVM
  (Platt-calibrated) on, the engineered features alone: widths and vertical
  offsets of the shoulders, hips, knees and ankles relative to the torso height
  (issue 18's table), knee and hip angles, the feet's and knees' offset from
  the hips, the pose's aspect ratio, how many keypoints are missing; every one
  mirror-invariant (so their mirror average is not a contender);
- ``mlp_eng seed N``: the recipe's MLP on the coordinates and those features;
- ``vote``: the mean of the recipe MLP's and another head's probabilities;
- ``+ offsets``: per-class additive log-probability offsets maximising balanced
  accuracy (the Bayes decision under a prior shift), nested: for each held-out
  fold they are fitted on the other folds' out-of-fold probabilities only, so
  the score is honest (``+ offsets bound``: fitted on the held-out fold itself,
  not a score but the most any offsets could give). scikit-learn's
  ``TunedThresholdClassifierCV`` tunes a binary threshold only, hence the grid
  search here.

The val videos are not read. Written to ``benchmarks/results/real_heads.json``;
``--quick`` (run by ``tests/test_benchmarks.py``) uses the trimmed copies in
``tests/data`` and tiny models: it proves the script works, its figures mean
nothing.
"""

import sys
import time
import warnings

import numpy as np
from _bench import REPO_ROOT, base_parser, environment, jaad_alphapose_path, pin_threads, write_json
from eval_real import LABELS
from eval_real_inputs import (
    column_names,
    fit_set,
    fold_differences,
    fold_scores,
    inputs,
    load,
    mean_scores,
    wide_classifier,
)

DEFAULT_JSON = REPO_ROOT / "benchmarks" / "results" / "real_heads.json"
#: the offsets' grid (log-probability units; the first class's offset is 0)
#: the heads that read the engineered features alone: mirror-invariant
INVARIANT = ("logreg", "svm")
OFFSET_GRID = np.round(np.arange(-1.5, 1.5001, 0.05), 2)


def _stable_names():
    from skcross import STABLE_KEYPOINTS

    return list(STABLE_KEYPOINTS)


def mirrored(X):
    """The left-right mirror of normalized stable-keypoint rows (x negated, each
    right keypoint swapped with its left twin)."""
    from skcross.estimators._mlp import _mirror_columns

    sign = np.tile([-1.0, 1.0], X.shape[1] // 2).astype(X.dtype)
    return X[:, _mirror_columns()] * sign


def _angle(a, b, c):
    """The angle at ``b`` (degrees) of the segments to ``a`` and ``c``."""
    u, v = a - b, c - b
    cos = (u * v).sum(axis=1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1))
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def engineered(X):
    """Mirror-invariant features of normalized stable-keypoint rows (NaN where a
    keypoint they need is missing)."""
    names = _stable_names()
    xy = X.reshape(len(X), -1, 2).astype(float)

    def point(name):
        return xy[:, names.index(name)]

    shoulders = 0.5 * (point("r_shoulder") + point("l_shoulder"))
    hips = 0.5 * (point("r_hip") + point("l_hip"))
    top = np.where(np.isnan(shoulders), point("neck"), shoulders)
    torso = np.abs(hips[:, 1] - top[:, 1])
    torso = np.where(torso > 1e-6, torso, np.nan)
    out = {}
    for part in ("shoulder", "hip", "knee", "ankle"):
        right, left = point(f"r_{part}"), point(f"l_{part}")
        out[f"{part}_width"] = np.abs(right[:, 0] - left[:, 0]) / torso
        out[f"{part}_drop"] = np.abs(right[:, 1] - left[:, 1]) / torso
    for side in "rl":
        out[f"{side}_knee_angle"] = _angle(
            point(f"{side}_hip"), point(f"{side}_knee"), point(f"{side}_ankle")
        )
        out[f"{side}_hip_angle"] = _angle(top, point(f"{side}_hip"), point(f"{side}_knee"))
    for kind in ("knee_angle", "hip_angle"):  # sorted: mirror-invariant
        pair = np.column_stack([out.pop(f"r_{kind}"), out.pop(f"l_{kind}")])
        out[f"{kind}_min"], out[f"{kind}_max"] = np.nanmin(pair, axis=1), np.nanmax(pair, axis=1)
    ankles = 0.5 * (point("r_ankle") + point("l_ankle"))
    out["ankle_offset"] = np.abs(ankles[:, 0] - hips[:, 0]) / torso
    out["knee_offset"] = (
        np.abs(0.5 * (point("r_knee")[:, 0] + point("l_knee")[:, 0]) - hips[:, 0]) / torso
    )
    width = np.nanmax(xy[:, :, 0], axis=1) - np.nanmin(xy[:, :, 0], axis=1)
    height = np.nanmax(xy[:, :, 1], axis=1) - np.nanmin(xy[:, :, 1], axis=1)
    out["aspect"] = width / np.where(height > 1e-6, height, np.nan)
    out["torso"] = torso
    out["n_missing"] = np.isnan(xy).any(axis=2).sum(axis=1).astype(float)
    return np.column_stack(list(out.values()))


#: the engineered features' names, padded to an even count (the MLP's missing
#: indicator reads pairs of columns: each pair here needs the same keypoints)
ENGINEERED = [
    *(
        f"{part}_{kind}"
        for part in ("shoulder", "hip", "knee", "ankle")
        for kind in ("width", "drop")
    ),
    *("knee_angle_min", "knee_angle_max", "hip_angle_min", "hip_angle_max"),
    *("ankle_offset", "knee_offset", "aspect", "torso", "n_missing", "pad"),
]


def with_engineered(X):
    """Normalized stable-keypoint rows with their engineered features (and a
    0 pad) appended; unusable rows stay all NaN."""
    out = np.column_stack([X, engineered(X), np.zeros(len(X))]).astype(np.float32)
    out[np.isnan(X).all(axis=1)] = np.nan
    return out


def _tabular(name, quick):
    """The sklearn head ``name`` (unfitted)."""
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.impute import SimpleImputer
    from sklearn.linear_model import LogisticRegression
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import SplineTransformer, StandardScaler
    from sklearn.svm import SVC

    if name == "hgb":
        return HistGradientBoostingClassifier(
            max_iter=20 if quick else 300,
            learning_rate=0.05,
            max_leaf_nodes=15,
            min_samples_leaf=40,
            l2_regularization=1.0,
            early_stopping=False,
            random_state=0,
        )
    impute = SimpleImputer(strategy="median", add_indicator=True, keep_empty_features=True)
    if name == "logreg":
        return make_pipeline(
            impute,
            StandardScaler(),
            SplineTransformer(n_knots=5, degree=3),
            LogisticRegression(C=1.0, max_iter=2000),
        )
    svm = SVC(C=1.0, gamma="scale", cache_size=500)
    return make_pipeline(
        impute,
        StandardScaler(),
        CalibratedClassifierCV(svm, method="sigmoid", cv=3, ensemble=False),
    )


def _tabular_input(name, X):
    if name == "hgb":
        return np.column_stack([X, engineered(X)])
    return engineered(X)


def fit_offsets(proba, y, classes):
    """Additive log-probability offsets (the first class's 0) that maximise the
    balanced accuracy of ``argmax(log proba + offsets)`` on ``proba``, ``y``: a
    grid search, the offsets nearest 0 among the ties."""
    log = np.log(np.clip(proba, 1e-12, None))
    truth = np.searchsorted(classes, y) if list(classes) == sorted(classes) else None
    if truth is None:
        truth = np.array([list(classes).index(label) for label in y])
    rows = [truth == c for c in range(len(classes))]
    best, best_key = np.zeros(len(classes)), None
    for a in OFFSET_GRID:
        for b in OFFSET_GRID:
            offsets = np.array([0.0, a, b])
            predicted = (log + offsets).argmax(axis=1)
            score = np.mean([np.mean(predicted[r] == c) for c, r in enumerate(rows) if r.any()])
            key = (round(float(score), 12), -(abs(a) + abs(b)))
            if best_key is None or key > best_key:
                best, best_key = offsets, key
    return best


def shifted(proba, offsets):
    """``proba`` with ``offsets`` added to its logs, renormalised (NaN rows stay)."""
    out = proba * np.exp(offsets)
    return out / out.sum(axis=1, keepdims=True)


def fold_models(data, *, folds, frame_step, epochs, quick, seeds, heads):
    """Every head's probabilities of each fold: the held-out poses, the OpenPose
    sample and the 0054 pairs' AlphaPose poses, each as is and mirrored."""
    from sklearn.model_selection import StratifiedGroupKFold

    from skcross._pipelines import ROBUST_MLP_DEFAULTS
    from skcross.models._builtin import _every_nth

    real, meta, syn, openpose, pairs = data
    params = {**ROBUST_MLP_DEFAULTS, "mirror": 0.5, "max_epochs": epochs}
    if quick:
        params.update(hidden_layer_sizes=(16, 16), max_epochs=2)
    columns = column_names(["stable"])
    X_real, X_syn, X_op = (inputs(["stable"], part) for part in (real, syn, openpose))
    train = np.flatnonzero(meta["split"].to_numpy() == "train")
    rows, X = meta.iloc[train].reset_index(drop=True), X_real[train]
    y = rows["label_paper"].to_numpy(dtype=object)
    splitter = StratifiedGroupKFold(n_splits=folds, shuffle=True, random_state=0)
    keep_syn = _every_nth(syn["groups"], frame_step)
    out = []
    for k, (fit_rows, test_rows) in enumerate(
        splitter.split(np.zeros(len(y)), y, rows["video"].to_numpy())
    ):
        X_fit, y_fit, weights = fit_set(  # the built-in recipe's synthetic share
            (rows.iloc[fit_rows], X, y),
            (X_syn[keep_syn], syn["y"][keep_syn]),
            step=frame_step,
            share=0.25,
        )
        parts = {"test": X[test_rows], "openpose": X_op, "pairs": X_real[pairs[:, 1]]}
        probas = {}
        classes = None

        def predict(name, proba_of, parts=parts, probas=probas):
            for part, Xp in parts.items():
                usable = ~np.isnan(Xp).all(axis=1)
                for suffix, Xq in (("", Xp), (" mirrored", mirrored(Xp))):
                    proba = np.full((len(Xp), len(LABELS)), np.nan)
                    proba[usable] = proba_of(Xq[usable])
                    probas.setdefault(name + suffix, {})[part] = proba

        for seed in seeds:
            began = time.perf_counter()
            model = wide_classifier(columns, **params, random_state=seed)
            model.fit(X_fit, y_fit, sample_weight=weights)
            classes = model.classes_
            predict(f"mlp seed {seed}", model.predict_proba)
            print(f"  fold {k}: mlp seed {seed} {time.perf_counter() - began:.0f} s", flush=True)
            if "mlp_eng" in heads:  # the same MLP on the coordinates and the engineered features
                began = time.perf_counter()
                model = wide_classifier(columns + ENGINEERED, **params, random_state=seed)
                model.fit(with_engineered(X_fit), y_fit, sample_weight=weights)
                predict(
                    f"mlp_eng seed {seed}",
                    lambda Xq, model=model: model.predict_proba(with_engineered(Xq)),
                )
                print(f"  fold {k}: mlp_eng seed {seed} {time.perf_counter() - began:.0f} s")
        usable_fit = ~np.isnan(X_fit).all(axis=1)
        for name in (head for head in heads if head != "mlp_eng"):
            began = time.perf_counter()
            model = _tabular(name, quick)
            key = (
                f"{model.steps[-1][0]}__sample_weight"
                if hasattr(model, "steps")
                else "sample_weight"
            )
            model.fit(
                _tabular_input(name, X_fit[usable_fit]),
                y_fit[usable_fit],
                **{key: weights[usable_fit]},
            )
            assert list(model.classes_) == list(classes)
            predict(
                name,
                lambda Xq, model=model, name=name: model.predict_proba(_tabular_input(name, Xq)),
            )
            print(f"  fold {k}: {name} {time.perf_counter() - began:.0f} s", flush=True)
        out.append({"test_rows": test_rows, "probas": probas})
    return rows, y, classes, out


def contenders(seeds, heads):
    """Each contender's name and how its probabilities come from the heads'
    (a list of head names, each ``(name, mirror averaged)``, averaged)."""
    mlp = [f"mlp seed {seed}" for seed in seeds]
    if "mlp_eng" in heads:
        mlp += [f"mlp_eng seed {seed}" for seed in seeds]
        heads = [head for head in heads if head != "mlp_eng"]
    out = {}
    for name in mlp + list(heads):
        out[name] = [(name, False)]
        if name not in INVARIANT:  # the others' mirror is the same pose
            out[f"{name} + mirror"] = [(name, False), (name, True)]
    for seed, name in zip(seeds, mlp, strict=False):  # the recipe's MLPs
        for head in heads:
            out[f"vote mlp seed {seed} + {head}"] = [(name, False), (head, False)]
            out[f"vote mlp seed {seed} + {head}, + mirror"] = [
                (name, False),
                (name, True),
                (head, False),
                (head, True),
            ]
    return out


def _combined(probas, recipe, part):
    return np.mean(
        [probas[name + (" mirrored" if flip else "")][part] for name, flip in recipe], axis=0
    )


def score(recipe, rows, y, classes, folds, data, *, offsets):
    """The four figures of each fold and their means for one contender."""
    oof = [_combined(f["probas"], recipe, "test") for f in folds]
    per_fold = []
    for k, fold in enumerate(folds):
        test_rows, proba = fold["test_rows"], oof[k]
        proba_op = _combined(fold["probas"], recipe, "openpose")
        proba_pairs = _combined(fold["probas"], recipe, "pairs")
        scores = {}
        if offsets:  # nested: the other folds'; "bound": the held-out fold's own
            others = [k] if offsets == "bound" else [j for j in range(len(folds)) if j != k]
            P = np.vstack([oof[j] for j in others])
            Y = np.concatenate([y[folds[j]["test_rows"]] for j in others])
            known = np.isfinite(P).all(axis=1)
            shift = fit_offsets(P[known], Y[known], classes)
            proba, proba_op, proba_pairs = (
                shifted(p, shift) for p in (proba, proba_op, proba_pairs)
            )
            scores["offsets"] = dict(zip(classes.tolist(), shift.tolist(), strict=True))
        scores.update(
            fold_scores(
                (proba, proba_op, proba_pairs), y[test_rows], rows.iloc[test_rows], classes, data
            )
        )
        per_fold.append(scores)
    mean = mean_scores(per_fold)
    mean["per_pose_ba_spread"] = float(np.ptp([f["per_pose_ba"] for f in per_fold]))
    return {"recipe": recipe, "offsets": offsets, "folds": per_fold, "mean": mean}


#: The ideas, each as the contender it makes of the recipe MLP of one seed
#: (``{mlp}``: ``mlp seed N``; ``{seed}``: N), for the summary.
IDEAS = {
    "mirror averaging": "{mlp} + mirror",
    "offsets (nested)": "{mlp}, + offsets",
    "offsets bound (on the held-out fold)": "{mlp}, + offsets bound",
    "MLP on coordinates + engineered": "mlp_eng seed {seed}",
    "vote with hgb": "vote {mlp} + hgb",
    "vote with logreg": "vote {mlp} + logreg",
    "vote with svm": "vote {mlp} + svm",
    "vote with svm, + mirror": "vote {mlp} + svm, + mirror",
}


def summary(contenders, seeds):
    """Each idea against the recipe MLP of the same seed, paired fold by fold:
    the mean, least and largest difference of the per-pose and smoothed balanced
    accuracy, how many of the seed-fold pairs gain, and the mean difference of
    the selection score; and the recipe MLP's per-pose score of each seed (the
    seed noise)."""
    out = {"mlp_per_pose_ba_by_seed": {}}
    for seed in seeds:
        out["mlp_per_pose_ba_by_seed"][str(seed)] = contenders[f"mlp seed {seed}"]["mean"][
            "per_pose_ba"
        ]
    for idea, template in IDEAS.items():
        pairs = [(f"mlp seed {s}", template.format(mlp=f"mlp seed {s}", seed=s)) for s in seeds]
        if not all(name in contenders for _, name in pairs):
            continue
        base_folds = [fold for base, _ in pairs for fold in contenders[base]["folds"]]
        idea_folds = [fold for _, name in pairs for fold in contenders[name]["folds"]]
        entry = {
            key: fold_differences(base_folds, idea_folds, key)
            for key in ("per_pose_ba", "smoothed_ba")
        }
        entry["selection_score"] = float(
            np.mean(
                [
                    contenders[name]["mean"]["selection_score"]
                    - contenders[base]["mean"]["selection_score"]
                    for base, name in pairs
                ]
            )
        )
        out[idea] = entry
    return out


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--folds", type=int, default=None, help="CV folds (default 3)")
    parser.add_argument("--cv-frame-step", type=int, default=4, help="default 4, as eval_real")
    parser.add_argument("--cv-epochs", type=int, default=30, help="default 30, as eval_real")
    parser.add_argument("--seeds", type=int, nargs="+", default=None, help="MLP seeds (0 1 2 3)")
    parser.add_argument(
        "--heads", nargs="*", default=None, help="other heads (default hgb logreg svm mlp_eng)"
    )
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    warnings.simplefilter("ignore")  # InvalidPoseWarning: the usable poses are counted
    started = time.perf_counter()
    data = load(args.quick)
    folds = args.folds or (2 if args.quick else 3)
    seeds = args.seeds or ([0] if args.quick else [0, 1, 2, 3])
    heads = args.heads if args.heads is not None else ["hgb", "logreg", "svm", "mlp_eng"]
    print(f"eval_real_heads: {threads}; grouped CV by video inside train, {folds} folds")
    rows, y, classes, fold_probas = fold_models(
        data,
        folds=folds,
        frame_step=args.cv_frame_step,
        epochs=args.cv_epochs,
        quick=args.quick,
        seeds=seeds,
        heads=heads,
    )
    print(
        f"  {'contender':44s} per pose BA (fold spread)  recall C / NC / LONG   smoothed BA  "
        "OpenPose C  0054 agree  mean of four"
    )
    results = {}
    for name, recipe in contenders(seeds, heads).items():
        for offsets in (False, True, "bound"):
            label = name + {False: "", True: ", + offsets", "bound": ", + offsets bound"}[offsets]
            results[label] = score(recipe, rows, y, classes, fold_probas, data, offsets=offsets)
            m = results[label]["mean"]
            recall = " / ".join(f"{v:.2f}" for v in m["per_pose_recall"].values())
            print(
                f"  {label:44s} {m['per_pose_ba']:.3f} ({m['per_pose_ba_spread']:.3f})"
                f"           {recall:20s}  {m['smoothed_ba']:.3f}        "
                f"{m['openpose_c_recall']:.3f}       {m['agreement_0054']:.3f}       "
                f"{m['selection_score']:.3f}",
                flush=True,
            )
    print("\n  each idea against the recipe MLP of the same seed, fold by fold (per pose BA):")
    for idea, entry in summary(results, seeds).items():
        if idea != "mlp_per_pose_ba_by_seed":
            pose = entry["per_pose_ba"]
            print(
                f"  {idea:40s} {pose['mean']:+.4f} ({pose['min']:+.3f} to {pose['max']:+.3f}, "
                f"{pose['gains']} of {pose['pairs']} gain); smoothed "
                f"{entry['smoothed_ba']['mean']:+.4f}; mean of four {entry['selection_score']:+.4f}"
            )
    payload = {
        "quick": args.quick,
        "environment": environment(threads),
        "config": {
            "data": str(jaad_alphapose_path(quick=args.quick).relative_to(REPO_ROOT.parent)),
            "folds": folds,
            "cv": "StratifiedGroupKFold by video inside the train split, shuffle, seed 0",
            "cv_fit": f"frame_step {args.cv_frame_step}, max_epochs {args.cv_epochs}",
            "seeds": seeds,
            "heads": heads,
            "offset_grid": [float(OFFSET_GRID[0]), float(OFFSET_GRID[-1]), 0.05],
        },
        "summary": summary(results, seeds),
        "contenders": results,
        "seconds": time.perf_counter() - started,
    }
    write_json(args.json or DEFAULT_JSON, payload)
    return 0


if __name__ == "__main__":
    sys.exit(main())
