"""The learning recipe on real poses (issue 18): chosen inside train, reported on val. Not a timing.

Data: the JAAD x AlphaPose set (``jaad-alphapose/poses.parquet``, ``label_paper``).
Every candidate recipe (a variation of ``skcross.models.BUILTIN_RECIPE``:
layout, confidence threshold, real / synthetic mix, mirror flips, scale and
keypoint-noise augmentation, class weighting) is scored by cross-validation
grouped by video inside the **train** split (``StratifiedGroupKFold`` over
videos, ``--folds``): balanced accuracy and per-class recall, per pose and
through ``CrossingStateFilter`` along each pedestrian's track, and the share
of poses that are usable. The recipe with the best mean smoothed balanced
accuracy over the folds is then fitted on the whole train split and reported
once on the **val** videos, with the current built-in model beside it.

The estimator shift is measured on the JAAD + OpenPose sample: the C recall
over all of it (every matched pedestrian crosses; ``load_jaad`` with the
confidence filters off), and on video 0054, which both estimators saw, the
agreement of the states predicted from OpenPose's and AlphaPose's pose of the
same pedestrian-frame.

Written to ``benchmarks/results/real.json``. ``--quick`` (run by
``tests/test_benchmarks.py``) uses the trimmed copies in ``tests/data`` and a
tiny net: it proves the script works, its figures mean nothing.
"""

import copy
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from _bench import (
    REPO_ROOT,
    base_parser,
    environment,
    jaad_alphapose_path,
    jaad_sample_root,
    pin_threads,
    print_targets,
    target,
    write_json,
)

DEFAULT_JSON = REPO_ROOT / "benchmarks" / "results" / "real.json"
LABELS = ("C", "NC", "LONG")


def variants(base):
    """The candidate recipes, by name: each one change from ``base`` (or two)."""

    def change(params=None, **top):
        recipe = copy.deepcopy(base)
        recipe["params"] = {**base["params"], **(params or {})}
        recipe.update(top)
        return recipe

    no_mirror = {"mirror": 0.0}
    return {
        "chosen": change(),
        "real only": change(synthetic_share=0.0),
        "synthetic share 0.5": change(synthetic_share=0.5),
        "no mirror": change(no_mirror),
        "min_confidence none": change(min_confidence=None),
        "min_confidence 0.1": change(min_confidence=0.1),
        "coco18 (estimator's own neck)": change(layout="coco18"),
        "scale 0.1 + noise 0.02": change({"scale_jitter": 0.1, "keypoint_noise": 0.02}),
    }


def _rows(table, mask):
    return table[mask].reset_index(drop=True)


def cross_validate(recipes, train, *, folds, seed, openpose):
    """Grouped-by-video CV of each recipe inside ``train``: per-fold and mean scores,
    and each fold model's estimator shift on the OpenPose sample (``openpose``:
    the arguments of :func:`openpose_shift` after the model)."""
    from sklearn.model_selection import StratifiedGroupKFold

    from skcross.models._builtin import fit_recipe, pose_scores

    splitter = StratifiedGroupKFold(n_splits=folds, shuffle=True, random_state=seed)
    y, videos = train["label_paper"].to_numpy(), train["video"].to_numpy()
    splits = list(splitter.split(np.zeros(len(y)), y, videos))
    results = {}
    for name, recipe in recipes.items():
        started = time.perf_counter()
        per_fold = []
        for fit_rows, _ in splits:
            fit_mask = np.zeros(len(y), dtype=bool)
            fit_mask[fit_rows] = True
            model = fit_recipe(recipe, _rows(train, fit_mask))
            scores = pose_scores(model, _rows(train, ~fit_mask))
            shift = openpose_shift(model, *openpose)
            scores["openpose_c_recall"] = shift["c_recall"]
            scores["agreement_0054"] = shift["paired_0054"].get("agreement", float("nan"))
            per_fold.append(scores)
        results[name] = {
            "recipe": recipe,
            "folds": per_fold,
            "mean": _mean_scores(per_fold),
            "seconds": time.perf_counter() - started,
        }
        mean = results[name]["mean"]
        print(
            f"  {name:32s} per pose {mean['per_pose_ba']:.3f}  smoothed {mean['smoothed_ba']:.3f}"
            f"  min recall {mean['min_recall']:.3f}  usable {mean['usable']:.3f}  OpenPose C "
            f"{mean['openpose_c_recall']:.3f}  0054 agreement {mean['agreement_0054']:.3f}  "
            f"-> {mean['selection_score']:.3f}  ({results[name]['seconds']:.0f} s)",
            flush=True,
        )
    return results


