"""What a predict run reports: the input's coordinates brought to pixels, the
summary line and the figures of ``plot``.

:func:`skcross.deploy.predict_to_file` calls the functions here; the
per-video work stays in :mod:`skcross.deploy._predict`.
"""

import re
import time
from pathlib import Path

import numpy as np

from .._classes import labelled, trusted_states
from .._io import output_folder, write_figure
from ..pose._coordinates import to_pixels

__all__ = ["RunSummary", "declare_coordinates", "in_pixels", "output_name", "write_plots"]


def in_pixels(videos, coordinates, image_size):
    """The :class:`~skcross.datasets._formats.PoseVideo` units of ``videos``, each
    loading its table in pixels (:func:`skcross.to_pixels`); unchanged for pixels."""
    if coordinates == "pixels":
        return videos
    return (_PixelVideo(unit, coordinates, image_size) for unit in videos)


class _PixelVideo:
    """A video unit whose table comes in pixels (picklable, for --n-jobs)."""

    def __init__(self, unit, coordinates, image_size):
        self.unit, self.coordinates, self.image_size = unit, coordinates, image_size
        self.video, self.source = unit.video, unit.source

    def load(self):
        table = self.unit.load()
        try:
            converted = to_pixels(table, self.coordinates, image_size=self.image_size)
        except ValueError as error:
            raise ValueError(f"{self.source}: --coordinates {self.coordinates}: {error}") from None
        converted.attrs = dict(table.attrs)
        return converted


def declare_coordinates(model, coordinates):
    """``model`` reading 0..1 isotropic coordinates as they are, for ``--coordinates
    normalized`` (the others are brought to pixels before the model)."""
    if coordinates != "normalized":
        return model
    if not hasattr(model, "set_params") or "select" not in getattr(model, "named_steps", {}):
        raise ValueError(
            "coordinates='normalized' needs the model's scikit-learn pipeline, whose "
            "selector reads 0..1 coordinates as they are (select__coordinates): "
            "load_model(kind='pipeline'), as skcross predict --coordinates normalized "
            f"does; {type(model).__name__} reads pixels (skcross.to_pixels brings the "
            "poses to them)."
        )
    return model.set_params(select__coordinates="normalized")


class RunSummary:
    """What a predict run gave, for its summary line: states, tracks, usable share,
    label switches along the tracks, accuracy against a carried label column, time
    per pose."""

    def __init__(self, keep=False):
        self.started = self.ended = time.perf_counter()
        self.videos = self.rows = self.usable = 0
        self.format = self.layout = self.compiled = None  # set by predict_to_file
        self.states = {}
        self.tracks = set()
        self.smoothed = False
        self.switches = {"state": 0, "state_smoothed": 0}
        self.labelled = {"state": [0, 0], "state_smoothed": [0, 0]}  # [right, answered]
        self.label = None
        self.results = [] if keep else None

    def add(self, video, result):
        self.videos += 1
        self.rows += len(result)
        self.usable += int(result["usable"].sum())
        states = result.assign(state=trusted_states(result))  # an unusable pose: no state
        self.smoothed = "state_smoothed" in result.columns
        column = "state_smoothed" if self.smoothed else "state"
        for state, count in states[column].value_counts(dropna=False).items():
            key = "no state" if not isinstance(state, str) else state
            self.states[key] = self.states.get(key, 0) + int(count)
        self.tracks.update((str(video), track) for track in result["track"].tolist())
        label = next((c for c in LABEL_COLUMNS if c in result.columns), None)
        self.label = self.label or label
        for kind in ("state", "state_smoothed")[: 1 + self.smoothed]:
            self.switches[kind] += label_switches(states, kind)
            if label is not None:
                right, answered = _agreement(states[kind], result[label])
                self.labelled[kind][0] += right
                self.labelled[kind][1] += answered
        if self.results is not None:
            self.results.append((video, result))
        self.ended = time.perf_counter()  # the time per pose: reading, predicting, writing

    def line(self, classes=("C", "NC", "LONG")):
        """``skcross predict: 694 poses in 24 track(s): C 448, ...; 98.8% usable; ...``"""
        elapsed = self.ended - self.started
        order = [c for c in classes if c in self.states]
        order += sorted(k for k in self.states if k not in order and k != "no state")
        order += ["no state"] if "no state" in self.states else []
        counts = ", ".join(f"{state} {self.states[state]:,}" for state in order)
        share = self.usable / self.rows if self.rows else 0.0
        per_pose = 1000 * elapsed / self.rows if self.rows else 0.0
        parts = [
            f"skcross predict: {self.rows:,} poses in {len(self.tracks):,} track(s): "
            f"{counts or 'none'}{' (smoothed)' if self.smoothed else ''}",
            f"{share:.1%} usable",
        ]
        switches = f"label switches {self.switches['state']:,}"
        if self.smoothed:
            switches += f" -> {self.switches['state_smoothed']:,} smoothed"
        parts.append(switches)
        if self.label is not None and self.labelled["state"][1]:
            accuracy = f"accuracy {_ratio(self.labelled['state'])}"
            if self.smoothed:
                accuracy += f" -> {_ratio(self.labelled['state_smoothed'])} smoothed"
            parts.append(f"{accuracy} (on {self.label!r})")
        parts.append(f"{per_pose:.2f} ms per pose")
        return "; ".join(parts)


