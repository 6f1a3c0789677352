"""How long do ``skcross predict`` and ``load_model`` take to start, light form against skops?

Issue 20: ``skcross predict`` on the vendored OpenPose sample (3 videos, 694
detections) should finish in <= 1.5 s wall and ``load_model`` in <= 0.7 s.
A model file holds the compiled predictor's arrays (``predictor.json`` and
``predictor/*.npy``), which ``load_model()`` (by default) and ``skcross
predict`` read with numpy alone; the full pipeline
(``load_model(kind="pipeline")``) comes back through skops (and torch, for the
MLP). Each contender is a fresh Python process, run in
rounds whose order rotates, so both forms see the same machine load; wall
and CPU seconds per run (medians), and each one's ratio to the floor: a
Python that imports numpy and pandas and does nothing else.

Contenders:

- ``skcross predict`` of the sample with the built-in model (its predictor),
  with and without ``--smooth`` (the filter without scikit-learn), and with
  the same model in a file without the predictor members (as files written
  before them are: loaded through skops and compiled);
- ``skcross predict --layout coco18`` of the BODY_25 sample: refused after
  reading the first video, before the model loads;
- ``load_model()`` (the predictor) and ``load_model(kind="pipeline")``.

    python benchmarks/bench_startup.py               # ~1 min
    python benchmarks/bench_startup.py --repeats 9
"""

import os
import sys
import tempfile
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
    run_child,
    target,
    write_json,
)

SAMPLE = REPO_ROOT / "tests" / "data" / "jaad_sample" / "openpose"
FLOOR = "python -c 'import numpy, pandas' [floor]"
PREDICT_GOAL_S = 1.5
LOAD_GOAL_S = 0.7


def contenders(scratch):
    """``{name: argv}`` of every contender, each a fresh Python."""
    from skcross.models import BUILTIN_MODEL
    from skcross.models._files import _without_predictor

    old = _without_predictor(BUILTIN_MODEL, scratch / "no_predictor.skcross")
    python = sys.executable
    predict = [python, "-m", "skcross", "predict", str(SAMPLE), "--quiet"]
    return {
        "skcross predict (the file's predictor: numpy only)": [
            *predict, "--out", str(scratch / "light.csv")
        ],
        "skcross predict --smooth (the predictor and the filter: numpy only)": [
            *predict, "--out", str(scratch / "smooth.csv"), "--smooth"
        ],
        "skcross predict (a file without it: skops + torch)": [
            *predict, "--out", str(scratch / "skops.csv"), "--model", str(old)
        ],
        "skcross predict --layout coco18 (refused)": [
            *predict, "--out", str(scratch / "refused.csv"), "--layout", "coco18"
        ],
        "load_model() (the predictor: numpy only)": [
            python, "-c", "import skcross; skcross.load_model()"
        ],
        "load_model(kind='pipeline') (skops + torch)": [
            python, "-c", "import skcross; skcross.load_model(kind='pipeline')"
        ],
        FLOOR: [python, "-c", "import numpy, pandas"],
    }  # fmt: skip


def run(commands, repeats):
    """Wall and CPU seconds of every command over ``repeats`` rotating rounds."""
    names = list(commands)
    wall = {name: [] for name in names}
    cpu = {name: [] for name in names}
    for repeat in range(repeats):
        shift = repeat % len(names)
        for name in names[shift:] + names[:shift]:
            result = run_child(commands[name])
            refused = "refused" in name
            if (result["returncode"] != 0) != refused:
                raise RuntimeError(f"{name}: exit {result['returncode']}: {result['stderr']}")
            wall[name].append(result["wall_s"])
            cpu[name].append(result["cpu_s"])
    return wall, cpu


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    print(f"threads pinned: {threads}")
    repeats = args.repeats or (1 if args.quick else 7)
    os.environ["PYTHONPATH"] = str(REPO_ROOT)  # this checkout's skcross in every child
    os.environ["OMP_NUM_THREADS"] = str(args.threads)
    with tempfile.TemporaryDirectory() as scratch:
        wall, cpu = run(contenders(Path(scratch)), repeats)
    floor = float(np.median(wall[FLOOR]))
    rows = []
    for name, seconds in wall.items():
        p25, median, p75 = np.percentile(seconds, [25, 50, 75])
        rows.append({
            "name": name, "median_s": float(median), "p25_s": float(p25), "p75_s": float(p75),
            "calls": len(seconds), "ratio_to_floor": float(median / floor),
            "cpu_median_s": float(np.median(cpu[name])),
        })  # fmt: skip
    print_table(
        f"start-up, wall seconds per fresh process ({repeats} rounds, order rotating)",
        rows,
        extra=(("cpu_median_s", "cpu s", ".2f"),),
    )
    by_name = {row["name"]: row for row in rows}
    light = by_name["skcross predict (the file's predictor: numpy only)"]
    smooth = by_name["skcross predict --smooth (the predictor and the filter: numpy only)"]
    heavy = by_name["skcross predict (a file without it: skops + torch)"]
    load_light = by_name["load_model() (the predictor: numpy only)"]
    load_heavy = by_name["load_model(kind='pipeline') (skops + torch)"]
    print(
        f"\nskops path / predictor: predict x{heavy['median_s'] / light['median_s']:.2f}, "
        f"load_model x{load_heavy['median_s'] / load_light['median_s']:.2f} (wall medians)"
    )
    targets = [
        target(f"skcross predict of the sample <= {PREDICT_GOAL_S} s wall", light["median_s"], "s",
               light["median_s"] <= PREDICT_GOAL_S),
        target(f"skcross predict --smooth of the sample <= {PREDICT_GOAL_S} s wall",
               smooth["median_s"], "s", smooth["median_s"] <= PREDICT_GOAL_S),
        target(f"load_model() <= {LOAD_GOAL_S} s wall", load_light["median_s"],
               "s", load_light["median_s"] <= LOAD_GOAL_S),
        target("the predictor starts faster than skops (predict, wall ratio > 1)",
               heavy["median_s"] / light["median_s"], "x",
               heavy["median_s"] > light["median_s"]),
    ]  # fmt: skip
    print_targets(targets)
    payload = {
        "quick": args.quick,
        "environment": environment(threads),
        "config": {"repeats": repeats, "floor": FLOOR, "sample": str(SAMPLE)},
        "rows": rows,
        "targets": targets,
        "peak_rss_mb": peak_rss_mb(),
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "startup.json", payload)


if __name__ == "__main__":
    main()
