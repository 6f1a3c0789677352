"""How fast are Fang & Lopez's 396 handcrafted features (the SVM baseline input)?

Contenders, all per pose on normalized 9-keypoint poses:

- ``FangFeatures.transform`` on 100,000 poses (target: >= 200k poses/s);
- the SVM baseline's feature steps from raw keypoints
  (select -> normalize -> FangFeatures), 100,000 poses;
- a per-pose pure-Python reference (``itertools`` + ``math``) on fewer
  poses, for scale;
- writing the ``(n, 396)`` float64 output once: the memory floor.

Run ``python benchmarks/bench_features.py`` (``--quick`` for a smoke run).
"""

import math
import warnings
from itertools import combinations

import numpy as np
from _bench import (
    REPO_ROOT,
    base_parser,
    environment,
    peak_rss_mb,
    pin_threads,
    print_table,
    print_targets,
    raw_poses,
    summarize,
    target,
    time_interleaved,
    write_json,
)

FANG = "skcross FangFeatures.transform"
RAW = "select -> normalize -> FangFeatures (raw poses)"
PYTHON = "per-pose pure Python reference"
FLOOR = "write the (n, 396) output once [floor]"
#: contender rows, in print order
CONTENDERS = [FANG, RAW, PYTHON, FLOOR]


def python_fang(pose):
    """Fang features of one normalized pose, straight from the definition."""
    points = list(zip(pose[0::2], pose[1::2], strict=True))
    pairs = list(combinations(range(len(points)), 2))
    dx = [points[b][0] - points[a][0] for a, b in pairs]
    dy = [points[b][1] - points[a][1] for a, b in pairs]
    dist = [math.hypot(u, v) for u, v in zip(dx, dy, strict=True)]
    angle = [math.atan2(v, u) for u, v in zip(dx, dy, strict=True)]
    inner = []
    for triad in combinations(range(len(points)), 3):
        for k, vertex in enumerate(triad):
            p, q = (points[t] for j, t in enumerate(triad) if j != k)
            u = (p[0] - points[vertex][0], p[1] - points[vertex][1])
            v = (q[0] - points[vertex][0], q[1] - points[vertex][1])
            inner.append(math.atan2(abs(u[0] * v[1] - u[1] * v[0]), u[0] * v[0] + u[1] * v[1]))
    return dx + dy + dist + angle + inner


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--n-poses", type=int, default=None, help="poses (default 100000)")
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    from skcross import FangFeatures, make_svm_baseline

    n = args.n_poses or (2000 if args.quick else 100_000)
    n_python = 50 if args.quick else 1000
    repeats = args.repeats or (2 if args.quick else 7)
    X_raw, _, source = raw_poses(n, random_state=0)
    features_steps = make_svm_baseline()[:3].set_params(normalize__on_invalid="nan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        features_steps.fit(X_raw[:1000])
        poses = features_steps[:2].transform(X_raw)
    fang = FangFeatures().fit(poses[:10])
    python_poses = [row.tolist() for row in poses[:n_python]]

    expected = fang.transform(poses[:20])
    reference = np.array([python_fang(p) for p in python_poses[:20]])
    if not np.allclose(reference, expected, atol=1e-9, equal_nan=True):
        raise AssertionError("the Python reference disagrees with FangFeatures")
    width = expected.shape[1]

    def raw_features():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return features_steps.transform(X_raw)

    def write_output():
        out = np.empty((n, width))
        out.fill(0.0)
        return out

    contenders = {
        FANG: lambda: fang.transform(poses),
        RAW: raw_features,
        PYTHON: lambda: [python_fang(p) for p in python_poses],
        FLOOR: write_output,
    }
    sizes = {FANG: n, RAW: n, PYTHON: n_python, FLOOR: n}
    print(f"bench_features: {width} features of 9 keypoints, {n} poses from {source}")
    print(f"threads pinned: {threads}; {repeats} interleaved repeats")
    samples = time_interleaved(contenders, repeats=repeats, calls=1)
    per_pose = {name: samples[name] / sizes[name] for name in CONTENDERS}
    floor = float(np.median(per_pose[FLOOR]))
    rows = []
    for name in CONTENDERS:
        row = {"name": name, "poses": sizes[name], **summarize(per_pose[name], floor)}
        row["poses_per_s"] = 1.0 / row["median_s"]
        rows.append(row)
    print_table(
        f"Per pose (median over {repeats} calls on 'poses' poses)",
        rows,
        extra=[("poses", "poses", ","), ("poses_per_s", "poses/s", ",.0f")],
    )
    rate = rows[0]["poses_per_s"]
    targets = [
        target(f"FangFeatures >= 200k poses/s on {n} poses", rate, "poses/s", rate >= 200_000)
    ]
    print_targets(targets)
    rss = peak_rss_mb()
    print(f"peak RSS of this benchmark process: {rss:.0f} MiB")
    payload = {
        "benchmark": "features",
        "quick": args.quick,
        "environment": environment(threads),
        "config": {"n_poses": n, "repeats": repeats, "poses": source, "floor": FLOOR},
        "rows": rows,
        "targets": targets,
        "peak_rss_mb": rss,
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "features.json", payload)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
