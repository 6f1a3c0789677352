"""Track-model variants against the HMM and the current track model, by grouped CV inside train.

Issue 19's open goals (0.90 per-frame balanced accuracy, < 1 false switch per
100 frames) asked for three more designs, each scored out of fold by
``GroupKFold(5)`` by video on the JAAD train tracks (never on val), over the same
out-of-fold per-pose probabilities (``jaad_track_table``, cached once with
``--cache``):

- ``per_pose``: the argmax of the per-pose probabilities;
- ``hmm``: ``CrossingStateFilter``, its switch probability chosen on each
  fold's fit videos (:data:`HMM_GRID`);
- ``track``: ``TrackStateClassifier`` with ``eval_track_model.py``'s choice
  (:data:`TRACK_PARAMS`), and with larger decision margins (:data:`MARGIN_TRADE`);
- ``calibrated_hmm``: a multinomial logistic on the log-probabilities
  (temperature and prior correction, class-balanced) fitted on the fit videos,
  class-specific transition probabilities counted on their real label
  transitions (Laplace-smoothed), an evidence exponent (the poses of one track
  are not independent) and a switch-rate scale, both chosen on the fit videos
  (:data:`CHMM_GRID`);
- ``stack``: the track model's features plus the HMM's log filtered belief
  (causal, no fitted parameter), through the same logistic, prior mix and
  hysteresis as ``track``;
- ``gru``: a one-layer GRU (skorch) over per-frame inputs (the per-pose
  log-probabilities, evidence flag and age, track age, the box's lateral speed
  and scale change relative to its height per frame, its aspect ratio: the
  track model's features at a vanishing half-life, so frame gaps are not
  motion), trained on whole fit tracks with a class-balanced loss; causal by
  construction (a GRU cell per frame is the online form); the average of one
  setting's seeds, and that average with the track model's probabilities.

Figures per contender: out-of-fold per-frame balanced accuracy and recalls,
their spread over the folds, label switches on constant stretches per 100
frames and the median response frame (``tte_report``).

    python benchmarks/eval_track_variants.py --cache /tmp/oof.parquet   # ~15 min
    python benchmarks/eval_track_variants.py --quick                     # tests/data: ~15 s
"""

import sys
import time
import warnings
from itertools import product
from pathlib import Path

import numpy as np
import pandas as pd
from _bench import REPO_ROOT, base_parser, environment, jaad_alphapose_path, pin_threads, write_json
from eval_track_model import CLASSES, HMM_GRID, hmm_labels, tte_figures

#: evidence exponent, switch-rate scale and the decision's division by the
#: stationary class frequencies (0: none, 1: all) of the calibrated HMM
CHMM_GRID = {"tau": (0.05, 0.1, 0.2, 0.4, 1.0), "scale": (0.3, 1.0, 3.0), "gamma": (0.0, 1.0),
             "margin": (0.0, 0.2)}  # fmt: skip
#: the track model's parameters eval_track_model.py's grouped CV chose
#: (benchmarks/results/track_model.json; the shipped file has half-lives 1/4/16, margin 0.2)
TRACK_PARAMS = {
    "box": ("xtl", "ytl", "xbr", "ybr"),
    "aspect": True,
    "half_lives": (1, 4, 16, 64),
    "C": 0.01,
    "switch_probability": None,
    "decision_margin": 0.1,
}
STACK_SWITCH = (0.001, 0.01)
#: fixed decision margins of the switches / accuracy trade-off
MARGIN_TRADE = (0.3, 0.4)
#: GRU settings tried ("inputs": "frame" the per-frame inputs, "rich" those plus the
#: track model's multi-horizon features and the HMM's log belief)
GRU_CONFIGS = {
    "gru16": {"hidden": 16, "epochs": 30, "lr": 5e-3, "weight_decay": 1e-4, "inputs": "frame"},
    "gru8_wd": {
        "hidden": 8,
        "epochs": 20,
        "lr": 5e-3,
        "weight_decay": 1e-2,
        "inputs": "frame",
        "seeds": 3,
    },  # fmt: skip
    "gru32_long": {"hidden": 32, "epochs": 60, "lr": 3e-3, "weight_decay": 1e-3, "inputs": "frame"},
    "gru8_rich": {"hidden": 8, "epochs": 20, "lr": 5e-3, "weight_decay": 1e-2, "inputs": "rich"},
    "gru8_wd3": {"hidden": 8, "epochs": 20, "lr": 5e-3, "weight_decay": 3e-2, "inputs": "frame"},
    "gru16_wd": {"hidden": 16, "epochs": 20, "lr": 5e-3, "weight_decay": 1e-2, "inputs": "frame"},
    "gru4_wd": {"hidden": 4, "epochs": 20, "lr": 5e-3, "weight_decay": 1e-2, "inputs": "frame"},
}
GRU_BATCH = 16


