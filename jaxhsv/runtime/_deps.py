"""Errors that name a missing third-party package and how to install it.

The library imports a few packages inside the functions that need them (scipy, matplotlib, the
optional python-control); when one is missing or cannot be imported, the user gets an
``ImportError`` that says which package and the ``pip install`` line, not a message about the
jaxhsv function that happened to import it.
"""

# import name -> the name pip installs it under, where they differ or an extra provides it
_PIP_NAMES = {"control": "control", "yaml": "pyyaml", "sklearn": "scikit-learn"}
_EXTRAS = {"control": "jaxhsv[control]"}


class MissingDependencyError(ImportError):
    """A third-party package jaxhsv needs is missing or broken (the message names it and the
    ``pip install`` line); the CLI prints it as one line."""


def install_hint(module: str) -> str:
    """The ``pip install`` line for the package that provides ``module``."""
    top = module.split(".")[0]
    pip = _PIP_NAMES.get(top, top)
    if top in _EXTRAS:
        return f"pip install '{_EXTRAS[top]}' (or: pip install {pip})"
    return f"pip install {pip}"


def dependency_error(exc: ImportError, needed_by: str) -> MissingDependencyError | None:
    """A ``MissingDependencyError`` (an ``ImportError``) naming the third-party package behind
    ``exc`` (raised while importing code that ``needed_by`` describes) and how to install it;
    ``None`` when ``exc`` is about one of jaxhsv's own modules or names no module."""
    module = getattr(exc, "name", None)
    if not module or module.split(".")[0] == "jaxhsv":
        return None
    top = module.split(".")[0]
    if isinstance(exc, ModuleNotFoundError):
        why = f"the package {top!r} is not installed"
    else:  # found, but a name is missing or its import failed: usually too old a release
        why = f"the package {top!r} could not be imported ({exc}; an old or broken install?)"
    hint = install_hint(module)
    return MissingDependencyError(f"{needed_by} needs {top!r}: {why}; install it with: {hint}",
                                  name=module)


def require(module: str, needed_by: str):
    """``importlib.import_module(module)``, or the ``MissingDependencyError`` of
    ``dependency_error`` when it (or a package it imports) is missing."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        err = dependency_error(exc, needed_by)
        if err is None:
            raise
        raise err from exc
