"""Alignment of a measured rail profile to its nominal profile on an unworn part of the head.

A measured profile comes in the instrument's position: shifted and slightly rotated against the
nominal rail. :func:`align_to_nominal` finds the rigid motion (rotation about the origin, then
translation; mm and rad, profile frame of :mod:`railprof_core.frames`) that puts the measured points
of a region that has not worn onto the nominal curve, by least squares on the point-to-curve
distance (scipy ``least_squares``), and returns the measured profile moved by it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..errors import ParameterError, ProfileError
from .cleaning import trace_single_valued
from .profile import Profile, ProfileKind

FIELD_SIDE_REGION_MM = (20.0, math.inf)
"""Default fitting region (lateral range on the nominal, mm): the field side of the head from
20 mm off the crown outwards — the outer shoulder, the field corner and the flank. Wheels run on
the crown and the gauge corner (a curve's high rail wears there, side wear included), so this part
stays as rolled; its normals turn from near-vertical to horizontal, so it fixes the vertical and the
lateral shift and, with its 15–20 mm of width, the rotation."""
MIN_REGION_POINTS = 10


@dataclass(frozen=True)
class Alignment:
    """Result of :func:`align_to_nominal`.

    The aligned points are ``y' = cos(r)·y - sin(r)·z + shift_y``, ``z' = sin(r)·y + cos(r)·z +
    shift_z`` (r = ``rotation_rad``, positive turning +y towards +z). ``rms_mm`` is the root mean
    square distance of the ``n_points`` fitted points from the nominal curve; ``region_mm`` the
    lateral range they cover on the nominal.
    """

    profile: Profile
    shift_y_mm: float
    shift_z_mm: float
    rotation_rad: float
    rms_mm: float
    n_points: int
    region_mm: tuple[float, float]

    def to_dict(self) -> dict:
        """The fit (not the profile) as plain JSON-serialisable values."""
        return {
            "shift_y_mm": self.shift_y_mm,
            "shift_z_mm": self.shift_z_mm,
            "rotation_rad": self.rotation_rad,
            "rms_mm": self.rms_mm,
            "n_points": self.n_points,
            "region_mm": list(self.region_mm),
        }


def _move(y: np.ndarray, z: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c, s = math.cos(p[2]), math.sin(p[2])
    return c * y - s * z + p[0], s * y + c * z + p[1]


def _distance(nominal: Profile, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Signed distance (mm, + below the surface) of points from the nominal curve, to first order
    in the distance: the vertical offset times the cosine of the surface slope."""
    return (z - nominal.z(y)) / np.sqrt(1.0 + nominal.slope(y) ** 2)


COARSE_SHIFT_MM = np.arange(-25.0, 25.0 + 1e-9, 0.5)
COARSE_ROTATION_RAD = 0.0125 * np.arange(-4, 5)
"""Grid of the coarse alignment search: lateral shifts (mm) and rotations (rad, ±1:20)."""


def coarse_alignment(measured: Profile, nominal: Profile) -> tuple[float, float, float]:
    """A starting motion (shift_y_mm, shift_z_mm, rotation_rad) for :func:`align_to_nominal`:
    the grid point whose moved profile lies closest to the nominal over their whole overlap, in
    the median absolute sense (so worn parts, being a minority, do not decide it), with the
    vertical shift the median offset there."""
    best, best_cost = (0.0, 0.0, 0.0), math.inf
    y, z = measured.y_mm[::4], measured.z_mm[::4]
    for rot in COARSE_ROTATION_RAD:
        yr, zr = _move(y, z, np.array([0.0, 0.0, rot]))
        for dy in COARSE_SHIFT_MM:
            ym = yr + dy
            inside = (ym > nominal.y_mm[0]) & (ym < nominal.y_mm[-1])
            if np.count_nonzero(inside) < max(MIN_REGION_POINTS, inside.size // 2):
                continue
            offset = nominal.z(ym[inside]) - zr[inside]
            dz = float(np.median(offset))
            cost = float(np.median(np.abs(offset - dz)))
            if cost < best_cost:
                best, best_cost = (float(dy), dz, float(rot)), cost
    return best


def align_to_nominal(
    measured: Profile,
    nominal: Profile,
    region_mm: tuple[float, float] = FIELD_SIDE_REGION_MM,
    *,
    initial: tuple[float, float, float] | None = None,
) -> Alignment:
    """Rigidly align a measured rail profile to the nominal one on ``region_mm`` (nominal y, mm).

    ``initial`` = (shift_y_mm, shift_z_mm, rotation_rad) starts the search; by default it comes
    from :func:`coarse_alignment` (a worn crown moves the readers' crown origin by millimetres,
    so zero is not a safe start). The measured points whose moved
    position falls in the region (clipped to the nominal's extent less 0.5 mm) are fitted with a
    soft-L1 loss (scale 0.1 mm, so a little wear left in the region hardly pulls the fit), the
    selection is renewed with the fitted motion and the fit repeated until the selection stays.
    """
    if measured.kind is not ProfileKind.RAIL or nominal.kind is not ProfileKind.RAIL:
        raise ParameterError("alignment to a nominal profile is defined for rail profiles")
    lo = max(region_mm[0], nominal.y_mm[0] + 0.5)
    hi = min(region_mm[1], nominal.y_mm[-1] - 0.5)
    if not lo < hi:
        raise ParameterError(
            f"alignment region {region_mm} mm does not overlap the nominal {nominal.name!r} "
            f"({nominal.y_mm[0]:.1f} … {nominal.y_mm[-1]:.1f} mm); give a region within it (--align-region Y0,Y1)"
        )
    p = np.asarray(coarse_alignment(measured, nominal) if initial is None else initial, dtype=float)
    selected = None
    for _ in range(5):
        ym, _zm = _move(measured.y_mm, measured.z_mm, p)
        inside = (ym >= lo) & (ym <= hi)
        if selected is not None and np.array_equal(inside, selected):
            break
        selected = inside
        n = int(np.count_nonzero(inside))
        if n < MIN_REGION_POINTS:
            raise ProfileError(
                f"only {n} points of {measured.name!r} lie in the alignment region {lo:.1f} … {hi:.1f} mm "
                f"(nominal y) at the current position; the measured profile ({measured.y_mm[0]:.1f} … "
                f"{measured.y_mm[-1]:.1f} mm) does not cover it. Give an unworn part it covers as the region "
                "(railprof profile show --align-region Y0,Y1; region_mm of align_to_nominal), or a better initial position"
            )
        y_fit, z_fit = measured.y_mm[inside], measured.z_mm[inside]
        distances = lambda q: _distance(nominal, *_move(y_fit, z_fit, q))  # noqa: E731
        p = least_squares(distances, p, loss="soft_l1", f_scale=0.1, x_scale=[1.0, 1.0, 0.01]).x
    ya, za = _move(measured.y_mm, measured.z_mm, p)
    residual = _distance(nominal, *_move(y_fit, z_fit, p))
    keep = trace_single_valued(ya, za, int(np.argmin(za)))
    aligned = measured.replace(
        y_mm=ya[keep], z_mm=za[keep], meta={**measured.meta, "aligned_to": nominal.name}
    )
    return Alignment(
        profile=aligned,
        shift_y_mm=float(p[0]),
        shift_z_mm=float(p[1]),
        rotation_rad=float(p[2]),
        rms_mm=float(np.sqrt(np.mean(residual**2))),
        n_points=int(y_fit.size),
        region_mm=(float(lo), float(hi)),
    )
