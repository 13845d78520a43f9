"""Deprecated alias of :mod:`fsvs.config.targets` (the module moved there in issue #16).

Importing ``fsvs.targets`` warns (:class:`DeprecationWarning`); import from
:mod:`fsvs.config.targets` instead.
"""

from __future__ import annotations

import warnings

from ._fsvs import (  # noqa: F401 - re-exported
    contour_area,
    orient_contour,
    resample_contour,
)
from .config.targets import (  # noqa: F401 - re-exported
    TargetError,
    blob,
    blob_coefficients,
    circle,
    ellipse,
    flower,
    make_target,
    object_points,
    polygon,
    rectangle,
    star,
)

__all__ = [
    "TargetError",
    "blob",
    "blob_coefficients",
    "circle",
    "ellipse",
    "flower",
    "make_target",
    "object_points",
    "polygon",
    "rectangle",
    "star",
]

warnings.warn(
    "fsvs.targets is deprecated; import from fsvs.config.targets",
    DeprecationWarning,
    stacklevel=2,
)
