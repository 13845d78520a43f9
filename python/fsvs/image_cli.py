"""Deprecated alias of :mod:`fsvs.cli.image` (the module moved there in issue #16).

Importing ``fsvs.image_cli`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.cli.image` instead.
"""

from __future__ import annotations

import warnings

from .cli.image import (  # noqa: F401 - re-exported
    TRACK_COLUMNS,
    TRACK_STAGES,
    add_commands,
)

__all__ = [
    "TRACK_COLUMNS",
    "TRACK_STAGES",
    "add_commands",
]

warnings.warn(
    "fsvs.image_cli is deprecated; import from fsvs.cli.image",
    DeprecationWarning,
    stacklevel=2,
)
