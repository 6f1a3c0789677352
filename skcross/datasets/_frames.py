"""The frames a pose estimator processed, as a reader keeps them in ``attrs["frames"]``.

pandas deep-copies ``DataFrame.attrs`` on nearly every operation
(``df["x"] + 1``, ``df[mask]``, ``df.assign``...). A plain list of every
``(video, frame)`` of a 20,000-frame folder made each of them cost tens of
milliseconds; :class:`ProcessedFrames` is a tuple of immutable pairs, so its
deep copy is itself and costs nothing, while it still compares, iterates,
pickles and serializes (``to_parquet`` writes ``attrs`` as JSON) as a tuple.
"""

__all__ = ["ProcessedFrames", "merged_frames"]


class ProcessedFrames(tuple):
    """Sorted, distinct ``(video, frame)`` pairs, with or without people.

    A tuple of ``(str, int)`` tuples: immutable all the way down, so a deep
    copy may return the object itself (as ``copy.deepcopy`` does for a str).

    Examples
    --------
    >>> import copy
    >>> from skcross.datasets._frames import ProcessedFrames
    >>> frames = ProcessedFrames([("b", 2), ("a", 1), ("b", 2)])
    >>> frames
    (('a', 1), ('b', 2))
    >>> copy.deepcopy(frames) is frames
    True
    """

    __slots__ = ()

    def __new__(cls, pairs=()):
        return super().__new__(cls, sorted({(str(v), int(f)) for v, f in pairs}))

    def __repr__(self):
        return tuple.__repr__(self)

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self

    def __reduce__(self):
        return ProcessedFrames, (tuple(self),)

    def by_video(self):
        """The pairs of each video, ``{video: ProcessedFrames}``, in one pass."""
        groups = {}
        for pair in self:
            groups.setdefault(pair[0], []).append(pair)
        return {video: ProcessedFrames(pairs) for video, pairs in groups.items()}


def merged_frames(tables):
    """The :class:`ProcessedFrames` of several reader tables, or None when none has any."""
    found = [t.attrs["frames"] for t in tables if "frames" in t.attrs]
    if not found:
        return None
    return ProcessedFrames(p for frames in found for p in frames)
