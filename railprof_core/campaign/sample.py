"""A synthetic, seeded measurement campaign of a metro line (for the bags, tests and demos).

Three curves (R300, R450, R650) with cant, transitions, track type and traffic; the high and low
rail measured at four chainages of each circular curve in two campaigns 182 days apart (or more,
``campaigns=3`` …, every ``spacing_days``: the hindcast's fit on 1→2 is checked on 2→3; beyond about
400 days the R300 curve's parametric side wear, 8 mm and more, folds the rail head); twelve
wheels (six wheelsets) of the fleet measured at the depot; track irregularities of each section
in each campaign. Everything is built from the standard profiles with a documented parametric
wear and seeded measurement noise — no wear model: ``railprof_core.wear`` gives real wear.

Parametric wear (metal removed normal to the surface, :func:`~railprof_core.optimise.synthetic.lens_wear`):

* high rail: gauge-corner/side wear, a cos² lens centred at y = -30 mm, 24 mm wide, of depth
  ``SIDE_WEAR_MM_PER_MGT * (300 / R)**2 * MGT``, plus half the low rail's crown wear;
* low rail: crown wear, a cos² lens centred at y = -5 mm, 60 mm wide, of depth
  ``CROWN_WEAR_MM_PER_MGT * (300 / R) * MGT``;
* MGT: the section's traffic (:meth:`Section.mgt_per_day`) times the days since the rails were
  last ground (``GROUND_DAYS_BEFORE`` before campaign 1), so wear grows between the campaigns;
* each chainage scales the depths by a seeded factor 1 ± 10 %;
* wheels: LM with a hollow-tread lens (centre +10 mm, 70 mm wide, 0.1–0.6 mm deep) and a
  flange-face lens (centre -38 mm, 14 mm wide, 0.2–0.8 mm), depths drawn per wheelset.

Measurement noise: Gaussian on z, ``NOISE_MM`` (MiniProf-class), after resampling every
``STEP_MM`` along the profile (RAW stage; the ingest cleans it). With these numbers the R300
curve is clearly worn against the hollow-worn wheels by the second campaign (side wear ≈ 3.7 mm at
14 mm below the running surface, equivalent conicity above 0.3, contact-point jumps over 30 mm)
and the R650 curve is within limits at the first (side wear 0.2 mm, conicity 0.10–0.12).
"""

from __future__ import annotations

import numpy as np

from ..dynamics.track import fra_irregularities
from ..errors import ParameterError
from ..frames import Side
from ..optimise.synthetic import lens_wear
from ..profiles import Profile, resample_profile, standard_profile
from .model import Campaign, Irregularity, RailMeasurement, Section, TrackType, Traffic, WheelMeasurement

SIDE_WEAR_MM_PER_MGT = 0.25
CROWN_WEAR_MM_PER_MGT = 0.05
GROUND_DAYS_BEFORE = 120.0
CAMPAIGN_SPACING_DAYS = 182.0
CAMPAIGN_1_TIME_S = 1_773_106_200.0  # 2026-03-10 01:30 UTC (night possession)
WHEELS_TIME_S = CAMPAIGN_1_TIME_S + 175 * 86_400.0  # depot measurement a week before campaign 2
NOISE_MM = 0.01
STEP_MM = 0.2
CHAINAGES_PER_CURVE = 4
WHEELSETS = 6

_METRO_B = "metro B car"


def sample_sections() -> tuple[Section, ...]:
    """The three curves of the sample line (radius > 0: curving left, so the right rail is high)."""
    def traffic(ppd: float, v: float) -> tuple[Traffic, ...]:
        return (Traffic(_METRO_B, ppd, 4, 137.3, v),)

    return (
        Section("S1-R300", 300.0, 120.0, 40.0, 120.0, 40.0, 1200.0, 1435.0, 1 / 40, "CHN60", "U75V",
                TrackType.SLAB, 60.0, traffic(1440.0, 50.0), "Line 1"),
        Section("S2-R450", -450.0, 100.0, 50.0, 150.0, 50.0, 3400.0, 1435.0, 1 / 40, "CHN60", "U75V",
                TrackType.BALLASTED, 70.0, traffic(1200.0, 60.0), "Line 1"),
        Section("S3-R650", 650.0, 80.0, 60.0, 200.0, 60.0, 6100.0, 1435.0, 1 / 40, "CHN60", "U75V",
                TrackType.BALLASTED, 80.0, traffic(960.0, 70.0), "Line 1"),
    )


