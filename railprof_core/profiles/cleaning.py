"""Cleaning of measured profiles: non-finite values, order, duplicates, spikes, gaps, resampling.

All coordinates in mm in the profile frame of :mod:`railprof_core.frames`. Cleaning removes what is
certainly not the surface (NaN/inf, exact repeats, isolated spikes); it never invents data: gaps in
the measurement are reported, not bridged (a later resampling interpolates across them, and the gaps
stay listed in the report and in ``Profile.meta["gaps_mm"]``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from itertools import combinations
from typing import Literal

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.ndimage import maximum_filter1d, median_filter

from ..errors import ProfileError
from ..frames import Side
from .profile import MIN_POINTS, Profile, ProfileKind

SPIKE_HALF_WINDOW = 3
"""Neighbours on each side that judge a point in the spike test (7-point window)."""
SPIKE_SPACING_FRACTION = 0.5
"""A spike must also stand out by this fraction of the local point spacing (half the distance
between its two neighbours): sharper detail cannot be told from the surface's own curvature at
that sampling. The end points, which have neighbours on one side only, are never spikes."""
MAX_SPIKE_FRACTION = 0.1
"""Cleaning refuses a profile in which more than this fraction of the points look like spikes."""


@dataclass(frozen=True)
class CleaningReport:
    """What :func:`clean_profile` removed or flagged; positions in mm (profile frame).

    ``unsorted_points`` counts the places where the input y went backwards (then sorted);
    ``duplicates`` the y positions where points closer than the tolerance were merged into their
    mean; ``spikes`` the (y, z) of removed spikes; ``gaps`` the (y_start, y_end) of stretches with
    no point for longer than ``gap_mm`` (distance along the profile, not bridged). For a profile
    read from a file: ``n_file`` point lines in it, ``reader_removed`` how many each reader step
    left out before cleaning (``n_file - sum(reader_removed) == n_input``; see
    :mod:`~railprof_core.profiles.readers`) and ``comments`` the (line, text) of comments on data
    lines.
    """

    n_input: int
    n_output: int
    nonfinite_removed: int
    unsorted_points: int
    duplicates: tuple[float, ...]
    spikes: tuple[tuple[float, float], ...]
    spike_threshold_mm: float | None
    gaps: tuple[tuple[float, float], ...]
    gap_mm: float
    resampled_step_mm: float | None
    n_file: int | None = None
    reader_removed: dict = field(default_factory=dict)
    comments: tuple[tuple[int, str], ...] = ()

    def to_dict(self) -> dict:
        """Plain JSON-serialisable form (lists instead of tuples)."""
        d = asdict(self)
        d["comments"] = [{"line": n, "text": t} for n, t in self.comments]
        d["duplicates"] = list(self.duplicates)
        d["spikes"] = [list(s) for s in self.spikes]
        d["gaps"] = [list(g) for g in self.gaps]
        return d


def check_lateral_extent(y_mm: np.ndarray, label: str) -> None:
    """Reject coordinates whose lateral extent cannot be millimetres, naming the likely unit.

    A wheel profile spans 120–140 mm, a rail head 40–80 mm; an extent below 1 says metres, below
    15 centimetres or inches, above 1000 micrometres.
    """
    y = np.asarray(y_mm, dtype=float)
    extent = float(np.ptp(y)) if y.size else 0.0
    if extent < 1.0:
        hint = "metres? multiply by 1000"
    elif extent < 15.0:
        hint = "centimetres or inches? multiply by 10 or 25.4"
    elif extent > 1000.0:
        hint = "micrometres? divide by 1000"
    elif extent > 400.0:
        hint = "wider than any wheel or rail cross-section"
    else:
        return
    raise ProfileError(
        f"{label}: lateral extent {extent:.6g} is not plausible in mm ({hint}); "
        "profile coordinates must be given in millimetres"
    )


FLANGE_MIN_HEIGHT_MM = 15.0
"""A wheel's flange tip lies at least this far (mm) below its tread (z down)."""
SHAPE_RISE_MM = 3.0
"""A wheel's flange falls again by at least this (mm) towards the flange back; a rail head never
rises again by this much away from its crown."""
RAIL_HEAD_DEPTH_MM = 35.0
RAIL_HEAD_MAX_WIDTH_MM = 100.0
"""The points of a rail within RAIL_HEAD_DEPTH_MM (mm) of its crown span at most
RAIL_HEAD_MAX_WIDTH_MM (a head is 60–80 mm wide; a wheel's tread 28 mm below its flange tip runs on
for 100 mm)."""


