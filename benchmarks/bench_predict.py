"""How fast does ``skcross predict`` label poses, and how much memory does streaming take?

Two questions of issue 11:

- **Throughput** through the compiled path on 1,000,000 raw COCO-18 poses
  (100 videos of 10,000), one thread, per pose:

  - *skcross predict per video*: what the command does for each video
    (``VideoPredictor.predict``: usable mask, ``compile_pipeline``'s
    ``predict_proba`` on the usable poses, states and the output table;
    the table has a ``track`` column, so no tracking is timed);
  - *compile_pipeline(pipe).predict_proba*: the compiled predictor alone on
    the same poses;
  - *usable_mask + predict_proba* against *usable_and_proba*: the compiled
    predictor's two calls, each normalizing the poses, and its one pass that
    gives both (what ``VideoPredictor.predict`` reads);
  - *numpy forward on features [floor]*: the network alone on already
    normalized features.

  Target: >= 200,000 poses/s per core.
- **Peak memory** of ``skcross predict`` streaming a 10,000,000-pose tidy
  Parquet file (1,000 videos of 10,000 poses) to a Parquet file, in its own
  process (peak RSS from ``wait4``). Each video holds 1,000 distinct poses,
  each for 10 frames, so the file stays small on disk (Parquet's dictionary
  and run-length encodings); in memory each batch is decoded in full.
  Target: < 1 GiB.

The model is the paper's default network (18 -> 768 -> 768 -> 3, as the
built-in model; weights from a one-epoch fit: timing does not depend on
them), another with ``--hidden W W``, or with ``--quick`` a tiny one on few
poses. Run ``python benchmarks/bench_predict.py``.
"""

import os
import sys
import tempfile
import time
from pathlib import Path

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
    run_child,
    summarize,
    target,
    time_interleaved,
    write_json,
)

PREDICT = "skcross predict per video (one pass: usable mask and probabilities)"
COMPILED = "compile_pipeline(pipe).predict_proba (raw poses)"
TWO_PASSES = "usable_mask + predict_proba (two normalizations, as before)"
ONE_PASS = "usable_and_proba (one normalization)"
FLOOR = "numpy forward on features [floor]"
CONTENDERS = [PREDICT, COMPILED, TWO_PASSES, ONE_PASS, FLOOR]
VIDEO_POSES = 10_000
DISTINCT_POSES = 10_000
HOLD_FRAMES = 10

