"""Per-detection crossing states of one video's pose table (the core of ``skcross predict``).

For each video, in one pass down: give every detection a track (the input's
track column, the estimator's own tracker ids, or
:func:`skcross.tracking.link_tracks`), convert the poses to the model's layout
when they are in another one, find the usable poses and their class
probabilities (:func:`skcross.usable_mask`, by the model's normalizer; from
one normalization through :func:`compile_pipeline` when the model compiles,
else the pipeline itself), and optionally filter them over time per track
(:class:`skcross.tracking.CrossingStateFilter`). An unusable
pose gets what the API gives it -- the model's label and probabilities --
with ``usable`` False, and is no evidence for the filter; nothing is dropped.
"""

import functools
import warnings

import numpy as np
import pandas as pd

from .._classes import CLASSES, format_names
from ..pose._convert import in_model_layout
from ..pose._input import model_input, read_keypoints
from ..pose._layouts import is_keypoint_column, layout_columns
from ..tracking._link import link_table
from ._compiled import CompiledPipeline, compile_pipeline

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
                self.predictor = compile_pipeline(model)
                self.compiled = True
            except (TypeError, ValueError):  # a baseline, or steps compile cannot reproduce
                self.predictor = model
                self.compiled = False
        self.model = model
        self.name = name
        self._resolved = layout_columns(layout)
        self.layout = self._resolved.layout.name
        self.classes = np.asarray(model.classes_)
        self.smooth = smooth
        self.track_column = track_column
        self.link_params = dict(link_params or {})
        # the paper's order of the classes in the output's probability columns
        order = [c for c in CLASSES if c in set(self.classes)]
        order += [c for c in self.classes if c not in order]
        self._columns = [int(np.flatnonzero(self.classes == c)[0]) for c in order]
        self.probability_columns = [f"p_{c}" for c in order]
        self._state_columns = ["state", *self.probability_columns, "usable"]
        if smooth:
            smoothed = [f"{c}_smoothed" for c in self.probability_columns]
            # evidence_age: frames since the track's last usable pose
            self._state_columns += ["state_smoothed", *smoothed, "evidence_age"]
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
        return columns + self._state_columns

    def carried_columns(self, table):
        """The columns of ``table`` carried to the output unchanged: all but its
        keypoint columns and the ones the output gives itself (a detection score,
        a pedestrian id, a user's own column ...)."""
        known = {"video", "frame", "track", "ped_id", "person", *_BOX, *self._state_columns}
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
        self._check_columns(table, source)
        columns = self.output_columns(table)
        # the table's keypoints, read and checked once: what linking, conversion, the
        # model's input and smoothing's boxes read
        named = table.attrs.get("layout")
        resolved = layout_columns(named) if named else self._resolved
        keypoints = read_keypoints(table, resolved, source=source)
        n, track = len(table), self.track_column
        if track is not None and track in table.columns:
            tracks = table[track].to_numpy()  # identifiers (integers or text), as they are
        elif track is not None and table.attrs.get("person_is_track"):
            tracks = table["person"].to_numpy(dtype=np.int64)
        else:
            # link_tracks' numbers (from 0 within the video; -1 for a detection
            # without keypoints), without its scikit-learn parameter validation
            tracks = link_table(table, keypoints, **self.link_params)
        usable, proba = np.zeros(n, dtype=bool), np.full((n, len(self.classes)), np.nan)
        if n:  # a video whose frames show nobody still gives its (empty) table
            poses = in_model_layout(keypoints, resolved, self._resolved, source=source,
                                    model=self.name)  # fmt: skip
            names, width = getattr(self.model, "feature_names_in_", None), self.model.n_features_in_
            X, added = model_input(poses, table, names, width, source=source, model=self.name,
                                   as_array=self.compiled)  # fmt: skip
            if added:
                warnings.warn(
                    InputNote(
                        f"{source}: no confidence columns for {len(added)} keypoint(s) "
                        f"({format_names(added, 3)}): each gets confidence 1 where its x and y "
                        "are numbers and 0 where they are missing (NaN), so "
                        f"{self.name} reads missing keypoints as it does with confidences."
                    ),
                    stacklevel=2,
                )
            if self.compiled:  # one normalization, without importing scikit-learn
                usable, proba = self.predictor.usable_and_proba(X)
            else:
                from ..pose._usable import usable_and_proba

                usable, proba = usable_and_proba(self.predictor, X)
        # one dict of arrays, one DataFrame: column-by-column assignment costs more
        out = {c: table[c].to_numpy() for c in columns if c in table.columns and c != "track"}
        out["video"] = out["video"].astype(str)
        out["track"], out["usable"] = tracks, usable
        probabilities = {"": proba}
        if self.smooth:
            # along each track in frame order, whatever the row order; an unusable
            # pose is no evidence; NaN before a track's first usable pose: no state
            evidence = np.where(usable[:, None], proba, np.nan)
            from ..tracking._evidence import evidence_age

            out["evidence_age"] = evidence_age(tracks, out["frame"], np.isfinite(evidence).all(1))
            smoothed, states = proba, None
            if n:
                smoothed, states = self._smoothed(evidence, tracks, out, table, keypoints, source)
            probabilities["_smoothed"] = smoothed
        for suffix, values in probabilities.items():
            known = np.isfinite(values).all(axis=1)
            state = np.full(len(values), None, dtype=object)
            if known.any():
                state[known] = self.classes[np.argmax(values[known], axis=1)]
            out[f"state{suffix}"] = state
            for name, column in zip(self.probability_columns, self._columns, strict=True):
                out[f"{name}{suffix}"] = values[:, column]
        if self.smooth and states is not None:  # the track model's decision (its hysteresis)
            out["state_smoothed"] = states
        return pd.DataFrame(out, columns=columns)

    def _check_columns(self, table, source):
        """Refuse a table whose columns the output would overwrite."""
        taken = [c for c in table.columns if c in self._state_columns]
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

    def _smoothed(self, proba, tracks, out, table, keypoints, source):
        try:
            if self.smoother == "hmm":
                return self._filter(proba, tracks=tracks, frames=out["frame"]), None
            from ..tracking._track_model import track_states, track_table

            rows = track_table(
                self._filter, tracks, out["frame"], proba, self.classes, table, keypoints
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