def load_table(cache, quick):
    """The train rows of ``jaad_track_table`` sorted by track and frame (cached)."""
    from skcross.tracking.build_track_model import jaad_track_table

    if cache is not None and Path(cache).is_file():
        table = pd.read_parquet(cache)
    else:
        path = jaad_alphapose_path(quick=quick)
        # --quick: the built-in model's probabilities as they are (no per-pose refits)
        per_pose = "builtin" if quick else "auto"
        table = jaad_track_table(pd.read_parquet(path), folds=5, per_pose=per_pose)
        table.attrs = {}
        if cache is not None:
            table.to_parquet(cache)
    train = table[table["split"] == "train"].sort_values(["track", "frame"], kind="stable")
    return train.reset_index(drop=True)


def fold_ids(train, folds):
    from sklearn.model_selection import GroupKFold

    out = np.empty(len(train), dtype=np.intp)
    for i, (_, held) in enumerate(GroupKFold(folds).split(train, groups=train["video"])):
        out[held] = i
    return out


def scores(train, predicted, fold):
    """Out-of-fold scores, their spread over folds, switches and response frames."""
    from skcross.tracking.build_track_model import frame_scores

    labels = train["label"].to_numpy(dtype=object)
    overall = frame_scores(labels, predicted)
    with warnings.catch_warnings():  # a fold without some class's videos
        warnings.simplefilter("ignore", UserWarning)
        per_fold = [frame_scores(labels[fold == i], predicted[fold == i]) for i in np.unique(fold)]
    bal = [f["balanced_accuracy"] for f in per_fold]
    tte = tte_figures(train, predicted)
    return {
        **overall,
        "fold_balanced_accuracy": bal,
        "fold_std": float(np.std(bal)),
        "switches_per_100": tte["switches_per_100"],
        "rf_median": tte["rf_median"],
        "n_transitions_within": tte["n_within"],
        "n_sequences": tte["n_sequences"],
    }


def _video_counts(train, predicted):
    """Per video: labelled frames and correct ones, by class (no state: wrong)."""
    labels = train["label"].to_numpy(dtype=object)
    video = pd.factorize(train["video"])[0]
    known = ~pd.isna(labels)
    index = {c: i for i, c in enumerate(CLASSES)}
    y = np.array([index[v] for v in labels[known]])
    right = (predicted[known] == labels[known]).astype(float)
    v = video[known]
    total = np.zeros((video.max() + 1, len(CLASSES)))
    correct = np.zeros_like(total)
    np.add.at(total, (v, y), 1.0)
    np.add.at(correct, (v, y), right)
    return total, correct


def paired_difference(train, fold, a, b, n_boot=2000, seed=0):
    """Balanced accuracy of ``a`` minus ``b``: overall, per fold, and a paired
    bootstrap over videos (90 % interval)."""
    ta, ca = _video_counts(train, a)
    _, cb = _video_counts(train, b)

    def bal(weights):
        t = weights @ ta
        return np.nanmean((weights @ ca) / t, axis=-1) - np.nanmean((weights @ cb) / t, axis=-1)

    n = len(ta)
    rng = np.random.default_rng(seed)
    weights = np.stack([np.bincount(rng.integers(0, n, n), minlength=n) for _ in range(n_boot)])
    with np.errstate(invalid="ignore", divide="ignore"):
        boot = bal(weights.astype(float))
    video = pd.factorize(train["video"])[0]
    folds = []
    for i in np.unique(fold):
        w = np.zeros(n)
        w[np.unique(video[fold == i])] = 1.0
        with np.errstate(invalid="ignore", divide="ignore"):
            folds.append(float(bal(w)))
    return {
        "mean": float(bal(np.ones(n))),
        "folds": folds,
        "fold_min": min(folds),
        "fold_max": max(folds),
        "ci90": np.nanpercentile(boot, [5, 95]).tolist(),
    }


