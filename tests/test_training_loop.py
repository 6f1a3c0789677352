"""PoseMLPClassifier trains with stock skorch; only its batch iterator is its own."""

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
from skcross.estimators._mlp import _PoseNet, _TensorBatches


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


def _net(valid, dropout=0.1, **kwargs):
    torch.manual_seed(0)
    return NeuralNetClassifier(
        PoseMLP,
        module__n_features=6,
        module__n_classes=3,
        module__hidden_layer_sizes=(12, 12),
        module__dropout=dropout,
        criterion=torch.nn.CrossEntropyLoss,
        optimizer=torch.optim.SGD,
        optimizer__momentum=0.5,
        lr=0.2,
        batch_size=16,
        max_epochs=4,
        train_split=predefined_split(valid),
        classes=[0, 1, 2],
        verbose=0,
        **kwargs,
    )


def _tensor_batches(shuffle):
    return {
        "iterator_train": _TensorBatches,
        "iterator_train__shuffle": shuffle,
        "iterator_valid": _TensorBatches,
    }


def _data(n=150):
    rng = np.random.RandomState(0)
    X = rng.normal(size=(n, 6)).astype(np.float32)
    y = rng.randint(0, 3, n).astype(np.int64)
    return X[:120], y[:120], Dataset(X[120:], y[120:])


def _assert_same_training(a, b):
    for key in ("train_loss", "valid_loss", "valid_acc"):
        assert a.history[:, key] == b.history[:, key]
    assert a.history[:, "batches", :, "train_loss"] == b.history[:, "batches", :, "train_loss"]
    for pa, pb in zip(a.module_.parameters(), b.module_.parameters(), strict=True):
        assert torch.equal(pa, pb)


def test_tensor_batches_train_bit_for_bit_like_skorchs_dataloader():
    # in order and without dropout, the DataLoader draws nothing that matters
    X, y, valid = _data()
    sliced = _net(valid, dropout=0.0, **_tensor_batches(shuffle=False)).fit(X, y)
    stock = _net(valid, dropout=0.0).fit(X, y)
    _assert_same_training(sliced, stock)


def test_the_weighing_net_trains_unweighted_poses_like_stock_skorch():
    X, y, valid = _data()
    stock = _net(valid, **_tensor_batches(shuffle=True)).fit(X, y)
    torch.manual_seed(0)
    params = _net(valid, **_tensor_batches(shuffle=True)).get_params()
    weighing = _PoseNet(**{k: v for k, v in params.items() if "__" not in k or k.startswith(
        ("module__", "optimizer__", "iterator_"))}, criterion__reduction="none")  # fmt: skip
    torch.manual_seed(0)
    weighing.fit(X, y)
    # the same steps, up to the order a mean of float32 losses is summed in
    for key in ("train_loss", "valid_loss"):
        np.testing.assert_allclose(weighing.history[:, key], stock.history[:, key], rtol=1e-5)
    for pa, pb in zip(weighing.module_.parameters(), stock.module_.parameters(), strict=True):
        torch.testing.assert_close(pa, pb, rtol=1e-4, atol=1e-5)


def test_classifier_net_is_stock_skorch_with_the_tensor_batches():
    rng = np.random.RandomState(0)
    X = rng.normal(size=(80, 4))
    y = np.array(["C", "NC"] * 40)
    net = PoseMLPClassifier((8,), max_epochs=2, random_state=0).fit(X, y).net_
    # skorch's classifier, with only the loss's reduction its own (per-pose weights)
    assert type(net) is _PoseNet and isinstance(net, NeuralNetClassifier)
    assert net.get_params()["criterion__reduction"] == "none"
    # ... and its fit loop, which lets Ctrl-C through (issue 22)
    assert "fit_loop" in vars(_PoseNet)
    assert net.iterator_train is _TensorBatches and net.iterator_valid is _TensorBatches
    assert net.get_params()["iterator_train__shuffle"] is True


def test_shuffled_tensor_batches_follow_the_torch_seed():
    X, y, valid = _data()
    a = _net(valid, **_tensor_batches(shuffle=True)).fit(X, y)
    b = _net(valid, **_tensor_batches(shuffle=True)).fit(X, y)
    _assert_same_training(a, b)
    in_order = _net(valid, **_tensor_batches(shuffle=False)).fit(X, y)
    assert a.history[:, "train_loss"] != in_order.history[:, "train_loss"]


def test_tensor_batches_cover_every_row_once_per_pass():
    X, y, _ = _data()
    batches = _TensorBatches(Dataset(X, y), batch_size=16, shuffle=True)
    assert len(batches) == 8
    for _ in range(2):
        rows = torch.cat([yb for _, yb in batches])
        assert sorted(rows.tolist()) == sorted(y.tolist())
    assert [len(Xb) for Xb, _ in batches] == [16] * 7 + [8]
    Xb, yb = next(iter(_TensorBatches(Dataset(X, None), batch_size=5)))
    assert yb is None and torch.equal(Xb, torch.from_numpy(X[:5]))
    with pytest.raises(TypeError, match="skorch Dataset"):
        _TensorBatches(torch.utils.data.TensorDataset(torch.from_numpy(X)))


def test_every_callback_that_implements_a_hook_gets_every_call():
    X, y, valid = _data()
    counter = _Counter()
    net = _net(valid, callbacks=[("counter", counter)], **_tensor_batches(True)).fit(X, y)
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