def _mean_scores(per_fold):
    def mean(values):
        values = [v for v in values if np.isfinite(v)]
        return float(np.mean(values)) if values else float("nan")

    recalls = {
        label: mean([fold["per_pose"]["recall"].get(label, np.nan) for fold in per_fold])
        for label in LABELS
    }
    out = {
        "per_pose_ba": mean([f["per_pose"]["balanced_accuracy"] for f in per_fold]),
        "smoothed_ba": mean([f["smoothed"]["balanced_accuracy"] for f in per_fold]),
        "per_pose_recall": recalls,
        "min_recall": min(recalls.values()),
        "usable": mean([f["usable"] for f in per_fold]),
        "openpose_c_recall": mean([f["openpose_c_recall"] for f in per_fold]),
        "agreement_0054": mean([f["agreement_0054"] for f in per_fold]),
    }
    out["selection_score"] = mean([out[key] for key in SELECTION])
    return out


#: The variants that change only the confidence threshold: reported, not picked
#: by score. Inside train they are within fold noise of each other (AlphaPose's
#: scores are high: 1 % of its stable keypoints score below 0.26), so the threshold
#: is set for what ``usable`` means (``confidence_evidence``): the recipe's.
THRESHOLD_VARIANTS = ("min_confidence none", "min_confidence 0.1")

#: What picks the recipe: the mean of these CV figures, two of unseen JAAD videos
#: (AlphaPose) and two of another estimator's poses (OpenPose), so that a recipe
#: that fits AlphaPose better but transfers worse does not win.
SELECTION = ("per_pose_ba", "smoothed_ba", "openpose_c_recall", "agreement_0054")


_JAAD = {}  # the OpenPose sample by (root, layout), read once


def openpose_shift(model, root, alphapose):
    """C recall on the whole JAAD + OpenPose sample, and the OpenPose / AlphaPose
    agreement of predicted states on the pedestrian-frames both estimators saw."""
    from skcross.datasets import load_jaad, read_openpose
    from skcross.models._builtin import keypoints_in_layout
    from skcross.models._files import layout_of

    layout = layout_of(model).name
    if (root, layout) not in _JAAD:
        _JAAD[root, layout] = load_jaad(
            root,
            read_openpose(root / "openpose"),
            layout=layout,
            min_keypoint_confidence=None,
            min_mean_confidence=None,
        ).reset_index(drop=True)
    jaad = _JAAD[root, layout]
    predicted, usable = _predict(model, keypoints_in_layout(jaad, layout, source=layout))
    c_rows = jaad["label"].to_numpy(dtype=object) == "C"
    # the same pedestrian-frames in the AlphaPose set (video 0054)
    keys = ["video", "frame", "ped_id"]
    pairs = jaad[keys].reset_index().merge(alphapose, on=keys, how="inner")
    agreement = {"n_pairs": int(len(pairs))}
    if len(pairs):
        ap_predicted, ap_usable = _predict(model, keypoints_in_layout(pairs, layout))
        op_predicted = predicted[pairs["index"].to_numpy()]
        both = ap_usable & usable[pairs["index"].to_numpy()]
        agreement.update(
            videos=sorted(pairs["video"].unique().tolist()),
            n_both_usable=int(both.sum()),
            agreement=float(np.mean(op_predicted[both] == ap_predicted[both])),
            openpose_c_share=float(np.mean(op_predicted[both] == "C")),
            alphapose_c_share=float(np.mean(ap_predicted[both] == "C")),
            labels=_counts(pairs["label_paper"]),
        )
    return {
        "n_detections": int(len(jaad)),
        "n_usable": int(usable.sum()),
        "c_recall": float(np.mean(predicted[c_rows] == "C")) if c_rows.any() else float("nan"),
        "c_recall_of_usable": float(np.mean(predicted[c_rows & usable] == "C")),
        "paired_0054": agreement,
    }


