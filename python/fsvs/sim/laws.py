"""The method -> law table: how the simulator builds and calls each method's law.

One entry per scenario ``method`` (``docs/scenarios.md``): ``build`` makes the core's
law (:mod:`fsvs._fsvs`) from the simulator's desired view, ``velocity`` calls it on
one measurement and returns the raw camera screw ``(vx, vy, vz, wx, wy, wz)`` (m/s,
rad/s, camera frame).  Which law takes the true correspondence and which the listed
desired contour is documented on :attr:`fsvs.sim.Simulator.listed_desired`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional, Protocol, Union

import numpy as np
import numpy.typing as npt

from .._fsvs import (
    IBVS,
    PBVS,
    AdaptiveGain,
    CorrespondenceFreeIBVS,
    FourierIBVS,
    MomentsServo,
    PathFollowingServo,
    StraightLineServo,
)
from ..config.methods import DOF_NAMES
from ..config.model import Scenario
from ..config.schema import ScenarioError
from ..geometry import inverse_depth_plane, invert_pose
from .result import Measurement

__all__ = ["LAWS", "Law", "LawHost", "LawSettings", "LawSpec", "build_law", "method_error"]

Array = npt.NDArray[np.float64]
Depth = Union[float, Array]


class Law(Protocol):
    """A control law of the core: ``velocity(current, ...)`` -> the (6,) camera screw."""

    #: the gain schedule (None: the constant gain); every law of the core has one
    adaptive_gain: Optional[AdaptiveGain]

    def velocity(self, current: Any, *args: Any, **kwargs: Any) -> Array: ...


class LawHost(Protocol):
    """What the table reads from the simulator (:class:`fsvs.sim.Simulator`)."""

    scenario: Scenario
    #: desired points (N, 2) and depths (N,) with the true correspondence
    desired: Array
    desired_depths: Array
    #: the depths of the desired contour as the laws without correspondence see it (N,)
    law_desired_depths: Array
    #: the listing offset of the desired contour (target.sample_offset)
    offset: int
    #: features = "image", laws that register: the registration's model contour
    registration_model: Optional[Array]
    #: features = "image": the image sensor (fsvs.imaging.ImageSensor), else None
    sensor: Any
    cdMo: Array
    waypoint_matrices: Optional[Array]

    @property
    def listed_desired(self) -> Array: ...

    @property
    def desired_plane(self) -> tuple[Array, float]: ...

    def current_plane(self, measurement: Measurement) -> tuple[float, float, float]: ...


@dataclass(frozen=True)
class LawSettings:
    """The parameters every law's construction shares, from the scenario and the host."""

    gain: float
    dof: list[str]
    #: the depth with the true correspondence: the scenario's constant or the desired depths
    depth: Depth
    #: the depth of the listed desired contour (rolled by the listing offset)
    shifted_depth: Depth
    #: correspondence = "estimated" (straight-line and path-following)
    estimated: bool


@dataclass(frozen=True)
class LawSpec:
    """One method's law: ``build(host, settings)`` and ``velocity(law, measurement, host)``."""

    build: Callable[[LawHost, LawSettings], Law]
    velocity: Callable[[Any, Measurement, LawHost], npt.ArrayLike]


# -- construction ---------------------------------------------------------------------------


def _ibvs(host: LawHost, p: LawSettings) -> Law:
    s = host.scenario
    return IBVS(
        host.desired, p.depth, gain=p.gain, interaction=s.interaction, dof=p.dof,
    )  # fmt: skip


def _fourier_ibvs(host: LawHost, p: LawSettings) -> Law:
    s = host.scenario
    return FourierIBVS(
        host.desired, p.depth, gain=p.gain, frequencies=s.frequencies,
        interaction=s.interaction, dof=p.dof,
    )  # fmt: skip


def _correspondence_free(host: LawHost, p: LawSettings) -> Law:
    s = host.scenario
    if host.sensor is not None:  # features = "image": see docs/images.md
        law: Law = host.sensor.correspondence_free_law(host.listed_desired, p.shifted_depth, p.dof)
        return law
    return CorrespondenceFreeIBVS(
        host.listed_desired, p.shifted_depth, gain=p.gain, shift_method=s.shift_method,
        interaction=s.interaction, dof=p.dof,
    )  # fmt: skip


def _pbvs(host: LawHost, p: LawSettings) -> Law:
    normal, distance = host.desired_plane
    model = host.registration_model
    if host.scenario.pose_source == "contour":
        return PBVS(
            gain=p.gain,
            dof=p.dof,
            plane=(normal, distance),
            desired=host.listed_desired if model is None else model,
        )
    return PBVS(gain=p.gain, dof=p.dof, plane=(normal, distance))


def _moments(host: LawHost, p: LawSettings) -> Law:
    s = host.scenario
    if s.depth != "desired":
        raise ScenarioError(
            s.source,
            "depth",
            "method 'moments' takes the goal depth from the desired pose and the "
            "current plane from the simulator; remove 'depth'",
        )
    abc = inverse_depth_plane(host.cdMo)
    # The goal contour as listed for the correspondence-free method: moments
    # need no correspondence.
    return MomentsServo(
        host.listed_desired, 1.0 / abc[2], gain=p.gain, interaction=s.interaction, dof=p.dof,
        desired_plane=abc,
    )  # fmt: skip


def _straight_line(host: LawHost, p: LawSettings) -> Law:
    s = host.scenario
    return StraightLineServo(
        host.listed_desired if p.estimated else host.desired,
        p.shifted_depth if p.estimated else p.depth,
        gain=s.gain,
        rotation_gain=s.rotation_gain,
        dof=p.dof,
        correspondence="registration" if p.estimated else "given",
        model=host.registration_model,
    )