def check_kind_shape(y_mm: np.ndarray, z_mm: np.ndarray, kind: ProfileKind | str, label: str) -> None:
    """Refuse points in the profile frame (y to the field, z down, mm) whose shape is not ``kind``'s.

    Judged on a 5-point running median of z. A wheel has a flange: a bump at least :data:`FLANGE_MIN_HEIGHT_MM` below the tread (the points
    within 5 mm of y = 0, else the one nearest it) on the gauge side, falling again by
    :data:`SHAPE_RISE_MM` towards the flange back. A rail head falls away from its crown (the highest
    point) towards both ends without rising again by SHAPE_RISE_MM, and is at most
    :data:`RAIL_HEAD_MAX_WIDTH_MM` wide within :data:`RAIL_HEAD_DEPTH_MM` of the crown.
    """
    order = np.argsort(y_mm)
    y = np.asarray(y_mm, dtype=float)[order]
    if y.size < MIN_POINTS:
        return
    z = median_filter(np.asarray(z_mm, dtype=float)[order], size=5, mode="nearest")  # RAW spikes do not decide
    if ProfileKind(kind) is ProfileKind.WHEEL:
        near = np.abs(y) < 5.0
        tread = float(np.median(z[near])) if near.any() else float(z[np.argmin(np.abs(y))])
        gauge = np.flatnonzero(y < 0.0)
        tip = int(gauge[np.argmax(z[gauge])]) if gauge.size else 0
        height, fall = float(z[tip] - tread), float(z[tip] - z[: tip + 1].min())
        if height < FLANGE_MIN_HEIGHT_MM or fall < SHAPE_RISE_MM:
            what = (f"its highest point on the gauge side is {height:.1f} mm below the tread"
                    if height < FLANGE_MIN_HEIGHT_MM else
                    f"its gauge side ({y[tip]:.1f} mm, {height:.1f} mm below the tread) does not fall again towards a flange back")
            raise ProfileError(f"{label}: not a wheel profile: no flange ({what}; a flange rises at least "
                               f"{FLANGE_MIN_HEIGHT_MM:g} mm and falls again by {SHAPE_RISE_MM:g} mm). A rail head? "
                               "give it as a rail")
        return
    crown = int(np.argmin(z))
    for part, side in ((z[crown::-1], "gauge"), (z[crown:], "field")):
        rise = np.maximum.accumulate(part) - part
        if rise.max() > SHAPE_RISE_MM:
            raise ProfileError(f"{label}: not a rail profile: on the {side} side the points rise again by "
                               f"{rise.max():.1f} mm after falling from the crown, as a wheel's flange does; "
                               "a wheel profile? give it as a wheel")
    head = y[z < z[crown] + RAIL_HEAD_DEPTH_MM]
    if np.ptp(head) > RAIL_HEAD_MAX_WIDTH_MM:
        raise ProfileError(f"{label}: not a rail profile: {np.ptp(head):.0f} mm wide within {RAIL_HEAD_DEPTH_MM:g} mm "
                           f"of its highest point (a rail head is at most {RAIL_HEAD_MAX_WIDTH_MM:g} mm); a wheel "
                           "profile? give it as a wheel")


