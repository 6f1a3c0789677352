"""Sphinx configuration: API pages are generated from the numpydoc docstrings."""

import os
import sys

sys.path.insert(0, os.path.abspath(".."))

import skcross  # noqa: E402

project = "skcross"
author = "skcross developers"
release = skcross.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.viewcode",
    "numpydoc",
]
autosummary_generate = True
numpydoc_show_class_members = False
autodoc_default_options = {"members": True, "inherited-members": False}
exclude_patterns = ["_build"]
html_theme = "alabaster"
