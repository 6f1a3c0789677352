"""Where a warning points: at the user's line, not inside skcross or scikit-learn.

A skcross warning is often raised under scikit-learn's wrappers (``set_output``,
``Pipeline``), so no fixed ``stacklevel`` finds the user's call; pandas solves
this the same way (``pandas.util._exceptions.find_stack_level``).
"""

import sys

__all__ = ["user_stacklevel"]

#: Packages whose frames are the library's own, not the caller's (scikit-learn's
#: Pipeline calls its steps through joblib's Memory).
_INTERNAL_PACKAGES = ("skcross", "sklearn", "joblib")


def _internal(module):
    return module.split(".", 1)[0] in _INTERNAL_PACKAGES


def user_stacklevel():
    """The ``stacklevel`` for :func:`warnings.warn`, called where it is raised,
    that points at the first frame outside skcross, scikit-learn and joblib."""
    frame, level = sys._getframe(1), 1  # the function about to call warnings.warn
    while frame is not None and _internal(frame.f_globals.get("__name__", "")):
        frame, level = frame.f_back, level + 1
    return level
