"""How long does training the paper's MLP take, and how much memory?

Contenders, all on the same normalized poses with the paper's recipe (SGD
lr 0.2, momentum 0.5, batches of 128, cross-entropy, 50 epochs, 10 % held out
for the validation loss that drives ReduceLROnPlateau(0.5, patience 3)):

- ``PoseMLPClassifier.fit`` (skcross on skorch);
- a stock skorch ``NeuralNetClassifier`` with the same callbacks;
- a hand-written torch loop doing the same epochs, batches and validation:
  the floor;
- scikit-learn's ``MLPClassifier`` with the same widths, SGD settings and
  epochs (it has no validation pass and no plateau scheduler).

The timing fits run in this process, a few epochs each, the contenders
interleaved round by round, so that the load of other processes falls on
all alike (the cost per epoch is what differs; setup is milliseconds). Then
each contender trains once with the full recipe in its own subprocess, which
reports that fit's time and the subprocess's peak RSS. The main job
(``skcross compare``) is run once in a subprocess for its peak RSS.

Run ``python benchmarks/bench_training.py`` (``--quick`` for a smoke run).
"""

import json
import sys
import time
import warnings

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

SKCROSS = "skcross PoseMLPClassifier.fit"
SKORCH = "plain skorch NeuralNetClassifier.fit"
TORCH = "hand-written torch loop [floor]"
SKLEARN = "sklearn MLPClassifier.fit (same widths, no validation)"
#: contender rows, in print order
CONTENDERS = [SKCROSS, SKORCH, TORCH, SKLEARN]
MAIN_JOB = "main job: skcross compare"

LR, MOMENTUM, BATCH, VALID_FRACTION, FACTOR, PATIENCE = 0.2, 0.5, 128, 0.1, 0.5, 3


def training_data(n_samples, seed):
    """Normalized, imputed float32 poses ``(n, 18)`` and string labels."""
    from skcross import make_paper_pipeline

    X, y, source = raw_poses(n_samples, random_state=seed)
    preprocess = make_paper_pipeline()[:-1].set_params(normalize__on_invalid="nan")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        features = preprocess.fit_transform(X)
    return features.astype(np.float32), y, source


def _split(features, codes, seed):
    from sklearn.model_selection import train_test_split

    n_valid = int(np.ceil(VALID_FRACTION * len(codes)))
    return train_test_split(features, codes, test_size=n_valid, random_state=seed, stratify=codes)


def fit_skcross(features, y, hidden, epochs, seed):
    from skcross import PoseMLPClassifier

    PoseMLPClassifier(hidden, max_epochs=epochs, random_state=seed).fit(features, y)


def fit_skorch(features, y, hidden, epochs, seed):
    import torch
    from skorch import NeuralNetClassifier
    from skorch.callbacks import LRScheduler
    from skorch.dataset import Dataset
    from skorch.helper import predefined_split

    from skcross import PoseMLP

    classes, codes = np.unique(y, return_inverse=True)
    X_train, X_valid, y_train, y_valid = _split(features, codes.astype(np.int64), seed)
    torch.manual_seed(seed)
    net = NeuralNetClassifier(
        PoseMLP,
        module__n_features=features.shape[1],
        module__n_classes=len(classes),
        module__hidden_layer_sizes=hidden,
        criterion=torch.nn.CrossEntropyLoss,
        optimizer=torch.optim.SGD,
        optimizer__momentum=MOMENTUM,
        lr=LR,
        batch_size=BATCH,
        max_epochs=epochs,
        train_split=predefined_split(Dataset(X_valid, y_valid)),
        callbacks=[
            LRScheduler(
                torch.optim.lr_scheduler.ReduceLROnPlateau,
                monitor="valid_loss",
                factor=FACTOR,
                patience=PATIENCE,
            )
        ],
        iterator_train__shuffle=True,
        verbose=0,
    )
    net.fit(X_train, y_train)


