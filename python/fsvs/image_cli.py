"""Deprecated alias of :mod:`fsvs.cli.image` (the module moved there in issue #16).

Importing ``fsvs.image_cli`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.cli.image` instead.
"""

from __future__ import annotations

from .compat import deprecated_module

__getattr__, __dir__, __all__ = deprecated_module(
    "fsvs.image_cli",
    "fsvs.cli.image",
    ("fsvs.cli.image",),
    "TRACK_COLUMNS TRACK_STAGES add_commands",
)
