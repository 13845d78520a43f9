"""The simulator's image sensor (``features = "image"``): render, then extract.

:class:`ImageSensor` renders the target at a pose with the scenario's ``[image]``
settings and extracts the contour that the laws receive (``docs/images.md``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

from .._fsvs import (
    CorrespondenceFreeIBVS,
    NormalContourIBVS,
    resample_contour,
)
from .extract import contour_pixels, drop_duplicates
from .laws import IMAGE_REGISTRATION_FACTOR
from .render import grey_noise_for_pixel_sigma, render_target

if TYPE_CHECKING:
    from ..config.model import Scenario

Array = npt.NDArray[np.float64]


#: The scenario keys of the core's parameters that the sensor passes on (an error's
#: ``parameter``): an option out of the core's range is the scenario's error there.
SCENARIO_KEYS = {
    "blur_sigma": "image.blur_sigma",
    "smooth_sigma": "image.smooth_sigma",
    "size": "camera",  # width x height beyond fsvs.MAX_RENDER_PIXELS
}


class ImageSensor:
    """Renders the scenario's target and extracts its contour (``features = "image"``).

    Built from a scenario (its ``[camera]``, its ``[image]`` table or the
    defaults, and ``[noise] pixel_sigma`` mapped to grey levels by
    :func:`grey_noise_for_pixel_sigma`).  :meth:`measure` returns the extracted
    contour as ``N`` normalized points listed from where the extractor starts
    (no correspondence with the target points) and the depth of the target plane
    along each of their rays.
    """

    def __init__(self, scenario: Scenario) -> None:
        # Rendering, extraction and normalization run in the core: no OpenCV needed.
        from ..config.model import ImageSpec

        spec = scenario.image if scenario.image is not None else ImageSpec()
        self.scenario = scenario
        self.spec = spec
        cam = scenario.camera
        self.intrinsics = cam.intrinsics
        self.width = cam.width
        self.height = cam.height
        self.n_points = scenario.target.n_points
        contrast = spec.background - spec.foreground
        if scenario.pixel_sigma > 0.0:
            self.noise = grey_noise_for_pixel_sigma(scenario.pixel_sigma, contrast, spec.blur_sigma)
        else:
            self.noise = spec.noise
        #: the known mid-level between the target and the background (grey levels).
        self.level = 0.5 * (spec.foreground + spec.background)
        self.last_image: Optional[npt.NDArray[np.uint8]] = None

    def correspondence_free_law(
        self,
        desired: npt.ArrayLike,
        depth: Union[float, npt.ArrayLike],
        dof: Optional[Sequence[str]] = None,
    ) -> Any:
        """The ``correspondence-free`` law of an image scenario.

        ``[image] error = "normal"`` (default): :class:`NormalContourIBVS`;
        ``"points"``: :class:`fsvs.CorrespondenceFreeIBVS` with ``subsample=True``
        (the 2-D point error, locally unstable on arc-length samples, see
        ``docs/images.md``).
        """
        s = self.scenario
        if self.spec.error == "points":
            return CorrespondenceFreeIBVS(
                desired,
                depth,
                gain=s.gain,
                shift_method=s.shift_method,
                interaction=s.interaction,
                dof=dof,
                subsample=True,
            )
        return NormalContourIBVS(
            desired,
            depth,
            gain=s.gain,
            shift_method=s.shift_method,
            interaction=s.interaction,
            dof=dof,
        )

    def render(
        self, cMo: npt.ArrayLike, contour: npt.ArrayLike, rng: Optional[np.random.Generator]
    ) -> npt.NDArray[np.uint8]:
        """The camera image at ``cMo``; noise only when ``rng`` is given."""
        s = self.spec
        return render_target(
            cMo,
            contour,
            (self.intrinsics, self.width, self.height),
            foreground=s.foreground,
            background=s.background,
            supersample=s.supersample,
            blur_sigma=s.blur_sigma,
            noise=self.noise if rng is not None else 0.0,
            rng=rng,
        )

    def measure(
        self,
        cMo: npt.ArrayLike,
        contour: npt.ArrayLike,
        rng: Optional[np.random.Generator] = None,
    ) -> Array:
        """The extracted outline of the camera image at ``cMo``, normalized ``(M, 2)``.

        As a camera gives it: the sub-pixel polygon from wherever the extractor
        starts it, no correspondence with the target points (:meth:`resampled`
        gives the law's sampling).  Raises an :class:`ImageError` subclass if no
        single whole contour is found.
        """
        image = self.render(cMo, contour, rng if self.noise > 0.0 else None)
        self.last_image = image
        s = self.spec
        found = contour_pixels(
            image,
            polarity="dark" if s.foreground < s.background else "bright",
            smooth_sigma=s.smooth_sigma,
            levels=(s.foreground, s.background),
        )
        normalized = np.asarray(self.intrinsics.pixels_to_normalized(found.points))
        return drop_duplicates(normalized)

    def resampled(self, outline: npt.ArrayLike, n_points: int) -> Array:
        """``outline`` resampled by arc length from its first point to ``n_points``
        (0: :data:`IMAGE_REGISTRATION_FACTOR` times the target's N, the sampling that
        the registering laws get)."""
        n = n_points if n_points > 0 else IMAGE_REGISTRATION_FACTOR * self.n_points
        return np.asarray(resample_contour(outline, n), dtype=np.float64)
