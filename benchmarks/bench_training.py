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

Each fit runs in its own subprocess, the contenders interleaved, so that
each reports its own peak RSS. The main job (``skcross compare``) is run
once in a subprocess for its peak RSS.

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
    raw_poses,
    run_child,
    summarize,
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
    parser.add_argument("--epochs", type=int, default=None, help="epochs (default 50)")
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
        defaults = {"epochs": 2, "n_samples": 600, "hidden": [32, 32], "repeats": 1}
        main_job = args.main_job or "none"
    else:
        defaults = {"epochs": 50, "n_samples": 12756, "hidden": [768, 768], "repeats": 3}
        main_job = args.main_job or "quick"
    for key, value in defaults.items():
        if getattr(args, key) is None:
            setattr(args, key, value)
    if args.worker is not None:
        return worker(args)

    threads = (
        f"each fit in a subprocess with torch.set_num_threads({args.threads}), "
        f"threadpoolctl limits={args.threads}"
    )
    _, _, source = raw_poses(2, random_state=0)
    print(
        f"bench_training: MLP 18 -> {tuple(args.hidden)} -> 3, {args.epochs} epochs, "
        f"{args.n_samples} poses from {source}"
    )
    print(f"threads pinned: {threads}; {args.repeats} interleaved repeats")
    base = [
        sys.executable, __file__, "--threads", str(args.threads), "--epochs", str(args.epochs),
        "--n-samples", str(args.n_samples), "--seed", str(args.seed), "--hidden",
        *map(str, args.hidden),
    ]  # fmt: skip
    samples = {name: [] for name in CONTENDERS}
    rss = {name: [] for name in CONTENDERS}
    for repeat in range(args.repeats):
        shift = repeat % len(CONTENDERS)
        for name in CONTENDERS[shift:] + CONTENDERS[:shift]:
            result = run_child(base + ["--worker", str(CONTENDERS.index(name))])
            if result["returncode"] != 0:
                raise RuntimeError(f"{name} failed:\n{result['stderr']}")
            report = json.loads(result["stdout"].strip().splitlines()[-1])
            samples[name].append(report["fit_s"])
            rss[name].append(result["peak_rss_mb"])
            print(f"  repeat {repeat + 1}: {name}: {report['fit_s']:.2f} s", flush=True)
    floor = float(np.median(samples[TORCH]))
    rows = []
    for name in CONTENDERS:
        row = {"name": name, **summarize(np.array(samples[name]), floor)}
        row["peak_rss_mb"] = float(np.max(rss[name]))
        rows.append(row)
    print_table(
        f"Training, {args.epochs} epochs on {args.n_samples} poses, {args.repeats} repeats",
        rows,
        extra=[("peak_rss_mb", "RSS MiB")],
    )
    ratio = rows[0]["median_s"] / floor
    targets = [
        {
            "target": "PoseMLPClassifier.fit <= 1.2x hand-written torch loop",
            "value": ratio,
            "unit": "x",
            "met": ratio <= 1.2,
        }
    ]
    print(
        f"\nTarget: {targets[0]['target']}: {ratio:.2f} x -> "
        f"{'met' if targets[0]['met'] else 'NOT met'}"
    )
    main_row = run_main_job(main_job)
    if "peak_rss_mb" in main_row:
        print(
            f"\nPeak RSS: {main_row['command']}: {main_row['peak_rss_mb']:.0f} MiB in "
            f"{main_row['wall_s']:.1f} s ({main_row['status']})"
        )
    else:
        print(f"\nPeak RSS: {main_row['command']}: {main_row['status']}")
    payload = {
        "benchmark": "training",
        "quick": args.quick,
        "environment": environment(threads),
        "config": {
            "hidden_layer_sizes": args.hidden,
            "epochs": args.epochs,
            "n_samples": args.n_samples,
            "repeats": args.repeats,
            "poses": source,
            "floor": TORCH,
        },
        "rows": rows,
        "targets": targets,
        "main_job": main_row,
        "peak_rss_mb_orchestrator": peak_rss_mb(),
    }
    write_json(args.json or REPO_ROOT / "benchmarks" / "results" / "training.json", payload)
    return 0


def argparse_hidden():
    import argparse

    return argparse.SUPPRESS


if __name__ == "__main__":
    raise SystemExit(main())