def _counts(values):
    labels, counts = np.unique(np.asarray(values, dtype=str), return_counts=True)
    return dict(zip(labels.tolist(), counts.tolist(), strict=True))


def _predict(model, X):
    """Labels of the usable poses of ``X`` (None for the others) and the usable mask."""
    from skcross import usable_mask

    usable = usable_mask(model, X)
    predicted = np.full(len(X), None, dtype=object)
    if usable.any():
        predicted[usable] = model.predict(X.loc[usable])
    return predicted, usable


#: the keypoint scores whose meaning is measured (confidence_evidence)
THRESHOLDS = (0.1, 0.3, 0.5)


def confidence_evidence(recipe, train, *, seed=0):
    """What a low keypoint score means on AlphaPose poses, inside train.

    The recipe with no confidence threshold is fitted on two thirds of the train
    videos (the first fold of the CV's split); on the held-out third, the accuracy
    of its answers by how many of the 9 stable keypoints score below each of
    :data:`THRESHOLDS`, and the share of poses each threshold would make unusable
    with the accuracy on them: if a low score is a guess, the poses made of
    guesses are the ones the model gets wrong.
    """
    from sklearn.model_selection import StratifiedGroupKFold

    from skcross import STABLE_KEYPOINTS, usable_mask
    from skcross.models._builtin import fit_recipe, keypoints_in_layout

    splitter = StratifiedGroupKFold(n_splits=3, shuffle=True, random_state=seed)
    y, videos = train["label_paper"].to_numpy(dtype=object), train["video"].to_numpy()
    fit_rows, test_rows = next(splitter.split(np.zeros(len(y)), y, videos))
    recipe = dict(recipe, min_confidence=None)
    model = fit_recipe(recipe, train.iloc[fit_rows].reset_index(drop=True))
    test = train.iloc[test_rows].reset_index(drop=True)
    X = keypoints_in_layout(test, recipe["layout"]).reset_index(drop=True)
    predicted, usable = _predict(model, X)
    correct = (predicted == y[test_rows]) & usable
    # the halpe26 scores of the stable keypoints (the neck: AlphaPose's own)
    scores = test[[f"{kp}_c" for kp in STABLE_KEYPOINTS]].to_numpy(dtype=float)
    out = {"n_poses": int(len(test)), "accuracy": float(correct.mean()), "thresholds": {}}
    for t in THRESHOLDS:
        low = (scores < t).sum(axis=1)
        bins = {"0": low == 0, "1-2": (low >= 1) & (low <= 2), "3+": low >= 3}
        unusable = ~usable_mask(model.set_params(select__min_confidence=t), X)
        model.set_params(select__min_confidence=None)
        out["thresholds"][str(t)] = {
            "by_low_keypoints": {
                name: {"share": float(rows.mean()), "accuracy": _share(correct, rows)}
                for name, rows in bins.items()
            },
            "unusable_share": float(unusable.mean()),
            "accuracy_on_unusable": _share(correct, unusable),
            "accuracy_on_usable": _share(correct, ~unusable),
        }
        entry = out["thresholds"][str(t)]
        print(
            f"  score < {t}: poses with 0 / 1-2 / 3+ such stable keypoints "
            + " / ".join(
                f"{v['share']:.1%} (accuracy {v['accuracy']:.3f})"
                for v in entry["by_low_keypoints"].values()
            )
            + f"; unusable at {t}: {entry['unusable_share']:.1%}, accuracy on them "
            f"{entry['accuracy_on_unusable']:.3f} (on the rest {entry['accuracy_on_usable']:.3f})"
        )
    return out


def _share(correct, rows):
    return float(correct[rows].mean()) if rows.any() else float("nan")


def _without(params, key):
    return {k: v for k, v in params.items() if k != key}


def _plain(value):
    """``value`` as JSON gives it back (tuples as lists)."""
    return json.loads(json.dumps(value))


