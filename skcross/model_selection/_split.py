"""The paper's protocol: the first 84 % of poses, in order, train; the rest test."""

from numbers import Integral, Real

import numpy as np
from sklearn.model_selection import BaseCrossValidator
from sklearn.utils import indexable
from sklearn.utils._indexing import _safe_indexing
from sklearn.utils.validation import _num_samples

__all__ = ["PaperSplit", "paper_split"]


class PaperSplit(BaseCrossValidator):
    """One ordered split: the first poses train, the last ``test_size`` test.

    The paper (Sec. IV-B) trains on the first 84 % of its 12,756 poses and
    tests on the rest, without shuffling. As a splitter it can be passed as
    ``cv`` to :func:`compare_models` or any scikit-learn search.

    The paper's own counts do not match its 84 %: it reports 10,544 training
    and 2,212 test poses (82.7 % / 17.3 %). ``test_size=2212`` reproduces
    those counts on 12,756 poses.

    Note that an ordered split keeps pedestrians together only if the poses
    are ordered by pedestrian; the pedestrian at the boundary may straddle it.

    Parameters
    ----------
    test_size : float or int, default=0.16
        A float in (0, 1) is the test fraction (rounded up to whole poses, as
        :func:`~sklearn.model_selection.train_test_split` does); an int is
        the number of test poses.

    Examples
    --------
    >>> from skcross.model_selection import PaperSplit
    >>> [(train.tolist(), test.tolist()) for train, test in PaperSplit(0.25).split(range(8))]
    [([0, 1, 2, 3, 4, 5], [6, 7])]
    """

    def __init__(self, test_size=0.16):
        self.test_size = test_size

    def _n_test(self, n_samples):
        size = self.test_size
        if isinstance(size, Integral) and not isinstance(size, bool):
            n_test = int(size)
        elif isinstance(size, Real) and 0 < size < 1:
            n_test = int(np.ceil(size * n_samples))
        else:
            raise ValueError(
                f"test_size must be a float in (0, 1) or a number of poses; got {size!r}."
            )
        if not 1 <= n_test < n_samples:
            raise ValueError(
                f"test_size={size!r} leaves {n_test} test and {n_samples - n_test} "
                f"training poses out of {n_samples}; both need at least one."
            )
        return n_test

    def split(self, X, y=None, groups=None):
        """Yield the one ``(train, test)`` pair of index arrays.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_features)
            Poses, in the order that defines the split.
        y, groups : ignored
            Present for API compatibility.

        Yields
        ------
        train, test : ndarray of int
        """
        n_samples = _num_samples(X)
        n_train = n_samples - self._n_test(n_samples)
        indices = np.arange(n_samples)
        yield indices[:n_train], indices[n_train:]

    def get_n_splits(self, X=None, y=None, groups=None):
        """Return the number of splits: always 1.

        Parameters
        ----------
        X, y, groups : object
            Ignored; present for API compatibility.

        Returns
        -------
        int
            1.
        """
        return 1


def paper_split(*arrays, test_size=0.16):
    """Split arrays in order as the paper does: first 84 % train, last 16 % test.

    Parameters
    ----------
    *arrays : sequence of indexables of the same length
        Typically ``X, y`` (and ``groups``); lists, arrays, DataFrames.
    test_size : float or int, default=0.16
        Test fraction, or number of test poses; see :class:`PaperSplit`.

    Returns
    -------
    splitting : list
        ``train, test`` for each array, in the order given, as
        :func:`~sklearn.model_selection.train_test_split` returns them.

    Examples
    --------
    >>> import numpy as np
    >>> from skcross.model_selection import paper_split
    >>> X, y = np.arange(20).reshape(10, 2), np.array(list("CCCNNNLLLL"))
    >>> X_train, X_test, y_train, y_test = paper_split(X, y, test_size=2)
    >>> y_train.tolist(), y_test.tolist()
    (['C', 'C', 'C', 'N', 'N', 'N', 'L', 'L'], ['L', 'L'])
    """
    if not arrays:
        raise ValueError("paper_split needs at least one array.")
    arrays = indexable(*arrays)
    train, test = next(PaperSplit(test_size).split(arrays[0]))
    return [part for a in arrays for part in (_safe_indexing(a, train), _safe_indexing(a, test))]