def paired_report(train, fold, predictions, width=22):
    """Each contender's :func:`paired_difference` with the HMM and the track model
    (those of ``predictions`` that ran), printed a line each."""
    paired = {}
    for name in predictions:
        paired[name] = {b: paired_difference(train, fold, predictions[name], predictions[b])
                        for b in ("hmm", "track") if b in predictions and b != name}  # fmt: skip
        text = "; ".join(
            f"vs {b} {d['mean']:+.3f} (folds {d['fold_min']:+.3f}..{d['fold_max']:+.3f}, "
            f"video bootstrap 90% {d['ci90'][0]:+.3f}..{d['ci90'][1]:+.3f})"
            for b, d in paired[name].items()
        )
        print(f"{name:{width}s} {text}")
    return paired


def write_results(args, train, folds, threads, started, **entries):
    """Write a run's JSON (``--json``): the fields every run over ``train``'s folds has,
    and ``entries``."""
    payload = {
        "quick": args.quick,
        "n_train_rows": len(train),
        "folds": f"GroupKFold({folds}) by video, train split only",
        "track_params": {
            k: list(v) if isinstance(v, tuple) else v for k, v in TRACK_PARAMS.items()
        },  # fmt: skip
        **entries,
        "environment": environment(threads),
        "seconds": time.perf_counter() - started,
        "repo": str(REPO_ROOT.name),
    }
    if args.json:
        write_json(args.json, payload)


def balanced(labels, predicted):
    from skcross.tracking.build_track_model import frame_scores

    with warnings.catch_warnings():  # "none" (no state) is a prediction, never a label
        warnings.simplefilter("ignore", UserWarning)
        return frame_scores(labels, predicted)["balanced_accuracy"]


# ---- the HMM and its calibrated variant ---------------------------------------------


def per_pose_labels(train):
    from _bench import labels_of

    return labels_of(CLASSES, train[[f"p_{c}" for c in CLASSES]].to_numpy())


def hmm_oof(train, fold):
    """CrossingStateFilter with the switch probability of each fold's fit videos."""
    labels = train["label"].to_numpy(dtype=object)
    by_s = {s: hmm_labels(train, s) for s in HMM_GRID}
    out = np.full(len(train), None, dtype=object)
    for i in np.unique(fold):
        fit = fold != i
        best = max(HMM_GRID, key=lambda s: balanced(labels[fit], by_s[s][fit]))
        out[~fit] = by_s[best][~fit]
    return out


def _track_steps(train):
    """Rows grouped by position within their track: (rows, previous row) per step."""
    code = pd.factorize(train["track"])[0]
    starts = np.r_[True, code[1:] != code[:-1]]
    start_row = np.maximum.accumulate(np.where(starts, np.arange(len(code)), 0))
    rank = np.arange(len(code)) - start_row
    order = np.argsort(rank, kind="stable")
    bounds = np.r_[0, np.flatnonzero(np.diff(rank[order])) + 1, len(order)]
    return code, [order[lo:hi] for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]


def hmm_filter(likelihood, transition, steps, code):
    """Forward filter with a general transition matrix (rows: from); NaN rows carry the
    prediction; no belief before a track's first evidence."""
    n, k = likelihood.shape
    state = np.full((code.max() + 1, k), np.nan)
    out = np.full((n, k), np.nan)
    known = np.isfinite(likelihood).all(axis=1)
    for rows in steps:
        t = code[rows]
        prev = state[t]
        first = np.isnan(prev[:, 0])
        pred = np.where(first[:, None], 1.0 / k, np.nan_to_num(prev) @ transition)
        post = pred * np.where(known[rows, None], likelihood[rows], 1.0)
        post /= post.sum(axis=1, keepdims=True)
        post[first & ~known[rows]] = np.nan
        state[t] = post
        out[rows] = post
    return out


def counted_transitions(train, rows):
    """Label transition matrix (C, NC, LONG) between consecutive frames of ``rows``'
    tracks, Laplace-smoothed."""
    t = train.iloc[rows]
    same = (t["track"].to_numpy()[1:] == t["track"].to_numpy()[:-1]) & (
        np.diff(t["frame"].to_numpy()) == 1
    )
    a, b = t["label"].to_numpy()[:-1][same], t["label"].to_numpy()[1:][same]
    counts = np.ones((len(CLASSES), len(CLASSES)))
    index = {c: i for i, c in enumerate(CLASSES)}
    for x, y in zip(a, b, strict=True):
        if x in index and y in index:
            counts[index[x], index[y]] += 1
    return counts / counts.sum(axis=1, keepdims=True)


