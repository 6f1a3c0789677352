"""Does the synthetic generator look like real poses? Not a timing.

Class-conditional distributions of normalized pose features on the real
JAAD AlphaPose poses of the **train** split (``label_paper``; the val
videos are never read) against ``load_synthetic()`` at two revisions: the
generator before its calibration on real poses (``--before-rev``, taken
from git) and this checkout's. Both are converted to COCO-18 with
:func:`skcross.convert_layout` (real poses are Halpe-26, whose first 17
keypoints are COCO-17; the synthetic ones are generated as Halpe-26 too,
so both necks are the shoulders' midpoint), keypoints scored below
``MIN_CONFIDENCE`` count as missing (:func:`skcross.pose._rules.missing_mask`)
and the poses are normalized the paper's way
(:func:`skcross.pose._rules.normalize_xy`: centred at the neck, divided by
the y-range). Widths and heights are then expressed in units of the
pose's shoulder-to-hip height, as issue 18 measured them.

A third set, ``after_alphapose``, is this checkout's ``load_synthetic(
estimator="alphapose")``: the same poses seen by the AlphaPose error model
(every keypoint reported, low scores where it guesses), whose presence and
low-score shares are those to compare with the real ones (the default
``"mixed"`` set is OpenPose's and a thresholded top-down model's misses).

Per class and feature: the median of the real and of each synthetic set
and ``scipy.stats.wasserstein_distance`` between them; per keypoint kind:
how often it is present (``c >= 0.3``) and low-scored (``c < 0.5``). The
issue's goal is judged on the four widths: every synthetic median within
0.05 of the real one after calibration.

As evidence, the robust pipeline (``make_robust_pipeline``) is trained on
each synthetic set alone (``max_epochs=40``, seeds ``--seeds``, their mean)
and scored on the real train split (it never trains on it): balanced
accuracy and per-class recall.

Also the ``"openpose"`` error model's presence of the stable keypoints
against OpenPose's on PIE set 05 (``tests/data/pie_openpose_set05``).

``--quick`` (run by ``tests/test_benchmarks.py``) uses the trimmed real copy
in ``tests/data`` and small synthetic sets: it proves the script works, its
figures mean nothing. Written to ``benchmarks/results/calibration.json``.
"""

import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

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

DEFAULT_JSON = REPO_ROOT / "benchmarks" / "results" / "calibration.json"
#: The last commit before the generator was calibrated on real poses.
BEFORE_REV = "cfb784b"
#: Keypoints scored below this count as missing (the "topdown" preset's threshold).
MIN_CONFIDENCE = 0.3
#: A keypoint scored below this is "low" (AlphaPose always returns all 26).
LOW_SCORE = 0.5
CLASSES = ("C", "NC", "LONG")
#: The issue's table: the goal is every median within this of the real one.
WIDTHS = ("shoulder_width", "hip_width", "ankle_spread", "knee_spread")
GOAL = 0.05
KINDS = ("nose", "eye", "ear", "shoulder", "elbow", "wrist", "hip", "knee", "ankle")

# A child process writes load_synthetic()'s poses at another revision.
_CHILD = """
import sys
sys.path.insert(0, sys.argv[1])
from skcross.datasets import load_synthetic, make_crossing_poses
n = int(sys.argv[3])
if n:
    b = make_crossing_poses(n, layout="halpe26", estimator="mixed", as_frame=True, random_state=0)
else:
    b = load_synthetic(layout="halpe26", as_frame=True)
b.frame.to_parquet(sys.argv[2])
"""


def synthetic_frame(n_quick, estimator="mixed"):
    """This checkout's synthetic poses (Halpe-26, with ``label``)."""
    from skcross.datasets import load_synthetic, make_crossing_poses

    if n_quick:
        bunch = make_crossing_poses(
            n_quick, layout="halpe26", estimator=estimator, as_frame=True, random_state=0
        )
    else:
        bunch = load_synthetic(layout="halpe26", estimator=estimator, as_frame=True)
    return bunch.frame


