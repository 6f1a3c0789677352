"""Model files: a fitted estimator and its metadata, in a format that runs no code on load.

A skcross model file is a ZIP archive with two members, and for a model that
compiles (:func:`skcross.compile_pipeline`) its predictor:

- ``metadata.json``: what the model is and how it was made (the format and
  its version, the skcross and library versions that wrote it, the keypoint
  layout, the classes, the input columns, and what the caller adds: the
  training data summary, the held-out scores, the training recipe). It can be
  read without loading the model (:func:`read_model_metadata`, or
  ``unzip -p model.skcross metadata.json``).
- ``estimator.skops``: the estimator, written with :mod:`skops.io`, which
  stores objects as a schema plus numpy arrays and rebuilds on load only the
  types it is told to trust, so loading a file runs none of its author's code
  (unlike pickle or joblib). skops cannot hold torch tensors, so each
  :class:`PoseMLPClassifier`'s skorch net is stored as its float32 weights
  (numpy arrays) and module arguments, and rebuilt on load.
- ``predictor.json`` and ``predictor/*.npy``: the compiled predictor's
  settings (JSON) and arrays (``.npy``: the stable keypoints' columns, the
  imputer's fill values, the network's weights), which :func:`load_model`
  reads by default with numpy alone -- no skops, torch or scikit-learn to
  import, so it starts in a fraction of a second.

``load_model(kind="pipeline")`` trusts the types skcross's own pipelines are made of and
scikit-learn's (which skops trusts by default); a file holding any other type
is refused unless that type is passed in ``trusted=``.
"""

import bz2
import copy
import io
import json
import lzma
import warnings
import zipfile
import zlib
from collections import Counter
from pathlib import Path

import numpy as np

from .._io import atomic_output
from .._version import InconsistentSkcrossVersionWarning, __version__, warn_if_other_version

__all__ = [
    "BUILTIN_MODEL",
    "FORMAT",
    "FORMAT_VERSION",
    "layout_of",
    "load_model",
    "read_model_metadata",
    "save_model",
]

#: The ``format`` of a model file's metadata, and the version of its layout.
FORMAT = "skcross-model"
FORMAT_VERSION = 1

#: The built-in model shipped with the package (see :mod:`skcross.models._builtin`).
BUILTIN_MODEL = Path(__file__).parent / "builtin" / "default.skcross"

_METADATA = "metadata.json"
_ESTIMATOR = "estimator.skops"
_PREDICTOR = "predictor.json"
_PREDICTOR_ARRAYS = "predictor/"  # one <name>.npy per array
_KINDS = ("auto", "predictor", "pipeline")

#: Limits on what a model file may inflate to, checked on the sizes its ZIP
#: directory declares before any member is inflated, and again while one is
#: read (a directory may lie): no member above ``MEMBER_LIMIT`` bytes
#: (``metadata.json`` above ``METADATA_LIMIT``), all members together at most
#: ``TOTAL_LIMIT``, and no member larger than 1 MiB inflating to more than
#: ``RATIO_LIMIT`` times its compressed size (the paper MLP's member is 2.4 MB
#: at a ratio near 1; a ZIP bomb's is near 1000).
MEMBER_LIMIT = 256 << 20
METADATA_LIMIT = 16 << 20
TOTAL_LIMIT = 512 << 20
RATIO_LIMIT = 100
_RATIO_FROM = 1 << 20
_READ_BLOCK = 1 << 20
# fixed member dates, so the archive depends only on its content
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


# plain-data types of installed libraries that skops 0.16 does not trust by
# default: numpy dtypes, and the per-class calibrators inside the SVM's
# CalibratedClassifierCV (``skcross train --model svm``)
_TRUSTED_LIBRARY_TYPES = {
    "numpy.dtype",
    "sklearn.calibration._CalibratedClassifier",
    "sklearn.calibration._SigmoidCalibration",
}


class _MLPWeights:
    """Stands in for a :class:`PoseMLPClassifier`'s skorch net inside a model file.

    Holds the torch module's arguments and its parameters as numpy arrays,
    which skops can store; :func:`_restore_net` turns it back into a net.
    """

    def __init__(self, module_params, state):
        self.module_params = module_params
        self.state = state