def _ratio(pair):
    right, answered = pair
    return f"{right / answered:.3f}" if answered else "n/a"


def _agreement(states, labels):
    """``(right, answered)``: poses with a state and a label, and how many agree."""
    answered = np.array([isinstance(s, str) for s in states]) & labelled(labels)
    states, labels = states.to_numpy(dtype=object), labels.to_numpy(dtype=object)
    right = int((states[answered].astype(str) == labels[answered].astype(str)).sum())
    return right, int(answered.sum())


def label_switches(result, column="state"):
    """How often the state changes along the tracks: per ``(video, track)``, in frame
    order, between consecutive poses that have a state (a pose without one is skipped)."""
    have = result[column].map(lambda s: isinstance(s, str)).to_numpy(dtype=bool)
    part = result.loc[have, ["video", "track", "frame", column]]
    part = part.sort_values(["video", "track", "frame"], kind="stable")
    same_track = part["video"].eq(part["video"].shift()) & part["track"].eq(part["track"].shift())
    changed = part[column].ne(part[column].shift())
    return int((same_track & changed).sum())


#: Columns of the input carried to the output that hold true states (the
#: ``skcross data jaad`` / ``data synth`` tables' ``label``): the summary line's
#: accuracy, and --plot's label strip.
LABEL_COLUMNS = ("label", "label_paper", "label_cross")


def output_name(video):
    """The file name (without suffix) of a video's output in a folder --out.

    Characters other than letters, digits, ``.`` and ``-`` become ``_``; a
    leading ``.`` or ``_`` is dropped, since Parquet readers (pandas, pyarrow
    datasets) skip such files as hidden or metadata when reading the folder.
    """
    name = re.sub(r"[^\w.-]", "_", str(video)).lstrip("._")
    return name or "video"


def write_plots(summary, videos, layout, folder, frames=None, command="predict"):
    """``--plot``: a figure per track and ``summary.png`` into ``folder``.

    ``videos`` are the run's video units again (their poses, for the
    skeletons); ``summary`` kept each video's result.
    """
    # lazy: matplotlib only when figures are asked for
    from ..metrics._state_plots import plot_state_summary, plot_track

    results = {str(video): result for video, result in summary.results}
    with output_folder(folder, command=command) as tmp:
        tmp = Path(tmp)
        for unit in videos:
            result = results.get(str(unit.video))
            if result is None or not len(result):
                continue
            table = unit.load()
            labels = next((c for c in LABEL_COLUMNS if c in result.columns), None)
            for track in dict.fromkeys(result["track"].tolist()):
                rows = (result["track"] == track).to_numpy()
                figure = plot_track(
                    result[rows],
                    table[rows].reset_index(drop=True),
                    layout=table.attrs.get("layout", layout),
                    frames=frames,
                    labels=labels,
                )
                name = f"{output_name(unit.video)}_track-{output_name(track)}.png"
                write_figure(figure, tmp / name, dpi=90)
        ax = plot_state_summary([r for _, r in summary.results])
        write_figure(ax.figure, tmp / "summary.png", dpi=90)
