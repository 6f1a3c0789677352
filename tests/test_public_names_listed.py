"""README's "What is in the box" and the API page name every public name.

The names come from the ``__all__`` of skcross and of each public subpackage
(found by walking the package), so a new public name must be documented.
"""

import importlib
import inspect
import re
from pathlib import Path

import pytest

from helpers.namespaces import public_namespaces

ROOT = Path(__file__).resolve().parents[1]
# dunder names and re-exports that are not an API of their own
NOT_LISTED = {"__version__"}


PUBLIC = sorted(
    (namespace, name)
    for namespace in public_namespaces()
    for name in importlib.import_module(namespace).__all__
    if name not in NOT_LISTED
)


def _box_table():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("## What is in the box")
    section = text[start : text.index("\n## ", start + 1)]
    return set(re.findall(r"`([A-Za-z_][A-Za-z0-9_.]*)`", section))


@pytest.mark.parametrize(("namespace", "name"), PUBLIC, ids=[f"{n}.{m}" for n, m in PUBLIC])
def test_readme_lists_the_name(namespace, name):
    assert name in _box_table(), f"README 'What is in the box' does not list {namespace}.{name}"


def _api_entries():
    text = (ROOT / "docs" / "api.rst").read_text(encoding="utf-8")
    # autosummary entries sit under a ``.. currentmodule::`` of their namespace
    current, listed = "skcross", set()
    for line in text.splitlines():
        if line.startswith(".. currentmodule::"):
            current = line.split("::", 1)[1].strip()
        elif line.startswith("   ") and line.strip() and not line.strip().startswith(":"):
            listed.add(f"{current}.{line.strip()}")
    return listed


DOCUMENTED_OBJECTS = [
    (namespace, name)
    for namespace, name in PUBLIC
    if inspect.isclass(obj := getattr(importlib.import_module(namespace), name))
    or inspect.isfunction(obj)
]


@pytest.mark.parametrize(
    ("namespace", "name"), DOCUMENTED_OBJECTS, ids=[f"{n}.{m}" for n, m in DOCUMENTED_OBJECTS]
)
def test_api_page_lists_the_class_or_function(namespace, name):
    # constants are described in the docstrings that use them; a name
    # re-exported by another namespace (skcross.models.load_model is
    # skcross.load_model) counts where it is listed
    obj = getattr(importlib.import_module(namespace), name)
    places = [
        entry
        for entry in _api_entries()
        if getattr(importlib.import_module(entry.rsplit(".", 1)[0]), entry.rsplit(".", 1)[1], None)
        is obj
    ]
    assert places, f"docs/api.rst does not list {namespace}.{name}"
