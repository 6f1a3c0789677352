"""Per-detection crossing states of one video's pose table (the core of ``skcross predict``).

For each video: convert the poses to the model's layout when they are in
another one, give every detection a track (the input's track column, the
estimator's own tracker ids, or :func:`skcross.tracking.link_tracks`), find
the usable poses (:func:`skcross.usable_mask`, by the model's normalizer),
predict the class probabilities (through :func:`compile_pipeline` when the
model compiles, else the pipeline itself), and optionally filter them over
time per track (:class:`skcross.tracking.CrossingStateFilter`). An unusable
pose gets what the API gives it -- the model's label and probabilities --
with ``usable`` False, and is no evidence for the filter; nothing is dropped.
"""

import functools
import warnings

import numpy as np
import pandas as pd

from .._classes import CLASSES, format_names
from ..pose._convert import in_model_layout
from ..pose._input import is_keypoint_column, with_unit_confidences
from ..pose._layouts import get_layout, keypoint_columns, split_keypoint_column
from ._compiled import CompiledPipeline

__all__ = ["InputNote", "VideoPredictor"]


class InputNote(UserWarning):
    """How the input was read, worth a line (``skcross predict: note: ...``) but not
    a problem: e.g. confidences filled in for a table without them."""


# output columns that describe the detection, in this order when present
_BOX = ["xtl", "ytl", "xbr", "ybr"]