def _trusted_types():
    """Type names a model file may hold: skcross's own building blocks."""
    from ..estimators._fang import FangFeatures
    from ..estimators._mlp import PoseMLPClassifier
    from ..pose._layouts import KeypointLayout
    from ..pose._normalization import PoseNormalizer
    from ..pose._selection import StablePoseSelector

    classes = [
        FangFeatures,
        KeypointLayout,
        PoseMLPClassifier,
        PoseNormalizer,
        StablePoseSelector,
        _MLPWeights,
    ]
    own = {f"{c.__module__}.{c.__qualname__}" for c in classes}
    return own | _TRUSTED_LIBRARY_TYPES


def _walk(obj, seen=None):
    """Yield every estimator reachable from ``obj`` (pipeline steps, fitted sub-estimators)."""
    from sklearn.base import BaseEstimator

    seen = set() if seen is None else seen
    if id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, BaseEstimator):
        yield obj
        children = vars(obj).values()
    elif isinstance(obj, (list, tuple)):
        children = obj
    elif isinstance(obj, dict):
        children = obj.values()
    else:
        return
    for child in children:
        yield from _walk(child, seen)


def _mlps(model):
    from ..estimators._mlp import PoseMLPClassifier

    return [est for est in _walk(model) if isinstance(est, PoseMLPClassifier)]


def _weights_of(net):
    """The :class:`_MLPWeights` of a fitted skorch net around a :class:`PoseMLP`."""
    from ..estimators._mlp import PoseMLP

    module = getattr(net, "module_", None)
    if type(module) is not PoseMLP:
        raise ValueError(
            "Only PoseMLPClassifier nets around skcross's PoseMLP can be saved; this "
            f"one holds {type(module).__name__}."
        )
    # the arguments fit built the module with, as the net records them
    params = {
        key[len("module__") :]: value
        for key, value in net.get_params().items()
        if key.startswith("module__")
    }
    state = {name: t.detach().cpu().numpy() for name, t in module.state_dict().items()}
    return _MLPWeights(params, state)


def _restore_net(mlp, path):
    """Give a loaded :class:`PoseMLPClassifier` a skorch net with its stored weights."""
    import inspect

    import torch

    from ..estimators._mlp import PoseMLP, make_pose_net

    weights = mlp.net_
    unknown = set(weights.module_params) - set(inspect.signature(PoseMLP).parameters)
    if unknown:
        raise ValueError(f"{path}: its MLP has unknown module arguments {sorted(unknown)}.")
    net = make_pose_net(weights.module_params, len(mlp.classes_), mlp.device).initialize()
    try:
        net.module_.load_state_dict({k: torch.from_numpy(v) for k, v in weights.state.items()})
    except (RuntimeError, TypeError) as error:
        raise ValueError(f"{path}: its MLP weights do not fit its network ({error}).") from None
    net.module_.eval()
    mlp.net_ = net


def layout_of(model):
    """The keypoint layout of the model's :class:`StablePoseSelector`, or None."""
    from ..pose._layouts import get_layout
    from ..pose._selection import StablePoseSelector

    for est in _walk(model):
        if isinstance(est, StablePoseSelector):
            return get_layout(est.layout)
    return None