def trace_single_valued(
    y_mm: np.ndarray, z_mm: np.ndarray, start: int, *, recede_mm: float = 1.0, min_step_mm: float = 1e-4
) -> np.ndarray:
    """Indices, in increasing y, of the part of an ordered profile curve that is a function z(y).

    The curve (points in measurement order, either direction) is followed from point ``start``
    (the crown of a rail, the flange tip of a wheel) towards both ends. A point is kept when it
    lies more than ``min_step_mm`` beyond the farthest point kept so far; a point that falls back
    by a little (scatter on a near-vertical face) is skipped; the walk stops where the curve turns
    back by more than ``recede_mm`` (an undercut head, the inner side of a rim).
    """
    y = np.asarray(y_mm, dtype=float)
    n = y.size
    sides: dict[float, list[int]] = {}
    for stop, step in ((n, 1), (-1, -1)):
        end = n - 1 if step > 0 else 0
        sign = float(np.sign(y[end] - y[start]))
        if sign == 0.0:
            continue
        if sign in sides:
            raise ProfileError(
                f"the profile curve runs to the same side from both sides of point {start} "
                f"(y = {y[start]:g} mm); it is not one cross-section in measurement order"
            )
        kept, far = [], y[start]
        for i in range(start + step, stop, step):
            d = sign * (y[i] - far)
            if d > min_step_mm:
                kept.append(i)
                far = y[i]
            elif d < -recede_mm:
                break
        sides[sign] = kept
    return np.array(sides.get(-1.0, [])[::-1] + [start] + sides.get(1.0, []), dtype=int)


