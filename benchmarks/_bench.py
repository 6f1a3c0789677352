"""Shared machinery of the benchmark scripts: threads, data, timing, tables.

Every script times all its contenders in the same run, interleaved (one
block of calls per contender in turn, the order rotating every repeat), so
that load from other processes falls on all of them alike; it reports the
median and spread of the individual calls and each contender's ratio to the
floor (the fastest thing that does the same arithmetic).
"""

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
# benchmark this checkout's skcross, installed or not
sys.path.insert(0, str(REPO_ROOT))

import numpy as np  # noqa: E402

__all__ = [
    "accuracy_by_completeness",
    "base_parser",
    "environment",
    "jaad_alphapose_path",
    "jaad_sample_root",
    "labels_of",
    "peak_rss_mb",
    "pin_threads",
    "print_table",
    "print_targets",
    "raw_poses",
    "run_child",
    "summarize",
    "target",
    "time_interleaved",
    "write_json",
]


def base_parser(description):
    """Options every script has: --quick, --threads, --repeats, --json."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument(
        "--quick", action="store_true", help="tiny sizes: proves the script works (CI)"
    )
    parser.add_argument("--threads", type=int, default=1, help="torch and BLAS threads (default 1)")
    parser.add_argument("--repeats", type=int, default=None, help="interleaved repeats")
    parser.add_argument("--json", type=Path, default=None, help="where to write the results")
    return parser


def accuracy_by_completeness(correct, n_missing):
    """Accuracy overall, on complete poses and on poses missing 2-4 stable
    keypoints (issue 10's measure), from per-pose ``correct`` and the number of
    stable keypoints each pose misses."""
    correct, n_missing = np.asarray(correct), np.asarray(n_missing)
    partial = (n_missing >= 2) & (n_missing <= 4)
    return {
        "accuracy": float(correct.mean()),
        "accuracy_complete": float(correct[n_missing == 0].mean()),
        "accuracy_missing_2_to_4": float(correct[partial].mean()),
    }


def labels_of(classes, scores):
    """The class of each row of ``scores`` (probabilities), None for a row that has
    none (NaN: e.g. ``CrossingStateFilter`` before a track's first usable pose)."""
    labels = np.full(len(scores), None, dtype=object)
    known = np.isfinite(scores).all(axis=1)
    labels[known] = np.asarray(classes)[np.asarray(scores)[known].argmax(axis=1)]
    return labels


def jaad_sample_root(*, quick):
    """The JAAD + OpenPose sample to evaluate on: the shared one beside the checkout
    when it is there, else the trimmed copy in tests/data (always for ``--quick``,
    which the tests run without the shared data)."""
    shared = REPO_ROOT.parent / "shared" / "data" / "jaad-openpose-sample"
    return shared if shared.is_dir() and not quick else REPO_ROOT / "tests" / "data" / "jaad_sample"


def jaad_alphapose_path(*, quick):
    """The real, labelled JAAD + AlphaPose poses: the shared set beside the checkout when it is
    there, else the trimmed copy in tests/data (always for ``--quick``)."""
    shared = REPO_ROOT.parent / "shared" / "data" / "jaad-alphapose" / "poses.parquet"
    trimmed = REPO_ROOT / "tests" / "data" / "jaad_alphapose" / "poses.parquet"
    return shared if shared.is_file() and not quick else trimmed


def pin_threads(n_threads):
    """Pin torch, BLAS and OpenMP to ``n_threads``; returns a description."""
    import torch
    from threadpoolctl import threadpool_limits

    torch.set_num_threads(n_threads)
    # kept alive for the whole process: the limits hold while it exists
    pin_threads.limits = threadpool_limits(limits=n_threads)
    return f"torch.set_num_threads({n_threads}), threadpoolctl limits={n_threads}"


def environment(threads_note):
    """Versions, CPU and load of this run, for the JSON and the header."""
    import sklearn
    import skorch
    import torch

    try:
        load = os.getloadavg()
    except OSError:  # pragma: no cover - not on every platform
        load = None
    return {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "torch": torch.__version__,
        "sklearn": sklearn.__version__,
        "skorch": skorch.__version__,
        "cpu": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "load_average": load,
        "threads": threads_note,
        "timestamp": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def raw_poses(n_samples, *, random_state=0):
    """Raw COCO-18 poses with confidences ``(n, 54)``, labels and groups.

    Uses :func:`skcross.datasets.make_crossing_poses` when the package has
    it; otherwise plausible random skeletons (a body template, random scale,
    position, leg phase and jitter, a few undetected keypoints), which is all
    timing needs. Returns ``(X, y, source)``.
    """
    try:
        from skcross.datasets import make_crossing_poses
    except ImportError:
        make_crossing_poses = None
    if make_crossing_poses is not None:
        X, y, _ = make_crossing_poses(
            n_samples, layout="coco18", with_confidence=True, random_state=random_state
        )
        X = X.to_numpy() if hasattr(X, "to_numpy") else np.asarray(X)
        return X.astype(np.float64), np.asarray(y), "skcross.datasets.make_crossing_poses"
    return (*_template_poses(n_samples, random_state), "random skeletons (benchmarks/_bench.py)")


# COCO-18 body template in pixels at scale 1 (y grows downwards)
_TEMPLATE = np.array(
    [
        [0, -60], [0, -50], [-12, -48], [-15, -30], [-16, -12], [12, -48],
        [15, -30], [16, -12], [-8, 0], [-9, 25], [-10, 50], [8, 0],
        [9, 25], [10, 50], [-3, -63], [3, -63], [-6, -61], [6, -61],
    ],
    dtype=np.float64,
)  # fmt: skip
_KNEES_ANKLES = [9, 10, 12, 13]


def _template_poses(n, seed):
    rng = np.random.RandomState(seed)
    labels = np.array(["C", "LONG", "NC"])[rng.randint(0, 3, n)]
    xy = np.repeat(_TEMPLATE[None], n, axis=0)
    swing = rng.uniform(-12, 12, n) * (labels != "NC")  # walkers spread their legs
    xy[:, _KNEES_ANKLES[:2], 0] += swing[:, None] * [[0.5, 1.0]]
    xy[:, _KNEES_ANKLES[2:], 0] -= swing[:, None] * [[0.5, 1.0]]
    xy[labels == "LONG", :, 0] *= 0.4  # seen from behind: narrow
    xy += rng.normal(0, 1.5, xy.shape)
    xy *= rng.uniform(1, 4, (n, 1, 1))
    xy += rng.uniform([100, 300], [1800, 800], (n, 1, 2))
    conf = rng.uniform(0.4, 1.0, (n, 18, 1))
    conf[rng.rand(n, 18) < 0.03] = 0.0  # undetected: OpenPose writes 0, 0, 0
    xy[conf[..., 0] == 0] = 0.0
    return np.concatenate([xy, conf], axis=2).reshape(n, 54), labels


def time_interleaved(contenders, *, repeats, calls, warmup=1):
    """Time every contender call by call, interleaved over ``repeats``.

    Parameters
    ----------
    contenders : dict of name -> callable
        Each is called without arguments.
    repeats : int
        Rounds; each round runs one block of ``calls`` calls per contender,
        the order rotating from round to round.
    calls : int or dict of name -> int
        Timed calls per block.
    warmup : int
        Untimed calls at the start of every block.

    Returns
    -------
    dict of name -> ndarray of seconds per call
    """
    names = list(contenders)
    samples = {name: [] for name in names}
    for repeat in range(repeats):
        shift = repeat % len(names)
        for name in names[shift:] + names[:shift]:
            fn = contenders[name]
            n_calls = calls[name] if isinstance(calls, dict) else calls
            for _ in range(warmup):
                fn()
            block = np.empty(n_calls)
            clock = time.perf_counter
            for i in range(n_calls):
                start = clock()
                fn()
                block[i] = clock() - start
            samples[name].append(block)
    return {name: np.concatenate(blocks) for name, blocks in samples.items()}


def summarize(seconds, floor_seconds):
    """Median, spread and ratio to the floor of one contender's call times."""
    p10, p25, median, p75, p90 = np.percentile(seconds, [10, 25, 50, 75, 90])
    return {
        "median_s": float(median),
        "p10_s": float(p10),
        "p25_s": float(p25),
        "p75_s": float(p75),
        "p90_s": float(p90),
        "calls": int(len(seconds)),
        "ratio_to_floor": float(median / floor_seconds),
    }


def format_seconds(seconds):
    if seconds < 1e-3:
        return f"{seconds * 1e6:8.1f} µs"
    if seconds < 1:
        return f"{seconds * 1e3:8.2f} ms"
    return f"{seconds:8.2f} s "


def print_table(title, rows, *, extra=()):
    """Print ``rows`` (dicts from :func:`summarize` plus ``name``) as a table.

    ``extra`` adds columns: ``(key, label, format spec)`` triples.
    """
    print(f"\n{title}")
    header = f"{'contender':58s} {'median':>11s} {'p25 - p75':>23s} {'x floor':>8s}"
    for _, label, _ in extra:
        header += f" {label:>10s}"
    print(header)
    print("-" * len(header))
    for row in rows:
        spread = f"{format_seconds(row['p25_s']).strip()} - {format_seconds(row['p75_s']).strip()}"
        line = (
            f"{row['name']:58s} {format_seconds(row['median_s'])} {spread:>23s} "
            f"{row['ratio_to_floor']:8.2f}"
        )
        for key, _, spec in extra:
            line += f" {format(row[key], spec):>10s}"
        print(line)


def target(description, value, unit, met, **extra):
    """One target of the issue, measured: a JSON-ready dict."""
    return {"target": description, "value": float(value), "unit": unit, "met": bool(met), **extra}


def print_targets(targets):
    """Print each target with its measured value and whether it is met."""
    print("\nTargets")
    for entry in targets:
        status = "met" if entry["met"] else "NOT met"
        print(f"  {entry['target']}: {entry['value']:,.2f} {entry['unit']} -> {status}")


def peak_rss_mb():
    """Peak resident set size of this process so far, in MiB."""
    return _rss_mb(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)


# A minimal Python that starts the command and reports the command's own
# rusage. Linux carries the peak RSS of the process that execs a command over
# into the command's ru_maxrss, so a big benchmark process would inflate its
# children's figures; this launcher is about 10 MiB.
_LAUNCHER = """
import json, os, sys
pid = os.posix_spawn(sys.argv[2], sys.argv[2:], os.environ)
_, status, usage = os.wait4(pid, 0)
with open(sys.argv[1], "w") as report:
    json.dump({"status": status, "ru_maxrss": usage.ru_maxrss,
               "cpu_s": usage.ru_utime + usage.ru_stime}, report)
"""


def run_child(argv, *, cwd=REPO_ROOT):
    """Run a command; returns its exit code, wall and CPU time, peak RSS and output.

    The peak RSS is the command's own high-water mark, from ``wait4`` in a
    small launcher process (see ``_LAUNCHER``).
    """
    with (
        tempfile.TemporaryFile("w+") as out,
        tempfile.TemporaryFile("w+") as err,
        tempfile.TemporaryDirectory() as scratch,
    ):
        report_path = Path(scratch) / "rusage.json"
        launcher = [sys.executable, "-S", "-c", _LAUNCHER, str(report_path), *argv]
        start = time.perf_counter()
        subprocess.run(launcher, cwd=cwd, stdout=out, stderr=err, check=False)
        wall = time.perf_counter() - start
        report = json.loads(report_path.read_text())
        out.seek(0)
        err.seek(0)
        return {
            "returncode": os.waitstatus_to_exitcode(report["status"]),
            "wall_s": wall,
            "cpu_s": report["cpu_s"],
            "peak_rss_mb": _rss_mb(report["ru_maxrss"]),
            "stdout": out.read(),
            "stderr": err.read(),
        }


def _rss_mb(ru_maxrss):
    # kilobytes on Linux, bytes on macOS
    return ru_maxrss / 2**20 if sys.platform == "darwin" else ru_maxrss / 1024


def write_json(path, payload):
    """Write the results through a temporary name and a rename (creating the
    directory): an interrupted run leaves the last results file whole."""
    from skcross._io import atomic_output

    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(payload, indent=2, default=str) + "\n")
    print(f"\nwrote {path}")
