"""Does CrossingStateFilter follow state changes as fast as the raw classifier, with less flicker?

The Time-To-Event test (``skcross.metrics.tte_report``) on synthetic
sequences with one state change each (``make_crossing_sequences``), of a
paper pipeline trained on ``load_synthetic()``, on its per-frame labels
(raw) and on the labels of its filtered probabilities. Three figures:

- CE within 15 frames: transitions with a confident estimation (9
  consecutive correct labels) starting at most 15 frames after the TTEF;
- mean RF: mean response frame over those CEs;
- label switches on constant stretches: frames whose true label is the
  previous frame's but whose predicted label is not (same pedestrian).

Goals: more CE within 15 frames than raw, mean RF at most 2 frames later
than raw, label switches down by 5x or more.

The default ``switch_probability`` is picked on one set of sequences (the
tuning seed), from a grid: among the values meeting the three goals there,
the one with the fewest switches, then the most CE within 15 frames. The
figures reported are on another set (the final seed), never used to pick it.

Every sequence has one true change, so a filter that follows it switches
once; unless that switch lands exactly on the TTEF it counts as a switch on
a constant stretch: about one switch per sequence is the floor.

    python benchmarks/eval_filter.py           # ~1 min
    python benchmarks/eval_filter.py --quick   # tiny sizes: proves the script works
"""

import sys
import time

import numpy as np
from _bench import REPO_ROOT, base_parser, environment, peak_rss_mb, pin_threads, write_json

GRID = (0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1)
TUNING_SEED, FINAL_SEED, MODEL_SEED = 101, 202, 0
MAX_RF_DELAY = 2.0
MIN_SWITCH_REDUCTION = 5.0


def label_switches(frames, predicted, *, by="ped_id", label="label", frame="frame"):
    """Frames where the true label does not change but the predicted one does.

    Counted between consecutive rows of one pedestrian (sorted by frame,
    consecutive frame numbers); returns ``(switches, constant_frames)``.
    """
    table = frames[[by, frame, label]].assign(_pred=np.asarray(predicted))
    table = table.sort_values([by, frame], kind="stable")
    same = (table[by].to_numpy()[1:] == table[by].to_numpy()[:-1]) & (
        np.diff(table[frame].to_numpy()) == 1
    )
    constant = same & (table[label].to_numpy()[1:] == table[label].to_numpy()[:-1])
    switched = table["_pred"].to_numpy()[1:] != table["_pred"].to_numpy()[:-1]
    return int((constant & switched).sum()), int(constant.sum())


def figures(frames, predicted):
    """The three figures (and a few more) of one set of per-frame labels."""
    from skcross.metrics import tte_report

    summary = tte_report(None, frames, predictions=np.asarray(predicted)).summary()
    switches, constant = label_switches(frames, predicted)
    truth = frames["label"].to_numpy()
    return {
        "n_sequences": summary["n_sequences"],
        "ce_within_15": summary["n_within"],
        "ce_late": summary["n_late"],
        "no_response": summary["n_no_response"],
        "rf_mean": summary["rf_mean"],
        "rf_median": summary["rf_median"],
        "label_switches_on_constant_stretches": switches,
        "constant_frames": constant,
        "frame_accuracy": float(np.mean(np.asarray(predicted) == truth)),
    }


def compare(model, frames, switch_probabilities):
    """Raw and filtered figures of ``model`` on ``frames``, one row per filter."""
    from skcross.tracking import CrossingStateFilter

    X = frames[list(model.feature_names_in_)] if hasattr(model, "feature_names_in_") else None
    if X is None:
        from skcross import keypoint_columns

        X = frames[keypoint_columns("coco18", confidence=True)].to_numpy()
    proba = model.predict_proba(X)
    classes = np.asarray(model.classes_)
    rows = [
        {"name": "raw", "switch_probability": None, **figures(frames, classes[proba.argmax(1)])}
    ]
    for s in switch_probabilities:
        smoother = CrossingStateFilter(switch_probability=s, classes=tuple(classes))
        filtered = smoother.filter(proba, tracks=frames["ped_id"].to_numpy())
        rows.append(
            {"name": f"filtered s={s:g}", "switch_probability": s,
             **figures(frames, classes[filtered.argmax(1)])}
        )  # fmt: skip
    return rows


def goals(raw, filtered):
    """Each goal, met or not, of a filtered row against the raw one."""
    reduction = raw["label_switches_on_constant_stretches"] / max(
        filtered["label_switches_on_constant_stretches"], 1
    )
    return [
        {"goal": "more CE within 15 frames than raw",
         "value": f"{filtered['ce_within_15']} vs {raw['ce_within_15']}",
         "met": bool(filtered["ce_within_15"] > raw["ce_within_15"])},
        {"goal": f"mean RF at most {MAX_RF_DELAY:g} frames later than raw",
         "value": f"{filtered['rf_mean']:.2f} vs {raw['rf_mean']:.2f}",
         "met": bool(filtered["rf_mean"] <= raw["rf_mean"] + MAX_RF_DELAY)},
        {"goal": f"label switches on constant stretches down >= {MIN_SWITCH_REDUCTION:g}x",
         "value": f"{filtered['label_switches_on_constant_stretches']} vs "
                  f"{raw['label_switches_on_constant_stretches']} ({reduction:.1f}x)",
         "met": bool(reduction >= MIN_SWITCH_REDUCTION)},
    ]  # fmt: skip