LINE_RADII_M = (250.0, 1200.0)
LINE_PASSES_PER_DAY = 720.0


def line_sections(n: int = 24) -> tuple[Section, ...]:
    """``n`` curves of a synthetic line (for network benchmarks): radii spread geometrically over
    :data:`LINE_RADII_M`, turning left and right in turn, 40 m transitions, a 100 m circular curve and
    300 m of tangent before each; line speed up to 80 km/h (``2.9 sqrt(R)`` km/h), 0.8 of the
    equilibrium cant (at most 120 mm), slab and ballasted track in turn, ``LINE_PASSES_PER_DAY``
    metro B cars (the R250 high rail worn 4.4 mm at the second campaign)."""
    if int(n) != n or n < 1:
        raise ParameterError(f"line sections must be a positive integer, got {n!r}")
    out = []
    for i, r in enumerate(np.geomspace(*LINE_RADII_M, int(n))):
        r = float(np.round(r))
        v = float(min(80.0, np.round(2.9 * np.sqrt(r))))
        cant = float(min(120.0, 5.0 * np.round(0.8 * 11.8 * v * v / r / 5.0)))
        sign = 1.0 if i % 2 == 0 else -1.0
        out.append(Section(f"L{i + 1:02d}-R{r:.0f}", sign * r, cant, 40.0, 100.0, 40.0, 480.0 * i + 300.0, 1435.0,
                           1 / 40, "CHN60", "U75V", TrackType.SLAB if i % 2 else TrackType.BALLASTED, v,
                           (Traffic(_METRO_B, LINE_PASSES_PER_DAY, 4, 137.3, v),), "Line 2"))
    return tuple(out)


def rail_wear_mm(section: Section, days_since_grinding: float) -> tuple[float, float]:
    """(high-rail side wear, low-rail crown wear) in mm after ``days_since_grinding``."""
    mgt = section.mgt_per_day() * days_since_grinding
    r = abs(section.radius_m)
    return SIDE_WEAR_MM_PER_MGT * (300.0 / r) ** 2 * mgt, CROWN_WEAR_MM_PER_MGT * (300.0 / r) * mgt


def worn_rail(nominal: Profile, high: bool, side_mm: float, crown_mm: float) -> Profile:
    """A rail worn by the parametric lenses of the module docstring."""
    if high:
        p = lens_wear(nominal, -30.0, 24.0, side_mm, "side wear")
        return lens_wear(p, -5.0, 60.0, 0.5 * crown_mm, "crown wear")
    return lens_wear(nominal, -5.0, 60.0, crown_mm, "crown wear")


def worn_wheel(nominal: Profile, hollow_mm: float, flange_mm: float) -> Profile:
    p = lens_wear(nominal, 10.0, 70.0, hollow_mm, "hollow")
    return lens_wear(p, -38.0, 14.0, flange_mm, "flange wear")


def _measured(p: Profile, rng: np.random.Generator, side: Side, source: str) -> Profile:
    q = resample_profile(p, STEP_MM, along="arc")
    z = q.z_mm + rng.normal(0.0, NOISE_MM, q.n_points)
    return q.replace(z_mm=z, side=side, source=source)