def _path_following(host: LawHost, p: LawSettings) -> Law:
    s = host.scenario
    if tuple(s.dof) != DOF_NAMES:
        raise ScenarioError(s.source, "dof", "path-following drives all six DOF; remove 'dof'")
    assert s.path is not None and host.waypoint_matrices is not None
    return PathFollowingServo(
        host.listed_desired if p.estimated else host.desired,
        p.shifted_depth if p.estimated else p.depth,
        host.waypoint_matrices,
        gain=s.gain,
        reach_tolerance_m=s.path.reach_tolerance_m,
        reach_tolerance_deg=s.path.reach_tolerance_deg,
        regularization=s.path.regularization,
        weight_bounds=s.path.weight_bounds,
        correspondence="registration" if p.estimated else "given",
        model=host.registration_model,
    )


# -- one call -------------------------------------------------------------------------------


def _with_depth(law: Any, m: Measurement, host: LawHost) -> npt.ArrayLike:
    """ibvs, fourier-ibvs, correspondence-free: the depth the scenario asks for."""
    depth = host.scenario.depth
    if depth == "true":
        return law.velocity(m.law_input, depth=m.depths)  # type: ignore[no-any-return]
    if isinstance(depth, float):
        return law.velocity(m.law_input, depth=depth)  # type: ignore[no-any-return]
    return law.velocity(m.law_input)  # type: ignore[no-any-return]


def _contour_only(law: Any, m: Measurement, host: LawHost) -> npt.ArrayLike:
    return law.velocity(m.law_input)  # type: ignore[no-any-return]


def _pbvs_velocity(law: Any, m: Measurement, host: LawHost) -> npt.ArrayLike:
    source = host.scenario.pose_source
    if source == "contour":
        return law.velocity_from_contour(m.law_input)  # type: ignore[no-any-return]
    if source == "homography":
        return law.velocity_from_points(m.law_input, host.desired)  # type: ignore[no-any-return]
    return law.velocity(host.cdMo @ invert_pose(m.cMo))  # type: ignore[no-any-return]


def _moments_velocity(law: Any, m: Measurement, host: LawHost) -> npt.ArrayLike:
    if host.scenario.interaction == "desired":
        return law.velocity(m.law_input)  # type: ignore[no-any-return]
    return law.velocity(m.law_input, plane=host.current_plane(m))  # type: ignore[no-any-return]


def _path_velocity(law: Any, m: Measurement, host: LawHost) -> npt.ArrayLike:
    if host.scenario.correspondence == "estimated":  # the pose from the contour
        return law.velocity(m.law_input)  # type: ignore[no-any-return]
    return law.velocity(m.law_input, host.cdMo @ invert_pose(m.cMo))  # type: ignore[no-any-return]


#: The method -> law table (every method of :data:`fsvs.config.METHODS`).
LAWS: dict[str, LawSpec] = {
    "ibvs": LawSpec(_ibvs, _with_depth),
    "fourier-ibvs": LawSpec(_fourier_ibvs, _with_depth),
    "correspondence-free": LawSpec(_correspondence_free, _with_depth),
    "pbvs": LawSpec(_pbvs, _pbvs_velocity),
    "moments": LawSpec(_moments, _moments_velocity),
    "straight-line": LawSpec(_straight_line, _contour_only),
    "path-following": LawSpec(_path_following, _path_velocity),
}


def method_error(scenario: Scenario, err: BaseException) -> ScenarioError:
    """The error for a method that this build of the core cannot run."""
    return ScenarioError(
        scenario.source,
        "method",
        f"method '{scenario.method}' is not usable with this build of the core "
        f"({type(err).__name__}: {err})",
    )


def build_law(host: LawHost) -> Law:
    """The law of ``host.scenario.method`` (raises :class:`ScenarioError` for a method or
    parameters the core rejects, naming the key)."""
    s = host.scenario
    depth: Depth = float(s.depth) if isinstance(s.depth, float) else host.desired_depths
    law_depth: Depth = float(s.depth) if isinstance(s.depth, float) else host.law_desired_depths
    try:
        if s.method in ("straight-line", "path-following") and s.interaction != "desired":
            raise ScenarioError(
                s.source,
                "interaction",
                f"method '{s.method}' builds its own interaction matrix; "
                "expected interaction = 'desired' (the default)",
            )
        adaptive = AdaptiveGain(*s.adaptive_gain) if s.adaptive_gain is not None else None
        spec = LAWS.get(s.method)
        if spec is not None:
            settings = LawSettings(
                gain=s.adaptive_gain[1] if s.adaptive_gain is not None else s.gain,
                dof=list(s.dof),
                depth=depth,
                # The desired depths in the order of the listed desired contour.
                shifted_depth=(
                    law_depth if isinstance(law_depth, float) else np.roll(law_depth, -host.offset)
                ),
                estimated=s.correspondence == "estimated",
            )
            law = spec.build(host, settings)
            if adaptive is not None:  # every law takes the schedule (the core's servo base)
                law.adaptive_gain = adaptive
            return law
    except (NotImplementedError, AttributeError) as err:
        raise method_error(s, err) from None
    except ScenarioError:
        raise
    except ValueError as err:
        raise ScenarioError(
            s.source, "method", f"the core rejected the parameters of '{s.method}': {err}"
        ) from None
    raise ScenarioError(s.source, "method", f"unknown method '{s.method}'")
