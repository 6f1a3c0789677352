"""The track model against the per-pose model and CrossingStateFilter on real JAAD tracks.

Real AlphaPose poses of the JAAD pedestrians (``jaad-alphapose``, labels
``label_paper``) get the built-in per-pose model's probabilities
(``jaad_track_table``: out-of-fold when that model was fitted on real data).
Three contenders label every frame:

- per-pose: the argmax of the per-pose probabilities;
- hmm: ``CrossingStateFilter`` over them, its ``switch_probability``
  chosen by grouped CV by video on the train split;
- track: ``TrackStateClassifier``, its parameters chosen by grouped CV by
  video on the train split (``build_track_model.GRID``), fitted on all
  train tracks.

Figures: per-frame balanced accuracy and per-class recall on the val videos
(reported once, never tuned on) and, on the train videos, out of fold; the
Time-To-Event test (``tte_report``) on the real transitions of val and of
the train videos out of fold (a frame without state is a wrong answer); label
switches on constant stretches per 100 frames (``eval_filter.label_switches``);
the online ``update`` against the batch ``predict_proba`` (max difference)
and its time per frame against ``CrossingStateFilter.update``'s (medians,
interleaved). Goals: median RF <= 8 frames, < 1 switch per 100 frames, val
balanced accuracy >= 0.90 with every recall >= 0.80, online <= 50 us/frame.

    python benchmarks/eval_track_model.py           # ~15 min (25 on a loaded machine)
    python benchmarks/eval_track_model.py --designs # + boosted trees, an MLP (~+3 min)
    python benchmarks/eval_track_model.py --quick   # tests/data: seconds
"""

import sys
import time

import numpy as np
import pandas as pd
from _bench import (
    REPO_ROOT,
    base_parser,
    environment,
    jaad_alphapose_path,
    pin_threads,
    print_targets,
    target,
    write_json,
)
from eval_filter import label_switches

HMM_GRID = (0.001, 0.01, 0.05, 0.2)
CLASSES = np.array(["C", "NC", "LONG"])
GOALS = {"rf_median": 8, "switches_per_100": 1.0, "balanced_accuracy": 0.90, "recall": 0.80,
         "online_us": 50.0}  # fmt: skip


def hmm_labels(table, s):
    from skcross.tracking import CrossingStateFilter

    proba = table[[f"p_{c}" for c in CLASSES]].to_numpy()
    filtered = CrossingStateFilter(switch_probability=s).filter(
        proba, tracks=table["track"], frames=table["frame"]
    )
    return _labels(filtered, CLASSES)


def _labels(proba, classes):
    out = np.full(len(proba), None, dtype=object)
    known = np.isfinite(proba).all(axis=1)
    out[known] = np.asarray(classes)[proba[known].argmax(axis=1)]
    return out


def tte_figures(table, predicted):
    """TTE summary and switches of one contender's labels on labelled rows."""
    from skcross.metrics import tte_report

    labelled = table["label"].notna().to_numpy()
    frames = table.loc[labelled, ["track", "frame", "label"]].reset_index(drop=True)
    pred = np.array(["none" if p is None else p for p in predicted[labelled]], dtype=object)
    report = tte_report(None, frames, predictions=pred, by="track")
    s = report.summary()
    switches, constant = label_switches(frames, pred, by="track")
    kinds = report.by_transition()
    return {
        "n_transitions": s["n_transitions"],
        "n_sequences": s["n_sequences"],
        "n_within": s["n_within"],
        "n_late": s["n_late"],
        "n_no_response": s["n_no_response"],
        "rf_median": s["rf_median"],
        "rf_mean": s["rf_mean"],
        "crt_median_s": s["crt_median"],
        "switches": switches,
        "constant_frames": constant,
        "switches_per_100": 100 * switches / max(constant, 1),
        "by_transition": {
            f"{a}->{b}": {
                "n_sequences": int(r.n_sequences),
                "n_within": int(r.n_within),
                "rf_median": None if pd.isna(r.rf_median) else float(r.rf_median),
            }
            for (a, b), r in kinds.iterrows()
        },  # fmt: skip
    }


def oof_track_labels(train, params, folds):
    from sklearn.model_selection import GroupKFold

    from skcross.tracking import TrackStateClassifier

    out = np.full(len(train), None, dtype=object)
    for a, b in GroupKFold(folds).split(train, groups=train["video"]):
        model = TrackStateClassifier(**params).fit(train.iloc[a], train["label"].iloc[a])
        out[b] = model.predict(train.iloc[b])
    return out