def _json_value(value):
    """numpy scalars and arrays as plain JSON values."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (tuple, set)):
        return list(value)
    raise TypeError(f"{type(value).__name__} is not JSON serializable")


def _describe(model):
    """Metadata that the model itself tells: layout, classes, input columns, steps."""
    import sklearn
    import skops
    import torch

    layout = layout_of(model)
    names = getattr(model, "feature_names_in_", None)
    classes = getattr(model, "classes_", None)
    described = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "skcross_version": __version__,
        "versions": {
            "scikit-learn": sklearn.__version__,
            "skops": skops.__version__,
            "torch": torch.__version__,
            "numpy": np.__version__,
        },
        "estimator": f"{type(model).__module__}.{type(model).__qualname__}",
        "steps": [name for name, _ in getattr(model, "steps", [])] or None,
        "layout": None if layout is None else layout.name,
        "layout_keypoints": None if layout is None else list(layout.keypoints),
        "classes": None if classes is None else [_plain(c) for c in classes],
        "n_features_in": getattr(model, "n_features_in_", None),
        "feature_names_in": None if names is None else [str(n) for n in names],
    }
    return json.loads(json.dumps(described, default=_json_value))


def _plain(value):
    return value.item() if isinstance(value, np.generic) else value


def save_model(model, path, *, metadata=None):
    """Write a fitted model and its metadata to a model file, atomically.

    The file is a ZIP archive of ``metadata.json`` and the estimator stored
    with :mod:`skops.io` (see :mod:`skcross.models`): sharing it is safe, since
    :func:`load_model` runs no code from it. The file is written to a
    temporary name and renamed, so an interrupted save leaves no partial file.

    Parameters
    ----------
    model : fitted estimator
        E.g. a fitted :func:`make_paper_pipeline`, :func:`make_svm_baseline`
        or :func:`make_logreg_baseline`; any scikit-learn estimator made of
        scikit-learn and skcross parts.
    path : str or path-like
        The file to write (``.skcross`` by convention); missing parent folders
        are created.
    metadata : dict, optional
        JSON-serializable facts to record with the model, e.g. ``data``,
        ``scores``, ``recipe`` (as :func:`train_model` returns). It may not
        contradict what the model tells of itself (``layout``, ``classes``,
        ``skcross_version``, ...), which is recorded in any case.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        If the model is not fitted, holds something skops cannot store, or
        ``metadata`` is not JSON-serializable or contradicts the model.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import numpy as np
    >>> from skcross import load_model, make_logreg_baseline, save_model
    >>> from skcross.datasets import make_crossing_poses
    >>> X, y, groups = make_crossing_poses(200, random_state=0)
    >>> pipe = make_logreg_baseline().fit(X, y)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "logreg.skcross"
    >>> _ = save_model(pipe, path, metadata={"note": "a doctest"})
    >>> loaded = load_model(path)
    >>> bool(np.array_equal(loaded.predict_proba(X), pipe.predict_proba(X)))
    True
    """
    import skops.io as sio
    from sklearn.utils.validation import check_is_fitted

    from ..deploy._compiled import CompiledPipeline

    if isinstance(model, CompiledPipeline):
        raise ValueError(
            "save_model stores a fitted scikit-learn estimator, and a CompiledPipeline "
            "is its numpy snapshot; save the pipeline (load_model(path, kind='pipeline') "
            "gives a model file's), which save_model stores with its predictor."
        )
    try:
        check_is_fitted(model)
    except Exception as error:  # NotFittedError, or not an estimator at all
        raise ValueError(f"save_model needs a fitted estimator: {error}") from None
    record = _describe(model)
    for key, value in _json_object(metadata).items():
        if key in record and record[key] is not None and record[key] != value:
            raise ValueError(
                f"metadata[{key!r}] = {value!r} contradicts the model, whose {key} is "
                f"{record[key]!r}; leave it out (it is recorded from the model)."
            )
        if record.get(key) is None:
            record[key] = value
    # the copy holds each MLP's weights as arrays instead of its torch net
    # (unfitted MLPs, e.g. a search's ``estimator``, have no net to replace)
    memo = {id(mlp.net_): _weights_of(mlp.net_) for mlp in _mlps(model) if "net_" in vars(mlp)}
    try:
        stored = sio.dumps(copy.deepcopy(model, memo))
    except Exception as error:
        raise ValueError(f"skops cannot store this model: {error}") from error
    members = [
        (_METADATA, json.dumps(record, indent=2, sort_keys=True) + "\n"),
        (_ESTIMATOR, stored),
        *_predictor_members(model),
    ]
    path = Path(path)
    path.absolute().parent.mkdir(parents=True, exist_ok=True)
    with atomic_output(path) as tmp:
        with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED) as archive:
            for name, data in members:
                info = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                archive.writestr(info, data)
    return path


def _predictor_members(model):
    """``(name, bytes)`` of the compiled predictor's members, none for a model that
    does not compile (a baseline, a search, a pipeline of other steps)."""
    from ..deploy._compiled import paper_pipeline_parts, parts_record

    try:
        description, arrays = parts_record(paper_pipeline_parts(model))
    except (TypeError, ValueError):
        return []
    members = [(_PREDICTOR, json.dumps(description, indent=2, sort_keys=True) + "\n")]
    for name, values in sorted(arrays.items()):
        buffer = io.BytesIO()
        np.save(buffer, values, allow_pickle=False)
        members.append((f"{_PREDICTOR_ARRAYS}{name}.npy", buffer.getvalue()))
    return members


def _read_predictor(archive, path):
    """The :class:`CompiledPipeline` of a model file's predictor members (numpy only)."""
    from ..deploy._compiled import CompiledPipeline, parts_from_record

    try:
        description = json.loads(_read_member(archive, _PREDICTOR, path))
        arrays = {}
        for name in archive.namelist():
            if name.startswith(_PREDICTOR_ARRAYS) and name.endswith(".npy"):
                key = name[len(_PREDICTOR_ARRAYS) : -len(".npy")]
                arrays[key] = np.load(
                    io.BytesIO(_read_member(archive, name, path)), allow_pickle=False
                )
        if not isinstance(description, dict):
            raise ValueError("its description is not a JSON object")
        return CompiledPipeline(parts_from_record(description, arrays))
    except (ValueError, KeyError, OSError) as error:
        raise ValueError(f"{path}: its predictor cannot be read ({error})") from None


