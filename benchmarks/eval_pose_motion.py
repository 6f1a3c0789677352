"""The recent poses' motion as track-model evidence, by grouped CV inside train (issue 19).

JAAD's ``label_paper`` is C = walking laterally, NC = standing, LONG = walking
longitudinally, and the per-pose model's errors are mostly a walker read as
standing (one pose in mid-stance looks like standing) or as walking along the
road. The legs' motion over a few frames tells walking from standing, and no
model here reads the poses over time, so this script adds causal pose-motion
features to ``TrackStateClassifier``'s own features and scores them by
``eval_track_variants.py``'s protocol: the same 5 folds by video of the JAAD
train tracks (val is not read), the same out-of-fold per-pose probabilities
(``--cache``), the same logistic, prior mix and hysteresis (``stack_oof``), and
paired differences with a 90 % video bootstrap against the track model and the
HMM.

The features, per track, at each frame from that frame and earlier ones only:
the knees and ankles (and, in one variant, the wrists) relative to the hip
centre, scaled by the box height (or 3 times the neck-hip distance), their
displacement since the track's previous pose with all of them divided by the
frame gap (none across a gap longer than the track model's ``max_box_gap``, so a
gap is not read as motion), and EWMAs of its magnitude (or of each axis's) over
the track model's half-lives with its gap-aware recurrence (a frame without a
displacement pulls toward 0 at the evidence half-life), the recurrences an
online ``update`` would run. The ``spread`` variant is the keypoints' positional
standard deviation over each horizon instead.

The track model's largest error is C (walking laterally) read as LONG (walking along the
road), so the ``orient`` variants add the walker's orientation: the shoulders' and hips'
widths over the torso height and the shoulders' signed left-right order, as gap-aware
weighted means (:func:`orientation_features`); ``scale_abs`` the box's scale change in
magnitude; the ``weights`` variants fit with per-pedestrian class-balanced weights
(:func:`pedestrian_weights`). Each result counts C read as LONG and as NC (``confusions``),
and ``widths_by_track_state`` shows how wide the C rows read as LONG are.

    python benchmarks/eval_pose_motion.py --cache /tmp/oof.parquet   # ~2 min after the cache
    python benchmarks/eval_pose_motion.py --quick                     # tests/data: ~15 s
"""

import sys
import time
import warnings

import numpy as np
import pandas as pd
from _bench import base_parser, jaad_alphapose_path, pin_threads
from eval_track_variants import (
    TRACK_PARAMS,
    add_cache_option,
    fold_ids,
    hmm_oof,
    load_table,
    paired_report,
    scores,
    stack_oof,
    write_results,
)

LAYOUT = "halpe26"
HIP = ("l_hip", "r_hip")
LEGS = ("l_knee", "r_knee", "l_ankle", "r_ankle")
WRISTS = ("l_wrist", "r_wrist")
SHOULDERS = ("l_shoulder", "r_shoulder")
#: the variants, all fixed before the run (a first exploration of ~15 of them, on these
#: folds, picked this list: the best of it is selection-inflated, see the README)
VARIANTS = {
    "motion_legs": {"keypoints": LEGS},
    "motion_ankles": {"keypoints": ("l_ankle", "r_ankle")},
    "motion_legs_xy": {"keypoints": LEGS, "axes": True},
    "motion_legs_wrists_xy": {"keypoints": (*LEGS, *WRISTS), "axes": True},
    "motion_legs_xy_torso": {"keypoints": LEGS, "axes": True, "scale": "torso"},
    "spread_legs": {"keypoints": LEGS, "kind": "spread"},
    # the walker's orientation (fixed before the run, none explored on these folds first):
    # shoulder and hip widths over the torso height, the shoulders' signed left-right order
    "orient_widths": {"kind": "orient", "parts": ("widths",)},
    "orient_order": {"kind": "orient", "parts": ("order",)},
    "orient_all": {"kind": "orient", "parts": ("widths", "order")},
    # the box's scale change magnitude: approaching and receding are both LONG, and the
    # track model's signed mean_vs cancels them in a linear logistic
    "scale_abs": {"kind": "scale_abs"},
    "orient_all_scale_abs": {"kind": "orient", "parts": ("widths", "order", "scale_abs")},
    # the track model's own features with per-pedestrian weights: each track's rows of a
    # class weigh 1 / n (or 1 / sqrt n), then each class sums to the same total
    "track_ped_weights": {"kind": "none", "weights": "track"},
    "track_ped_sqrt_weights": {"kind": "none", "weights": "sqrt"},
    "orient_all_ped_sqrt_weights": {
        "kind": "orient",
        "parts": ("widths", "order"),
        "weights": "sqrt",
    },
}
# a horizon's spread needs this much pose weight (fractions of a pose) to be read
_SPREAD_WEIGHT = 1e-3


