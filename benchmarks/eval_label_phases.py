"""Where the paper's labels disagree with the frames' crossing field, and what that caps.

``label_paper`` (the paper's mapping, the score of issues 18 and 19) labels a
frame from its ``action`` and the pedestrian's ``motion_direction``, and JAAD
gives ``motion_direction`` once per pedestrian. So a pedestrian annotated LAT
is C on every walking frame, also while walking along the curb before (or
after) the crossing, and a LONG pedestrian stays LONG while crossing. Each
labelled frame gets a *phase* from its own ``cross`` field: ``crossing``, or
a not-crossing frame ``before`` / ``during`` (a gap) / ``after`` the track's
crossing frames, or on a track that ``never`` crosses.

Figures, per label and phase: the share of the frames and the recall of

- ``per_pose``: the argmax of the per-pose probabilities;
- ``hmm``: ``CrossingStateFilter`` (switch probability chosen on each fold's
  fit videos, as ``eval_track_variants.py`` does);
- ``track``: ``TrackStateClassifier`` with ``eval_track_variants.py``'s
  parameters,

on the train videos out of fold (``GroupKFold(5)`` by video, the same
out-of-fold per-pose probabilities: ``jaad_track_table``, cached with
``--cache``) and, reported once, on the val videos (the built-in per-pose
model, the HMM's default and the shipped track model). Two ceilings per
contender: its balanced accuracy if every crossing-phase C frame were right
(the rest as predicted), and if every frame whose phase disagrees with its
label (C not crossing, LONG crossing) were right. They say how far a better
reading of crossing poses alone can go.

    python benchmarks/eval_label_phases.py --cache /tmp/oof.parquet   # ~15 min, seconds when cached
    python benchmarks/eval_label_phases.py --quick                     # tests/data: seconds
"""

import sys
import time

import numpy as np
import pandas as pd
from _bench import REPO_ROOT, base_parser, environment, jaad_alphapose_path, pin_threads, write_json
from eval_track_model import CLASSES
from eval_track_variants import (
    TRACK_PARAMS,
    add_cache_option,
    balanced,
    fold_ids,
    hmm_oof,
    per_pose_labels,
    track_oof,
)

DEFAULT_JSON = REPO_ROOT / "benchmarks" / "results" / "label_phases.json"
PHASES = ("crossing", "before", "during", "after", "never")


def load_tables(cache, quick):
    """Train rows (sorted by track and frame) and val rows of ``jaad_track_table``,
    each with the frame's ``cross`` field and its phase."""
    from pathlib import Path

    from skcross.tracking.build_track_model import jaad_track_table

    poses = pd.read_parquet(jaad_alphapose_path(quick=quick))
    if cache is not None and Path(cache).is_file():
        table = pd.read_parquet(cache)
    else:
        per_pose = "builtin" if quick else "auto"  # --quick: no per-pose refits
        table = jaad_track_table(poses, folds=5, per_pose=per_pose)
        table.attrs = {}
        if cache is not None:
            table.to_parquet(cache)
    keys = ["video", "ped_id", "frame"]
    if len(table) != len(poses) or not table[keys].equals(poses[keys]):
        sys.exit(f"{cache}: not the per-pose table of {jaad_alphapose_path(quick=quick)}")
    table["cross"] = poses["cross"].to_numpy()
    table["phase"] = phases(table)
    train = table[table["split"] == "train"].sort_values(["track", "frame"], kind="stable")
    val = table[table["split"] == "val"].sort_values(["track", "frame"], kind="stable")
    return train.reset_index(drop=True), val.reset_index(drop=True)


def phases(table):
    """Each frame's phase: ``crossing``, or where a not-crossing frame lies
    against its track's first and last crossing frames."""
    crossing = table["cross"].to_numpy() == "crossing"
    span = table[crossing].groupby("track")["frame"].agg(["min", "max"])
    first = table["track"].map(span["min"]).to_numpy(dtype=float)
    last = table["track"].map(span["max"]).to_numpy(dtype=float)
    frame = table["frame"].to_numpy(dtype=float)
    where = np.select(
        [np.isnan(first), frame < first, frame > last], ["never", "before", "after"], "during"
    )
    return np.where(crossing, "crossing", where)


