"""Pedestrian tracks from per-frame detections, and per-track temporal filtering."""

import lazy_loader as _lazy

# names load on first use (PEP 562), so the command line stays cheap
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_agreement": ["track_agreement"],
        "_link": ["link_tracks"],
        "_state_filter": ["CrossingStateFilter"],
        "_track_model": ["TrackStateClassifier"],
        "_track_files": ["load_track_model", "save_track_model"],
    },
)

__all__ = [
    "CrossingStateFilter",
    "TrackStateClassifier",
    "link_tracks",
    "load_track_model",
    "save_track_model",
    "track_agreement",
]