def fit_torch(features, y, hidden, epochs, seed):
    import torch

    from skcross import PoseMLP

    classes, codes = np.unique(y, return_inverse=True)
    X_train, X_valid, y_train, y_valid = (
        torch.from_numpy(np.ascontiguousarray(a))
        for a in _split(features, codes.astype(np.int64), seed)
    )
    torch.manual_seed(seed)
    module = PoseMLP(features.shape[1], len(classes), hidden)
    optimizer = torch.optim.SGD(module.parameters(), lr=LR, momentum=MOMENTUM)
    scheduler = torch.optim.lr_scheduler.ReduceLROnPlateau(
        optimizer, factor=FACTOR, patience=PATIENCE
    )
    criterion = torch.nn.CrossEntropyLoss()
    generator = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        module.train()
        order = torch.randperm(len(X_train), generator=generator)
        for start in range(0, len(X_train), BATCH):
            rows = order[start : start + BATCH]
            optimizer.zero_grad()
            loss = criterion(module(X_train[rows]), y_train[rows])
            loss.backward()
            optimizer.step()
            loss.item()  # skorch records every batch loss: same sync here
        module.eval()
        total = 0.0
        with torch.no_grad():
            for start in range(0, len(X_valid), BATCH):
                batch = slice(start, start + BATCH)
                loss = criterion(module(X_valid[batch]), y_valid[batch])
                total += loss.item() * len(y_valid[batch])
        scheduler.step(total / len(y_valid))


def fit_sklearn(features, y, hidden, epochs, seed):
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.neural_network import MLPClassifier

    model = MLPClassifier(
        hidden,
        solver="sgd",
        alpha=0.0,
        learning_rate_init=LR,
        momentum=MOMENTUM,
        nesterovs_momentum=False,
        batch_size=BATCH,
        max_iter=epochs,
        n_iter_no_change=epochs + 1,  # never stop early: all epochs, like the others
        random_state=seed,
    )
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        model.fit(features, y)


_FITS = {SKCROSS: fit_skcross, SKORCH: fit_skorch, TORCH: fit_torch, SKLEARN: fit_sklearn}


def worker(args):
    """Child process: build the data, time one fit, print a JSON line."""
    pin_threads(args.threads)
    features, y, _ = training_data(args.n_samples, args.seed)
    fit = _FITS[CONTENDERS[args.worker]]
    # untimed: the first fit pays one-time lazy imports (torch's optimizer
    # hooks import torch._dynamo, about a second) that are not training cost
    fit(features[:256], y[:256], (4, 4), 1, args.seed)
    start = time.perf_counter()
    fit(features, y, tuple(args.hidden), args.epochs, args.seed)
    seconds = time.perf_counter() - start
    print(json.dumps({"fit_s": seconds, "peak_rss_mb": peak_rss_mb()}))
    return 0


