"""Deprecated alias of :mod:`fsvs.config.targets` (the module moved there in issue #16).

Importing ``fsvs.targets`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.config.targets` instead.
"""

from __future__ import annotations

from .compat import deprecated_module

__getattr__, __dir__, __all__ = deprecated_module(
    "fsvs.targets",
    "fsvs.config.targets",
    ("fsvs.config.targets", "fsvs._fsvs"),
    "TargetError blob blob_coefficients circle contour_area ellipse flower make_target "
    "object_points orient_contour polygon rectangle resample_contour star",
)