def attach_keypoints(train, quick):
    """``train``'s rows' keypoints (layout ``halpe26``), joined from the pose table by
    video, pedestrian and frame (one pose each: an unmatched or doubled row is an error)."""
    from skcross.pose._layouts import layout_columns

    columns = layout_columns(LAYOUT)
    names = (*HIP, *LEGS, *WRISTS, *SHOULDERS, "neck")
    wanted = [c for kp in names for c in columns.channels[kp]]
    key = ["video", "ped_id", "frame"]
    poses = pd.read_parquet(jaad_alphapose_path(quick=quick))
    present = [c for c in wanted if c in poses.columns]
    joined = train.merge(
        poses[key + present], on=key, how="left", validate="one_to_one", indicator=True
    )
    unmatched = int((joined["_merge"] != "both").sum())
    if unmatched:
        raise ValueError(f"{unmatched} track rows have no pose of the same video/ped_id/frame.")
    return joined.drop(columns="_merge")


def _keypoints(table, names):
    from skcross.pose._input import keypoint_xy
    from skcross.pose._layouts import layout_columns

    return keypoint_xy(table, layout_columns(LAYOUT), list(names))


def motion_features(
    table, keypoints, *, params=TRACK_PARAMS, axes=False, scale="box", kind="speed"
):
    """Causal pose-motion EWMAs of the rows of ``table`` (sorted by track and frame),
    one column per half-life (per half-life and axis with ``axes``).

    ``kind="speed"``: the mean displacement per frame of ``keypoints`` relative to the
    hip centre, in box heights (``scale="torso"``: 3 neck-hip distances), since the
    track's previous row with all of them within the track model's ``max_box_gap``;
    ``kind="spread"``: their positional standard deviation over each horizon.
    """
    from skcross.tracking._track_model import _scan

    model, d, r, f, starts, start_row, idle = _track_rows(table, params)
    memory = model._memory()
    n = len(table)
    xy = _keypoints(table, (*HIP, *keypoints, "neck"))
    hip = xy[:, :2].mean(axis=1)
    if scale == "torso":
        size = 3 * np.linalg.norm(xy[:, -1] - hip, axis=1)
    else:
        size = (table["ybr"] - table["ytl"]).to_numpy(dtype=np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = (xy[:, 2:-1] - hip[:, None]) / size[:, None, None]
    ok = np.isfinite(rel).all(axis=(1, 2)) & (size > 0)
    if kind == "spread":
        values = np.where(ok[:, None], rel.reshape(n, -1), 0.0)
        q = values.shape[1]
        b = np.concatenate([values, values**2, ok[:, None].astype(float)], axis=1)
        c = idle[:, None] * np.where(ok[:, None], d[None, :], r)
        y = _scan(c, (1 - d)[None, :, None] * b[:, None, :], starts, memory)
        weight = y[:, :, -1:]
        with np.errstate(invalid="ignore", divide="ignore"):
            var = np.clip(y[:, :, q : 2 * q] / weight - (y[:, :, :q] / weight) ** 2, 0, None)
        return np.where(weight[:, :, 0] > _SPREAD_WEIGHT, np.sqrt(var.sum(axis=2)), 0.0)
    j, gap, seen = _previous(ok, f, start_row, model.max_box_gap)
    with np.errstate(invalid="ignore"):
        step = rel - rel[j]
        speed = np.abs(step).mean(axis=1) if axes else np.linalg.norm(step, axis=2).mean(axis=1)
        speed = speed.reshape(n, -1) / gap[:, None]
    speed = np.where(seen[:, None], speed, 0.0)
    c = idle[:, None] * np.where(seen[:, None], d[None, :], r)
    y = _scan(c, (1 - d)[None, :, None] * speed[:, None, :], starts, memory)
    return y.reshape(n, -1)


def _track_rows(table, params):
    """The track model, its recurrences and the rows' track starts and idle decays."""
    from skcross.tracking import TrackStateClassifier

    model = TrackStateClassifier(**params)
    d, r = model._recurrences()
    n = len(table)
    code = pd.factorize(table["track"])[0]
    f = table["frame"].to_numpy(dtype=np.float64)
    starts = np.r_[True, code[1:] != code[:-1]]
    start_row = np.maximum.accumulate(np.where(starts, np.arange(n), 0))
    idle = r ** np.maximum(np.r_[0.0, np.diff(f)] - 1, 0)  # frames between rows: evidence decay
    return model, d, r, f, starts, start_row, idle


def _previous(ok, f, start_row, max_gap):
    """Each row's previous usable row of its track (``j``), the frame gap to it and
    whether a step is read (this row usable, a previous one, the gap ``<= max_gap``)."""
    n = len(ok)
    last = np.maximum.accumulate(np.where(ok, np.arange(n), -1))
    prev = np.r_[-1, last[:-1]]
    prev = np.where(prev >= start_row, prev, -1)
    j = np.maximum(prev, 0)
    gap = np.where(prev >= 0, f - f[j], np.inf)
    return j, gap, ok & (prev >= 0) & (gap <= max_gap)


def orientation_features(table, parts, *, params=TRACK_PARAMS):
    """Causal gap-aware EWMAs of the walker's orientation, per half-life, of the rows of
    ``table`` (sorted by track and frame).

    ``"widths"``: the shoulders' and the hips' horizontal widths over the torso height
    (shoulder centre to hip centre): wide in a frontal or back view (LONG), narrow in a
    side view (C); weighted means over the poses with all four keypoints and a torso.
    ``"order"``: the shoulders' signed left-right offset over the torso height, the
    absolute value of its weighted mean and that over the mean of its magnitude (1: the
    same shoulder always on the left, as in a side view of a lateral walker or a steady
    frontal view; near 0: the order flips). ``"scale_abs"``: the EWMA of the box's
    log-height change per frame in magnitude (the track model's ``mean_vs`` is signed),
    with its gap rules (none across more than ``max_box_gap``).
    """
    from skcross.tracking._track_model import _scan

    model, d, r, f, starts, start_row, idle = _track_rows(table, params)
    memory = model._memory()
    n = len(table)
    out = []

    def weighted(values, ok):
        q = values.shape[1]
        b = np.concatenate([np.where(ok[:, None], values, 0.0), ok[:, None].astype(float)], 1)
        c = idle[:, None] * np.where(ok[:, None], d[None, :], r)
        y = _scan(c, (1 - d)[None, :, None] * b[:, None, :], starts, memory)
        weight = y[:, :, -1:]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(weight > _SPREAD_WEIGHT, y[:, :, :q] / weight, 0.0)
        return mean  # (n, half-lives, q)

    if "widths" in parts or "order" in parts:
        xy = _keypoints(table, (*SHOULDERS, *HIP))
        shoulder, hip = xy[:, :2].mean(axis=1), xy[:, 2:].mean(axis=1)
        torso = np.linalg.norm(shoulder - hip, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            offset = (xy[:, 0, 0] - xy[:, 1, 0]) / torso  # left minus right shoulder
            hips = np.abs(xy[:, 2, 0] - xy[:, 3, 0]) / torso
        ok = np.isfinite(offset) & np.isfinite(hips) & (torso > 0)
        if "widths" in parts:
            out.append(weighted(np.stack([np.abs(offset), hips], axis=1), ok).reshape(n, -1))
        if "order" in parts:
            m = weighted(np.stack([offset, np.abs(offset)], axis=1), ok)
            signed = np.abs(m[:, :, 0])
            with np.errstate(invalid="ignore", divide="ignore"):
                stable = np.where(m[:, :, 1] > 0, signed / m[:, :, 1], 0.0)
            out.append(np.concatenate([signed, stable], axis=1))
    if "scale_abs" in parts:
        box = table[["xtl", "ytl", "xbr", "ybr"]].to_numpy(dtype=np.float64)
        finite = np.isfinite(box).all(axis=1) & (box[:, 3] > box[:, 1])
        height = np.where(finite, box[:, 3] - box[:, 1], np.nan)
        j, gap, seen = _previous(finite, f, start_row, model.max_box_gap)
        with np.errstate(invalid="ignore", divide="ignore"):
            vs = np.where(seen, np.abs(np.log(height / height[j])) / gap, 0.0)
        c = idle[:, None] * np.where(seen[:, None], d[None, :], r)
        y = _scan(c, (1 - d)[None, :, None] * vs[:, None, None], starts, memory)
        out.append(y.reshape(n, -1))
    return np.concatenate(out, axis=1)


def variant_features(table, v, params=TRACK_PARAMS):
    """The extra columns of variant ``v`` (None: the track model's own features only)."""
    kind = v.get("kind", "speed")
    if kind == "none":
        return None
    if kind == "orient":
        return orientation_features(table, v["parts"], params=params)
    if kind == "scale_abs":
        return orientation_features(table, ("scale_abs",), params=params)
    opts = {k: val for k, val in v.items() if k not in ("keypoints", "weights")}
    return motion_features(table, v["keypoints"], params=params, **opts)


def column_names(v, half_lives):
    """Names of variant ``v``'s extra columns, in :func:`variant_features`' order."""
    kind = v.get("kind", "speed")
    if kind == "none":
        return []
    if kind in ("orient", "scale_abs"):
        parts = v.get("parts", ("scale_abs",))
        names = []
        if "widths" in parts:
            names += [f"{w}_width_hl{h}" for h in half_lives for w in ("shoulder", "hip")]
        if "order" in parts:
            names += [f"shoulder_order_hl{h}" for h in half_lives]
            names += [f"shoulder_order_stability_hl{h}" for h in half_lives]
        if "scale_abs" in parts:
            names += [f"mean_abs_vs_hl{h}" for h in half_lives]
        return names
    per = (["x", "y"] if v.get("axes") else [""]) if kind == "speed" else [""]
    return [f"hl{h}{a}" for h in half_lives for a in per]


def pedestrian_weights(train, mode):
    """Per-row weights: each track's rows of a class weigh 1 / n (``"track"``) or
    1 / sqrt(n) (``"sqrt"``), n that track's rows of that class, then each class's
    weights sum to the same total (class-balanced, as ``class_weight="balanced"``)."""
    labels = train["label"].astype(object)
    known = ~pd.isna(labels)
    key = train["track"].astype(str) + "|" + labels.astype(str)
    n = key.map(key[known].value_counts()).to_numpy(dtype=np.float64)
    w = 1 / n if mode == "track" else 1 / np.sqrt(n)
    w = np.where(known, w, 0.0)
    for c in pd.unique(labels[known]):
        rows = (labels == c).to_numpy()
        w[rows] *= known.sum() / (len(pd.unique(labels[known])) * w[rows].sum())
    return w


def confusions(train, predicted):
    """Frames of each true class read as each other class (None: no state)."""
    labels = train["label"].to_numpy(dtype=object)
    known = ~pd.isna(labels)
    out = {}
    for t in ("C", "NC", "LONG"):
        for p in ("C", "NC", "LONG"):
            if t != p:
                out[f"{t}->{p}"] = int(((labels == t) & (predicted == p) & known).sum())
    out["no_state"] = int((known & pd.isna(predicted)).sum())
    return out


def where_read(train, keyed, predicted, half_lives, horizon="16"):
    """Median shoulder and hip widths (weighted means at half-life ``horizon``) of the
    labelled rows by true class and the track model's state: do the C rows it reads as
    LONG look like C (narrow) or like LONG (wide)?"""
    widths = orientation_features(keyed, ("widths",))
    names = column_names({"kind": "orient", "parts": ("widths",)}, half_lives)
    labels = train["label"].to_numpy(dtype=object)
    out = {}
    for t, p in (("C", "C"), ("C", "LONG"), ("LONG", "LONG"), ("LONG", "C")):
        rows = (labels == t) & (predicted == p)
        out[f"{t}->{p}"] = {
            "rows": int(rows.sum()),
            **{
                w: float(np.median(widths[rows, names.index(f"{w}_width_hl{horizon}")]))
                for w in ("shoulder", "hip")
            },
        }
    return out


def self_checks():
    """Causality and gaps on a synthetic track: the features of a prefix equal the whole
    track's on those rows, and a keypoint jump (for ``scale_abs``: a box height jump)
    across a gap longer than ``max_box_gap`` changes nothing (max absolute differences,
    0 expected), while the same jump between consecutive frames is read
    (``*_jump_read_without_gap`` > 0)."""
    from skcross.pose._layouts import layout_columns
    from skcross.tracking import TrackStateClassifier

    rng = np.random.default_rng(0)
    gap = TrackStateClassifier(**TRACK_PARAMS).max_box_gap + 5
    frames = np.r_[np.arange(30), np.arange(30) + 30 + gap]
    n = len(frames)
    table = pd.DataFrame(
        {"track": "t", "frame": frames, "xtl": 0.0, "ytl": 0.0, "xbr": 40.0, "ybr": 100.0}
    )
    columns = layout_columns(LAYOUT)
    for kp in (*HIP, *LEGS, *WRISTS, *SHOULDERS):
        x, y, conf = columns.channels[kp]
        table[x], table[y], table[conf] = rng.normal(20, 3, n), rng.normal(60, 3, n), 0.9
    # the neck 30 px above the hip centre: a steady torso scale
    x, y, conf = columns.channels["neck"]
    table[x] = (table[columns.channels["l_hip"][0]] + table[columns.channels["r_hip"][0]]) / 2
    table[y] = (table[columns.channels["l_hip"][1]] + table[columns.channels["r_hip"][1]]) / 2 - 30
    table[conf] = 0.9
    jumped = table.copy()
    for kp in (*LEGS, *WRISTS):
        jumped.loc[30:, columns.channels[kp][0]] += 50.0  # after the gap
    steady = table.copy()  # the same jump inside the first stretch is read as motion
    for kp in (*LEGS, *WRISTS):
        steady.loc[10:, columns.channels[kp][0]] += 50.0
    # for the box's scale: it grows by half after the gap (or inside the first stretch)
    grown, grown_steady = table.copy(), table.copy()
    grown.loc[30:, "ybr"] = 150.0
    grown_steady.loc[10:, "ybr"] = 150.0
    out = {}
    for name, v in VARIANTS.items():
        kind = v.get("kind", "speed")
        if kind == "none":
            continue
        whole = variant_features(table, v)
        prefix = variant_features(table.iloc[:20], v)
        out[f"{name}_prefix_max_abs_diff"] = float(np.abs(whole[:20] - prefix).max())
        if kind in ("speed", "scale_abs"):
            after, inside = (jumped, steady) if kind == "speed" else (grown, grown_steady)
            moved = variant_features(after, v)
            out[f"{name}_gap_jump_max_abs_diff"] = float(np.abs(whole - moved).max())
            read = variant_features(inside, v)
            out[f"{name}_jump_read_without_gap"] = float(np.abs(whole - read).max())
    return out


def separation(train, extra, names, other="NC"):
    """AUC of C against ``other`` (labelled rows) of each column of ``extra``."""
    from sklearn.metrics import roc_auc_score

    labels = train["label"].to_numpy(dtype=object)
    rows = np.isin(labels, ["C", other])
    y = labels[rows] == "C"
    if y.all() or not y.any():
        return {}
    return {n: float(roc_auc_score(y, extra[rows, i])) for i, n in enumerate(names)}


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    add_cache_option(parser)
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    warnings.filterwarnings("ignore", message="y_pred contains classes not in y_true")
    started = time.perf_counter()
    train = load_table(args.cache, args.quick)
    keyed = attach_keypoints(train, args.quick)
    folds = 2 if args.quick else 5
    fold = fold_ids(train, folds)
    print(f"{len(train)} train rows, {train['track'].nunique()} tracks, {folds} folds by video")
    predictions, results, auc, auc_long = {}, {}, {}, {}
    half_lives = [f"{h:g}" for h in TRACK_PARAMS["half_lives"]]

    def run(name, make):
        t = time.perf_counter()
        predictions[name] = make()
        results[name] = {
            **scores(train, predictions[name], fold),
            "confusions": confusions(train, predictions[name]),
            "seconds": time.perf_counter() - t,
        }
        r = results[name]
        print(
            f"{name:28s} bal.acc {r['balanced_accuracy']:.3f} (folds sd {r['fold_std']:.3f}) "
            f"recall {'/'.join(f'{v:.2f}' for v in r['recall'].values())} "
            f"C->LONG {r['confusions']['C->LONG']} C->NC {r['confusions']['C->NC']} "
            f"sw/100 {r['switches_per_100']:.2f} RF med {r['rf_median']:g}",
            flush=True,
        )

    run("hmm", lambda: hmm_oof(train, fold))
    run("track", lambda: stack_oof(train, fold, TRACK_PARAMS, None))
    for name, v in VARIANTS.items():
        extra = variant_features(keyed, v)
        weight = pedestrian_weights(train, v["weights"]) if "weights" in v else None
        if extra is not None:
            names = column_names(v, half_lives)
            auc[name] = separation(train, extra, names)
            auc_long[name] = separation(train, extra, names, other="LONG")
        run(name, lambda e=extra, w=weight: stack_oof(train, fold, TRACK_PARAMS, e, w))
    # the track model's own box features, for scale
    from eval_track_variants import _track_features

    model, features, _ = _track_features(train, TRACK_PARAMS)
    own = [i for i, n in enumerate(model._feature_names()) if "aspect" in n or "log_p_C" in n]
    auc["track_features"] = separation(
        train, features[:, own], [model._feature_names()[i] for i in own]
    )
    own = [
        i
        for i, n in enumerate(model._feature_names())
        if "aspect" in n or "_vs_" in n or "log_p_" in n
    ]
    auc_long["track_features"] = separation(
        train, features[:, own], [model._feature_names()[i] for i in own], other="LONG"
    )
    where = where_read(train, keyed, predictions["track"], half_lives)
    print("median widths at half-life 16 by true -> track model's state:", where)
    paired = paired_report(train, fold, predictions, width=24)
    checks = self_checks()
    zero = max(v for k, v in checks.items() if k.endswith("max_abs_diff"))
    read = min(v for k, v in checks.items() if k.endswith("without_gap"))
    print(
        f"self-checks: causal prefix and jump across a gap change nothing (max {zero:.2g}); "
        f"the same jump without a gap is read as motion (min {read:.2g})"
    )
    variants = {k: {a: list(b) if isinstance(b, tuple) else b for a, b in v.items()}
                for k, v in VARIANTS.items()}  # fmt: skip
    write_results(args, train, folds, threads, started, variants=variants, paired=paired,
                  results=results, auc_c_vs_nc=auc, auc_c_vs_long=auc_long,
                  widths_by_track_state=where, self_checks=checks)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
