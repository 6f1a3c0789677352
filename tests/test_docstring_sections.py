"""The shared docstring sections of skcross/_docstrings.py: filled in at the
placeholder's indentation, an unknown name refused, none left unfilled."""

import importlib
import inspect

import pytest

from skcross._docstrings import SECTIONS, fill_doc

from helpers.namespaces import public_namespaces


def test_a_section_is_filled_in_at_the_placeholder_indentation():
    def f():
        """Plot.

        Parameters
        ----------
        %(ax)s
        width : float
            In 73 % of the cases, %(x)d stays as written.

        %(returns_ax)s
        """

    doc = fill_doc(f).__doc__
    assert "        ax : matplotlib Axes, optional\n            Where to draw;" in doc
    assert "        Returns\n        -------\n        ax : matplotlib Axes\n" in doc
    assert "In 73 % of the cases, %(x)d stays as written." in doc
    assert "%(ax)s" not in doc and "%(returns_ax)s" not in doc


def test_an_unknown_section_is_refused_naming_the_function():
    def g():
        """%(no_such_section)s"""

    with pytest.raises(KeyError, match="g: no shared docstring section 'no_such_section'"):
        fill_doc(g)


def test_no_public_docstring_keeps_a_placeholder():
    for namespace in public_namespaces():
        module = importlib.import_module(namespace)
        for name in module.__all__:
            obj = getattr(module, name)
            members = [obj, *vars(obj).values()] if inspect.isclass(obj) else [obj]
            for member in members:
                doc = getattr(member, "__doc__", None) or ""
                assert not any(f"%({key})s" in doc for key in SECTIONS), (namespace, name)


def test_the_filled_modules_import_without_docstrings():
    # python -OO strips docstrings: fill_doc must leave a None docstring alone
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "skcross"
    users = [  # every module that fills a docstring, found in the source
        ".".join(path.relative_to(root.parent).with_suffix("").parts)
        for path in sorted(root.rglob("*.py"))
        if "@fill_doc" in path.read_text(encoding="utf-8")
    ]
    assert len(users) >= 2
    code = f"import {', '.join(users)}; print('ok')"
    done = subprocess.run([sys.executable, "-OO", "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok"