def disagrees(table):
    """Frames whose label the pedestrian-level direction decides against the
    frame's own crossing field: C while not crossing, LONG while crossing."""
    label, crossing = table["label"].to_numpy(dtype=object), table["cross"] == "crossing"
    return ((label == "C") & ~crossing) | ((label == "LONG") & crossing)


def phase_figures(table, predicted):
    """Per label and phase: frames, share of the label's frames, recall; and the ceilings."""
    labels = table["label"].to_numpy(dtype=object)
    known = ~pd.isna(labels)
    rows = []
    for label in CLASSES:
        of_label = known & (labels == label)
        for phase in PHASES:
            at = of_label & (table["phase"].to_numpy() == phase)
            if at.any():
                rows.append({
                    "label": label,
                    "phase": phase,
                    "frames": int(at.sum()),
                    "share": float(at.sum() / of_label.sum()),
                    "recall": float(np.mean(predicted[at] == label)),
                })  # fmt: skip
    ceilings = {}
    for name, right in {
        "crossing C right": (labels == "C") & (table["cross"] == "crossing").to_numpy(),
        "disagreeing frames right": disagrees(table),
    }.items():
        fixed = predicted.copy()
        fixed[right] = labels[right]
        ceilings[name] = balanced(labels, fixed)
    return {"balanced_accuracy": balanced(labels, predicted), "phases": rows, "ceilings": ceilings}


def val_contenders(val):
    """The shipped models on the val rows: per-pose, the HMM's default, the track model."""
    from _bench import labels_of

    from skcross.tracking import CrossingStateFilter, load_track_model

    proba = val[[f"p_{c}" for c in CLASSES]].to_numpy()
    filtered = CrossingStateFilter().filter(proba, tracks=val["track"], frames=val["frame"])
    return {
        "per_pose": per_pose_labels(val),
        "hmm": labels_of(CLASSES, filtered),
        "track": load_track_model().predict(val),
    }


def print_figures(where, figures):
    print(f"\n{where}: recall by label and phase (share of the label's frames)")
    names = list(figures)

    def line(head, values, fmt="8.3f"):
        print(f"{head:29s} " + " ".join(f"{v:{fmt}}" for v in values))

    line("label phase        frames share", names, ">8s")
    for i, row in enumerate(figures[names[0]]["phases"]):
        head = f"{row['label']:5s} {row['phase']:9s} {row['frames']:6d} {row['share']:6.2f}"
        line(head, [figures[n]["phases"][i]["recall"] for n in names])
    line("balanced accuracy", [figures[n]["balanced_accuracy"] for n in names])
    for ceiling in figures[names[0]]["ceilings"]:
        line(f"if {ceiling}", [figures[n]["ceilings"][ceiling] for n in names])


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    add_cache_option(parser)
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    print(threads)
    started = time.perf_counter()
    train, val = load_tables(args.cache, args.quick)
    fold = fold_ids(train, 2 if args.quick else 5)
    on_train = {
        "per_pose": per_pose_labels(train),
        "hmm": hmm_oof(train, fold),
        "track": track_oof(train, fold, TRACK_PARAMS),
    }
    results = {
        "train_oof": {n: phase_figures(train, p) for n, p in on_train.items()},
        "val": {n: phase_figures(val, p) for n, p in val_contenders(val).items()},
    }
    for where, figures in results.items():
        print_figures(where, figures)
    write_json(
        args.json or DEFAULT_JSON,
        {
            "quick": args.quick,
            "label": "label_paper",
            "folds": "GroupKFold by video, train split only; val reported once",
            "track_params": TRACK_PARAMS,
            **results,
            "environment": environment(threads),
            "seconds": time.perf_counter() - started,
        },
    )


if __name__ == "__main__":
    main()