def pick(rows):
    """Among filtered rows meeting every goal: fewest switches, then most CE within 15."""
    raw = rows[0]
    meeting = [r for r in rows[1:] if all(g["met"] for g in goals(raw, r))]
    candidates = meeting or rows[1:]
    best = max(
        candidates,
        key=lambda r: (-r["label_switches_on_constant_stretches"], r["ce_within_15"]),
    )
    return best, bool(meeting)


def real_tracks(model, s, root):
    """Switches and accuracy, raw vs filtered, on the JAAD sample's labelled tracks."""
    from skcross import keypoint_columns
    from skcross.datasets import load_jaad
    from skcross.tracking import CrossingStateFilter

    data = load_jaad(root, root / "openpose").sort_values(["video", "ped_id", "frame"])
    data = data.assign(ped_id=data["video"] + "/" + data["ped_id"])
    proba = model.predict_proba(data[keypoint_columns("coco18", confidence=True)].to_numpy())
    classes = np.asarray(model.classes_)
    smoother = CrossingStateFilter(switch_probability=s, classes=tuple(classes))
    filtered = smoother.filter(proba, tracks=data["ped_id"].to_numpy())
    rows = []
    for name, p in (("raw", proba), (f"filtered s={s:g}", filtered)):
        labels = classes[p.argmax(1)]
        switches, constant = label_switches(data, labels)
        accuracy = float(np.mean(labels == data["label"].to_numpy()))
        rows.append(
            {"name": name, "label_switches_on_constant_stretches": switches,
             "constant_frames": constant, "frame_accuracy": accuracy}
        )  # fmt: skip
    return {"n_detections": len(data), "n_tracks": int(data["ped_id"].nunique()), "rows": rows}


def print_rows(title, rows):
    print(f"\n{title}")
    header = f"{'':22s} {'CE<=15':>7s} {'late':>5s} {'none':>5s} {'RF mean':>8s} "
    print(header + f"{'switches':>9s} {'accuracy':>9s}")
    for r in rows:
        print(
            f"{r['name']:22s} {r['ce_within_15']:7d} {r['ce_late']:5d} {r['no_response']:5d} "
            f"{r['rf_mean']:8.2f} {r['label_switches_on_constant_stretches']:9d} "
            f"{r['frame_accuracy']:9.3f}"
        )


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--n-pedestrians", type=int, default=None, help="sequences per set")
    parser.add_argument("--epochs", type=int, default=None, help="training epochs")
    args = parser.parse_args(argv)
    print(pin_threads(args.threads))
    from skcross import make_paper_pipeline
    from skcross.datasets import load_synthetic, make_crossing_sequences

    n = args.n_pedestrians or (10 if args.quick else 200)
    epochs = args.epochs or (3 if args.quick else 50)
    hidden = (32,) if args.quick else (256, 256)
    X, y, _ = load_synthetic()
    start = time.perf_counter()
    model = make_paper_pipeline(
        hidden_layer_sizes=hidden, max_epochs=epochs, random_state=MODEL_SEED
    ).fit(X, y)
    fit_s = time.perf_counter() - start

    def sequences(seed):
        # 15 frames of the old state, 39 of the new: late responses up to RF 30 are seen
        return make_crossing_sequences(n, frames_before=15, frames_after=39, random_state=seed)

    tuning = compare(model, sequences(TUNING_SEED), GRID)
    best, all_met = pick(tuning)
    s = best["switch_probability"]
    final = compare(model, sequences(FINAL_SEED), [s])
    print_rows(f"tuning set (seed {TUNING_SEED}, {n} sequences): pick switch_probability", tuning)
    print(f"picked switch_probability={s:g} ({'meets' if all_met else 'does NOT meet'} the goals)")
    print_rows(f"final set (seed {FINAL_SEED}, {n} sequences)", final)
    targets = goals(final[0], final[1])
    for t in targets:
        print(f"  [{'met' if t['met'] else 'NOT met'}] {t['goal']}: {t['value']}")

    sample = REPO_ROOT.parent / "shared" / "data" / "jaad-openpose-sample"
    jaad = real_tracks(model, s, sample) if (sample / "openpose").is_dir() else None
    if jaad is not None:
        n, n_tracks = jaad["n_detections"], jaad["n_tracks"]
        print(f"\nJAAD sample: {n} labelled detections in {n_tracks} tracks")
        for r in jaad["rows"]:
            switches, accuracy = r["label_switches_on_constant_stretches"], r["frame_accuracy"]
            print(
                f"  {r['name']:20s} switches on constant stretches {switches:3d}, {accuracy=:.3f}"
            )

    result = {
        "quick": args.quick,
        "environment": environment(f"torch.set_num_threads({args.threads})"),
        "config": {
            "model": f"make_paper_pipeline(hidden_layer_sizes={hidden}, max_epochs={epochs}, "
            f"random_state={MODEL_SEED}) on load_synthetic()",
            "model_fit_s": round(fit_s, 1),
            "sequences": f"make_crossing_sequences({n}, frames_before=15, frames_after=39)",
            "tuning_seed": TUNING_SEED,
            "final_seed": FINAL_SEED,
            "grid": list(GRID),
            "picked_switch_probability": s,
            "picked_meets_goals_on_tuning_set": all_met,
        },
        "tuning": tuning,
        "final": final,
        "targets": targets,
        "jaad_sample": jaad,
        "peak_rss_mb": peak_rss_mb(),
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "filter.json", result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