class VideoPredictor:
    """A fitted skcross pipeline ready to label the detections of pose tables.

    Parameters
    ----------
    model : Pipeline or CompiledPipeline
        A fitted skcross pipeline whose first step is ``select``
        (:class:`StablePoseSelector`), e.g. from :func:`skcross.load_model`, or
        a :class:`CompiledPipeline` (``load_model(kind="predictor")``, which
        needs neither scikit-learn nor torch).
    smooth : bool
        Add the per-track filtered states and probabilities.
    smoother : {"hmm", "track"}
        How: :class:`~skcross.tracking.CrossingStateFilter`, or the built-in track
        model (:class:`~skcross.tracking.TrackStateClassifier`, probabilities and box
        kinematics; the box columns, else the keypoints' box).
    name : str
        How errors name the model (its file).
    track_column : str or None
        The table's column of track ids (identifiers, as they are), used when
        the table has it; else the estimator's own tracker ids, else
        :func:`~skcross.tracking.link_tracks`. None: always link.
    filter_params : dict, optional
        Parameters of the ``smooth`` filter (``switch_probability``).
    link_params : dict, optional
        Parameters of :func:`~skcross.tracking.link_tracks` (``max_distance``,
        ``max_gap``).
    """

    def __init__(
        self,
        model,
        *,
        smooth=False,
        smoother="hmm",
        name="the model",
        track_column="track",
        filter_params=None,
        link_params=None,
    ):
        if isinstance(model, CompiledPipeline):
            self.predictor, self.compiled, layout = model, True, model.layout_
        else:
            select = getattr(model, "named_steps", {}).get("select")
            if select is None or not hasattr(select, "layout"):
                raise ValueError(
                    f"{name}: not a skcross pose pipeline (its first step must be 'select', "
                    f"a StablePoseSelector); got {type(model).__name__}."
                )
            layout = select.layout
            try:
                from ._compiled import compile_pipeline

                self.predictor = compile_pipeline(model)
                self.compiled = True
            except (TypeError, ValueError):  # a baseline, or steps compile cannot reproduce
                self.predictor = model
                self.compiled = False
        self.model = model
        self.name = name
        self._layout = get_layout(layout)
        self.layout = self._layout.name
        self.classes = np.asarray(model.classes_)
        self.smooth = smooth
        self.track_column = track_column
        self.link_params = dict(link_params or {})
        # the paper's order of the classes in the output's probability columns
        order = [c for c in CLASSES if c in set(self.classes)]
        order += [c for c in self.classes if c not in order]
        self._columns = [int(np.flatnonzero(self.classes == c)[0]) for c in order]
        self.probability_columns = [f"p_{c}" for c in order]
        self.smoother = smoother
        if smooth and smoother == "hmm":
            # CrossingStateFilter's arithmetic, without importing scikit-learn
            from ..tracking._forward_filter import (
                DEFAULT_SWITCH_PROBABILITY,
                filter_tracks,
                n_filter_classes,
            )

            params = dict(filter_params or {})
            switch = params.pop("switch_probability", DEFAULT_SWITCH_PROBABILITY)
            if params:
                raise TypeError(f"filter_params takes switch_probability; got {sorted(params)}.")
            n_filter_classes(self.classes, switch)  # checked before any video is read
            self._filter = functools.partial(
                filter_tracks, classes=list(self.classes), switch_probability=switch
            )
        elif smooth:
            from ..tracking import load_track_model

            self._filter = load_track_model()
            wanted = [str(c) for c in self._filter.classes]
            if set(wanted) - {str(c) for c in self.classes}:
                raise ValueError(
                    f"{name}: the track model (--smoother track) reads the probabilities of "
                    f"{wanted}; the model gives {list(self.classes)}: use --smoother hmm."
                )
            if filter_params:
                self._filter.set_params(**filter_params)

    def output_columns(self, table):
        """The columns :meth:`predict` gives for ``table``."""
        columns = ["video", "frame", "track"]
        # the pedestrian ids of a JAAD / synthetic sequence table, to join its labels back
        columns += [c for c in ("ped_id", "person") if c in table.columns]
        columns += [c for c in _BOX if c in table.columns]
        columns += self.carried_columns(table)
        return columns + self._state_columns()

    def _state_columns(self):
        columns = ["state", *self.probability_columns, "usable"]
        if self.smooth:
            columns += ["state_smoothed", *(f"{c}_smoothed" for c in self.probability_columns)]
            columns.append("evidence_age")  # frames since the track's last usable pose
        return columns

    def carried_columns(self, table):
        """The columns of ``table`` carried to the output unchanged: all but its
        keypoint columns and the ones the output gives itself (a detection score,
        a pedestrian id, a user's own column ...)."""
        known = {"video", "frame", "track", "ped_id", "person", *_BOX, *self._state_columns()}
        known.add(self.track_column)  # its ids are the output's track column
        return [c for c in table.columns if c not in known and not is_keypoint_column(c)]

    def predict(self, table, source):
        """One row per detection of ``table``: track, box, state, probabilities, usable.

        Parameters
        ----------
        table : DataFrame
            One video's reader table (``video``, ``frame``, ``person``,
            keypoint columns, ``attrs["layout"]``), sorted by frame.
        source : str
            How errors name the input (its file or folder).

        Returns
        -------
        DataFrame
            Columns of :meth:`output_columns`, rows in the table's order.
        """
        layout = table.attrs.get("layout") or self.layout
        own = set(self._state_columns())
        taken = [c for c in table.columns if c in own]
        if taken:
            raise ValueError(
                f"{source}: has the columns {taken}, which the output gives itself "
                "(other columns are carried to it unchanged); rename or drop them."
            )
        if self.track_column not in (None, "track") and "track" in table.columns:
            raise ValueError(
                f"{source}: has a 'track' column, and --track-column names "
                f"{self.track_column!r}, whose ids the output's 'track' column holds; "
                "drop or rename the input's 'track' column (nothing of it would be kept)."
            )
        tracks = self._tracks(table, layout, source)
        n = len(table)
        proba = np.full((n, len(self.classes)), np.nan)
        usable = np.zeros(n, dtype=bool)
        if n:  # a video whose frames show nobody still gives its (empty) table
            poses = in_model_layout(table, layout, self.layout, source=source, model=self.name)
            X = self._model_input(poses, source)
            usable, proba = self._usable_and_proba(X)
        # one dict of arrays, one DataFrame: column-by-column assignment costs more
        out = {c: table[c].to_numpy() for c in ("video", "frame") if c in table.columns}
        out["video"] = out["video"].astype(str)
        out["track"] = tracks
        for c in ("ped_id", "person", *_BOX, *self.carried_columns(table)):
            if c in table.columns:
                out[c] = table[c].to_numpy()
        self._add_states(out, proba, np.isfinite(proba).all(axis=1), "")
        out["usable"] = usable
        if self.smooth:
            # along each track in frame order, whatever the row order; an unusable
            # pose is no evidence; NaN before a track's first usable pose: no state
            evidence = np.where(usable[:, None], proba, np.nan)
            smoothed, states = proba, None
            if n:
                smoothed, states = self._smoothed(evidence, tracks, out, table, layout, source)
            self._add_states(out, smoothed, np.isfinite(smoothed).all(axis=1), "_smoothed")
            if states is not None:  # the track model's decision (its hysteresis)
                out["state_smoothed"] = states
            from ..tracking._evidence import evidence_age

            evident = np.isfinite(evidence).all(axis=1)
            out["evidence_age"] = evidence_age(tracks, out["frame"], evident)
        return pd.DataFrame(out, columns=self.output_columns(table))

    def _usable_and_proba(self, X):
        """The usable poses, by the model's normalizer (:func:`skcross.usable_mask`),
        and every pose's probabilities, as ``predict_proba`` gives them; the
        unusable poses are counted by the ``usable`` column and the run's summary,
        not by a warning per video. A model that refuses them
        (``on_invalid="raise"``) gives them NaN: no answer."""
        if self.compiled:  # one normalization, without importing scikit-learn
            return self.predictor.usable_and_proba(X)
        from ..pose._invalid import InvalidPoseWarning
        from ..pose._usable import usable_mask

        usable = usable_mask(self.predictor, X)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", InvalidPoseWarning)
            try:
                return usable, self.predictor.predict_proba(X)
            except ValueError:
                if usable.all():
                    raise
            # normalize__on_invalid="raise": the usable poses alone
            proba = np.full((len(usable), len(self.classes)), np.nan)
            if usable.any():
                rows = X[usable] if isinstance(X, np.ndarray) else X.loc[usable]
                proba[usable] = self.predictor.predict_proba(rows)
            return usable, proba

    def _smoothed(self, proba, tracks, out, table, layout, source):
        try:
            if self.smoother == "hmm":
                return self._filter(proba, tracks=tracks, frames=out["frame"]), None
            from ..tracking._track_model import track_states, track_table

            rows = track_table(
                self._filter, tracks, out["frame"], proba, self.classes, table, layout
            )
            smoothed, states, _ = track_states(self._filter, rows)
            columns = [list(self._filter.classes_).index(c) for c in self.classes]
            return smoothed[:, columns], states
        except ValueError as error:
            raise ValueError(
                f"{source}: video {out['video'][0]!r}: {error} (rows count from 0 within the "
                "video). A track is one pedestrian: fix its ids, or link the detections into "
                "tracks instead (skcross predict --track-column none)."
            ) from None

    def _add_states(self, out, proba, known, suffix):
        state = np.full(len(proba), None, dtype=object)
        if known.any():
            state[known] = self.classes[np.argmax(proba[known], axis=1)]
        out[f"state{suffix}"] = state
        for name, column in zip(self.probability_columns, self._columns, strict=True):
            out[f"{name}{suffix}"] = proba[:, column]

    def _tracks(self, table, layout, source):
        column = self.track_column
        if column is not None and column in table.columns:
            return table[column].to_numpy()  # identifiers (integers or text), as they are
        if column is not None and table.attrs.get("person_is_track"):
            return table["person"].to_numpy(dtype=np.int64)
        if len(table) == 0:
            return np.zeros(0, dtype=np.int64)
        from ..tracking._link import link_table

        # link_tracks' numbers (from 0 within the video; -1 for a detection
        # without keypoints), without its scikit-learn parameter validation
        return link_table(table, layout=layout, **self.link_params)

    def _model_input(self, poses, source):
        names = getattr(self.model, "feature_names_in_", None)
        if names is not None:
            columns, needs = list(names), "was trained on"
        else:
            with_confidence = self.model.n_features_in_ == 3 * self._layout.n_keypoints
            columns = keypoint_columns(self._layout, confidence=with_confidence)
            needs = (
                f"needs ({self.model.n_features_in_} values per pose"
                f"{', with confidences' if with_confidence else ''})"
            )
        poses = self._with_confidences(poses, columns, source)
        absent = [c for c in columns if c not in poses.columns]
        if absent:
            raise ValueError(
                f"{source}: lacks the columns {format_names(absent)} that {self.name} {needs}."
            )
        if names is not None:
            return poses.loc[:, columns].reset_index(drop=True)
        return poses[columns].to_numpy(dtype=np.float64, na_value=np.nan)

    def _with_confidences(self, poses, columns, source):
        """Poses without the confidences the model reads get 1 for a keypoint that is
        there and 0 for a missing one (NaN), with a note: the model's missing-keypoint
        rule then reads them as it would the estimator's."""
        wanted = [c for c in columns if split_keypoint_column(c)[1] == "c"]
        poses, added = with_unit_confidences(poses, wanted)
        if not added:
            return poses
        shown = format_names(added, 3)
        warnings.warn(
            InputNote(
                f"{source}: no confidence columns for {len(added)} keypoint(s) ({shown}): "
                "each gets confidence 1 where its x and y are numbers and 0 where they are "
                f"missing (NaN), so {self.name} reads missing keypoints as it does with "
                "confidences."
            ),
            stacklevel=2,
        )
        return poses
