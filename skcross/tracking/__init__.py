"""Pedestrian tracks from per-frame detections, and per-track temporal filtering."""

import lazy_loader as _lazy

# names load on first use (PEP 562), so the command line stays cheap
__getattr__, __dir__, _ = _lazy.attach(
    __name__,
    submod_attrs={
        "_agreement": ["track_agreement"],
        "_link": ["link_tracks"],
        "_state_filter": ["CrossingStateFilter"],
    },
)

__all__ = ["CrossingStateFilter", "link_tracks", "track_agreement"]
