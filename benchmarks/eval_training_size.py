"""Does more synthetic training data help on partial poses? Not a timing.

The robust pipeline (its defaults) trained with seeds ``--seeds`` on
``load_synthetic()`` (12,756 poses of 639 pedestrians, about 20 frames each)
and on ``make_crossing_poses(n, estimator="mixed")`` for each ``n`` of
``--sizes`` (more pedestrians of the same kind), then scored on one test
set of pedestrians none of them has seen (``make_crossing_poses(12000,
estimator="mixed", random_state=999)``): accuracy on complete poses, on
poses missing 2-4 stable keypoints and their ratio (issue 10's measure),
and the C recall on the real JAAD sample (``min_keypoint_confidence=None``;
every pedestrian there crosses). Written to
``benchmarks/results/training_size.json``.

It tells whether the loss on partial poses is a shortage of training data
(the ratio would rise with ``n``) or what one partial pose holds (it would
not), and whether more synthetic data carries over to real poses.

``--quick`` (run by ``tests/test_benchmarks.py``) shrinks everything to
seconds: it proves the script works, its figures mean nothing.
"""

import sys
import time
import warnings

import numpy as np
from _bench import (
    REPO_ROOT,
    accuracy_by_completeness,
    base_parser,
    environment,
    jaad_sample_root,
    pin_threads,
    write_json,
)

DEFAULT_JSON = REPO_ROOT / "benchmarks" / "results" / "training_size.json"
TEST_SET = {"n_samples": 12000, "estimator": "mixed", "random_state": 999}


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        default=None,
        help="poses of make_crossing_poses to train on, besides load_synthetic() "
        "(default 25000 50000)",
    )
    parser.add_argument("--seeds", type=int, default=None, help="seeds (default 2; --quick 1)")
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    print(f"eval_training_size: threads pinned ({threads})")
    warnings.simplefilter("ignore")  # InvalidPoseWarning on every fit: usable poses are counted

    from skcross import make_robust_pipeline
    from skcross.datasets import load_jaad, load_synthetic, make_crossing_poses, read_openpose
    from skcross.metrics import missing_stable_keypoints

    started = time.perf_counter()
    mlp = {"hidden_layer_sizes": (32, 32), "max_epochs": 3} if args.quick else {}
    test = dict(TEST_SET, n_samples=600) if args.quick else TEST_SET
    X_test, y_test, _ = make_crossing_poses(**test)
    n_missing = missing_stable_keypoints(X_test).sum(axis=1).to_numpy()
    complete, partial = n_missing == 0, (n_missing >= 2) & (n_missing <= 4)
    root = jaad_sample_root(quick=args.quick)
    jaad = load_jaad(root, read_openpose(root / "openpose"), min_keypoint_confidence=None)
    sizes = args.sizes or ([900] if args.quick else [25000, 50000])
    training = {"load_synthetic()": lambda: load_synthetic()}
    for n in sizes:
        training[f"make_crossing_poses({n}, estimator='mixed', random_state=1)"] = lambda n=n: (
            make_crossing_poses(n, estimator="mixed", random_state=1)
        )
    rows = []
    for data, load in training.items():
        X, y, groups = load()
        for seed in range(args.seeds or (1 if args.quick else 2)):
            pipe = make_robust_pipeline(**mlp, random_state=seed).fit(X, y)
            correct = pipe.predict(X_test) == y_test
            row = {
                "data": data,
                "n_poses": len(y),
                "n_pedestrians": len(np.unique(groups)),
                "seed": seed,
                **accuracy_by_completeness(correct, n_missing),
                "jaad_c_recall": float((pipe.predict(jaad) == "C").mean()),
            }
            del row["accuracy"]  # the two the question is about
            row["ratio"] = row["accuracy_missing_2_to_4"] / row["accuracy_complete"]
            rows.append(row)
            print(
                f"{data} ({row['n_pedestrians']} pedestrians), seed {seed}: complete "
                f"{row['accuracy_complete']:.3f}, missing 2-4 {row['accuracy_missing_2_to_4']:.3f} "
                f"(ratio {row['ratio']:.2f}); JAAD C recall {row['jaad_c_recall']:.3f}",
                flush=True,
            )
    payload = {
        "quick": args.quick,
        "environment": environment(threads),
        "test_set": f"make_crossing_poses(**{test})",
        "n_test": len(y_test),
        "n_test_complete": int(complete.sum()),
        "n_test_missing_2_to_4": int(partial.sum()),
        "jaad": {"root": str(root), "n_detections": len(jaad)},
        "rows": rows,
        "seconds": time.perf_counter() - started,
    }
    if args.json or not args.quick:  # a --quick run never replaces the real figures
        write_json(args.json or DEFAULT_JSON, payload)
    return 0


if __name__ == "__main__":
    sys.exit(main())