# the command line as a user runs it
_CHILD = """
import sys
from skcross.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _model(quick, X, y, hidden=None):
    from skcross import make_paper_pipeline

    size = {"hidden_layer_sizes": (16,)} if quick else {}
    if hidden:
        size = {"hidden_layer_sizes": tuple(hidden)}
    return make_paper_pipeline(max_epochs=1, random_state=0, **size).fit(X[:2000], y[:2000])


def _table(X, n_videos, video_poses):
    import pandas as pd

    from skcross import keypoint_columns

    table = pd.DataFrame(X, columns=keypoint_columns("coco18", confidence=True))
    table.insert(0, "video", np.repeat([f"video_{i:04d}" for i in range(n_videos)], video_poses))
    table.insert(1, "frame", np.tile(np.arange(video_poses), n_videos))
    table.insert(2, "track", 0)
    table.attrs["layout"] = "coco18"
    return table


def _write_parquet(path, X, n_videos, video_poses):
    """``n_videos * video_poses`` rows cycling through the poses of ``X``, one video at a time."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    # each pose held for HOLD_FRAMES frames (a pedestrian barely moves between frames):
    # runs that Parquet's dictionary and run-length encodings store in a few bytes
    held = np.repeat(X[: -(-video_poses // HOLD_FRAMES)], HOLD_FRAMES, axis=0)[:video_poses]
    template = _table(held, 1, video_poses)
    writer = None
    for v in range(n_videos):
        part = template.assign(video=f"video_{v:05d}")
        batch = pa.Table.from_pandas(part, preserve_index=False)
        if writer is None:
            writer = pq.ParquetWriter(path, batch.schema)
        writer.write_table(batch)
    writer.close()


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--n-poses", type=int, default=None, help="throughput poses (1,000,000)")
    parser.add_argument("--stream-poses", type=int, default=None, help="streamed (10,000,000)")
    parser.add_argument(
        "--hidden", type=int, nargs="+", default=None, help="hidden widths (default 768 768)"
    )
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    for name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[name] = str(args.threads)  # the streaming child too
    # the child imports this checkout's skcross, as this process does
    os.environ["PYTHONPATH"] = os.pathsep.join(
        [str(REPO_ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]
    )
    from skcross import compile_pipeline
    from skcross.deploy._predict import VideoPredictor

    n = args.n_poses or (20_000 if args.quick else 1_000_000)
    n_stream = args.stream_poses or (50_000 if args.quick else 10_000_000)
    video_poses = min(VIDEO_POSES, n)
    repeats = args.repeats or (2 if args.quick else 3)
    X_pool, y, source = raw_poses(DISTINCT_POSES, random_state=0)
    pipe = _model(args.quick, X_pool, y, args.hidden)
    X = np.tile(X_pool, (int(np.ceil(n / len(X_pool))), 1))[:n]
    n_videos = n // video_poses
    table = _table(X[: n_videos * video_poses], n_videos, video_poses)
    videos = [part for _, part in table.groupby("video", sort=False)]
    for part in videos:
        part.attrs["layout"] = "coco18"
    predictor = VideoPredictor(pipe)
    assert predictor.compiled
    fast = compile_pipeline(pipe)
    features = fast.transform(X)
    weights = [w.astype(np.float32) for w in fast._weights_t]
    biases = fast._biases

    def forward():  # video by video, as the others: a 1M-row batch would not fit in cache
        out = []
        for i in range(0, n, video_poses):
            h = features[i : i + video_poses].astype(np.float32)
            for j, (w, b) in enumerate(zip(weights, biases, strict=True)):
                h = h @ w + b
                if j < len(weights) - 1:
                    np.maximum(h, 0, out=h)
            out.append(h)
        return out

    def predict_videos():
        return [predictor.predict(part, "bench") for part in videos]

    def compiled():
        return [fast.predict_proba(X[i : i + video_poses]) for i in range(0, n, video_poses)]

    def two_passes():
        chunks = range(0, n, video_poses)
        return [
            (fast.usable_mask(X[i : i + video_poses]), fast.predict_proba(X[i : i + video_poses]))
            for i in chunks
        ]

    def one_pass():
        return [fast.usable_and_proba(X[i : i + video_poses]) for i in range(0, n, video_poses)]

    # CPU time of each call too: on a shared machine it is the per-core figure
    cpu = {name: [] for name in CONTENDERS}

    def with_cpu(name, fn):
        def call():
            start = time.process_time()
            fn()
            cpu[name].append(time.process_time() - start)

        return call

    timed = {
        PREDICT: predict_videos,
        COMPILED: compiled,
        TWO_PASSES: two_passes,
        ONE_PASS: one_pass,
        FLOOR: forward,
    }
    contenders = {name: with_cpu(name, fn) for name, fn in timed.items()}
    widths = [w.shape[1] for w in weights]
    print(f"bench_predict: {n:,} poses ({n_videos} videos of {video_poses:,}) from {source}")
    print(f"model 18 -> {' -> '.join(map(str, widths))}")
    print(f"threads pinned: {threads}; {repeats} interleaved repeats")
    samples = time_interleaved(contenders, repeats=repeats, calls=1, warmup=0)
    per_pose = {name: samples[name] / n for name in CONTENDERS}
    floor = float(np.median(per_pose[FLOOR]))
    rows = []
    for name in CONTENDERS:
        row = {"name": name, "poses": n, **summarize(per_pose[name], floor)}
        row["poses_per_s"] = 1.0 / row["median_s"]
        row["cpu_poses_per_s"] = n / float(np.median(cpu[name]))
        rows.append(row)
    print_table(
        f"Per pose (median over {repeats} calls on {n:,} poses)",
        rows,
        extra=[("poses_per_s", "poses/s", ",.0f"), ("cpu_poses_per_s", "/CPU-s", ",.0f")],
    )

    # CPU time: on a shared machine the wall time also counts other jobs' time slices
    one_pass_gain = float(np.median(cpu[TWO_PASSES]) / np.median(cpu[ONE_PASS]))
    print(f"usable_and_proba: {one_pass_gain:.2f}x the speed of its two calls (CPU medians)")

    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        src, out, model = (
            scratch / "poses.parquet",
            scratch / "states.parquet",
            scratch / "model.skops",
        )
        started = time.perf_counter()
        stream_videos = max(n_stream // VIDEO_POSES, 1)
        stream_video_poses = min(VIDEO_POSES, n_stream)
        _write_parquet(src, X_pool, stream_videos, stream_video_poses)
        written = time.perf_counter() - started
        import skcross

        skcross.save_model(pipe, model)
        script = scratch / "skcross_cli.py"
        script.write_text(_CHILD)
        command = [sys.executable, str(script), "predict", str(src), "--out", str(out),
                   "--model", str(model), "--quiet"]  # fmt: skip
        child = run_child(command)
        if child["returncode"] != 0:
            raise RuntimeError(f"skcross predict failed: {child['stderr'][-2000:]}")
        import pyarrow.parquet as pq

        n_out = pq.ParquetFile(out).metadata.num_rows
        streamed = stream_videos * stream_video_poses
        if n_out != streamed:
            raise AssertionError(f"{n_out} output rows for {streamed} poses")
        stream = {
            "poses": streamed,
            "videos": stream_videos,
            "input_mb": src.stat().st_size / 2**20,
            "output_mb": out.stat().st_size / 2**20,
            "write_input_s": written,
            "wall_s": child["wall_s"],
            "poses_per_s": streamed / child["wall_s"],
            "cpu_s": child["cpu_s"],
            "cpu_poses_per_s": streamed / child["cpu_s"],
            "peak_rss_mb": child["peak_rss_mb"],
        }
    print(
        f"\nStreaming {stream['poses']:,} poses ({stream['videos']} videos, Parquet "
        f"{stream['input_mb']:.0f} MiB in, {stream['output_mb']:.0f} MiB out): "
        f"{stream['wall_s']:.1f} s ({stream['cpu_s']:.1f} CPU-s), "
        f"{stream['poses_per_s']:,.0f} poses/s end to end "
        f"({stream['cpu_poses_per_s']:,.0f} per CPU-second), "
        f"peak RSS {stream['peak_rss_mb']:.0f} MiB"
    )
    # per core: poses per CPU-second of the one-thread process (on a shared
    # machine its wall time also counts other jobs' time slices)
    rate = rows[0]["cpu_poses_per_s"]
    targets = [
        target(
            f"skcross predict >= 200k poses/s per core on {n:,} poses",
            rate,
            "poses/CPU-s",
            rate >= 200_000,
        ),
        target(
            f"peak RSS < 1 GiB streaming {stream['poses']:,} poses",
            stream["peak_rss_mb"],
            "MiB",
            stream["peak_rss_mb"] < 1024,
        ),  # fmt: skip
    ]
    print_targets(targets)
    rss = peak_rss_mb()
    print(f"peak RSS of this benchmark process: {rss:.0f} MiB")
    payload = {
        "benchmark": "predict",
        "quick": args.quick,
        "environment": environment(threads),
        "config": {
            "n_poses": n,
            "video_poses": video_poses,
            "repeats": repeats,
            "poses": source,
            "hidden": widths[:-1],
            "floor": FLOOR,
        },
        "rows": rows,
        "one_pass_gain": one_pass_gain,
        "streaming": stream,
        "targets": targets,
        "peak_rss_mb": rss,
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "predict.json", payload)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
