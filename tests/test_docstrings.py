"""numpydoc validation of every public name and of its public methods.

The names are read from the ``__all__`` of each public namespace, so a new
public function or class is validated without being listed here.
"""

import importlib
import inspect

# numpydoc comes with the `test` extra: a missing one fails here
import numpydoc.validate as numpydoc_validate
import pytest

from helpers.namespaces import public_namespaces

PUBLIC_NAMESPACES = public_namespaces()

# numpydoc checks not applied, each with the reason
IGNORED_EVERYWHERE = {
    # a single return value is named (``self : object``, ``pipe : Pipeline``)
    # so the text can refer to it, as scikit-learn does
    "RT02",
    # cross-references are made in the text where they help; a See Also on
    # every name would repeat the grouping of the API page
    "SA01",
    # an extended summary only where the summary line, Parameters and Returns
    # leave something unsaid (numpydoc leaves it to the project)
    "ES01",
}
# on methods and properties only: the class docstring's Examples show how its
# methods are used together (scikit-learn's rule too)
IGNORED_ON_MEMBERS = {"EX01"}
# no Examples section: these read a JAAD folder that a doctest does not have
# (tests/test_jaad.py runs them on the vendored sample in tests/data)
WITHOUT_EXAMPLES = {"skcross.datasets.load_jaad", "skcross.datasets.load_jaad_boxes"}


def _public_names():
    names = []
    for namespace in PUBLIC_NAMESPACES:
        module = importlib.import_module(namespace)
        for name in module.__all__:
            obj = getattr(module, name)
            if not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue  # constants and __version__: no docstring of their own
            names.append(f"{namespace}.{name}")
            if inspect.isclass(obj):
                # the members the class defines itself, not the inherited ones
                names += [
                    f"{namespace}.{name}.{member}"
                    for member, value in vars(obj).items()
                    if not member.startswith("_")
                    and (inspect.isfunction(value) or isinstance(value, property))
                ]
    return names


PUBLIC_NAMES = _public_names()


def _is_member(name):
    parent = name.rsplit(".", 1)[0]
    return parent not in PUBLIC_NAMESPACES


@pytest.mark.parametrize("name", PUBLIC_NAMES)
def test_docstring(name):
    ignored = IGNORED_EVERYWHERE | (IGNORED_ON_MEMBERS if _is_member(name) else set())
    if name in WITHOUT_EXAMPLES:
        ignored = ignored | {"EX01"}
    errors = [
        f"{code}: {message}"
        for code, message in numpydoc_validate.validate(name)["errors"]
        if code not in ignored
    ]
    assert not errors, "\n".join(errors)


def test_every_public_namespace_contributes():
    for namespace in PUBLIC_NAMESPACES:
        assert any(name.rsplit(".", 1)[0] == namespace for name in PUBLIC_NAMES), namespace
    assert WITHOUT_EXAMPLES <= set(PUBLIC_NAMES)  # no stale exemption
