"""Pedestrian tracks from per-frame detections, and per-track temporal filtering."""

from ._agreement import track_agreement
from ._link import link_tracks
from ._state_filter import CrossingStateFilter

__all__ = ["CrossingStateFilter", "link_tracks", "track_agreement"]