def _without_predictor(path, out):
    """A copy of a model file without its predictor members, as files written
    before skcross stored the predictor are (for tests and benchmarks)."""
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(out, "w") as copy:
        for info in source.infolist():
            if info.filename != _PREDICTOR and not info.filename.startswith(_PREDICTOR_ARRAYS):
                copy.writestr(info, source.read(info.filename))
    return Path(out)


def has_predictor(path=None):
    """Whether a model file (default the built-in one) holds the compiled predictor
    that ``load_model(kind="predictor")`` reads without skops or torch."""
    path = BUILTIN_MODEL if path is None else Path(path)
    with _open(path) as archive:
        return _PREDICTOR in archive.namelist()


def _json_object(metadata):
    """``metadata`` as a JSON object (dict with str keys), or a clear error."""
    if metadata is None:
        return {}
    if not isinstance(metadata, dict):
        raise ValueError(f"metadata must be a dict; got {type(metadata).__name__}.")
    try:
        return json.loads(json.dumps(metadata, default=_json_value))
    except (TypeError, ValueError) as error:
        raise ValueError(f"metadata must be JSON-serializable: {error}.") from None


#: The compressions of ``joblib.dump(..., compress=...)``: the magic bytes a file
#: starts with (joblib's own prefixes) and a decompressor for its first bytes.
#: (``compress="lz4"`` needs the lz4 package, which skcross does not use.)
_JOBLIB_COMPRESSIONS = (
    (b"\x78", zlib.decompressobj),  # zlib: compress=True or a level, joblib's default
    (b"\x1f\x8b", lambda: zlib.decompressobj(16 + zlib.MAX_WBITS)),  # gzip
    (b"BZh", bz2.BZ2Decompressor),
    (b"\xfd7zXZ\x00", lambda: lzma.LZMADecompressor(lzma.FORMAT_XZ)),
    (b"\x5d\x00", lambda: lzma.LZMADecompressor(lzma.FORMAT_ALONE)),
)
#: How much of a compressed file is read to find the pickle in it: bz2 gives
#: nothing before a whole block (up to 900 kB of pickle) is in
_COMPRESSED_READ_LIMIT = 4 << 20


def _starts_a_pickle(start):
    # pickle protocol 2+ starts with PROTO (0x80); joblib.dump writes such a pickle
    return len(start) >= 2 and start[0] == 0x80 and 2 <= start[1] <= 5


def _holds_a_pickle(file):
    """Whether an open file is a pickle, plain or compressed as joblib compresses
    one: its first bytes are read (decompressed), nothing is unpickled."""
    start = file.read(8)
    if _starts_a_pickle(start):
        return True
    for magic, decompressor in _JOBLIB_COMPRESSIONS:
        if start.startswith(magic):
            stream, data, read = decompressor(), start, len(start)
            try:
                while True:
                    out = stream.decompress(data, 2)  # the first 2 bytes are enough
                    if out or stream.eof or read > _COMPRESSED_READ_LIMIT:
                        return _starts_a_pickle(out)
                    data = file.read(64 << 10)
                    read += len(data)
                    if not data:
                        return False
            except (zlib.error, OSError, EOFError, lzma.LZMAError):
                return False  # not that compression after all
    return False


