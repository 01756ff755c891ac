"""Public names imported on first use (PEP 562).

A package lists its public names by the module that defines them; they are
imported when first read, so that ``rpms simulate`` and a refusal of bad
input start without loading scipy.signal, pandas or the study machinery, and
so that no package imports its siblings at import time (which would make
import cycles of the stages).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable


def lazy_exports(package: str, exports: dict[str, tuple[str, ...]], namespace: dict,
                 submodules: bool = True) -> tuple[list[str], Callable, Callable]:
    """``__all__``, ``__getattr__`` and ``__dir__`` for the package ``package``.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : dict of str to tuple of str
        Public names by the module (relative to ``package``) that defines them.
    namespace : dict
        The package's ``globals()``; a name read once is cached there.
    submodules : bool
        Whether an unknown name is tried as a submodule (``rpms.plotting``
        after a bare ``import rpms``).
    """
    home = {name: module for module, names in exports.items() for name in names}

    def __getattr__(name: str):
        if name in home:
            value = getattr(importlib.import_module(f".{home[name]}", package), name)
        elif submodules and not name.startswith("__"):
            try:
                value = importlib.import_module(f".{name}", package)
            except ModuleNotFoundError as exc:
                if exc.name != f"{package}.{name}":
                    raise
                raise AttributeError(f"module {package!r} has no attribute {name!r}") from None
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        namespace[name] = value
        return value

    names = sorted(home)

    def __dir__() -> list[str]:
        return sorted(set(namespace) | set(names))

    return names, __getattr__, __dir__