def _scaled(transition, scale):
    off = transition * (1 - np.eye(len(transition))) * scale
    stay = np.clip(1 - off.sum(axis=1), 1e-6, None)
    out = off + np.diag(stay)
    return out / out.sum(axis=1, keepdims=True)


def _stationary(transition):
    w, v = np.linalg.eig(transition.T)
    pi = np.abs(np.real(v[:, np.argmin(np.abs(w - 1))]))
    return pi / pi.sum()


def calibrated_hmm_oof(train, fold, margins=CHMM_GRID["margin"], grid=CHMM_GRID):
    """The calibrated HMM, every part fitted or chosen on each fold's fit videos (the
    decision margin among ``margins``)."""
    from sklearn.linear_model import LogisticRegression

    labels = train["label"].to_numpy(dtype=object)
    proba = train[[f"p_{c}" for c in CLASSES]].to_numpy()
    known = np.isfinite(proba).all(axis=1)
    logp = np.log(np.clip(np.nan_to_num(proba, nan=1.0 / 3), 1e-6, 1))
    code, steps = _track_steps(train)
    out = np.full(len(train), None, dtype=object)
    chosen = []
    for i in np.unique(fold):
        fit = fold != i
        rows = fit & known & ~pd.isna(labels)
        lr = LogisticRegression(C=1.0, class_weight="balanced", max_iter=1000)
        lr.fit(logp[rows], labels[rows].astype(str))
        order = [list(lr.classes_).index(c) for c in CLASSES]
        q = lr.predict_proba(logp)[:, order]
        q[~known] = np.nan
        base = counted_transitions(train, np.flatnonzero(fit))
        best, best_score, best_labels = None, -1.0, None
        for tau, scale, gamma in product(grid["tau"], grid["scale"], grid["gamma"]):
            transition = _scaled(base, scale)
            belief = hmm_filter(q**tau, transition, steps, code)
            decided = belief / _stationary(transition) ** gamma
            decided /= decided.sum(axis=1, keepdims=True)
            for margin in margins:
                lab = decide(train, decided, margin)
                s = balanced(labels[fit], lab[fit])
                if s > best_score:
                    best, best_score, best_labels = (tau, scale, gamma, margin), s, lab
        out[~fit] = best_labels[~fit]
        chosen.append({**dict(zip(CHMM_GRID, best, strict=True)),
                       "stay": np.diag(base).tolist()})  # fmt: skip
    return out, chosen


# ---- the track model and stacking ---------------------------------------------------


def track_oof(train, fold, params):
    from skcross.tracking import TrackStateClassifier

    out = np.full(len(train), None, dtype=object)
    for i in np.unique(fold):
        fit = fold != i
        model = TrackStateClassifier(**params).fit(train[fit], train["label"][fit])
        out[~fit] = model.predict(train[~fit])
    return out


def track_oof_proba(train, fold, params):
    """The track model's out-of-fold probabilities, columns in the order of CLASSES."""
    from skcross.tracking import TrackStateClassifier

    out = np.full((len(train), len(CLASSES)), np.nan)
    for i in np.unique(fold):
        fit = fold != i
        model = TrackStateClassifier(**params).fit(train[fit], train["label"][fit])
        p = model.predict_proba(train[~fit])
        out[~fit] = p[:, [list(model.classes_).index(c) for c in CLASSES]]
    return out


def _track_features(train, params):
    from skcross.tracking import TrackStateClassifier

    model = TrackStateClassifier(**params)
    model._validate_params()
    features, ages = model._features(*model._read(train, reset=True))
    return model, features, ages