def _member_limit(name):
    return METADATA_LIMIT if name == _METADATA else MEMBER_LIMIT


def _check_members(archive, path):
    """Refuse a model file whose members could exhaust memory, or are ambiguous,
    before any is inflated: the one check of every member, whatever its name.

    A name twice (``unzip -p`` shows one copy, Python's reader another), a
    member declared above its limit, all of them above :data:`TOTAL_LIMIT`,
    or one compressed more than :data:`RATIO_LIMIT` to one.
    """
    infos = archive.infolist()
    counts = Counter(info.filename for info in infos)
    twice = sorted(name for name, count in counts.items() if count > 1)
    if twice:
        raise ValueError(
            f"{path} holds {', '.join(twice)} more than once; a model file holds each member "
            "once (which copy a reader takes differs), so it was edited or is damaged."
        )
    for info in infos:
        limit = _member_limit(info.filename)
        if info.file_size > limit:
            raise ValueError(
                f"{path}: its member {info.filename} would inflate to {info.file_size:,} "
                f"bytes, above the model-file limit of {limit:,}; it is not a model "
                "skcross wrote (docs/guarantees.rst, model files)."
            )
        ratio = info.file_size / max(info.compress_size, 1)
        if info.file_size > _RATIO_FROM and ratio > RATIO_LIMIT:
            raise ValueError(
                f"{path}: its member {info.filename} inflates {ratio:,.0f} times (from "
                f"{info.compress_size:,} to {info.file_size:,} bytes), above the model-file "
                f"limit of {RATIO_LIMIT}; it is not a model skcross wrote."
            )
    total = sum(info.file_size for info in infos)
    if total > TOTAL_LIMIT:
        raise ValueError(
            f"{path}: its members would inflate to {total:,} bytes together, above the "
            f"model-file limit of {TOTAL_LIMIT:,}."
        )


def _read_member(archive, name, path):
    """The bytes of one member, read within its limit (even if the ZIP directory
    understates its size); a damaged member is a ValueError naming the file."""
    limit = _member_limit(name)
    blocks, size = [], 0
    try:
        with archive.open(name) as member:
            while block := member.read(_READ_BLOCK):
                size += len(block)
                if size > limit:
                    raise ValueError(
                        f"{path}: its member {name} inflates to more than the model-file "
                        f"limit of {limit:,} bytes."
                    )
                blocks.append(block)
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError) as error:
        raise ValueError(_damaged(path, error)) from None
    return b"".join(blocks)


def _check_skops_members(stored, path):
    """The limits of :func:`_check_members` on the ZIP archive skops writes (the
    estimator's schema and arrays), before skops inflates any of it."""
    try:
        with zipfile.ZipFile(io.BytesIO(stored)) as inner:
            _check_members(inner, f"{path} ({_ESTIMATOR})")
    except zipfile.BadZipFile as error:
        raise ValueError(_damaged(path, error)) from None


def _damaged(path, error):
    return (
        f"{path} is damaged ({error}); it is not the model file skcross wrote: copy it "
        "again or write it anew with skcross train / skcross.save_model."
    )