def side_by_side(recipe, train, *, quick):
    """The paper MLP, the robust pipeline and the SVM trained on the recipe's real
    poses (no synthetic ones; every class weighs alike), for the README's table."""
    from sklearn.calibration import CalibratedClassifierCV

    from skcross import make_model
    from skcross.models._builtin import training_set

    real = dict(recipe, synthetic_share=0.0)
    small = {"hidden_layer_sizes": (16, 16), "max_epochs": 2} if quick else {}
    contenders = {
        "paper MLP (real train, balanced)": ("mlp", {**small, "random_state": 0}, 1),
        "robust (real train, balanced)": ("robust", {**small, "random_state": 0}, 1),
        # an RBF SVC's fit grows with the square of the poses, and its probabilities
        # (Platt scaling, as skcross train gives them) take 3 more: every 4th pose
        "SVM on Fang features (real train, balanced)": ("svm", {}, 4),
    }
    fitted = {}
    for name, (model_name, params, step) in contenders.items():
        X, y, _, weights, _ = training_set(dict(real, frame_step=real["frame_step"] * step), train)
        model = make_model(
            model_name, real["layout"], min_confidence=real.get("min_confidence"), **params
        )
        if model_name == "svm":  # probabilities, for the filter
            svm = CalibratedClassifierCV(model.named_steps["svm"], ensemble=False, cv=3)
            model.set_params(svm=svm)
        started = time.perf_counter()
        model.fit(X, y, **{f"{model.steps[-1][0]}__sample_weight": weights})
        print(f"  fitted {name} on {len(y)} poses in {time.perf_counter() - started:.0f} s")
        fitted[name] = model
    return fitted


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--folds", type=int, default=None, help="CV folds (default 3)")
    parser.add_argument(
        "--only", nargs="*", default=None, help="run only these candidate recipes (names)"
    )
    parser.add_argument(
        "--cv-frame-step", type=int, default=4, help="every n-th frame trains in CV (default 4)"
    )
    parser.add_argument(
        "--table",
        action="store_true",
        help="also train the paper MLP, robust and SVM on the real train split (README table)",
    )
    parser.add_argument(
        "--cv-results",
        type=Path,
        default=None,
        help="take the CV from this earlier real.json instead of running it again",
    )
    parser.add_argument("--cv-epochs", type=int, default=30, help="epochs of a CV fit (default 30)")
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    print(f"eval_real: threads pinned ({threads})")
    warnings.simplefilter("ignore")  # InvalidPoseWarning on every fit: usable poses are counted
    from skcross import load_model
    from skcross.models._builtin import BUILTIN_RECIPE, fit_recipe, pose_scores, read_real_poses

    started = time.perf_counter()
    path = jaad_alphapose_path(quick=args.quick)
    table, _ = read_real_poses(path)
    train, val = (_rows(table, table["split"] == s) for s in ("train", "val"))
    base = copy.deepcopy(BUILTIN_RECIPE)
    if args.quick:
        base["params"] = {**base["params"], "hidden_layer_sizes": (16, 16), "max_epochs": 2}
    if args.quick:
        args.cv_epochs = 2
    recipes = variants(base)
    if args.quick and args.only is None:  # two candidates prove the selection works
        args.only = ["real only"]
    if args.only is not None:
        recipes = {name: r for name, r in recipes.items() if name in args.only or name == "chosen"}
    # CV fits are cheaper than the final one (fewer frames, fewer epochs), alike for all
    cv_recipes = {
        name: dict(
            recipe,
            frame_step=args.cv_frame_step,
            params={**recipe["params"], "max_epochs": args.cv_epochs},
        )
        for name, recipe in recipes.items()
    }
    folds = args.folds or (2 if args.quick else 3)
    print(f"\nCV grouped by video inside train ({len(train)} poses, {folds} folds):")
    root = jaad_sample_root(quick=args.quick)
    if args.cv_results is None:
        cv = cross_validate(cv_recipes, train, folds=folds, seed=0, openpose=(root, table))
    else:  # a previous run's CV, its recipes as they were
        cv = json.loads(args.cv_results.read_text())["cv"]
        recipes = {name: entry["recipe"] for name, entry in cv.items()}
        print(f"  (read from {args.cv_results})")
        for name, entry in cv.items():
            print(f"  {name:32s} -> {entry['mean']['selection_score']:.3f}")
    # the confidence threshold is not picked by score (see THRESHOLD_VARIANTS)
    learning = [name for name in cv if name not in THRESHOLD_VARIANTS]
    best = max(learning, key=lambda name: cv[name]["mean"]["selection_score"])
    print(f"\nbest by the mean of {', '.join(SELECTION)}: {best!r}")

    print("\nWhat a low AlphaPose keypoint score means (inside train, one grouped split):")
    confidence = confidence_evidence(recipes[best], train)

    print("\nOnce on the val videos:")
    shipped, meta = load_model(kind="pipeline", return_metadata=True)
    picked = dict(recipes[best], frame_step=base["frame_step"], params=base["params"])
    picked["params"] = {**picked["params"], **_without(recipes[best]["params"], "max_epochs")}
    if not args.quick and meta.get("recipe") == _plain(picked):
        final = shipped  # the built-in model is this recipe fitted on train: no second fit
        print("  the shipped built-in model is the picked recipe fitted on the train split")
    else:
        final = fit_recipe(picked, train)
    models = {f"recipe {best!r}": final, "built-in model (shipped)": shipped}
    if args.table or args.quick:  # --quick proves it works
        models.update(side_by_side(recipes[best], train, quick=args.quick))
    report = {}
    for name, model in models.items():
        scores = pose_scores(model, val)
        shift = openpose_shift(model, root, table)
        report[name] = {"val": scores, "openpose": shift}
        pp, sm = scores["per_pose"], scores["smoothed"]
        print(
            f"  {name:32s} per pose {pp['balanced_accuracy']:.3f} "
            f"{ {k: round(v, 3) for k, v in pp['recall'].items()} }  smoothed "
            f"{sm['balanced_accuracy']:.3f} { {k: round(v, 3) for k, v in sm['recall'].items()} }"
        )
        print(
            f"  {'':32s} OpenPose sample C recall {shift['c_recall']:.3f}; 0054 pairs "
            f"{shift['paired_0054'].get('n_both_usable', 0)}, agreement "
            f"{shift['paired_0054'].get('agreement', float('nan')):.3f}"
        )
    chosen = report[f"recipe {best!r}"]
    pp, sm = chosen["val"]["per_pose"], chosen["val"]["smoothed"]
    agreement = chosen["openpose"]["paired_0054"].get("agreement", float("nan"))
    targets = [
        target("val balanced accuracy per pose >= 0.78", pp["balanced_accuracy"], "", pp[
            "balanced_accuracy"] >= 0.78),
        target("val balanced accuracy smoothed >= 0.88", sm["balanced_accuracy"], "", sm[
            "balanced_accuracy"] >= 0.88),
        target("val every class recall per pose >= 0.70", min(pp["recall"].values()), "",
               min(pp["recall"].values()) >= 0.70),
        target("OpenPose / AlphaPose agreement on 0054 >= 85 %", 100 * agreement, "%",
               agreement >= 0.85),
        target("OpenPose sample C recall >= 0.80", chosen["openpose"]["c_recall"], "",
               chosen["openpose"]["c_recall"] >= 0.80),
    ]  # fmt: skip
    print_targets(targets)
    payload = {
        "quick": args.quick,
        "environment": environment(threads),
        "config": {
            "data": str(path.relative_to(REPO_ROOT.parent)),
            "openpose_sample": str(root.relative_to(REPO_ROOT.parent)),
            "folds": folds,
            "cv": "StratifiedGroupKFold by video inside the train split, shuffle, seed 0",
            "picked": best,
            "selection": f"highest mean of {', '.join(SELECTION)} over the folds, among "
            f"the variants other than {list(THRESHOLD_VARIANTS)} (the threshold is not picked "
            "by score)",
            "cv_fit": f"frame_step {args.cv_frame_step}, max_epochs {args.cv_epochs}",
            "cv_results_from": None if args.cv_results is None else str(args.cv_results),
        },
        "cv": cv,
        "confidence": confidence,
        "val": report,
        "targets": targets,
        "seconds": time.perf_counter() - started,
    }
    write_json(args.json or DEFAULT_JSON, payload)
    return 0


if __name__ == "__main__":
    sys.exit(main())