def stack_oof(train, fold, params, extra, sample_weight=None):
    """The track model's logistic, prior mix and hysteresis over its features plus
    ``extra`` columns (``None``: the track model itself, a check of this path);
    ``sample_weight``: per-row weights of the fit, already class-balanced (then no
    ``class_weight``)."""
    from sklearn.linear_model import LogisticRegression
    from sklearn.preprocessing import StandardScaler

    from skcross.tracking._track_model import _decide

    model, features, ages = _track_features(train, params)
    if extra is not None:
        features = np.concatenate([features, extra], axis=1)
    labels = train["label"].to_numpy(dtype=object)
    state = ages <= model.max_evidence_age
    code = pd.factorize(train["track"])[0]
    starts = np.r_[True, code[1:] != code[:-1]]
    proba = np.full((len(train), len(CLASSES)), np.nan)
    for i in np.unique(fold):
        fit = (fold != i) & state & ~pd.isna(labels)
        scaler = StandardScaler().fit(features[fit])
        balanced = "balanced" if sample_weight is None else None
        lr = LogisticRegression(C=params["C"], class_weight=balanced, max_iter=2000)
        weight = None if sample_weight is None else sample_weight[fit]
        lr.fit(scaler.transform(features[fit]), labels[fit].astype(str), sample_weight=weight)
        held = fold == i
        p = lr.predict_proba(scaler.transform(features[held]))
        proba[held] = p[:, [list(lr.classes_).index(c) for c in CLASSES]]
    weight = 0.5 ** (np.nan_to_num(ages, nan=0.0) / model.evidence_half_life)
    proba = weight[:, None] * proba + (1 - weight[:, None]) / len(CLASSES)
    proba[~state] = np.nan
    index = _decide(proba, starts, params["decision_margin"])
    out = np.full(len(train), None, dtype=object)
    out[index >= 0] = CLASSES[index[index >= 0]]
    return out


def hmm_belief_features(train, s):
    from skcross.tracking import CrossingStateFilter

    proba = train[[f"p_{c}" for c in CLASSES]].to_numpy()
    belief = CrossingStateFilter(switch_probability=s).filter(
        proba, tracks=train["track"], frames=train["frame"]
    )
    return np.log(np.clip(np.nan_to_num(belief, nan=1.0 / 3), 1e-6, 1))


# ---- the GRU --------------------------------------------------------------------------


def gru_inputs(train):
    """Per-frame inputs: the track model's features at a vanishing half-life (each row's
    own values: log-probabilities, evidence flag, |lateral speed|, scale change, log
    aspect, log1p evidence and track age)."""
    params = {**TRACK_PARAMS, "half_lives": (1e-3,)}
    model, features, ages = _track_features(train, params)
    names = model._feature_names()
    keep = [j for j, n in enumerate(names) if not n.startswith("abs_mean_vx")]  # = mean_abs
    return features[:, keep], ages, model.max_evidence_age


class GRUTagger(__import__("torch").nn.Module):
    """A one-layer GRU and a linear read-out per frame: logits (tracks, classes, frames)."""

    def __init__(self, n_inputs, hidden, n_classes=3):
        import torch

        super().__init__()
        self.gru = torch.nn.GRU(n_inputs, hidden, batch_first=True)
        self.out = torch.nn.Linear(hidden, n_classes)

    def forward(self, x, lengths):
        import torch.nn.functional as F

        width = x.shape[1]
        x = x[:, : int(lengths.max())]  # a causal GRU: padding after a track changes nothing
        logits = self.out(self.gru(x)[0]).transpose(1, 2)
        return F.pad(logits, (0, width - logits.shape[2]))


class BucketSampler:
    """Batches of tracks of similar length (less padding), in a seeded random order."""

    def __init__(self, lengths, batch, seed):
        order = np.argsort(lengths, kind="stable")
        self.batches = [order[i : i + batch].tolist() for i in range(0, len(order), batch)]
        self.rng = np.random.default_rng(seed)

    def __iter__(self):
        return iter([self.batches[i] for i in self.rng.permutation(len(self.batches))])

    def __len__(self):
        return len(self.batches)


def _sequences(code, rows, X, y):
    """Padded (tracks, frames, features) and (tracks, frames) targets (-100: ignored)."""
    tracks = np.unique(code[rows])
    lengths = np.array([np.sum(code[rows] == t) for t in tracks])
    T = lengths.max()
    xs = np.zeros((len(tracks), T, X.shape[1]), dtype=np.float32)
    ys = np.full((len(tracks), T), -100, dtype=np.int64)
    where = []
    for i, t in enumerate(tracks):
        r = rows[code[rows] == t]
        xs[i, : len(r)] = X[r]
        ys[i, : len(r)] = y[r]
        where.append(r)
    return xs, ys, lengths, where