def _open(path):
    """The archive of a model file, or a clear error naming the file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"model file not found: {path}")
    with path.open("rb") as file:
        pickled = _holds_a_pickle(file)
    if pickled:
        raise ValueError(
            f"{path} is a pickle/joblib file, which would run code when loaded; skcross "
            "reads only model files from skcross train or skcross.save_model."
        )
    try:
        archive = zipfile.ZipFile(path)
    except zipfile.BadZipFile:
        raise ValueError(
            f"{path} is not a skcross model file (not a ZIP archive); write model files "
            "with skcross.save_model or skcross train."
        ) from None
    except (EOFError, OSError, ValueError, NotImplementedError) as error:  # a bad directory
        raise ValueError(_damaged(path, error)) from None
    try:
        _check_members(archive, path)
        names = set(archive.namelist())
        if not {_METADATA, _ESTIMATOR} <= names:
            raise ValueError(
                f"{path} is not a skcross model file: it lacks {_METADATA} / {_ESTIMATOR}."
            )
    except BaseException:
        archive.close()
        raise
    return archive


def _read_metadata(archive, path):
    text = _read_member(archive, _METADATA, path)
    try:
        metadata = json.loads(text)
    except ValueError as error:
        raise ValueError(f"{path}: {_METADATA} is not valid JSON ({error}).") from None
    if not isinstance(metadata, dict) or metadata.get("format") != FORMAT:
        raise ValueError(f"{path} is not a skcross model file (its format is not {FORMAT!r}).")
    version = metadata.get("format_version")
    if not isinstance(version, int) or version > FORMAT_VERSION:
        raise ValueError(
            f"{path} has model-file format version {version!r}; this skcross "
            f"({__version__}) reads up to {FORMAT_VERSION}: upgrade skcross."
        )
    return metadata


def read_model_metadata(path=None):
    """The metadata of a model file, without loading the model.

    Parameters
    ----------
    path : str or path-like, optional
        A model file; by default the built-in model's.

    Returns
    -------
    dict
        The parsed ``metadata.json``: ``format``, ``format_version``,
        ``skcross_version``, ``versions``, ``estimator``, ``steps``,
        ``layout``, ``layout_keypoints``, ``classes``, ``n_features_in``,
        ``feature_names_in``, and whatever the writer added (``data``,
        ``scores``, ``recipe`` for files written by ``skcross train``).

    Examples
    --------
    >>> from skcross import read_model_metadata
    >>> meta = read_model_metadata()  # the built-in model's
    >>> meta["layout"], meta["classes"]
    ('coco17', ['C', 'LONG', 'NC'])
    """
    path = BUILTIN_MODEL if path is None else Path(path)
    with _open(path) as archive:
        return _read_metadata(archive, path)


def load_model(path=None, *, kind="auto", trusted=None, return_metadata=False):
    """Load a model file written by :func:`save_model` or ``skcross train``.

    By default, for predicting: the file's compiled predictor
    (:class:`~skcross.CompiledPipeline`), read with numpy alone -- no
    scikit-learn, skops or torch is imported, so it takes a fraction of a
    second. ``kind="pipeline"`` rebuilds the fitted scikit-learn pipeline
    through :mod:`skops.io` (and torch, for an MLP), for refitting,
    ``get_params`` / ``set_params``, a grid search or its ``named_steps``: a
    few seconds.

    Without ``path``, the built-in model: the recipe of
    :data:`skcross.models.BUILTIN_RECIPE` (the robust pipeline on COCO-17
    poses) trained on real JAAD x AlphaPose poses and
    :func:`skcross.datasets.load_synthetic`, shipped in the package so that it
    needs neither a download nor minutes of training on first use. Its
    metadata records its data and their licences, and its scores on the
    held-out val videos.

    Loading runs no code from the file: the estimator is rebuilt by
    :mod:`skops.io` from the types skcross trusts (scikit-learn's and
    skcross's own); a file holding any other type is refused unless that type
    is listed in ``trusted``. The predictor is plain JSON and ``.npy`` arrays
    (read with ``allow_pickle=False``).

    Parameters
    ----------
    path : str or path-like, optional
        A model file; by default the built-in model.
    kind : {"auto", "predictor", "pipeline"}, default="auto"
        What to load. ``"predictor"``: the :class:`~skcross.CompiledPipeline`
        the file holds (numpy only; a file written before skcross stored it is
        loaded through skops and compiled). ``"pipeline"``: the fitted
        estimator, through skops. ``"auto"``: the predictor when the file
        holds one (every pipeline that compiles: the paper and robust
        pipelines, the built-in model), else the pipeline (the baselines, or
        a file written before skcross stored the predictor). Either answers
        ``predict``, ``predict_proba`` and ``score`` alike and has
        ``classes_``, ``n_features_in_`` and ``feature_names_in_``.
    trusted : list of str, optional
        Further type names to trust (as
        :func:`skops.io.get_untrusted_types` lists them), for models with
        your own estimators, when the estimator is loaded (the predictor
        holds arrays only). Only list types from code you trust.
    return_metadata : bool, default=False
        Also return the file's metadata (see :func:`read_model_metadata`).

    Returns
    -------
    model : CompiledPipeline or fitted estimator
        Ready to ``predict`` / ``predict_proba`` poses of the layout recorded
        in its metadata (see ``kind``).
    metadata : dict
        Only with ``return_metadata=True``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file is not a skcross model file, was written by a newer
        format, or holds types that are not trusted; with
        ``kind="predictor"``, if its model does not compile.

    Warns
    -----
    InconsistentSkcrossVersionWarning
        When the file was written by another skcross version (once per file:
        the estimators inside it do not warn again).

    Examples
    --------
    >>> from skcross import load_model
    >>> from skcross.datasets import make_crossing_poses
    >>> model, meta = load_model(return_metadata=True)  # the built-in model's predictor
    >>> type(model).__name__, model.layout_, model.classes_.tolist()
    ('CompiledPipeline', 'coco17', ['C', 'LONG', 'NC'])
    >>> meta["scores"]["split"], sorted(meta["scores"]["smoothed"]["recall"])  # val videos
    ('val', ['C', 'LONG', 'NC'])
    >>> poses = make_crossing_poses(300, random_state=1, as_frame=True)
    >>> meta["feature_names_in"][:3]
    ['nose_x', 'nose_y', 'nose_c']
    >>> bool(model.score(poses.data, poses.target) > 0.5)
    True

    The fitted scikit-learn pipeline, to refit or inspect:

    >>> pipeline = load_model(kind="pipeline")
    >>> list(pipeline.named_steps)  # the robust pipeline (make_robust_pipeline)
    ['select', 'normalize', 'mlp']
    >>> bool((pipeline.predict(poses.data) == model.predict(poses.data)).all())
    True
    """
    if kind not in _KINDS:
        raise ValueError(f"kind must be one of {list(_KINDS)}; got {kind!r}.")
    path = BUILTIN_MODEL if path is None else Path(path)
    with _open(path) as archive:
        metadata = _read_metadata(archive, path)
        light = kind != "pipeline" and _PREDICTOR in archive.namelist()
        if light:
            model = _read_predictor(archive, path)
        else:
            stored = _read_member(archive, _ESTIMATOR, path)
    warn_if_other_version(f"model file {path}", metadata.get("skcross_version"))
    if light:
        found = model.layout_
    else:
        model = _load_estimator(stored, path, trusted)
        found = getattr(layout_of(model), "name", None)
        if kind == "predictor":
            from ..deploy._compiled import compile_pipeline

            try:
                model = compile_pipeline(model)
            except (TypeError, ValueError) as error:
                raise ValueError(
                    f"{path}: its model does not compile to a predictor ({error}); load "
                    "it with kind='pipeline'."
                ) from None
    recorded = metadata.get("layout")
    if found is not None and recorded not in (None, found):
        raise ValueError(
            f"{path}: its metadata says layout {recorded!r} but its model reads "
            f"{found!r} poses; the file was edited or is damaged."
        )
    recorded, classes = metadata.get("classes"), getattr(model, "classes_", None)
    if recorded is not None and classes is not None and recorded != [_plain(c) for c in classes]:
        raise ValueError(
            f"{path}: its metadata says classes {recorded!r} but its model predicts "
            f"{[_plain(c) for c in classes]!r}; the file was edited or is damaged."
        )
    return (model, metadata) if return_metadata else model


def _load_estimator(stored, path, trusted):
    """The estimator of a model file's skops member, with its MLP nets rebuilt."""
    import skops.io as sio

    allowed = _trusted_types() | set(trusted or ())
    _check_skops_members(stored, path)
    try:
        untrusted = sio.get_untrusted_types(data=stored)
    except Exception as error:
        raise ValueError(f"{path}: its estimator cannot be read ({error}).") from None
    refused = sorted(set(untrusted) - allowed)
    if refused:
        raise ValueError(
            f"{path} holds types skcross does not trust: {refused}; if you trust "
            "the code they come from, pass them as load_model(..., trusted=[...])."
        )
    with warnings.catch_warnings():
        # the file's own version check covers the estimators inside it
        warnings.simplefilter("ignore", InconsistentSkcrossVersionWarning)
        try:
            model = sio.loads(stored, trusted=sorted(set(untrusted)))
        except Exception as error:  # a crafted file: its checksums hold, its content not
            raise ValueError(f"{path}: its estimator cannot be read ({error}).") from None
    for mlp in _mlps(model):
        if isinstance(getattr(mlp, "net_", None), _MLPWeights):
            _restore_net(mlp, path)
    return model