def sample_campaign(seed: int = 7, campaigns: int = 2, spacing_days: float = CAMPAIGN_SPACING_DAYS,
                    sections: tuple[Section, ...] | None = None) -> Campaign:
    """The sample campaign; the same ``seed`` (``campaigns``, at least 1, ``spacing_days`` apart)
    always gives the same campaign. The bundled bag is ``sample_campaign(7)``. ``sections``
    replaces the three curves of :func:`sample_sections` (e.g. :func:`line_sections`)."""
    if int(campaigns) != campaigns or campaigns < 1:
        raise ParameterError(f"campaigns must be a positive integer, got {campaigns!r}")
    if not spacing_days > 0.0:
        raise ParameterError(f"campaigns must be a positive number of days apart, got {spacing_days!r}")
    days_of = float(spacing_days) * np.arange(campaigns)
    rng = np.random.default_rng(seed)
    sections = sample_sections() if sections is None else tuple(sections)
    rails, irregularities = [], []
    for k, s in enumerate(sections):
        nominal = standard_profile(s.rail_profile)
        high_side = Side.RIGHT if s.radius_m > 0 else Side.LEFT
        chainages = s.start_chainage_m + s.transition_in_length_m + s.circular_length_m * (
            np.arange(1, CHAINAGES_PER_CURVE + 1) / (CHAINAGES_PER_CURVE + 1))
        factors = 1.0 + 0.1 * rng.uniform(-1.0, 1.0, chainages.size)
        base = fra_irregularities(6 if s.track_type is TrackType.SLAB else 5, s.end_chainage_m - s.start_chainage_m,
                                  seed=seed * 100 + k, ds_m=0.25, wavelength_range_m=(3.0, 25.0))
        for c, day in enumerate(days_of, 1):
            t0 = CAMPAIGN_1_TIME_S + day * 86_400.0 + 3600.0 * k
            side_mm, crown_mm = rail_wear_mm(s, GROUND_DAYS_BEFORE + day)
            for i, (ch, f) in enumerate(zip(chainages, factors)):
                for side in (Side.LEFT, Side.RIGHT):
                    high = side is high_side
                    p = worn_rail(nominal, high, f * side_mm, f * crown_mm)
                    mid = f"{s.section_id}-C{c}-{int(round(ch)):05d}-{side.value[0].upper()}"
                    p = _measured(p, rng, side, f"sample seed {seed}").replace(
                        name=mid, meta={"nominal_profile": s.rail_profile, "inclination": s.rail_inclination})
                    rails.append(RailMeasurement(mid, s.section_id, float(ch), side, p,
                                                 t0 + 60.0 * (2 * i + (side is Side.RIGHT)), "MiniProf BT 2127"))
            grow = 1.0 + 0.2 * (c - 1)
            irregularities.append(Irregularity(
                f"{s.section_id}-C{c}-TRC", s.section_id, s.start_chainage_m, 0.25,
                grow * base.lateral_left_mm, grow * base.lateral_right_mm,
                grow * base.vertical_left_mm, grow * base.vertical_right_mm,
                grow * (base.lateral_left_mm - base.lateral_right_mm),
                grow * (base.vertical_left_mm - base.vertical_right_mm), t0 + 1800.0))
    lm = standard_profile("LM")
    wheels = []
    for ws in range(WHEELSETS):
        hollow, flange = rng.uniform(0.1, 0.6), rng.uniform(0.2, 0.8)
        diameter = 840.0 - rng.uniform(0.0, 20.0)
        km = float(np.round(rng.uniform(40_000.0, 120_000.0), -2))
        vehicle, axle = f"{7200 + ws // 4 * 2 + 1}", f"{ws % 4 + 1}"
        for side in (Side.LEFT, Side.RIGHT):
            p = worn_wheel(lm, hollow * (1.0 + 0.05 * rng.standard_normal()), flange * (1.0 + 0.05 * rng.standard_normal()))
            mid = f"W-{vehicle}-{axle}-{side.value[0].upper()}"
            p = _measured(p, rng, side, f"sample seed {seed}").replace(name=mid, meta={"nominal_profile": "LM"})
            wheels.append(WheelMeasurement(mid, vehicle, axle, side, p, float(diameter), WHEELS_TIME_S + 120.0 * len(wheels),
                                           km, "MiniProf Wheel 3311"))
    return Campaign(sections, tuple(rails), tuple(wheels), tuple(irregularities), name=f"sample-line-1 seed {seed}",
                    meta={"seed": seed, "generator": "railprof_core.campaign.sample.sample_campaign"})


__all__ = ["LINE_PASSES_PER_DAY", "LINE_RADII_M", "line_sections", "sample_campaign", "sample_sections", "rail_wear_mm", "worn_rail", "worn_wheel"]