def gru_oof(train, fold, config, seed=0):
    import torch
    from skorch import NeuralNet

    X, ages, horizon = gru_inputs(train)
    if config["inputs"] == "rich":
        _, track_features, _ = _track_features(train, TRACK_PARAMS)
        X = np.concatenate([X, track_features, hmm_belief_features(train, 0.001)], axis=1)
    labels = train["label"].to_numpy(dtype=object)
    state = ages <= horizon
    target = np.full(len(train), -100, dtype=np.int64)
    good = state & ~pd.isna(labels)
    target[good] = [list(CLASSES).index(v) for v in labels[good]]
    code = pd.factorize(train["track"])[0]
    proba = np.full((len(train), len(CLASSES)), np.nan)
    online_gap = 0.0
    for i in np.unique(fold):
        fit = np.flatnonzero(fold != i)
        mean, std = X[fit].mean(axis=0), X[fit].std(axis=0) + 1e-6
        Z = (X - mean) / std
        xs, ys, lengths, _ = _sequences(code, fit, Z, target)
        counts = np.bincount(ys[ys >= 0], minlength=len(CLASSES))
        weight = torch.tensor(counts.sum() / (len(CLASSES) * counts), dtype=torch.float32)
        torch.manual_seed(seed)
        net = NeuralNet(
            GRUTagger,
            module__n_inputs=X.shape[1],
            module__hidden=config["hidden"],
            criterion=torch.nn.CrossEntropyLoss,
            criterion__weight=weight,
            criterion__ignore_index=-100,
            optimizer=torch.optim.Adam,
            optimizer__weight_decay=config["weight_decay"],
            lr=config["lr"],
            max_epochs=config["epochs"],
            batch_size=1,
            iterator_train__batch_sampler=BucketSampler(lengths, GRU_BATCH, seed),
            iterator_train__shuffle=False,
            train_split=None,
            verbose=0,
            device="cpu",
        )
        net.fit({"x": xs, "lengths": lengths}, ys)
        held = np.flatnonzero(fold == i)
        hx, _, hl, where = _sequences(code, held, Z, target)
        with torch.no_grad():
            logits = net.module_(torch.from_numpy(hx), torch.from_numpy(hl))
            p = torch.softmax(logits, dim=1).numpy()  # (tracks, classes, frames)
        for j, r in enumerate(where):
            proba[r] = p[j, :, : len(r)].T
        online_gap = max(online_gap, _online_difference(net.module_, hx[0, : hl[0]], p[0]))
    proba[~state] = np.nan
    return proba, online_gap


def _online_difference(module, x, batch):
    """Max |one GRU cell step per frame - the batch output| of one track (causal, bounded
    memory: the online form is a cell and its hidden state)."""
    import torch

    cell = torch.nn.GRUCell(module.gru.input_size, module.gru.hidden_size)
    cell.weight_ih.data, cell.weight_hh.data = module.gru.weight_ih_l0, module.gru.weight_hh_l0
    cell.bias_ih.data, cell.bias_hh.data = module.gru.bias_ih_l0, module.gru.bias_hh_l0
    h = torch.zeros(1, module.gru.hidden_size)
    gap = 0.0
    with torch.no_grad():
        for t, row in enumerate(torch.from_numpy(x)):
            h = cell(row[None], h)
            p = torch.softmax(module.out(h), dim=1)[0].numpy()
            gap = max(gap, float(np.abs(p - batch[:, t]).max()))
    return gap


def decide(train, proba, margin):
    from skcross.tracking._track_model import _decide

    code = pd.factorize(train["track"])[0]
    index = _decide(proba, np.r_[True, code[1:] != code[:-1]], margin)
    out = np.full(len(train), None, dtype=object)
    out[index >= 0] = CLASSES[index[index >= 0]]
    return out


def add_cache_option(parser):
    """``--cache``: the per-pose table :func:`load_table` reads or writes."""
    parser.add_argument(
        "--cache",
        type=Path,
        default=None,
        help="the per-pose table (parquet): written by the first run, read by later ones "
        "(--quick's holds the built-in model's probabilities, not out-of-fold ones)",
    )


