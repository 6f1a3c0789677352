"""The lean skorch loop behind PoseMLPClassifier trains exactly like skorch's."""

import pickle

import numpy as np
import pytest
import torch
from skorch import NeuralNetClassifier
from skorch.callbacks import Callback
from skorch.dataset import Dataset
from skorch.helper import predefined_split
from skorch.history import History

from skcross import PoseMLP, PoseMLPClassifier
from skcross.estimators._mlp import _PoseNet


class _StockBookkeeping(_PoseNet):
    """The same batches, with skorch's own dispatch, closure and history."""

    notify = NeuralNetClassifier.notify
    train_step = NeuralNetClassifier.train_step
    _set_training = NeuralNetClassifier._set_training
    initialize_history = NeuralNetClassifier.initialize_history


class _Counter(Callback):
    def initialize(self):
        self.calls = {}
        return self

    def _count(self, name):
        self.calls[name] = self.calls.get(name, 0) + 1

    def on_batch_begin(self, net, **kwargs):
        self._count("on_batch_begin")

    def on_batch_end(self, net, **kwargs):
        self._count("on_batch_end")

    def on_grad_computed(self, net, named_parameters, **kwargs):
        assert len(list(named_parameters)) == 6  # 3 Linear layers: weight + bias
        self._count("on_grad_computed")

    def on_epoch_end(self, net, **kwargs):
        self._count("on_epoch_end")


def _net(cls, valid, **kwargs):
    torch.manual_seed(0)
    return cls(
        PoseMLP,
        module__n_features=6,
        module__n_classes=3,
        module__hidden_layer_sizes=(12, 12),
        module__dropout=0.1,
        criterion=torch.nn.CrossEntropyLoss,
        optimizer=torch.optim.SGD,
        optimizer__momentum=0.5,
        lr=0.2,
        batch_size=16,
        max_epochs=4,
        train_split=predefined_split(valid),
        classes=[0, 1, 2],
        shuffle_seed=3,
        verbose=0,
        **kwargs,
    )


def _data(n=150):
    rng = np.random.RandomState(0)
    X = rng.normal(size=(n, 6)).astype(np.float32)
    y = rng.randint(0, 3, n).astype(np.int64)
    return X[:120], y[:120], Dataset(X[120:], y[120:])


def test_lean_bookkeeping_trains_bit_for_bit_like_skorch():
    X, y, valid = _data()
    lean = _net(_PoseNet, valid).fit(X, y)
    stock = _net(_StockBookkeeping, valid).fit(X, y)
    for key in ("train_loss", "valid_loss", "valid_acc"):
        assert lean.history[:, key] == stock.history[:, key]
    assert (
        lean.history[:, "batches", :, "train_loss"] == stock.history[:, "batches", :, "train_loss"]
    )
    for a, b in zip(lean.module_.parameters(), stock.module_.parameters(), strict=True):
        assert torch.equal(a, b)


def test_every_callback_that_implements_a_hook_gets_every_call():
    X, y, valid = _data()
    counter = _Counter()
    net = _net(_PoseNet, valid, callbacks=[("counter", counter)]).fit(X, y)
    n_train, n_valid = -(-120 // 16), -(-30 // 16)
    assert counter.calls == {
        "on_batch_begin": 4 * (n_train + n_valid),
        "on_batch_end": 4 * (n_train + n_valid),
        "on_grad_computed": 4 * n_train,
        "on_epoch_end": 4,
    }
    # swapping the callback between fits: the new one is dispatched to
    fresh = _Counter()
    net.set_params(callbacks__counter=fresh).fit(X, y)
    assert fresh.calls["on_epoch_end"] == 4


def test_history_is_skorchs_and_survives_pickling():
    rng = np.random.RandomState(0)
    X = rng.normal(size=(80, 4))
    y = np.array(["C", "NC"] * 40)
    clf = PoseMLPClassifier((8,), max_epochs=3, random_state=0).fit(X, y)
    history = clf.net_.history
    assert isinstance(history, History)
    assert len(history[:, "valid_loss"]) == 3
    assert history[-1, "batches", -1, "valid_batch_size"] > 0
    restored = pickle.loads(pickle.dumps(clf))
    assert restored.net_.history[:, "train_loss"] == history[:, "train_loss"]
    np.testing.assert_array_equal(restored.predict_proba(X), clf.predict_proba(X))
    # a refit of the restored model starts a fresh history
    restored.fit(X, y)
    assert len(restored.net_.history) == 3


def test_history_record_needs_an_epoch():
    X, y, valid = _data()
    net = _net(_PoseNet, valid).initialize()
    with pytest.raises(ValueError, match="new_epoch"):
        net.history.record("x", 1)
