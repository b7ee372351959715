"""Campaign data model (mirrors the railprof_msgs wire contract, without ROS).

Units as in the messages: chainage and lengths in m, profile coordinates in mm, cant in mm, axle
load in kN, times as POSIX seconds (UTC). A section's radius is signed: > 0 curving to the left in
the running direction, < 0 to the right, 0 on tangent track; the high rail of a curve to the left
is the right rail.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import Enum
from typing import ClassVar

import numpy as np

from ..errors import ParameterError
from ..frames import Side
from ..profiles import Profile, ProfileKind


class RailRole(str, Enum):
    TANGENT = "tangent"
    HIGH = "high"
    LOW = "low"


class TrackType(str, Enum):
    BALLASTED = "ballasted"
    SLAB = "slab"
    FLOATING_SLAB = "floating-slab"
    EMBEDDED = "embedded"


MAX_AXLE_LOAD_KN = 500.0
"""Bound on the static axle load of any traffic (heavy haul runs 40 t = 392 kN; a metro axle 10–17 t)."""


@dataclass(frozen=True)
class Traffic:
    """One vehicle type running through a section."""

    vehicle_type: str
    passes_per_day: float
    axles_per_vehicle: int = 4
    axle_load_kn: float = 137.3
    speed_kmh: float = 60.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.passes_per_day < math.inf:
            raise ParameterError(f"traffic {self.vehicle_type!r}: passes per day {self.passes_per_day!r} must be "
                                 ">= 0 (0: not known)")
        if not 0.0 < self.axle_load_kn <= MAX_AXLE_LOAD_KN:
            raise ParameterError(f"traffic {self.vehicle_type!r}: axle load {self.axle_load_kn!r} kN must be in "
                                 f"(0, {MAX_AXLE_LOAD_KN:g}] kN")
        if not self.axles_per_vehicle >= 1:
            raise ParameterError(f"traffic {self.vehicle_type!r}: {self.axles_per_vehicle!r} axles per vehicle; give >= 1")

    def mgt_per_pass(self) -> float:
        """Million gross tonnes carried per vehicle pass (axle load / g)."""
        return self.axles_per_vehicle * self.axle_load_kn * 1e3 / 9.80665 / 1e3 / 1e6


@dataclass(frozen=True)
class Section:
    """A curve (with its transitions) or a tangent of the line. ``flange_back_mm``: the wheelsets'
    flange-back spacing on it, when the campaign says (else the advice's or the vehicle's)."""

    section_id: str
    radius_m: float = 0.0
    cant_mm: float = 0.0
    transition_in_length_m: float = 0.0
    circular_length_m: float = 0.0
    transition_out_length_m: float = 0.0
    start_chainage_m: float = 0.0
    gauge_mm: float = 1435.0
    rail_inclination: float = 1.0 / 40.0
    rail_profile: str = "60E1"
    rail_grade: str = "R260"
    track_type: TrackType = TrackType.BALLASTED
    line_speed_kmh: float = 80.0
    traffic: tuple[Traffic, ...] = ()
    line: str = ""
    flange_back_mm: float | None = None

    def __post_init__(self) -> None:
        if not self.section_id:
            raise ParameterError("a section needs a section_id")
        if self.flange_back_mm is not None and not 1300.0 <= self.flange_back_mm <= 1400.0:
            raise ParameterError(f"section {self.section_id!r}: flange-back spacing {self.flange_back_mm:g} mm "
                                 "is outside 1300 .. 1400 mm")
        if self.radius_m != 0.0 and abs(self.radius_m) < 50.0:
            raise ParameterError(f"section {self.section_id!r}: radius {self.radius_m:g} m is below 50 m")
        object.__setattr__(self, "track_type", TrackType(self.track_type))
        object.__setattr__(self, "traffic", tuple(self.traffic))

    @property
    def end_chainage_m(self) -> float:
        return self.start_chainage_m + self.transition_in_length_m + self.circular_length_m + self.transition_out_length_m

    def role(self, side: Side) -> RailRole:
        """High, low or tangent rail for a side: on a curve to the left the right rail is high."""
        if self.radius_m == 0.0:
            return RailRole.TANGENT
        high = Side.RIGHT if self.radius_m > 0.0 else Side.LEFT
        return RailRole.HIGH if Side(side) is high else RailRole.LOW

    def passes_per_day(self) -> float:
        return float(sum(t.passes_per_day for t in self.traffic))

    def mgt_per_day(self) -> float:
        return float(sum(t.passes_per_day * t.mgt_per_pass() for t in self.traffic))

    def axle_load_kn(self) -> float | None:
        """Mean static axle load of the traffic (kN), weighted by axle passes per day (by axles
        per vehicle when no passes are given); None without traffic."""
        if not self.traffic:
            return None
        axles = [t.axles_per_vehicle * (t.passes_per_day if self.passes_per_day() > 0.0 else 1.0) for t in self.traffic]
        return float(sum(a * t.axle_load_kn for a, t in zip(axles, self.traffic)) / sum(axles))


@dataclass(frozen=True)
class RailMeasurement:
    """One measured rail profile at a chainage of a section."""

    measurement_id: str
    section_id: str
    chainage_m: float
    side: Side
    profile: Profile
    time_s: float
    device: str = ""

    def __post_init__(self) -> None:
        if self.profile.kind is not ProfileKind.RAIL:
            raise ParameterError(f"measurement {self.measurement_id!r}: a rail measurement needs a rail profile")
        object.__setattr__(self, "side", Side(self.side))


@dataclass(frozen=True)
class WheelMeasurement:
    """One measured wheel profile of the fleet."""

    measurement_id: str
    vehicle: str
    wheelset: str
    side: Side
    profile: Profile
    diameter_mm: float
    time_s: float
    distance_run_km: float = 0.0
    device: str = ""

    def __post_init__(self) -> None:
        if self.profile.kind is not ProfileKind.WHEEL:
            raise ParameterError(f"measurement {self.measurement_id!r}: a wheel measurement needs a wheel profile")
        object.__setattr__(self, "side", Side(self.side))


@dataclass(frozen=True, eq=False)
class Irregularity:
    """Track geometry of a section on a uniform chainage grid (mm; alignment positive to the left,
    level positive up, cross level left rail high > 0)."""

    measurement_id: str
    section_id: str
    start_chainage_m: float
    spacing_m: float
    alignment_left_mm: np.ndarray
    alignment_right_mm: np.ndarray
    vertical_left_mm: np.ndarray
    vertical_right_mm: np.ndarray
    gauge_deviation_mm: np.ndarray
    cross_level_mm: np.ndarray
    time_s: float = 0.0

    CHANNELS: ClassVar[tuple[str, ...]] = ("alignment_left_mm", "alignment_right_mm", "vertical_left_mm",
                                           "vertical_right_mm", "gauge_deviation_mm", "cross_level_mm")

    def __post_init__(self) -> None:
        if not self.spacing_m > 0.0:
            raise ParameterError(f"irregularity {self.measurement_id!r}: spacing must be positive (m)")
        arrays = [np.array(getattr(self, n), dtype=float).reshape(-1) for n in self.CHANNELS]
        if len({a.size for a in arrays}) != 1:
            raise ParameterError(f"irregularity {self.measurement_id!r}: the six channels differ in length")
        for n, a in zip(self.CHANNELS, arrays):
            if not np.all(np.isfinite(a)):
                raise ParameterError(f"irregularity {self.measurement_id!r}: {n} contains NaN or inf")
            a.setflags(write=False)
            object.__setattr__(self, n, a)

    @property
    def chainage_m(self) -> np.ndarray:
        return self.start_chainage_m + self.spacing_m * np.arange(self.alignment_left_mm.size)


@dataclass(frozen=True)
class Campaign:
    """Everything measured on a line: sections, rail and wheel measurements, track geometry."""

    sections: tuple[Section, ...]
    rails: tuple[RailMeasurement, ...] = ()
    wheels: tuple[WheelMeasurement, ...] = ()
    irregularities: tuple[Irregularity, ...] = ()
    name: str = ""
    meta: dict = field(default_factory=dict, compare=False)

    def section(self, section_id: str) -> Section:
        for s in self.sections:
            if s.section_id == section_id:
                return s
        known = ", ".join(s.section_id for s in self.sections) or "none"
        raise ParameterError(f"unknown section {section_id!r}; the campaign has: {known}")

    def rails_of(self, section_id: str) -> tuple[RailMeasurement, ...]:
        """The section's rail measurements, oldest first."""
        return tuple(sorted((r for r in self.rails if r.section_id == section_id), key=lambda r: r.time_s))

    def irregularities_of(self, section_id: str) -> tuple[Irregularity, ...]:
        return tuple(i for i in self.irregularities if i.section_id == section_id)
