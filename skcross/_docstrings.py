"""Docstring text that several public functions share, written once.

A docstring line holding only ``%(name)s`` stands for the section ``SECTIONS[name]``;
:func:`fill_doc` puts it in at the line's indentation (MNE-Python's ``fill_doc``
rule; any other ``%`` in a docstring is left as it is).
"""

import re
import textwrap

__all__ = ["SECTIONS", "fill_doc"]

#: The shared sections, by name (numpydoc text without indentation).
SECTIONS = {
    "ax": """\
ax : matplotlib Axes, optional
    Where to draw; by default a new figure (not registered with pyplot, so
    nothing pops up: save it with ``ax.figure.savefig(path)``).""",
    "returns_ax": """\
Returns
-------
ax : matplotlib Axes
    The axes drawn on.""",
    "layout_min_confidence": """\
layout : str, default="coco18"
    Keypoint layout of ``X``.
min_confidence : float or None, default=None
    Keypoints below this confidence count as missing.""",
    "model": """\
model : str
    One of :attr:`models`.""",
}

_PLACEHOLDER = re.compile(r"^( *)%\((\w+)\)s$", re.MULTILINE)


def fill_doc(func):
    """Put :data:`SECTIONS` into ``func``'s docstring (a decorator); an unknown name is
    a KeyError naming ``func``."""

    def section(match):
        indent, name = match.groups()
        if name not in SECTIONS:
            raise KeyError(f"{func.__qualname__}: no shared docstring section {name!r}.")
        return textwrap.indent(SECTIONS[name], indent)

    if func.__doc__ is not None:  # python -OO strips docstrings
        func.__doc__ = _PLACEHOLDER.sub(section, func.__doc__)
    return func
