"""Contact diagnosis of a wheelset on a track: the contact table, EN 15302 conicity and jumps.

One function, :func:`diagnose_contact`, used alike by the CLI (`railprof contact`), the ROS
`diagnose_contact` service and the advisor, so that all three report the same numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .conicity import ConicityCurve, equivalent_conicity_curve
from ..errors import ContactError
from .geometry import ContactJump, ContactTable, Track, Wheelset, contact_table, displacement_grid

REFERENCE_AMPLITUDE_MM = 3.0
"""Amplitude (mm) of the singled-out equivalent conicity (EN 15302, EN 14363)."""


@dataclass(frozen=True)
class ContactDiagnosis:
    """Contact table, conicity curve and largest contact-point jump of one wheelset on one track."""

    table: ContactTable
    conicity: ConicityCurve
    jump: ContactJump

    @property
    def equivalent_conicity(self) -> float:
        """EN 15302 equivalent conicity at 3 mm amplitude (tan γe); NaN if the table is too short."""
        if self.conicity.amplitude_mm[-1] < REFERENCE_AMPLITUDE_MM - 1e-9:
            return float("nan")
        return float(self.conicity.at(REFERENCE_AMPLITUDE_MM))

    def to_dict(self, with_table: bool = True) -> dict:
        """The JSON contract of `railprof contact --json` (keys documented in the README)."""
        out = {
            "equivalent_conicity": _num(self.equivalent_conicity),
            "y_range_mm": [float(self.table.y_mm[0]), float(self.table.y_mm[-1])],
            "equivalent_conicity_curve": [
                {"amplitude_mm": float(a), "conicity": _num(c)}
                for a, c in zip(self.conicity.amplitude_mm, self.conicity.conicity)
            ],
            "max_contact_jump_mm": self.jump.size_mm,
            "max_contact_jump": {
                "side": self.jump.side,
                "surface": self.jump.surface,
                "y_from_mm": self.jump.y_from_mm,
                "y_to_mm": self.jump.y_to_mm,
            },
        }
        if with_table:
            out["table"] = self.table.to_rows()
        return out


def _num(v: float) -> float | None:
    return None if not np.isfinite(v) else float(v)


def diagnose_contact(
    wheelset: Wheelset,
    track: Track,
    y_max_mm: float = 20.0,
    dy_mm: float = 0.1,
    yaw_rad: float = 0.0,
    roll: bool = True,
) -> ContactDiagnosis:
    """Contact table over −y_max…+y_max, EN 15302 conicity curve and the largest contact jump.

    The conicity curve runs from 1 mm by 0.1 mm up to 10 mm or the largest amplitude whose motion
    stays inside the table; r0 is the mean rolling-circle radius (Klingel's formula). Where the
    wheels find no contact at large displacements (a measured rail that stops short of the flange
    contact), the table is cut to the solved range around y = 0, reported as ``y_range_mm``.
    ``roll=False``: the EN 15302 reference convention (level wheelset), see :func:`contact_table`.
    """
    y = displacement_grid(y_max_mm, dy_mm)
    full = contact_table(wheelset, track, y, yaw_rad, roll=roll, allow_missing=True)
    solved = full.solved_range()
    if solved.stop - solved.start < 3:
        raise ContactError(
            "no contact solution around the centred position: the wheels do not reach both rails "
            "(check gauge, flange-back spacing and that the profiles are wheels and rails in mm)"
        )
    table = full.rows(solved)
    r0 = 0.5 * (wheelset.radius_left_mm + wheelset.radius_right_mm)
    curve = equivalent_conicity_curve(table.y_mm, table.rrd_mm, None, r0_mm=r0)
    return ContactDiagnosis(table, curve, table.max_contact_jump())


FLANGE_CONTACT_ANGLE_RAD = float(np.radians(45.0))
"""A contact angle above this is flange contact (the flange flank against the gauge face)."""
FLANGE_SCAN_MM = 30.0
FLANGE_SCAN_STEP_MM = 0.25
"""Displacements (mm) over which :func:`flange_limits` looks for flange contact, and their step."""


@dataclass(frozen=True)
class FlangeLimits:
    """How far a wheelset moves towards one rail (mm, lateral displacement from the centred position).

    ``clearance_mm``: where the flange first touches (contact angle above
    :data:`FLANGE_CONTACT_ANGLE_RAD`: the flangeway clearance of the pair); ``climb_mm``: the last
    displacement at which the flange contact is still on the flank (angle above the same value) —
    further out the contact has run up over the flank onto the rounding of the flange tip, the
    wheel climbs out (the flange-climb limit; the last displacement with a contact solution if that
    comes first). Both are the scan's end (:data:`FLANGE_SCAN_MM`) when the flange never touches.
    """

    side: str
    clearance_mm: float
    climb_mm: float


def flange_limits(wheelset: Wheelset, track: Track, side) -> FlangeLimits:
    """Flangeway clearance and flange-climb limit of a wheelset on a track towards ``side``
    (:class:`~railprof_core.frames.Side`): the wheel on that side flanges."""
    from ..frames import Side

    side = Side(side)
    y = np.round(np.arange(0.0, FLANGE_SCAN_MM + 1e-9, FLANGE_SCAN_STEP_MM), 10)
    t = contact_table(wheelset, track, side.sign * y)
    angle = np.abs(t.contact_angle_left_rad if side is Side.LEFT else t.contact_angle_right_rad)
    solved = np.isfinite(t.rrd_mm) & np.isfinite(angle)
    last = int(np.argmin(solved)) - 1 if not solved.all() else y.size - 1
    if last < 1:
        raise ContactError(f"no contact solution for the wheelset displaced towards the {side.value} rail; "
                           "check the gauge, flange-back spacing and profiles")
    flange = np.flatnonzero(angle[: last + 1] > FLANGE_CONTACT_ANGLE_RAD)
    if flange.size == 0:
        return FlangeLimits(side.value, float(y[last]), float(y[last]))
    first = int(flange[0])
    off = np.flatnonzero(angle[first: last + 1] <= FLANGE_CONTACT_ANGLE_RAD)
    climb = first + int(off[0]) - 1 if off.size else last
    return FlangeLimits(side.value, float(y[first]), float(y[climb]))