def run_main_job(mode):
    """Peak RSS and wall time of ``skcross compare`` in a subprocess."""
    argv = [sys.executable, "-m", "skcross", "compare"] + (["--quick"] if mode == "quick" else [])
    command = "skcross compare" + (" --quick" if mode == "quick" else "")
    if mode == "none":
        return {"name": MAIN_JOB, "command": command, "status": "skipped (--main-job none)"}
    result = run_child(argv)
    row = {
        "name": MAIN_JOB,
        "command": command,
        "returncode": result["returncode"],
        "wall_s": result["wall_s"],
        "peak_rss_mb": result["peak_rss_mb"],
    }
    if result["returncode"] == 0:
        row["status"] = "ok"
    else:
        tail = (result["stderr"].strip().splitlines() or ["no output"])[-1]
        row["status"] = f"failed: {tail}"
    return row


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    parser.add_argument("--worker", type=int, default=None, help=argparse_hidden())
    parser.add_argument(
        "--epochs", type=int, default=None, help="epochs of the full fits (default 50)"
    )
    parser.add_argument(
        "--timing-epochs",
        type=int,
        default=None,
        help="epochs of each interleaved timing fit (default 10)",
    )
    parser.add_argument("--n-samples", type=int, default=None, help="poses (default 12756)")
    parser.add_argument("--hidden", type=int, nargs="+", default=None, help="hidden widths")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--main-job",
        choices=["quick", "full", "none"],
        default=None,
        help="also run skcross compare [--quick] for its peak RSS (default quick; "
        "none with --quick)",
    )
    args = parser.parse_args(argv)
    if args.quick:
        defaults = {"epochs": 2, "timing_epochs": 1, "n_samples": 600, "hidden": [32, 32],
                    "repeats": 1}  # fmt: skip
        main_job = args.main_job or "none"
    else:
        defaults = {"epochs": 50, "timing_epochs": 10, "n_samples": 12756,
                    "hidden": [768, 768], "repeats": 5}  # fmt: skip
        main_job = args.main_job or "quick"
    for key, value in defaults.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    if args.worker is not None:
        return worker(args)

    threads = pin_threads(args.threads)
    hidden = tuple(args.hidden)
    features, y, source = training_data(args.n_samples, args.seed)
    print(f"bench_training: MLP 18 -> {hidden} -> 3 on {args.n_samples} poses from {source}")
    print(
        f"threads pinned: {threads} (here and in every subprocess); {args.repeats} "
        f"interleaved repeats of {args.timing_epochs}-epoch fits, then one "
        f"{args.epochs}-epoch fit per contender in its own subprocess for peak RSS"
    )
    # Timing: fits of a few epochs, interleaved, so that the load of other
    # processes (which drifts over minutes) falls on every contender alike.
    fits = {name: _FITS[name] for name in CONTENDERS}
    for fit in fits.values():  # untimed: one-time lazy imports
        fit(features[:256], y[:256], (4, 4), 1, args.seed)
    samples = time_interleaved(
        {
            name: (lambda fit=fit: fit(features, y, hidden, args.timing_epochs, args.seed))
            for name, fit in fits.items()
        },
        repeats=args.repeats,
        calls=1,
        warmup=0,
    )
    # Memory: the paper's full recipe, one subprocess per contender
    base = [
        sys.executable, __file__, "--threads", str(args.threads), "--epochs", str(args.epochs),
        "--n-samples", str(args.n_samples), "--seed", str(args.seed), "--hidden",
        *map(str, args.hidden),
    ]  # fmt: skip
    full = {}
    for name in CONTENDERS:
        result = run_child(base + ["--worker", str(CONTENDERS.index(name))])
        if result["returncode"] != 0:
            raise RuntimeError(f"{name} failed:\n{result['stderr']}")
        report = json.loads(result["stdout"].strip().splitlines()[-1])
        full[name] = {"full_fit_s": report["fit_s"], "peak_rss_mb": result["peak_rss_mb"]}
        print(f"  {args.epochs}-epoch fit: {name}: {report['fit_s']:.1f} s", flush=True)

    floor = float(np.median(samples[TORCH]))
    rows = []
    for name in CONTENDERS:
        row = {"name": name, **summarize(samples[name], floor), **full[name]}
        # the same round's floor ran minutes apart at most: a paired ratio
        row["paired_ratio_to_floor"] = float(np.median(samples[name] / samples[TORCH]))
        rows.append(row)
    print_table(
        f"Training, {args.timing_epochs}-epoch fits x {args.repeats} interleaved; "
        f"then one {args.epochs}-epoch fit each",
        rows,
        extra=[("full_fit_s", f"{args.epochs} ep. s", ".2f"), ("peak_rss_mb", "RSS MiB", ".0f")],
    )
    ratio = rows[0]["ratio_to_floor"]
    paired = rows[0]["paired_ratio_to_floor"]
    targets = [
        target(
            "PoseMLPClassifier.fit <= 1.2x hand-written torch loop",
            ratio,
            "x",
            ratio <= 1.2,
            paired_value=paired,
        )
    ]
    print_targets(targets)
    print(f"  (the same ratio paired round by round: {paired:.2f} x)")
    main_row = run_main_job(main_job)
    if "peak_rss_mb" in main_row:
        print(
            f"\nPeak RSS: {main_row['command']}: {main_row['peak_rss_mb']:.0f} MiB in "
            f"{main_row['wall_s']:.1f} s ({main_row['status']})"
        )
    else:
        print(f"\nPeak RSS: {main_row['command']}: {main_row['status']}")
    rss = peak_rss_mb()
    print(f"peak RSS of this benchmark process (all timing fits): {rss:.0f} MiB")
    payload = {
        "benchmark": "training",
        "quick": args.quick,
        "environment": environment(threads),
        "config": {
            "hidden_layer_sizes": args.hidden,
            "epochs": args.epochs,
            "timing_epochs": args.timing_epochs,
            "n_samples": args.n_samples,
            "repeats": args.repeats,
            "poses": source,
            "floor": TORCH,
        },
        "rows": rows,
        "targets": targets,
        "main_job": main_row,
        "peak_rss_mb": rss,
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "training.json", payload)
    return 0


def argparse_hidden():
    import argparse

    return argparse.SUPPRESS


if __name__ == "__main__":
    raise SystemExit(main())
