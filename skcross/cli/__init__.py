"""The ``skcross`` command line: one private module per command, each a thin layer
over the public Python API (``python -m skcross`` and the ``skcross`` script
run :func:`main`).

No library module imports this package; it has no ``__all__``: it is no
Python API of its own.
"""

from ._main import main  # noqa: F401