def online_check(model, table, n_tracks):
    """Max |online - batch| over the first tracks, and both models' update times (s):
    wall clock and CPU time of this process (the cost on one core, whatever the load)."""
    from skcross.tracking import CrossingStateFilter

    tracks = table["track"].drop_duplicates().to_numpy()[:n_tracks]
    rows = table[table["track"].isin(tracks)].sort_values(["track", "frame"])
    batch = model.predict_proba(rows)
    p = rows[[f"p_{c}" for c in CLASSES]].to_numpy()
    box = rows[["xtl", "ytl", "xbr", "ybr"]].to_numpy()
    ids, frames = rows["track"].to_numpy(), rows["frame"].to_numpy()
    hmm = CrossingStateFilter()
    times = {"track": [], "hmm": []}
    cpu = {"track": [], "hmm": []}
    online = None
    for repeat in range(3):
        for name in ("track", "hmm") if repeat % 2 == 0 else ("hmm", "track"):
            model.reset()
            hmm.reset()
            out = np.empty_like(batch)
            started, cpu_started = time.perf_counter(), time.process_time()
            if name == "track":
                for i in range(len(rows)):
                    out[i] = model.update(ids[i], p[i], frame=frames[i], box=box[i])
                online = out
            else:
                for i in range(len(rows)):
                    hmm.update(ids[i], p[i])
            times[name].append((time.perf_counter() - started) / len(rows))
            cpu[name].append((time.process_time() - cpu_started) / len(rows))
    diff = np.abs(np.nan_to_num(online, nan=-1) - np.nan_to_num(batch, nan=-1)).max()
    medians = {k: float(np.median(v)) for k, v in times.items()}
    medians.update({f"{k}_cpu": float(np.median(v)) for k, v in cpu.items()})
    return float(diff), medians, len(rows)


def other_designs(train, params, folds):
    """Grouped-CV balanced accuracy of other learners on the track model's features."""
    from sklearn.ensemble import HistGradientBoostingClassifier
    from sklearn.model_selection import GroupKFold
    from sklearn.neural_network import MLPClassifier
    from sklearn.pipeline import make_pipeline
    from sklearn.preprocessing import StandardScaler
    from sklearn.utils.class_weight import compute_sample_weight

    from skcross.tracking import TrackStateClassifier
    from skcross.tracking.build_track_model import frame_scores

    model = TrackStateClassifier(**params)
    features, _ = model._features(*model._read(train, reset=True))
    labels = train["label"].to_numpy(dtype=object)
    known = ~pd.isna(labels)
    F, y, groups = features[known], labels[known].astype(str), train["video"].to_numpy()[known]
    learners = {
        "hist_gradient_boosting": lambda: HistGradientBoostingClassifier(
            class_weight="balanced", max_iter=200, learning_rate=0.05, max_leaf_nodes=15
        ),
        "mlp_16": lambda: make_pipeline(
            StandardScaler(), MLPClassifier((16,), alpha=1e-2, max_iter=300, random_state=0)
        ),
    }
    scores = {}
    for name, make in learners.items():
        predicted = np.empty(len(y), dtype=object)
        for a, b in GroupKFold(folds).split(F, groups=groups):
            learner = make()
            weights = compute_sample_weight("balanced", y[a])
            if name == "mlp_16":
                learner.fit(F[a], y[a], mlpclassifier__sample_weight=weights)
            else:
                learner.fit(F[a], y[a])
            predicted[b] = learner.predict(F[b])
        scores[name] = frame_scores(y.astype(object), predicted)
        print(f"  {name} on the same features: grouped-CV balanced accuracy "
              f"{scores[name]['balanced_accuracy']:.3f}")  # fmt: skip
    return scores


