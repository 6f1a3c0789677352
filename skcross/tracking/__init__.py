"""Pedestrian tracks from per-frame detections, and per-track temporal filtering."""

from ._agreement import track_agreement
from ._link import link_tracks

__all__ = ["link_tracks", "track_agreement"]