def main(argv=None):
    parser = base_parser(__doc__.splitlines()[0])
    add_cache_option(parser)
    parser.add_argument("--skip", nargs="*", default=(), help="contenders not to run")
    parser.add_argument("--gru", nargs="*", default=None, help="GRU configs (default all)")
    args = parser.parse_args(argv)
    threads = pin_threads(args.threads)
    # "none" (a row without state) is a prediction, never a label
    warnings.filterwarnings("ignore", message="y_pred contains classes not in y_true")
    sys.path.insert(0, str(Path(__file__).parent))
    started = time.perf_counter()
    train = load_table(args.cache, args.quick)
    folds = 2 if args.quick else 5
    fold = fold_ids(train, folds)
    print(f"{len(train)} train rows, {train['track'].nunique()} tracks, {folds} folds by video")
    results, notes = {}, {}

    def run(name, make):
        if name in args.skip:
            return
        t = time.perf_counter()
        predicted = make()
        results[name] = {**scores(train, predicted, fold), "seconds": time.perf_counter() - t,
                         "predicted": predicted}  # fmt: skip
        r = results[name]
        print(f"{name:22s} bal.acc {r['balanced_accuracy']:.3f} (folds sd {r['fold_std']:.3f}) "
              f"recall {'/'.join(f'{v:.2f}' for v in r['recall'].values())} "
              f"sw/100 {r['switches_per_100']:.2f} RF med {r['rf_median']:g} "
              f"[{r['seconds']:.0f} s]", flush=True)  # fmt: skip

    run("per_pose", lambda: per_pose_labels(train))
    run("hmm", lambda: hmm_oof(train, fold))
    run("track", lambda: track_oof(train, fold, TRACK_PARAMS))
    run("track_same_path", lambda: stack_oof(train, fold, TRACK_PARAMS, None))

    # --quick: one point of each list but the scale (proves the code runs)
    grid = {k: v[:1] if args.quick and k != "scale" else v for k, v in CHMM_GRID.items()}

    def chmm():
        labels, notes["calibrated_hmm"] = calibrated_hmm_oof(train, fold, grid=grid)
        return labels

    run("calibrated_hmm", chmm)
    # fewer switches for some accuracy: larger decision margins, fixed (not chosen)
    for margin in MARGIN_TRADE[:1] if args.quick else MARGIN_TRADE:
        run(
            f"track_margin_{margin:g}",
            lambda m=margin: track_oof(train, fold, {**TRACK_PARAMS, "decision_margin": m}),
        )
        run(
            f"calibrated_hmm_margin_{margin:g}",
            lambda m=(margin,): calibrated_hmm_oof(train, fold, margins=m, grid=grid)[0],
        )
    for s in STACK_SWITCH:
        belief = hmm_belief_features(train, s)
        run(f"stack_hmm_{s:g}", lambda b=belief: stack_oof(train, fold, TRACK_PARAMS, b))
    configs = {k: GRU_CONFIGS[k] for k in args.gru} if args.gru is not None else GRU_CONFIGS
    if args.quick:
        configs = {"gru16": {**GRU_CONFIGS["gru16"], "epochs": 2, "seeds": 2}}
    seeds = {}
    for name, config in configs.items():
        if name in args.skip or "gru" in args.skip:
            continue
        for seed in range(config.get("seeds", 1)):
            tag = name if seed == 0 else f"{name}_seed{seed}"
            t = time.perf_counter()
            proba, notes[f"{tag}_online_max_abs_diff"] = gru_oof(train, fold, config, seed)
            notes[f"{tag}_fit_seconds"] = time.perf_counter() - t
            for margin in (0.0, 0.2):
                run(f"{tag}_margin_{margin:g}", lambda m=margin, p=proba: decide(train, p, m))
            seeds.setdefault(name, []).append(proba)
    # averages: a GRU's seeds, and those with the track model's probabilities
    track_proba = track_oof_proba(train, fold, TRACK_PARAMS) if seeds else None
    for name, probas in seeds.items():
        if len(probas) < 2:
            continue
        mean = np.mean(probas, axis=0)
        both = (mean + track_proba) / 2
        for margin in (0.0, 0.2):
            for tag, p in ((f"{name}_seed_mean", mean), (f"{name}_mean_and_track", both)):
                run(f"{tag}_margin_{margin:g}", lambda m=margin, p=p: decide(train, p, m))
    predictions = {name: r.pop("predicted") for name, r in results.items()}
    paired = paired_report(train, fold, predictions)
    write_results(args, train, folds, threads, started, chmm_grid=grid, gru=GRU_CONFIGS,
                  paired=paired, results=results, notes=notes)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