def synthetic_frame_at(rev, n_quick):
    """The synthetic poses of revision ``rev`` (git archive of its skcross), or a reason."""
    with tempfile.TemporaryDirectory() as scratch:
        archive = subprocess.run(
            ["git", "-C", str(REPO_ROOT), "archive", "--format=tar", rev, "skcross"],
            capture_output=True,
            check=False,
        )
        if archive.returncode != 0:
            return None, f"git archive {rev} failed: {archive.stderr.decode().strip()}"
        subprocess.run(["tar", "-x", "-C", scratch], input=archive.stdout, check=True)
        out = Path(scratch) / "poses.parquet"
        child = subprocess.run(
            [sys.executable, "-c", _CHILD, scratch, str(out), str(n_quick)],
            capture_output=True,
            text=True,
            check=False,
        )
        if child.returncode != 0:
            return None, f"generator at {rev} failed: {child.stderr.strip()[-500:]}"
        return pd.read_parquet(out), None


def to_coco18(frame):
    """``(n, 18, 3)`` COCO-18 poses (neck from the shoulders) of a Halpe-26 table."""
    from skcross import convert_layout, keypoint_columns

    coco17 = frame[keypoint_columns("coco17", confidence=True)]
    return np.asarray(convert_layout(coco17, "coco17", "coco18"), dtype=float).reshape(-1, 18, 3)


