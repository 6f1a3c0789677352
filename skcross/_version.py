"""The skcross version, and what records it: pickled skcross estimators (and model
files) say which version wrote them, and a mismatch is warned about."""

import inspect
import warnings

__version__ = "0.1.0.dev0"

__all__ = ["InconsistentSkcrossVersionWarning", "__version__"]

# the state key; scikit-learn's own estimators use "_sklearn_version"
_VERSION_KEY = "_skcross_version"
# what a pickle written before skcross recorded its version reports
_UNRECORDED = "unrecorded (before versioned pickles)"


class InconsistentSkcrossVersionWarning(UserWarning):
    """A skcross estimator or model file was loaded under another skcross version.

    The skcross counterpart of scikit-learn's ``InconsistentVersionWarning``
    (which covers scikit-learn's own estimators only): the model may not
    behave as it did when it was saved. Refit it, or load it under the
    version it was saved with. Raised when unpickling a skcross estimator and
    by :func:`skcross.load_model` for a model file.

    Parameters
    ----------
    estimator_name : str
        Class name of the unpickled estimator, or the model file.
    current_version : str
        The skcross version loading it.
    original_version : str
        The skcross version that pickled it.

    Examples
    --------
    >>> from skcross import InconsistentSkcrossVersionWarning
    >>> print(InconsistentSkcrossVersionWarning(
    ...     estimator_name="PoseNormalizer", current_version="0.2.0",
    ...     original_version="0.1.0"))  # doctest: +ELLIPSIS
    Loading PoseNormalizer saved by skcross 0.1.0 under skcross 0.2.0: ...
    """

    def __init__(self, estimator_name, current_version, original_version):
        # positional too: exceptions unpickle (from worker processes) from their args
        super().__init__(estimator_name, current_version, original_version)
        self.estimator_name = estimator_name
        self.current_version = current_version
        self.original_version = original_version

    def __str__(self):
        return (
            f"Loading {self.estimator_name} saved by skcross {self.original_version} "
            f"under skcross {self.current_version}: it may give other results or fail. "
            "Refit it, or load it with the version it was saved with."
        )


def warn_if_other_version(name, saved, stacklevel=3):
    """Warn (:class:`InconsistentSkcrossVersionWarning`) that ``name``, saved by skcross
    ``saved``, is loaded under another version; nothing when it is this one."""
    if saved != __version__:
        warning = InconsistentSkcrossVersionWarning(name, __version__, saved)
        warnings.warn(warning, stacklevel=stacklevel)


class _VersionedPickleMixin:
    """Write the skcross version into the pickled state; warn on a mismatch.

    Goes before ``BaseEstimator`` in the bases, so that it wraps
    scikit-learn's ``__getstate__`` / ``__setstate__``.
    """

    def __getstate__(self):
        return {**super().__getstate__(), _VERSION_KEY: __version__}

    def __setstate__(self, state):
        state = dict(state)
        warn_if_other_version(type(self).__name__, state.pop(_VERSION_KEY, _UNRECORDED))
        # a model saved before a parameter existed lacks it: that version's
        # behaviour is the parameter's default
        for name, param in inspect.signature(type(self).__init__).parameters.items():
            if param.default is not inspect.Parameter.empty:
                state.setdefault(name, param.default)
        super().__setstate__(state)
