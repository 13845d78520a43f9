"""Deprecated import paths: one helper for the modules that moved in issue #16.

An alias module (``fsvs.scenario``, ``fsvs.simulator``, ...) warns once when it is
imported and resolves its old public names lazily from their new homes (PEP 562
module ``__getattr__``), so that each name is written once, where it now lives.
"""

from __future__ import annotations

import importlib
import warnings
from typing import Any, Callable, Sequence

__all__ = ["deprecated_module"]


def deprecated_module(
    name: str, home: str, sources: Sequence[str], names: str
) -> tuple[Callable[[str], Any], Callable[[], list[str]], list[str]]:
    """``(__getattr__, __dir__, __all__)`` of the deprecated module ``name``.

    ``home``: where to import from now (named in the :class:`DeprecationWarning`);
    ``sources``: the modules searched in order for each of ``names`` (the old
    module's public names, separated by white space).
    """
    warnings.warn(f"{name} is deprecated; import from {home}", DeprecationWarning, stacklevel=3)
    exported = names.split()

    def __getattr__(attr: str) -> Any:
        if attr in exported:
            for source in sources:
                module = importlib.import_module(source)
                if hasattr(module, attr):
                    return getattr(module, attr)
        raise AttributeError(f"module {name!r} has no attribute {attr!r}")

    def __dir__() -> list[str]:
        return sorted(exported)

    return __getattr__, __dir__, exported