def pose_features(frame):
    """Normalized pose features per row (DataFrame) and the usable mask."""
    from skcross import get_layout
    from skcross.pose._rules import missing_mask, normalize_xy

    layout = get_layout("coco18")
    cube = to_coco18(frame)
    conf = cube[:, :, 2]
    xy = np.where(missing_mask(conf, MIN_CONFIDENCE)[:, :, None], np.nan, cube[:, :, :2])
    xy, reason = normalize_xy(xy, neck_index=layout.index("neck"), scale="yrange")

    def kp(name):
        return xy[:, layout.index(name)]

    def mid(part):
        return 0.5 * (kp(f"r_{part}") + kp(f"l_{part}"))

    neck, hips = kp("neck"), mid("hip")
    torso = hips[:, 1] - neck[:, 1]
    torso = np.where(torso > 0, torso, np.nan)  # shoulder-to-hip height, the unit

    def spread(part):
        return np.abs(kp(f"r_{part}")[:, 0] - kp(f"l_{part}")[:, 0]) / torso

    def bend(side, a, b, c):
        """Image angle at ``b`` between ``a`` and ``c``: 0 straight, degrees."""
        u, v = kp(f"{side}_{a}") - kp(f"{side}_{b}"), kp(f"{side}_{c}") - kp(f"{side}_{b}")
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = (u * v).sum(axis=1) / np.linalg.norm(u, axis=1) / np.linalg.norm(v, axis=1)
        return 180.0 - np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))

    knees = np.stack([bend(s, "hip", "knee", "ankle") for s in "rl"], axis=1)
    elbows = np.stack([bend(s, "shoulder", "elbow", "wrist") for s in "rl"], axis=1)
    wrists = np.stack([kp(f"{s}_wrist") for s in "rl"], axis=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows stay NaN
        features = {
            "shoulder_width": spread("shoulder"),
            "hip_width": spread("hip"),
            "ankle_spread": spread("ankle"),
            "knee_spread": spread("knee"),
            "leg_length": (mid("ankle")[:, 1] - hips[:, 1]) / torso,
            # one foot lower in the image: perspective of a step along the line of sight
            "ankle_height_gap": np.abs(kp("r_ankle")[:, 1] - kp("l_ankle")[:, 1]) / torso,
            "knee_bend_deg": np.nanmax(knees, axis=1),
            "elbow_bend_deg": np.nanmean(elbows, axis=1),
            "elbow_height": (mid("elbow")[:, 1] - neck[:, 1]) / torso,
            "wrist_height": (mid("wrist")[:, 1] - neck[:, 1]) / torso,
            "wrist_reach": np.nanmean(np.abs(wrists[:, :, 0] - hips[:, None, 0]), axis=1) / torso,
            "nose_height": (neck[:, 1] - kp("nose")[:, 1]) / torso,
            "nose_offset": np.abs(kp("nose")[:, 0] - neck[:, 0]) / torso,
            "ear_width": spread("ear"),
            "ear_height": (neck[:, 1] - mid("ear")[:, 1]) / torso,
            "trunk_lean": np.abs(hips[:, 0] - neck[:, 0]) / torso,
        }
    presence = {}
    for kind in KINDS:
        columns = [j for j, name in enumerate(layout.keypoints) if name.endswith(kind)]
        presence[f"present:{kind}"] = (~missing_mask(conf[:, columns], MIN_CONFIDENCE)).mean(1)
        presence[f"low_score:{kind}"] = missing_mask(conf[:, columns], LOW_SCORE).mean(axis=1)
    stable = [layout.index(name) for name in ("neck",) + tuple(
        f"{s}_{p}" for p in ("shoulder", "hip", "knee", "ankle") for s in "rl"
    )]  # fmt: skip
    presence["complete"] = (~missing_mask(conf[:, stable], MIN_CONFIDENCE)).all(axis=1) * 1.0
    return pd.DataFrame(features), pd.DataFrame(presence), reason == 0


def compare(real, synthetic):
    """Per class and feature: medians, Wasserstein distance; per class presence shares."""
    from scipy.stats import wasserstein_distance

    out = {}
    for label in CLASSES:
        r_feat, r_pres, r_ok, r_lab = real
        s_feat, s_pres, s_ok, s_lab = synthetic
        rows = {}
        for name in r_feat.columns:
            a = r_feat[name][(r_lab == label) & r_ok].dropna().to_numpy()
            b = s_feat[name][(s_lab == label) & s_ok].dropna().to_numpy()
            if len(a) == 0 or len(b) == 0:
                rows[name] = {"real_median": None, "synthetic_median": None, "wasserstein": None}
                continue
            rows[name] = {
                "real_median": float(np.median(a)),
                "synthetic_median": float(np.median(b)),
                "wasserstein": float(wasserstein_distance(a, b)),
                "n_real": len(a),
                "n_synthetic": len(b),
            }
        for name in r_pres.columns:
            a = float(r_pres[name][r_lab == label].mean())
            b = float(s_pres[name][s_lab == label].mean())
            rows[name] = {"real_share": a, "synthetic_share": b, "difference": b - a}
        out[label] = rows
    return out


def model_scores(train_frame, real_frame, real_labels, *, quick, seed):
    """The robust pipeline trained on ``train_frame`` (synthetic), scored on the real poses."""
    from sklearn.metrics import balanced_accuracy_score, recall_score

    from skcross import make_robust_pipeline

    mlp = {"hidden_layer_sizes": (32, 32), "max_epochs": 3} if quick else {"max_epochs": 40}
    X = to_coco18(train_frame).reshape(len(train_frame), -1)
    pipe = make_robust_pipeline(**mlp, random_state=seed).fit(X, train_frame["label"].to_numpy())
    pred = pipe.predict(to_coco18(real_frame).reshape(len(real_frame), -1))
    recall = recall_score(real_labels, pred, labels=list(CLASSES), average=None, zero_division=0)
    return {
        "balanced_accuracy": float(balanced_accuracy_score(real_labels, pred)),
        "recall": dict(zip(CLASSES, map(float, recall), strict=True)),
        "mlp": {k: list(v) if isinstance(v, tuple) else v for k, v in mlp.items()},
    }


def pie_presence(frame):
    """Presence of the stable keypoints: PIE's OpenPose record vs the "openpose" model."""
    from skcross.datasets import make_crossing_poses

    pie = pd.read_csv(REPO_ROOT / "tests" / "data" / "pie_openpose_set05" / "presence.csv")
    n = 4000 if frame is None else 1500
    synthetic = make_crossing_poses(n, estimator="openpose", as_frame=True, random_state=0).data
    out = {}
    for kp in ("neck", "r_shoulder", "r_hip", "r_knee", "r_ankle", "l_ankle"):
        out[kp] = {
            "pie": float(pie[kp].mean()),
            "openpose_model": float(synthetic[f"{kp}_x"].notna().mean()),
        }
    return out


def print_comparison(table, names):
    for label in CLASSES:
        print(f"\n{label}")
        header = f"{'feature':18s}" + "".join(f" {n:>22s}" for n in ("real", *names))
        print(header + "   (median | Wasserstein to real)")
        for feature, row in table[names[0]][label].items():
            if "real_median" in row:
                line = f"{feature:18s} {_fmt(row['real_median']):>22s}"
                for name in names:
                    r = table[name][label][feature]
                    cell = f"{_fmt(r['synthetic_median'])} | {_fmt(r['wasserstein'])}"
                    line += f" {cell:>22s}"
            else:
                line = f"{feature:18s} {_fmt(row['real_share']):>22s}"
                for name in names:
                    line += f" {_fmt(table[name][label][feature]['synthetic_share']):>22s}"
            print(line)


def _fmt(value):
    return "-" if value is None else f"{value:.3f}"


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument(
        "--before-rev",
        default=BEFORE_REV,
        help=f"git revision of the uncalibrated generator (default {BEFORE_REV})",
    )
    parser.add_argument("--no-model", action="store_true", help="skip the model scores")
    parser.add_argument("--seeds", type=int, default=None, help="seeds (default 2; --quick 1)")
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    print(f"eval_calibration: threads pinned ({threads})")
    warnings.simplefilter("ignore")  # InvalidPoseWarning on every fit: usable poses are counted
    started = time.perf_counter()

    path = jaad_alphapose_path(quick=args.quick)
    real_frame = pd.read_parquet(path)
    real_frame = real_frame[
        (real_frame["split"] == "train") & real_frame["label_paper"].isin(CLASSES)
    ].reset_index(drop=True)  # the val videos are never read
    real_labels = real_frame["label_paper"].to_numpy()
    n_quick = 1500 if args.quick else 0
    frames = {
        "after": synthetic_frame(n_quick),
        "after_alphapose": synthetic_frame(n_quick, estimator="alphapose"),
    }
    before, why_not = synthetic_frame_at(args.before_rev, n_quick)
    if before is not None:
        frames = {"before": before, **frames}
    else:
        print(f"\nno 'before' set: {why_not}")

    real = (*pose_features(real_frame), real_labels)
    synthetic = {name: (*pose_features(f), f["label"].to_numpy()) for name, f in frames.items()}
    table = {name: compare(real, s) for name, s in synthetic.items()}
    names = list(frames)
    print(f"\nreal: {path} (train split, {len(real_frame)} poses); synthetic: {names}")
    print_comparison(table, names)

    scores = {}
    seeds = range(args.seeds or (1 if args.quick else 2))
    if not args.no_model:
        for name, frame in frames.items():
            runs = [
                model_scores(frame, real_frame, real_labels, quick=args.quick, seed=seed)
                for seed in seeds
            ]
            scores[name] = {
                "balanced_accuracy": float(np.mean([r["balanced_accuracy"] for r in runs])),
                "recall": {
                    label: float(np.mean([r["recall"][label] for r in runs])) for label in CLASSES
                },
                "seeds": runs,
            }
            s = scores[name]
            recall = ", ".join(f"{k} {v:.3f}" for k, v in s["recall"].items())
            print(
                f"\nrobust pipeline trained on '{name}' ({len(runs)} seeds): balanced accuracy "
                f"{s['balanced_accuracy']:.3f} on the real train split (recall {recall})"
            )

    after = table["after"]
    gaps = {
        f"{label} {feature}": abs(
            after[label][feature]["synthetic_median"] - after[label][feature]["real_median"]
        )
        for label in CLASSES
        for feature in WIDTHS
        if after[label][feature]["real_median"] is not None
    }
    worst = max(gaps, key=gaps.get)
    targets = [
        target(
            f"every width median within {GOAL} of the real train split's (largest gap: {worst})",
            gaps[worst],
            "shoulder-to-hip heights",
            gaps[worst] <= GOAL,
        )
    ]
    print_targets(targets)
    write_json(
        args.json or DEFAULT_JSON,
        {
            "quick": args.quick,
            "environment": environment(threads),
            "config": {
                "real": str(path.relative_to(REPO_ROOT.parent))
                if path.is_relative_to(REPO_ROOT.parent)
                else str(path),
                "real_split": "train",
                "label_column": "label_paper",
                "n_real": len(real_frame),
                "synthetic": {
                    "before": "load_synthetic() at before_rev",
                    "after": "load_synthetic()",
                    "after_alphapose": "load_synthetic(estimator='alphapose')",
                }
                if not args.quick
                else "make_crossing_poses(1500, estimator=...)",
                "before_rev": args.before_rev if before is not None else None,
                "before_unavailable": why_not,
                "min_confidence": MIN_CONFIDENCE,
                "low_score": LOW_SCORE,
                "unit": "shoulder-to-hip height of the normalized pose",
            },
            "features": table,
            "usable": {
                name: {label: int((s[2] & (s[3] == label)).sum()) for label in CLASSES}
                for name, s in {"real": real, **synthetic}.items()
            },
            "model_on_real_train": scores,
            "pie_openpose_presence": pie_presence(None if not args.quick else real_frame),
            "targets": targets,
            "elapsed_s": time.perf_counter() - started,
        },
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
