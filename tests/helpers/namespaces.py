"""The public namespaces of skcross, found by walking its subpackages."""

import importlib
import pkgutil

import skcross


def public_namespaces():
    """``"skcross"`` and every public subpackage: a name without a leading
    underscore whose module has ``__all__``, so a new one cannot be missed."""
    names = ["skcross"]
    for info in pkgutil.iter_modules(skcross.__path__):
        if info.ispkg and not info.name.startswith("_"):
            module = importlib.import_module(f"skcross.{info.name}")
            if hasattr(module, "__all__"):
                names.append(module.__name__)
    return names