def _spike_residuals(y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Distance (mm, normal to the local line) of each point from a robust line through its
    neighbours, minus the same quantity's median over those neighbours.

    The line through the ``2 * SPIKE_HALF_WINDOW`` nearest points in order (window moved inwards at
    the ends) is a Theil–Sen fit, so one or two spikes among the neighbours do not move it. Its
    offset from a curved surface varies smoothly along the profile, and subtracting the
    neighbours' median removes it; an isolated spike keeps its full height.
    """
    n = y.size
    h = SPIKE_HALF_WINDOW
    start = np.clip(np.arange(n) - h, 0, n - 2 * h - 1)
    window = start[:, None] + np.arange(2 * h + 1)[None, :]
    neighbours = window[window != np.arange(n)[:, None]].reshape(n, 2 * h)
    pairs = np.array(list(combinations(range(2 * h), 2)))
    yj, zj = y[neighbours], z[neighbours]
    dy = yj[:, pairs[:, 1]] - yj[:, pairs[:, 0]]
    dz = zj[:, pairs[:, 1]] - zj[:, pairs[:, 0]]
    slope = np.median(dz / dy, axis=1)
    pred = np.median(zj + slope[:, None] * (y[:, None] - yj), axis=1)
    r = (z - pred) / np.sqrt(1.0 + slope * slope)
    return r - np.median(r[neighbours], axis=1)


def _parabola_residuals(y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Distance (mm, normal to the local slope) of each point from the least-squares parabola
    through its ``2 * SPIKE_HALF_WINDOW`` nearest neighbours in order (window moved inwards at the
    ends), the point itself left out.

    A parabola follows the curvature of the head (R13 corners included) so a genuine point sits
    on it to the third order of the spacing, while an isolated spike keeps its full height; a spike
    among the neighbours shifts the fit by a fraction of its height only, and the caller removes
    one spike per window at a time (the largest), refitting after each pass.
    """
    n = y.size
    h = SPIKE_HALF_WINDOW
    start = np.clip(np.arange(n) - h, 0, n - 2 * h - 1)
    window = start[:, None] + np.arange(2 * h + 1)[None, :]
    neighbours = window[window != np.arange(n)[:, None]].reshape(n, 2 * h)
    t = y[neighbours] - y[:, None]
    scale = np.max(np.abs(t), axis=1, keepdims=True)
    u = t / scale
    basis = np.stack([np.ones_like(u), u, u * u], axis=-1)
    gram = np.einsum("nki,nkj->nij", basis, basis)
    rhs = np.einsum("nki,nk->ni", basis, z[neighbours])
    coef = np.linalg.solve(gram, rhs[..., None])[..., 0]
    slope = coef[:, 1] / scale[:, 0]
    return (z - coef[:, 0]) / np.sqrt(1.0 + slope * slope)


def _merge_duplicates(y: np.ndarray, z: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Merge runs of sorted points whose y steps are <= ``tol`` into their mean point."""
    new_group = np.concatenate(([True], np.diff(y) > tol))
    if new_group.all():
        return y, z, []
    group = np.cumsum(new_group) - 1
    counts = np.bincount(group)
    ym = np.bincount(group, y) / counts
    zm = np.bincount(group, z) / counts
    return ym, zm, [float(v) for v in ym[counts > 1]]


def clean_profile(
    y_mm: np.ndarray | Profile,
    z_mm: np.ndarray | None = None,
    *,
    kind: ProfileKind | str | None = None,
    name: str = "",
    side: Side | str | None = None,
    source: str = "",
    meta: dict | None = None,
    duplicate_tol_mm: float = 1e-4,
    spike_sigma: float = 6.0,
    min_spike_mm: float = 0.1,
    gap_mm: float = 2.0,
    step_mm: float | None = None,
    along: Literal["y", "arc"] = "y",
) -> tuple[Profile, CleaningReport]:
    """A clean :class:`Profile` from measured points, and a report of what was done.

    Pass either arrays ``y_mm, z_mm`` (profile frame, any order) with ``kind``, or a
    :class:`Profile` (its fields are kept unless given). Steps, in order:

    1. drop points with NaN or inf; reject coordinates that are not mm (:func:`check_lateral_extent`);
    2. sort by y; merge points whose y differ by at most ``duplicate_tol_mm`` into their mean;
    3. remove spikes: points whose residual from a robust local line (:func:`_spike_residuals`)
       exceeds ``max(spike_sigma * sigma, min_spike_mm)`` (sigma: 1.4826 × the median absolute
       residual) and half the local point spacing, and is the largest within the 7-point window
       (so a spike's neighbours, whose lines it disturbs, are judged again once it has gone);
       repeated until none is left, so cleaning a cleaned profile changes nothing;
    4. report gaps: consecutive points farther apart than ``gap_mm`` (mm along the profile);
    5. if ``step_mm`` is given, resample (:func:`resample_profile`, ``along`` y or arc length).

    Raises :class:`ProfileError` when fewer than 4 points remain or more than
    :data:`MAX_SPIKE_FRACTION` of them look like spikes.
    """
    if isinstance(y_mm, Profile):
        base = y_mm
        y_in, z_in = base.y_mm, base.z_mm
        kind = base.kind if kind is None else kind
        name, side, source = name or base.name, side if side is not None else base.side, source or base.source
        meta = dict(base.meta) if meta is None else meta
    else:
        if z_mm is None or kind is None:
            raise ProfileError("clean_profile needs y_mm, z_mm and kind (or a Profile)")
        y_in = np.asarray(y_mm, dtype=float).reshape(-1)
        z_in = np.asarray(z_mm, dtype=float).reshape(-1)
        if y_in.shape != z_in.shape:
            raise ProfileError(f"y has {y_in.size} points but z has {z_in.size}")
    label = f"profile {name!r}" if name else "profile"
    finite = np.isfinite(y_in) & np.isfinite(z_in)
    y, z = y_in[finite], z_in[finite]
    if y.size < MIN_POINTS:
        raise ProfileError(f"{label}: {y.size} finite points; at least {MIN_POINTS} are needed")
    check_lateral_extent(y, label)

    unsorted = int(np.count_nonzero(np.diff(y) < 0.0))
    order = np.argsort(y, kind="stable")
    y, z = y[order], z[order]
    y, z, duplicates = _merge_duplicates(y, z, duplicate_tol_mm)

    spikes: list[tuple[float, float]] = []
    threshold = None
    if y.size > 2 * SPIKE_HALF_WINDOW:
        while True:
            d = _spike_residuals(y, z)
            sigma = 1.4826 * float(np.median(np.abs(d - np.median(d))))
            threshold = max(spike_sigma * sigma, min_spike_mm)
            spacing = 0.5 * np.hypot(y[2:] - y[:-2], z[2:] - z[:-2])  # about a point, not through it
            # a spike stands off both the robust line and the parabola through its neighbours; a
            # genuine point where the head curves sharply (R13 corner, sparse sampling) is off the
            # line only
            size = np.minimum(np.abs(d), np.abs(_parabola_residuals(y, z)))
            bad = np.zeros(y.size, dtype=bool)
            bad[1:-1] = size[1:-1] > np.maximum(threshold, SPIKE_SPACING_FRACTION * spacing)
            bad &= size >= maximum_filter1d(size, 2 * SPIKE_HALF_WINDOW + 1, mode="nearest")
            if not bad.any():
                break
            spikes.extend((float(a), float(b)) for a, b in zip(y[bad], z[bad]))
            if len(spikes) > MAX_SPIKE_FRACTION * y_in.size:
                raise ProfileError(
                    f"{label}: {len(spikes)} of {y_in.size} points look like spikes (> {threshold:.3g} mm "
                    "off their neighbours); the measurement is too noisy to clean. Check the data or "
                    "raise spike_sigma / min_spike_mm"
                )
            y, z = y[~bad], z[~bad]
            if y.size <= 2 * SPIKE_HALF_WINDOW:
                break
    if y.size < MIN_POINTS:
        raise ProfileError(f"{label}: only {y.size} points remain after cleaning")

    step = np.hypot(np.diff(y), np.diff(z))
    gaps = tuple((float(y[i]), float(y[i + 1])) for i in np.flatnonzero(step > gap_mm))
    out_meta = dict(meta or {})
    out_meta["gaps_mm"] = [list(g) for g in gaps]
    profile = Profile(y, z, ProfileKind(kind), name=name, side=side, source=source, meta=out_meta)
    if step_mm is not None:
        profile = resample_profile(profile, step_mm, along=along)
    report = CleaningReport(
        n_input=int(y_in.size),
        n_output=profile.n_points,
        nonfinite_removed=int(np.count_nonzero(~finite)),
        unsorted_points=unsorted,
        duplicates=tuple(duplicates),
        spikes=tuple(spikes),
        spike_threshold_mm=threshold,
        gaps=gaps,
        gap_mm=gap_mm,
        resampled_step_mm=step_mm,
        n_file=(meta or {}).get("points_in_file"),
        reader_removed=dict((meta or {}).get("points_dropped", {})),
        comments=tuple((int(n), str(t)) for n, t in (meta or {}).get("comments", ())),
    )
    return profile, report


def resample_profile(profile: Profile, step_mm: float, *, along: Literal["y", "arc"] = "y") -> Profile:
    """The profile resampled at a uniform step (mm) over its whole extent.

    Both evaluate the profile's own cubic spline z(y). ``along="y"``: uniform lateral step
    (:meth:`Profile.resampled`). ``along="arc"``: uniform step along the profile, so near-vertical
    faces (gauge face, flange back) keep as many points as the tread; the lateral positions come
    from a monotone (PCHIP) interpolation of y over the chord length s of the input points, so they
    stay increasing and are ``step_mm`` apart along the chord polygon.
    """
    if along == "y":
        return profile.resampled(step_mm)
    if along != "arc":
        raise ProfileError(f"resampling along {along!r}: use 'y' or 'arc'")
    if not step_mm > 0.0:
        raise ProfileError(f"resampling step must be positive, got {step_mm!r} mm")
    y, z = profile.y_mm, profile.z_mm
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(y), np.diff(z)))))
    n = int(np.floor(s[-1] / step_mm + 1e-9)) + 1
    if n < MIN_POINTS:
        raise ProfileError(f"resampling {profile.name!r} ({s[-1]:g} mm long) at {step_mm:g} mm leaves {n} points")
    y_new = PchipInterpolator(s, y)(step_mm * np.arange(n))
    return profile.replace(y_mm=y_new, z_mm=profile.z(y_new))
