"""PoseMLPClassifier: the paper's shallow MLP, trained with skorch."""

import threading
from collections.abc import Mapping
from numbers import Integral, Real

import numpy as np
import torch
from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context
from sklearn.model_selection import train_test_split
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.class_weight import compute_sample_weight
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, column_or_1d, validate_data
from skorch import NeuralNetClassifier
from skorch.callbacks import Callback, LRScheduler, ProgressBar
from skorch.dataset import Dataset
from skorch.helper import predefined_split
from torch import nn

from .._classes import check_class_labels, format_rows, labels_of
from .._version import _VersionedPickleMixin
from ..pose._layouts import STABLE_KEYPOINTS
from ..pose._validation import validate_fitted_input

__all__ = ["PoseMLP", "PoseMLPClassifier"]

# rows per forward pass in predict_proba: bounds memory on huge inputs
_PREDICT_CHUNK = 65536

# The weights (and dropout) draw from torch's process-wide RNG, so seeded fits
# running in concurrent threads (joblib's threading backend, Dask workers with
# several threads) would interleave their draws: one fit at a time seeds it.
_SEEDED_FIT = threading.Lock()


class PoseMLP(nn.Module):
    """Fully connected ReLU network: ``n_features -> hidden layers -> n_classes``.

    Parameters
    ----------
    n_features : int
        Input width (18 for the 9 stable keypoints).
    n_classes : int
        Number of output logits.
    hidden_layer_sizes : tuple of int
        Width of each hidden layer.
    dropout : float
        Dropout probability after each hidden ReLU (0 disables it).
    missing_indicator : bool
        Read missing values: one 0/1 indicator per keypoint (an ``x, y`` pair;
        1.0 where either is NaN) is appended and both coordinates of a
        missing keypoint become 0, so the first Linear layer reads
        ``n_features + n_features // 2`` inputs.
    input_mean, input_scale : sequence of float, optional
        Standardize the inputs first, ``(X - input_mean) / input_scale``
        (kept as buffers); a missing value then reads as 0, the mean.

    Examples
    --------
    >>> import torch
    >>> from skcross import PoseMLP
    >>> module = PoseMLP(n_features=18, n_classes=3, hidden_layer_sizes=(16,))
    >>> module(torch.zeros(4, 18)).shape
    torch.Size([4, 3])
    >>> reader = PoseMLP(n_features=18, hidden_layer_sizes=(16,), missing_indicator=True)
    >>> reader(torch.full((2, 18), float("nan"))).isfinite().all().item()
    True
    """

    #: set by ``input_mean``; a module pickled before it existed does not standardize
    standardize = False

    def __init__(
        self,
        n_features=18,
        n_classes=3,
        hidden_layer_sizes=(768, 768),
        dropout=0.0,
        missing_indicator=False,
        input_mean=None,
        input_scale=None,
    ):
        super().__init__()
        self.missing_indicator = missing_indicator
        self.standardize = input_mean is not None
        if self.standardize:
            self.register_buffer("input_mean", torch.tensor(input_mean, dtype=torch.float32))
            self.register_buffer("input_scale", torch.tensor(input_scale, dtype=torch.float32))
        width = n_features + (n_features // 2 if missing_indicator else 0)
        layers = []
        for size in hidden_layer_sizes:
            layers += [nn.Linear(width, size), nn.ReLU()]
            if dropout:
                layers.append(nn.Dropout(dropout))
            width = size
        layers.append(nn.Linear(width, n_classes))
        self.layers = nn.Sequential(*layers)

    def forward(self, X):
        """Return the logits of a batch.

        Parameters
        ----------
        X : torch.Tensor of shape (n_samples, n_features)
            Input features (NaN for a missing value with
            ``missing_indicator=True``).

        Returns
        -------
        torch.Tensor of shape (n_samples, n_classes)
            Unnormalized class scores.
        """
        if self.standardize:
            X = (X - self.input_mean) / self.input_scale
        if self.missing_indicator:
            missing = torch.isnan(X).view(len(X), -1, 2).any(dim=2)
            # a keypoint with one coordinate missing is missing as a whole
            pairs = missing.repeat_interleave(2, dim=1)
            X = torch.cat([torch.where(pairs, torch.zeros_like(X), X), missing.to(X.dtype)], dim=1)
        return self.layers(X)


class _TrainingInterrupted(BaseException):
    """Carries a KeyboardInterrupt out of skorch's ``partial_fit``, which catches
    KeyboardInterrupt around its fit loop and returns as if training had finished.
    A BaseException, like KeyboardInterrupt, so no ``except Exception`` holds it."""


def make_pose_net(module_params, n_classes, device, **net_params):
    """The skorch net around a :class:`PoseMLP`: how fit builds it and a model file restores it.

    Parameters
    ----------
    module_params : dict
        The arguments of :class:`PoseMLP` (``n_features``, ``n_classes``, ...).
    n_classes : int
        The classes the net tells apart, encoded ``0 .. n_classes - 1`` (the
        loss is cross-entropy).
    device : str
        Torch device.
    **net_params
        Further arguments of :class:`skorch.NeuralNetClassifier`: fit's
        training recipe (optimizer, batches, callbacks, ...); a restored net
        only predicts and needs none.

    Returns
    -------
    skorch.NeuralNetClassifier
        Not initialized.
    """
    return _PoseNet(
        PoseMLP,
        **{f"module__{name}": value for name, value in module_params.items()},
        criterion=nn.CrossEntropyLoss,
        criterion__reduction="none",
        classes=list(range(n_classes)),
        device=device,
        **net_params,
    )


#: the key of the training poses in a weighted fit's ``X`` dict (PoseMLP's argument)
_POSES = "X"
#: the key of the per-pose weights in a weighted fit's ``X`` dict
_WEIGHTS = "sample_weight"


class _PoseNet(NeuralNetClassifier):
    """skorch's classifier with per-pose weights in the loss, as skorch documents
    sample weights: the criterion does not reduce (``criterion__reduction="none"``),
    the weights ride along with the poses in an ``X`` dict
    (``{"X": poses, "sample_weight": weights}``) and :meth:`get_loss` takes the
    weighted mean. Unweighted input (a plain array) gets the plain mean, the
    loss of ``nn.CrossEntropyLoss()``; :meth:`infer` hands the module the poses
    alone.

    Its public ``fit_loop`` lets Ctrl-C through: skorch (``NeuralNet.partial_fit``)
    stops training on KeyboardInterrupt and returns normally, leaving a
    half-trained net that looks fitted; here it raises :class:`_TrainingInterrupted`
    instead, which :meth:`PoseMLPClassifier.fit` turns back into a KeyboardInterrupt."""

    def fit_loop(self, X, y=None, epochs=None, **fit_params):
        try:
            return super().fit_loop(X, y, epochs, **fit_params)
        except KeyboardInterrupt:
            raise _TrainingInterrupted from None

    def infer(self, x, **fit_params):
        if isinstance(x, Mapping):
            x = x[_POSES]
        return super().infer(x, **fit_params)

    def get_loss(self, y_pred, y_true, X=None, training=False):
        losses = super().get_loss(y_pred, y_true, X=X, training=training)
        if isinstance(X, Mapping) and _WEIGHTS in X:
            weights = torch.as_tensor(X[_WEIGHTS], dtype=losses.dtype, device=losses.device)
            return (weights * losses).mean()
        return losses.mean()


# Stable keypoints (in ``STABLE_KEYPOINTS`` order) an occluder hides from the
# feet up: reach 1 the ankles, 2 also the knees, 3 also the hips.
_BOTTOM_UP = tuple(
    tuple(STABLE_KEYPOINTS.index(f"{side}_{joint}") for side in "rl")
    for joint in ("ankle", "knee", "hip")
)


class _KeypointDropout:
    """Hide keypoints of training poses (set them to NaN) as a pose estimator would.

    Two kinds of hiding, drawn anew for each pose of each batch:

    - independent: each keypoint (an ``x, y`` pair) with probability ``rate``;
    - occlusion (only for the 9 stable keypoints, in ``STABLE_KEYPOINTS``
      order): with probability ``occlusion_rate`` an occluder hides the body
      from the feet up -- the ankles, the knees too, or the hips too (each
      reach 1/3) -- on both legs, or on one leg (a third of the occluders,
      either side), the way parked cars and the image border hide people.

    Parameters
    ----------
    rate, occlusion_rate : float
        Probabilities in [0, 1).
    generator : torch.Generator
        The source of every draw, so the global torch RNG is left alone and a
        seeded fit reproduces.
    """

    _ONE_LEG_SHARE = 1 / 3

    def __init__(self, rate, occlusion_rate, generator):
        self.rate = rate
        self.occlusion_rate = occlusion_rate
        self.generator = generator

    def __call__(self, X):
        n = len(X)
        xy = X.reshape(n, -1, 2)
        hidden = torch.zeros(xy.shape[:2], dtype=torch.bool)
        if self.rate:
            hidden |= torch.rand(hidden.shape, generator=self.generator) < self.rate
        if self.occlusion_rate:
            occluded = torch.rand(n, generator=self.generator) < self.occlusion_rate
            reach = torch.randint(1, 4, (n,), generator=self.generator)
            one_leg = torch.rand(n, generator=self.generator) < self._ONE_LEG_SHARE
            side = torch.randint(0, 2, (n,), generator=self.generator)
            for level, joints in enumerate(_BOTTOM_UP, start=1):
                for which, column in enumerate(joints):
                    hit = occluded & (reach >= level) & (~one_leg | (side == which))
                    hidden[:, column] |= hit
        if not hidden.any():
            return X
        xy = xy.clone()
        xy[hidden] = float("nan")
        return xy.reshape(X.shape)


def _mirror_columns():
    """The column order of a left-right mirrored pose of the 9 stable keypoints:
    each right keypoint's ``x, y`` pair swapped with its left twin."""
    names = [
        {"r": "l", "l": "r"}[name[0]] + name[1:] if name[:2] in ("r_", "l_") else name
        for name in STABLE_KEYPOINTS
    ]
    order = [STABLE_KEYPOINTS.index(name) for name in names]
    return [2 * k + axis for k in order for axis in (0, 1)]


class _PoseJitter:
    """Vary training poses the ways real ones vary while their class stays.

    Drawn anew for each pose of each batch, before keypoint dropout:

    - mirror: with probability ``mirror``, flip the pose left-right (x to -x
      about the centre, each right keypoint swapped with its left twin; the
      9 stable keypoints in ``STABLE_KEYPOINTS`` order). A mirrored crossing
      pedestrian crosses the other way: the class is the same;
    - scale: multiply the whole pose by ``exp(N(0, scale_jitter))``, a scale
      estimated too large or too small from a partial pose;
    - noise: add ``N(0, keypoint_noise)`` to each coordinate, a pose
      estimator's error (in units of the normalized pose, about its height).

    Parameters
    ----------
    mirror, scale_jitter, keypoint_noise : float
        As above; 0 switches each off.
    generator : torch.Generator
        The source of every draw.
    """

    def __init__(self, mirror, scale_jitter, keypoint_noise, generator):
        self.mirror = mirror
        self.scale_jitter = scale_jitter
        self.keypoint_noise = keypoint_noise
        self.generator = generator
        self._mirrored = torch.tensor(_mirror_columns())
        self._sign = torch.tensor([-1.0, 1.0] * len(STABLE_KEYPOINTS))

    def __call__(self, X):
        n = len(X)
        if self.mirror:
            flip = torch.rand(n, generator=self.generator) < self.mirror
            if flip.any():
                X = X.clone()
                X[flip] = X[flip][:, self._mirrored] * self._sign.to(X.dtype)
        if self.scale_jitter:
            factor = torch.exp(torch.randn(n, 1, generator=self.generator) * self.scale_jitter)
            X = X * factor.to(X.dtype)
        if self.keypoint_noise:
            X = X + torch.randn(X.shape, generator=self.generator).to(X.dtype) * self.keypoint_noise
        return X


class _Augment:
    """Apply training augmentations in turn (each a callable on a batch)."""

    def __init__(self, steps):
        self.steps = steps

    def __call__(self, X):
        for step in self.steps:
            X = step(X)
        return X


class _StopOnNonFiniteLoss(Callback):
    """Stop ``fit`` with a clear error once an epoch's loss is not finite:
    training has diverged and every later epoch would only carry NaN weights."""

    def on_epoch_end(self, net, **kwargs):
        row = net.history[-1]
        for key in ("train_loss", "valid_loss"):
            if key in row and not np.isfinite(row[key]):
                raise ValueError(
                    f"Training diverged: the {key.replace('_', ' ')} is {row[key]} at epoch "
                    f"{row['epoch']} (learning rate {net.optimizer_.param_groups[0]['lr']:g}); "
                    "lower lr, or check the inputs for huge values."
                )


class _TensorBatches:
    """Mini-batches sliced straight from the tensors of a skorch ``Dataset``.

    A stand-in for ``torch.utils.data.DataLoader`` as skorch's
    ``iterator_train`` / ``iterator_valid``: skorch calls it as
    ``iterator(dataset, batch_size=..., **iterator_train__*)``. The default
    ``DataLoader`` fetches each sample through ``Dataset.__getitem__`` and
    collates them again, which dominates the cost of an epoch for 18-number
    inputs; slicing whole batches avoids that. Shuffling draws from torch's
    global RNG, like the ``DataLoader``'s default sampler, so a fit seeded
    with ``torch.manual_seed`` reproduces.

    Parameters
    ----------
    dataset : skorch.dataset.Dataset
        Holds the arrays ``X`` and ``y`` (``y`` may be None); ``X`` may be a
        dict of arrays (the poses and their weights), sliced alike.
    batch_size : int, default=1
        Rows per batch; the last batch may be shorter.
    shuffle : bool, default=False
        Draw a new order of the rows on every pass.
    augment : callable or None, default=None
        Applied to each batch of ``X`` (a tensor) before it is yielded; the
        training batches of ``PoseMLPClassifier`` get its keypoint dropout here.
    """

    def __init__(self, dataset, batch_size=1, shuffle=False, augment=None):
        if not isinstance(dataset, Dataset):
            raise TypeError(
                f"_TensorBatches slices a skorch Dataset of arrays; got {type(dataset).__name__}."
            )
        if isinstance(dataset.X, Mapping):  # the poses and their weights (_PoseNet)
            self.X = {key: torch.as_tensor(value) for key, value in dataset.X.items()}
        else:
            self.X = torch.as_tensor(dataset.X)
        self.y = None if dataset.y is None else torch.as_tensor(dataset.y)
        self.batch_size = batch_size
        self.shuffle = shuffle
        self.augment = augment

    def _n_rows(self):
        return len(self.X[_POSES] if isinstance(self.X, dict) else self.X)

    def __len__(self):
        return -(-self._n_rows() // self.batch_size)

    def _batch(self, rows):
        if isinstance(self.X, dict):
            batch = {key: value[rows] for key, value in self.X.items()}
            if self.augment is not None:
                batch[_POSES] = self.augment(batch[_POSES])
            return batch
        return self.X[rows] if self.augment is None else self.augment(self.X[rows])

    def __iter__(self):
        n = self._n_rows()
        order = torch.randperm(n) if self.shuffle else None
        for start in range(0, n, self.batch_size):
            if order is None:
                rows = slice(start, start + self.batch_size)
            else:
                rows = order[start : start + self.batch_size]
            yield self._batch(rows), (None if self.y is None else self.y[rows])


def _checked_sample_weight(sample_weight, n_samples):
    """``sample_weight`` as a float array of ``n_samples`` finite, non-negative
    weights, not all zero; else a ValueError saying which rule it breaks and where."""
    weights = np.asarray(sample_weight, dtype=np.float64)
    if weights.ndim != 1 or len(weights) != n_samples:
        raise ValueError(
            f"sample_weight must have one weight per pose, shape ({n_samples},); got shape "
            f"{weights.shape}."
        )
    for bad, what in ((~np.isfinite(weights), "NaN or infinite"), (weights < 0, "negative")):
        if bad.any():
            rows = np.flatnonzero(bad)
            raise ValueError(
                f"sample_weight has {len(rows)} {what} weight(s), at row(s) "
                f"{format_rows(rows)}; weights must be finite and >= 0."
            )
    if not weights.any():
        raise ValueError(
            "sample_weight is zero for every pose (all weights are zero): nothing to learn from."
        )
    return weights


class PoseMLPClassifier(_VersionedPickleMixin, ClassifierMixin, BaseEstimator):
    """The paper's shallow MLP for C / NC / LONG, as a scikit-learn classifier.

    A PyTorch network with two hidden fully connected ReLU layers, trained by
    skorch with the paper's recipe (Sec. IV-C): SGD with learning rate 0.2 and
    momentum 0.5, ``ReduceLROnPlateau`` (factor 0.5, patience 3) on the
    validation loss, batches of 128, 50 epochs, cross-entropy loss.

    The paper does not print the layer widths. Its 2,378 KB pickle holds about
    607k float32 parameters, which matches ``18 -> 768 -> 768 -> 3``
    (607,491 parameters, 2,373 KiB as float32), hence ``hidden_layer_sizes=(768, 768)``.

    Parameters
    ----------
    hidden_layer_sizes : tuple of int, default=(768, 768)
        Width of each hidden layer (the paper has two).
    dropout : float, default=0.0
        Dropout probability after each hidden layer.
    missing_indicator : bool, default=False
        Accept missing values (NaN) in ``X``: the network replaces them by 0
        and reads one 0/1 indicator per keypoint (an ``x, y`` pair of
        columns; 1.0 = missing) next to the coordinates, so it knows *which*
        keypoints are missing instead of seeing an imputed guess. Needs an
        even number of features. Without it, NaN input is an error.
    standardize : bool, default=False
        Standardize each input column inside the network by its mean and
        standard deviation over the training poses (missing values left
        out), so every input has the same spread and a missing value read
        as 0 is the training mean. The paper's recipe does not; SGD at its
        learning rate trains the robust pipeline's net much better with it
        (``benchmarks/eval_robust.py``). The fitted statistics are buffers
        of the torch module, applied in float32 the same way by
        :func:`compile_pipeline` and :func:`export_onnx`.
    keypoint_dropout : float, default=0.0
        Training only: each keypoint of each training pose is hidden (set to
        NaN, then read as missing) with this probability, drawn anew for
        every batch, so the network learns partial poses. Needs
        ``missing_indicator=True``.
    occlusion_dropout : float, default=0.0
        Training only: the probability that an occluder hides a training pose
        from the feet up (the ankles; the knees too; or the hips too, each
        reach 1/3; both legs, or one leg for a third of them), the
        correlated lower-body loss of real detections. Needs
        ``missing_indicator=True`` and the 18 columns of the 9 stable
        keypoints (``StablePoseSelector``'s order).
    mirror : float, default=0.0
        Training only: the probability that a training pose is flipped
        left-right (x to -x about the centre, right and left keypoints
        swapped), drawn anew for every batch; a mirrored pose keeps its class
        (a pedestrian crossing the other way). 0.5 shows each pose both ways
        equally often. Needs the 18 columns of the 9 stable keypoints.
    scale_jitter : float, default=0.0
        Training only: each training pose is multiplied by
        ``exp(N(0, scale_jitter))``, drawn anew for every batch, as a
        normalizer's scale misjudged from a partial or noisy pose would.
    keypoint_noise : float, default=0.0
        Training only: ``N(0, keypoint_noise)`` is added to each coordinate of
        each training pose (in normalized units, about a fraction of the body
        height), a pose estimator's error.
    class_weight : dict, "balanced" or None, default=None
        Weights of the classes in the loss: ``{label: weight}``, or
        ``"balanced"`` (``n_samples / (n_classes * np.bincount(y))``, as in
        scikit-learn), multiplied into ``sample_weight``. Real pose data are
        imbalanced (most JAAD poses cross): without it the net learns to
        answer the majority class.
    lr : float, default=0.2
        Initial SGD learning rate.
    momentum : float, default=0.5
        SGD momentum.
    batch_size : int, default=128
        Mini-batch size.
    max_epochs : int, default=50
        Number of training epochs.
    validation_fraction : float, default=0.1
        Fraction of the training data held out (stratified by class when every
        class has at least two samples and both sides can hold every class,
        else a plain shuffled split) to
        compute the validation loss that drives the learning-rate scheduler.
        With 0, or with fewer than 2 samples, nothing is held out and the
        scheduler follows the training loss.
    lr_factor : float, default=0.5
        Factor by which the scheduler cuts the learning rate.
    lr_patience : int, default=3
        Epochs without improvement before the scheduler cuts it.
    random_state : int, RandomState instance or None, default=None
        Seeds weight initialization, the validation split, shuffling,
        dropout and keypoint dropout. The same integer gives identical predictions on refit; the
        global torch random state is left untouched.
    device : str, default="cpu"
        Torch device to train on; :meth:`predict` runs on the device the
        model was fitted on.
    verbose : int, default=0
        0 is silent; 1 shows a progress bar per epoch (skorch's
        ``ProgressBar``) and skorch's epoch log.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
        Class labels, sorted (labels are returned as given, e.g. ``"C"``).
    n_features_in_ : int
        Number of input features seen in :meth:`fit`.
    feature_names_in_ : ndarray of str
        Input feature names, when fitted on a DataFrame.
    net_ : skorch.NeuralNetClassifier
        The fitted skorch net; ``net_.history`` holds the per-epoch losses
        and ``net_.module_`` the torch module.

    See Also
    --------
    make_paper_pipeline : Selection, normalization, imputation and this model.
    compile_pipeline : A fitted pipeline as a lean numpy predictor.

    Notes
    -----
    ``net_`` is a skorch ``NeuralNetClassifier`` (whose ``fit_loop`` lets
    Ctrl-C through, see below) whose ``iterator_train``
    and ``iterator_valid`` slice batches straight from tensors instead of
    collating samples one by one; that is what brings training near a
    hand-written torch loop (``benchmarks/bench_training.py``).
    :meth:`predict_proba` runs the fitted torch module directly, on the device
    it was fitted on.

    Keypoint and occlusion dropout hide keypoints *after* normalization,
    which matches what the normalizer gives for a keypoint that is really
    missing only when the scale does not depend on it: use it with
    ``PoseNormalizer(scale="body")`` (as :func:`make_robust_pipeline` does),
    not with the paper's y-range scale. The draws come from a
    ``torch.Generator`` seeded from ``random_state`` and go into the training
    batches through skorch's ``iterator_train``; validation batches and
    :meth:`predict` never drop anything.

    Ctrl-C (KeyboardInterrupt) while :meth:`fit` trains is an interruption,
    not an early stop: skorch's own fit would return a half-trained net as if
    it had finished, so :meth:`fit` re-raises KeyboardInterrupt and leaves
    the classifier unfitted (every learned attribute removed, also those of
    an earlier fit), and a pipeline, search or ``skcross train`` / ``compare``
    / ``tte`` around it stops too (``docs/guarantees.rst``).

    A training loss that becomes NaN or infinite (a diverging learning rate,
    huge inputs) stops :meth:`fit` with a ``ValueError``. :meth:`predict`
    raises a ``ValueError`` naming the rows whose probabilities are NaN
    rather than return ``classes_[0]`` for them (argmax's NaN convention);
    with finite weights that cannot happen, since every input is finite or,
    with ``missing_indicator=True``, read as missing.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross import PoseMLPClassifier
    >>> rng = np.random.RandomState(0)
    >>> X = np.r_[rng.normal(-2, 1, (60, 4)), rng.normal(2, 1, (60, 4))]
    >>> y = np.array(["NC"] * 60 + ["C"] * 60)
    >>> clf = PoseMLPClassifier(hidden_layer_sizes=(16, 16), max_epochs=10,
    ...                         random_state=0).fit(X, y)
    >>> clf.classes_.tolist()
    ['C', 'NC']
    >>> clf.predict(X[:2]).tolist()
    ['NC', 'NC']
    >>> clf.predict_proba(X[:1]).sum().round(6)
    np.float64(1.0)
    """

    _parameter_constraints = {
        "hidden_layer_sizes": ["array-like", Interval(Integral, 1, None, closed="left")],
        "dropout": [Interval(Real, 0, 1, closed="left")],
        "missing_indicator": ["boolean"],
        "standardize": ["boolean"],
        "keypoint_dropout": [Interval(Real, 0, 1, closed="left")],
        "occlusion_dropout": [Interval(Real, 0, 1, closed="left")],
        "mirror": [Interval(Real, 0, 1, closed="both")],
        "scale_jitter": [Interval(Real, 0, None, closed="left")],
        "keypoint_noise": [Interval(Real, 0, None, closed="left")],
        "class_weight": [dict, StrOptions({"balanced"}), None],
        "lr": [Interval(Real, 0, None, closed="neither")],
        "momentum": [Interval(Real, 0, None, closed="left")],
        "batch_size": [Interval(Integral, 1, None, closed="left")],
        "max_epochs": [Interval(Integral, 1, None, closed="left")],
        "validation_fraction": [Interval(Real, 0, 1, closed="left"), None],
        "lr_factor": [Interval(Real, 0, 1, closed="neither")],
        "lr_patience": [Interval(Integral, 0, None, closed="left")],
        "random_state": ["random_state"],
        "device": [str, torch.device],
        "verbose": ["verbose"],
    }

    def __init__(
        self,
        hidden_layer_sizes=(768, 768),
        *,
        dropout=0.0,
        missing_indicator=False,
        standardize=False,
        keypoint_dropout=0.0,
        occlusion_dropout=0.0,
        mirror=0.0,
        scale_jitter=0.0,
        keypoint_noise=0.0,
        class_weight=None,
        lr=0.2,
        momentum=0.5,
        batch_size=128,
        max_epochs=50,
        validation_fraction=0.1,
        lr_factor=0.5,
        lr_patience=3,
        random_state=None,
        device="cpu",
        verbose=0,
    ):
        self.hidden_layer_sizes = hidden_layer_sizes
        self.dropout = dropout
        self.missing_indicator = missing_indicator
        self.keypoint_dropout = keypoint_dropout
        self.occlusion_dropout = occlusion_dropout
        self.mirror = mirror
        self.scale_jitter = scale_jitter
        self.keypoint_noise = keypoint_noise
        self.class_weight = class_weight
        self.standardize = standardize
        self.lr = lr
        self.momentum = momentum
        self.batch_size = batch_size
        self.max_epochs = max_epochs
        self.validation_fraction = validation_fraction
        self.lr_factor = lr_factor
        self.lr_patience = lr_patience
        self.random_state = random_state
        self.device = device
        self.verbose = verbose

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y, sample_weight=None):
        """Train the network on poses ``X`` with labels ``y``.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Normalized poses (or any numeric features); NaN marks a missing
            value only with ``missing_indicator=True``.
        y : array-like of shape (n_samples,)
            Class labels, e.g. ``"C"``, ``"NC"``, ``"LONG"``.
        sample_weight : array-like of shape (n_samples,), optional
            Weight of each pose in the loss (times ``class_weight``); finite,
            non-negative and not all zero. In a Pipeline, pass it as
            ``mlp__sample_weight``. The weights are scaled to a mean of 1 over
            the training poses, so they change the balance of the loss, not
            the step size of ``lr``; the held-out validation poses keep
            theirs, so the scheduler follows the weighted loss.

        Returns
        -------
        self : object
            Fitted classifier.

        Raises
        ------
        ValueError
            For weights that are negative, NaN or infinite, all zero, of the
            wrong length, or a ``class_weight`` naming a label ``y`` lacks.
        """
        check_class_labels(y)  # sortable: no missing label, no text among numbers
        X, y = validate_data(
            self,
            X,
            y,
            dtype=np.float32,
            y_numeric=False,
            ensure_all_finite="allow-nan" if self.missing_indicator else True,
        )
        self._check_missing_params(X.shape[1])
        y = column_or_1d(y, warn=True)
        check_classification_targets(y)
        self.classes_, y_encoded = np.unique(y, return_inverse=True)
        weights = self._weights(y, sample_weight)
        hidden = self._hidden_sizes()
        rng = check_random_state(self.random_state)
        seed, split_seed = (int(s) for s in rng.randint(0, 2**31 - 1, size=2))
        augment = self._augmentation(rng)

        X_train, y_train, valid = self._split(X, y_encoded.astype(np.int64), split_seed, weights)
        monitor = "valid_loss" if valid is not None else "train_loss"
        callbacks = [
            (
                "lr_scheduler",
                LRScheduler(
                    torch.optim.lr_scheduler.ReduceLROnPlateau,
                    monitor=monitor,
                    mode="min",
                    factor=self.lr_factor,
                    patience=self.lr_patience,
                ),
            ),
            ("stop_on_non_finite_loss", _StopOnNonFiniteLoss()),
        ]
        if self.verbose:
            callbacks.append(("progress_bar", ProgressBar()))
        module_params = dict(
            n_features=X.shape[1],
            n_classes=len(self.classes_),
            hidden_layer_sizes=hidden,
            dropout=self.dropout,
            missing_indicator=self.missing_indicator,
            **self._standardization(X),
        )
        net = make_pose_net(
            module_params,
            len(self.classes_),
            self.device,
            optimizer=torch.optim.SGD,
            optimizer__momentum=self.momentum,
            lr=self.lr,
            batch_size=self.batch_size,
            max_epochs=self.max_epochs,
            train_split=None if valid is None else predefined_split(valid),
            iterator_train=_TensorBatches,
            iterator_train__shuffle=True,
            iterator_train__augment=augment,
            iterator_valid=_TensorBatches,
            callbacks=callbacks,
            verbose=int(bool(self.verbose)),
        )
        if valid is None:  # no valid_acc column without validation data
            net.set_params(callbacks__valid_acc=None)
        # initialization, shuffling and dropout all draw from this seed
        try:
            with _SEEDED_FIT, torch.random.fork_rng(devices=[]):
                torch.manual_seed(seed)
                net.fit(X_train, y_train)
        except (KeyboardInterrupt, _TrainingInterrupted):
            self._forget_fit()  # an interrupted fit leaves no half-trained model
            raise KeyboardInterrupt(
                f"PoseMLPClassifier.fit interrupted after {max(len(net.history) - 1, 0)} of "
                f"{self.max_epochs} epochs; the classifier is not fitted."
            ) from None
        self.net_ = net
        return self

    def _augmentation(self, rng):
        """The training batches' augmentation (None without any): mirror, scale
        and noise first, keypoint dropout last, each from its own seeded generator."""
        steps = []
        if self.mirror or self.scale_jitter or self.keypoint_noise:
            generator = torch.Generator().manual_seed(int(rng.randint(0, 2**31 - 1)))
            steps.append(
                _PoseJitter(self.mirror, self.scale_jitter, self.keypoint_noise, generator)
            )
        if self.keypoint_dropout or self.occlusion_dropout:
            generator = torch.Generator().manual_seed(int(rng.randint(0, 2**31 - 1)))
            steps.append(_KeypointDropout(self.keypoint_dropout, self.occlusion_dropout, generator))
        if not steps:
            return None
        return steps[0] if len(steps) == 1 else _Augment(steps)

    def _weights(self, y, sample_weight):
        """Each pose's weight in the loss (``sample_weight`` times ``class_weight``),
        scaled to a mean of 1; None when neither is given."""
        if sample_weight is None and self.class_weight is None:
            return None
        weights = np.ones(len(y))
        if sample_weight is not None:
            weights = _checked_sample_weight(sample_weight, len(y))
        if self.class_weight is not None:
            if isinstance(self.class_weight, dict):
                unknown = sorted(map(str, set(self.class_weight) - set(self.classes_)))
                if unknown:
                    raise ValueError(
                        f"class_weight names label(s) {unknown} that y does not hold; "
                        f"its classes are {self.classes_.tolist()}."
                    )
            weights = weights * compute_sample_weight(self.class_weight, y)
        total = weights.sum()
        if not total > 0:
            raise ValueError(
                "sample_weight times class_weight is zero for every pose: nothing to learn from."
            )
        return (weights * (len(weights) / total)).astype(np.float32)

    def _forget_fit(self):
        """Drop every learned attribute, so an interrupted fit is no fit at all."""
        for name in [key for key in vars(self) if key.endswith("_") and not key.startswith("_")]:
            delattr(self, name)

    def _standardization(self, X):
        """PoseMLP's ``input_mean`` / ``input_scale``: per-column mean and
        standard deviation of the training poses, missing values left out (a
        column without values, or without spread, keeps 0 and 1)."""
        if not self.standardize:
            return {}
        X = np.asarray(X, dtype=np.float64)
        present = ~np.isnan(X)
        count = present.sum(axis=0)
        filled = np.where(present, X, 0.0)
        mean = np.divide(filled.sum(axis=0), count, out=np.zeros(X.shape[1]), where=count > 0)
        spread = np.where(present, X - mean, 0.0)
        var = np.divide((spread**2).sum(axis=0), count, out=np.ones(X.shape[1]), where=count > 0)
        scale = np.sqrt(var)
        scale[~(scale > 1e-12)] = 1.0
        return {
            "input_mean": tuple(mean.tolist()),
            "input_scale": tuple(scale.tolist()),
        }

    def _check_missing_params(self, n_features):
        if (self.keypoint_dropout or self.occlusion_dropout) and not self.missing_indicator:
            raise ValueError(
                "keypoint_dropout and occlusion_dropout hide keypoints as NaN, which only "
                "missing_indicator=True reads; set missing_indicator=True."
            )
        if self.missing_indicator and n_features % 2:
            raise ValueError(
                "missing_indicator=True reads the columns as x, y pairs of keypoints; "
                f"got an odd number of features ({n_features})."
            )
        if self.occlusion_dropout and n_features != 2 * len(STABLE_KEYPOINTS):
            raise ValueError(
                "occlusion_dropout hides the stable keypoints from the feet up, so it needs "
                f"the {2 * len(STABLE_KEYPOINTS)} columns of StablePoseSelector's output; "
                f"got {n_features} features."
            )
        if self.mirror and n_features != 2 * len(STABLE_KEYPOINTS):
            raise ValueError(
                "mirror swaps the right and left stable keypoints, so it needs the "
                f"{2 * len(STABLE_KEYPOINTS)} columns of StablePoseSelector's output; "
                f"got {n_features} features."
            )

    def _hidden_sizes(self):
        sizes = self.hidden_layer_sizes
        sizes = (sizes,) if isinstance(sizes, Integral) else tuple(sizes)
        if not sizes or not all(isinstance(s, Integral) and s >= 1 for s in sizes):
            raise ValueError(
                "hidden_layer_sizes must be a non-empty tuple of positive integers; "
                f"got {self.hidden_layer_sizes!r}."
            )
        return tuple(int(s) for s in sizes)

    def _split(self, X, y, seed, weights=None):
        """Hold out ``validation_fraction`` of the data for the scheduler; with
        ``weights``, the poses go with their weights (skorch's ``X`` dict)."""
        fraction = self.validation_fraction or 0.0
        n_valid = int(np.ceil(fraction * len(y)))
        if weights is not None:
            X = {_POSES: X, _WEIGHTS: weights}
        if n_valid == 0 or len(y) - n_valid < 1:
            return X, y, None
        counts = np.bincount(y)
        n_classes = int((counts > 0).sum())
        can_stratify = (
            counts[counts > 0].min() >= 2 and n_valid >= n_classes and len(y) - n_valid >= n_classes
        )
        stratify = y if can_stratify else None
        train, valid = train_test_split(
            np.arange(len(y)), test_size=n_valid, random_state=seed, stratify=stratify
        )
        if weights is None:
            return X[train], y[train], Dataset(X[valid], y[valid])
        X_train = {key: value[train] for key, value in X.items()}
        X_valid = {key: value[valid] for key, value in X.items()}
        return X_train, y[train], Dataset(X_valid, y[valid])

    def predict_proba(self, X):
        """Class probabilities for each pose.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Poses in the form seen by :meth:`fit`.

        Returns
        -------
        proba : ndarray of shape (n_samples, n_classes)
            Probabilities in the order of ``classes_``; rows sum to 1.
        """
        if "net_" not in self.__dict__:
            check_is_fitted(self)
        X = validate_fitted_input(
            self, X, dtype=np.float32, allow_nan=bool(self.net_.module_.missing_indicator)
        )
        return self._proba(X)

    def _proba(self, X):
        # The torch module directly: skorch's predict_proba builds a
        # DataLoader per call, which costs far more than the forward itself.
        module = self.net_.module_
        # the fitted module's device, not ``self.device``: a parameter set after fit
        device = next(module.parameters()).device
        if module.training:  # eval() walks every submodule: only when needed
            module.eval()
        parts = []
        with torch.inference_mode():
            for start in range(0, max(len(X), 1), _PREDICT_CHUNK):
                chunk = torch.from_numpy(np.ascontiguousarray(X[start : start + _PREDICT_CHUNK]))
                logits = module(chunk.to(device)).double()
                parts.append(torch.softmax(logits, dim=1).cpu().numpy())
        return np.concatenate(parts) if len(parts) > 1 else parts[0]

    def predict(self, X):
        """Predicted class label for each pose.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Poses in the form seen by :meth:`fit`.

        Returns
        -------
        y_pred : ndarray of shape (n_samples,)
            Labels from ``classes_``.

        Raises
        ------
        ValueError
            When some probabilities are NaN (non-finite weights): no label is
            invented for them.
        """
        cause = " (the model's weights are not finite)"
        return labels_of(self.predict_proba(X), self.classes_, cause)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.non_deterministic = False
        tags.input_tags.allow_nan = bool(self.missing_indicator)
        return tags