def main(argv=None):
    from skcross.tracking import TrackStateClassifier
    from skcross.tracking.build_track_model import (
        GRID,
        frame_scores,
        jaad_track_table,
        select_params,
    )

    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument(
        "--designs",
        action="store_true",
        help="also score boosted trees and a small MLP on the same features (grouped CV)",
    )
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    print(threads)
    started = time.perf_counter()
    path = jaad_alphapose_path(quick=args.quick)
    folds = 2 if args.quick else 5
    grid = {k: v[:1] for k, v in GRID.items()} if args.quick else GRID
    table = jaad_track_table(pd.read_parquet(path), folds=folds)
    train = table[table["split"] == "train"].reset_index(drop=True)
    val = table[table["split"] == "val"].reset_index(drop=True)
    print(f"{path}: {len(train)} train rows, {len(val)} val rows; per-pose probabilities: "
          f"{table.attrs['per_pose']}")  # fmt: skip

    # the choices, by grouped CV by video inside the train split
    switch_grid = [None, 0.02] if args.quick else None
    margin_grid = [0.0, 0.2] if args.quick else None
    best, results = select_params(
        train, grid=grid, switch_grid=switch_grid, margin_grid=margin_grid, folds=folds
    )
    hmm_cv = {s: frame_scores(train["label"].to_numpy(), hmm_labels(train, s)) for s in HMM_GRID}
    best_s = max(hmm_cv, key=lambda s: hmm_cv[s]["balanced_accuracy"])
    print(f"track model by CV: {best}; hmm switch_probability by CV: {best_s}")
    model = TrackStateClassifier(**best).fit(train, train["label"])
    designs = other_designs(train, best, folds) if args.designs else None

    contenders = {
        "per_pose": lambda t: _labels(t[[f"p_{c}" for c in CLASSES]].to_numpy(), CLASSES),
        "hmm": lambda t: hmm_labels(t, best_s),
        "track": model.predict,
    }
    figures = {}
    for name, label_of in contenders.items():
        on_val = label_of(val)
        on_train = oof_track_labels(train, best, folds) if name == "track" else label_of(train)
        figures[name] = {
            "val": frame_scores(val["label"].to_numpy(), on_val),
            "train_oof": frame_scores(train["label"].to_numpy(), on_train),
            "tte_val": tte_figures(val, on_val),
            "tte_train_oof": tte_figures(train, on_train),
        }
    diff, times, n_online = online_check(model, val, 3 if args.quick else 20)

    print(
        f"\n{'contender':10s} {'val bal.acc':>11s} {'recall C/NC/LONG':>18s} {'train-oof':>9s} "
        f"{'RF med val':>10s} {'RF med train':>12s} {'CE/seq train':>12s} {'sw/100':>7s}"
    )
    for name, f in figures.items():
        r = f["val"]["recall"]
        tt, tv = f["tte_train_oof"], f["tte_val"]
        print(
            f"{name:10s} {f['val']['balanced_accuracy']:11.3f} "
            f"{r['C']:6.2f}/{r['NC']:4.2f}/{r['LONG']:4.2f}    "
            f"{f['train_oof']['balanced_accuracy']:9.3f} {tv['rf_median']:10g} "
            f"{tt['rf_median']:12g} {tt['n_within']:5d}/{tt['n_sequences']:<6d} "
            f"{tt['switches_per_100']:7.2f}"
        )
    print(f"\nonline update: {1e6 * times['track_cpu']:.1f} us CPU per frame "
          f"({1e6 * times['track']:.1f} us wall clock at this load; CrossingStateFilter.update "
          f"{1e6 * times['hmm_cpu']:.1f} us CPU), max |online - batch| = {diff:.2e} over "
          f"{n_online} frames; goal <= {GOALS['online_us']:g} us")  # fmt: skip
    track, val_recall = figures["track"], figures["track"]["val"]["recall"]
    tte = track["tte_train_oof"]
    targets = [
        target("track model: median RF over CE within 15 frames (train videos, out of fold)",
               tte["rf_median"], "frames", tte["rf_median"] <= GOALS["rf_median"]),
        target("track model: label switches on constant stretches (train, out of fold)",
               tte["switches_per_100"], "per 100 frames",
               tte["switches_per_100"] < GOALS["switches_per_100"]),
        target("track model: val per-frame balanced accuracy",
               track["val"]["balanced_accuracy"], "",
               track["val"]["balanced_accuracy"] >= GOALS["balanced_accuracy"]),
        target("track model: val lowest class recall", min(val_recall.values()), "",
               min(val_recall.values()) >= GOALS["recall"]),
        target("online update per frame per track (CPU time on one core)",
               1e6 * times["track_cpu"], "us", 1e6 * times["track_cpu"] <= GOALS["online_us"]),
        target("online = batch: max |difference|", diff, "", diff < 1e-9),
    ]  # fmt: skip
    print_targets(targets)
    payload = {
        "quick": args.quick,
        "data": str(
            path.relative_to(REPO_ROOT.parent) if path.is_relative_to(REPO_ROOT.parent) else path
        ),
        "per_pose": table.attrs["per_pose"],
        "n_train_rows": len(train),
        "n_val_rows": len(val),
        "track_params": {k: (list(v) if isinstance(v, tuple) else v) for k, v in best.items()},
        "track_cv": [
            {
                **r,
                "params": {
                    k: (list(v) if isinstance(v, tuple) else v) for k, v in r["params"].items()
                },
            }
            for r in results
        ],  # fmt: skip
        "hmm_switch_probability": best_s,
        "other_designs": designs,
        "hmm_cv": {str(s): v for s, v in hmm_cv.items()},
        "contenders": figures,
        "online": {
            "max_abs_diff": diff,
            "us_per_frame": 1e6 * times["track_cpu"],
            "wall_us_per_frame": 1e6 * times["track"],
            "hmm_us_per_frame": 1e6 * times["hmm_cpu"],
            "hmm_wall_us_per_frame": 1e6 * times["hmm"],
            "n_frames": n_online,
        },  # fmt: skip
        "goals": GOALS,
        "targets": targets,
        "environment": environment(threads),
        "seconds": time.perf_counter() - started,
    }
    if args.json:
        write_json(args.json, payload)
    return 0


if __name__ == "__main__":
    sys.exit(main())
