"""Campaigns from measurement files: a manifest CSV of profile files, ``sections.csv`` and an
optional ``irregularities.csv`` into the campaign store, and back (``railprof campaign``).

Layout (columns in any order; JSON schemas in ``docs/campaign_*.schema.json``):

* manifest, one row per measurement file: :data:`MANIFEST_COLUMNS` (``measurement_id`` and
  ``device``, default "file import", optional).
  ``kind`` rail or wheel; ``file`` relative to the manifest, any format
  :func:`~railprof_core.profiles.read_profile` takes (empty: the ``nominal`` standard profile,
  e.g. an unmeasured new low rail); ``side`` left or right; ``measured_at`` ISO 8601 (UTC unless
  it has an offset); rails need ``section_id`` and ``chainage_m`` (m), wheels ``vehicle``,
  ``wheelset`` and ``diameter_mm``; ``nominal`` the nominal profile (rails: default the section's).
* ``sections.csv``: :data:`SECTION_COLUMNS`; ``radius_m`` signed (> 0 curving left),
  ``inclination`` 1/40, 1/20, 0 or none, ``transition_length_m`` each end, one traffic flow of
  ``passes_per_day`` at ``axle_load_kn`` and the line speed (a stored section keeps what the file
  cannot say: :func:`_merged`).
* ``irregularities.csv``: :data:`IRREGULARITY_COLUMNS` (optional
  :data:`OPTIONAL_IRREGULARITY_COLUMNS`), each file in the layout of
  :func:`~railprof_core.dynamics.track.read_irregularity_csv`; gauge deviation and cross level
  from its optional ``gauge_deviation_mm`` and ``cross_level_mm`` columns, else derived from the
  rails' alignment (left − right) and level (left − right).

Import checks every row before it writes anything; any bad row raises :class:`ManifestError`
naming the file, the line and the problem, and the store is left as it was. Measurement ids are
``measurement_id`` or derived from the row (kind, file, section or wheelset, side, chainage,
time), so re-importing a manifest stores nothing twice (the store reports duplicates).
No rclpy here.
"""
from __future__ import annotations

import csv
import hashlib
import math
import re
from dataclasses import dataclass, replace
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

from railprof_core.campaign.model import Irregularity, Section, TrackType, Traffic
from railprof_core.dynamics.track import read_irregularity_csv
from railprof_core.errors import RailprofError
from railprof_core.frames import Side, parse_inclination
from railprof_core.profiles import ProfileKind, clean_profile, read_profile, standard_profile
from railprof_core.profiles.readers import PROFILE_FRAME_MARK
from railprof_ros import store as st
from railprof_ros.convert import campaign_label

MANIFEST_COLUMNS = ("kind", "file", "section_id", "side", "chainage_m", "measured_at", "vehicle", "wheelset",
                    "diameter_mm", "nominal")
OPTIONAL_MANIFEST_COLUMNS = ("measurement_id", "device")
OPTIONAL_IRREGULARITY_COLUMNS = ("measurement_id", "device", "min_wavelength_m", "max_wavelength_m")
SECTION_COLUMNS = ("section_id", "radius_m", "cant_mm", "circular_length_m", "transition_length_m", "track_type",
                   "rail_profile", "inclination", "gauge_mm", "flange_back_mm", "line_speed_kmh", "passes_per_day",
                   "axle_load_kn")
IRREGULARITY_COLUMNS = ("section_id", "file", "measured_at")
SECTIONS_FILE, IRREGULARITIES_FILE, MANIFEST_FILE = "sections.csv", "irregularities.csv", "manifest.csv"
_KINDS = {"rail": "rail_profile", "wheel": "wheel_profile"}


class ManifestError(RailprofError):
    """A manifest, sections or irregularities file (or a file it names) cannot be imported; the
    message lists every bad row as ``file, line N: problem``, separated by "; "."""


@dataclass(frozen=True)
class ImportSummary:
    """What :func:`import_campaign` did: ids stored now, already there (same content), and in
    conflict (already there with other content: the stored version is kept)."""

    sections: tuple[str, ...]
    stored: tuple[str, ...]
    duplicates: tuple[str, ...]
    conflicts: tuple[str, ...]

    def to_dict(self) -> dict:
        return {"sections": list(self.sections), "stored": list(self.stored), "duplicates": list(self.duplicates),
                "conflicts": list(self.conflicts)}


def _rows(path: Path, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> list[tuple[int, dict]]:
    """(line number, row) of a CSV file whose header has every required column and no unknown one."""
    if not path.is_file():
        raise ManifestError(f"{path}: no such file")
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ManifestError(f"{path}: cannot be read as UTF-8 CSV ({exc})") from None
    reader = csv.DictReader(text.splitlines())
    names = [n.strip() for n in (reader.fieldnames or [])]
    unknown = [n for n in names if n not in required + optional]
    missing = [n for n in required if n not in names]
    if unknown or missing:
        what = "; ".join(filter(None, (f"unknown column(s) {', '.join(map(repr, unknown))}" if unknown else "",
                                       f"missing column(s) {', '.join(missing)}" if missing else "")))
        raise ManifestError(f"{path}, line 1: {what}; the columns are {', '.join(required + optional)}")
    reader.fieldnames = names
    out = []
    for row in reader:
        if None in row:
            raise ManifestError(f"{path}, line {reader.line_num}: more values than the header's {len(names)} columns")
        out.append((reader.line_num, {k: (v or "").strip() for k, v in row.items()}))
    return out


def _number(row: dict, name: str, *, required: bool = True) -> float | None:
    text = row.get(name, "")
    if not text:
        if required:
            raise ValueError(f"{name} is empty")
        return None
    try:
        v = float(text)
    except ValueError:
        raise ValueError(f"{name} {text!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{name} is {text}, not a finite number")
    return v


def _time_s(text: str) -> float:
    if not text:
        raise ValueError("measured_at is empty (ISO 8601, e.g. 2026-03-10T01:30:00Z)")
    try:
        t = datetime.fromisoformat(text)
    except ValueError:
        raise ValueError(f"measured_at {text!r} is not ISO 8601 (e.g. 2026-03-10T01:30:00Z)") from None
    return (t if t.tzinfo else t.replace(tzinfo=timezone.utc)).timestamp()


def _iso(time_s: float) -> str:
    return datetime.fromtimestamp(time_s, tz=timezone.utc).isoformat().replace("+00:00", "Z")


def _section(row: dict) -> Section:
    """A :class:`Section` from a ``sections.csv`` row (ValueError/RailprofError name the problem)."""
    num = {n: _number(row, n) for n in ("radius_m", "cant_mm", "circular_length_m", "transition_length_m",
                                         "gauge_mm", "line_speed_kmh", "passes_per_day", "axle_load_kn")}
    if not row["section_id"]:
        raise ValueError("section_id is empty")
    try:
        track = TrackType(row["track_type"] or TrackType.BALLASTED.value)
    except ValueError:
        raise ValueError(f"track_type {row['track_type']!r} is not one of "
                         f"{', '.join(t.value for t in TrackType)}") from None
    for name in ("cant_mm", "circular_length_m", "transition_length_m", "line_speed_kmh", "passes_per_day"):
        if num[name] < 0.0:
            raise ValueError(f"{name} {num[name]:g} is negative")
    if not 900.0 <= num["gauge_mm"] <= 1700.0:
        raise ValueError(f"gauge_mm {num['gauge_mm']:g} is outside 900 .. 1700 mm")
    if not num["axle_load_kn"] > 0.0:
        raise ValueError(f"axle_load_kn {num['axle_load_kn']:g} must be positive")
    rail = row["rail_profile"] or "60E1"
    standard_profile(rail)  # an unknown nominal rail is refused here, not in the advice
    return Section(row["section_id"], num["radius_m"], num["cant_mm"], num["transition_length_m"],
                   num["circular_length_m"], num["transition_length_m"], 0.0, num["gauge_mm"],
                   parse_inclination(row["inclination"] or "1/40"), rail, "", track, num["line_speed_kmh"],
                   (Traffic("", num["passes_per_day"], 4, num["axle_load_kn"], num["line_speed_kmh"]),),
                   flange_back_mm=_number(row, "flange_back_mm", required=False))


def _merged(new: Section, old: Section | None) -> Section:
    """``new`` (a sections.csv row) over a section already stored: what the file cannot say — line,
    rail grade, start chainage and, while the passes per day and the mean axle load are the same,
    the traffic flows (vehicle types, axles, speeds) — is kept, so a re-import loses nothing."""
    if old is None:
        return new
    t = new.traffic[0]
    same = (math.isclose(old.passes_per_day(), t.passes_per_day, rel_tol=1e-9)
            and math.isclose(old.axle_load_kn() or 0.0, t.axle_load_kn, rel_tol=1e-9))
    return replace(new, line=old.line, rail_grade=old.rail_grade, start_chainage_m=old.start_chainage_m,
                   traffic=old.traffic if same and old.traffic else new.traffic)


def _measurement_id(row: dict) -> str:
    if row.get("measurement_id"):
        return row["measurement_id"]
    key = [row[c] for c in ("kind", "file", "section_id", "side", "chainage_m", "measured_at", "vehicle",
                             "wheelset", "nominal")]
    stem = Path(row["file"]).stem if row["file"] else row["nominal"]
    return f"{row['kind']}-{stem}-{hashlib.sha256(repr(key).encode()).hexdigest()[:10]}"


def _measurement(row: dict, base: Path, sections: dict[str, Section]) -> st.Measurement:
    """The store record of a manifest row: the file as read (profile frame) and cleaned."""
    if row["kind"] not in _KINDS:
        raise ValueError(f"kind {row['kind']!r} is not rail or wheel")
    kind = ProfileKind.RAIL if row["kind"] == "rail" else ProfileKind.WHEEL
    try:
        side = Side(row["side"])
    except ValueError:
        raise ValueError(f"side {row['side']!r} is not left or right") from None
    time_s = _time_s(row["measured_at"])
    fields: dict = {}
    if kind is ProfileKind.RAIL:
        section = sections.get(row["section_id"])
        if section is None:
            raise ValueError(f"unknown section {row['section_id']!r}; add it to {SECTIONS_FILE} (known: "
                             f"{', '.join(sorted(sections)) or 'none'})")
        nominal = row["nominal"] or section.rail_profile
        fields = dict(section_id=section.section_id, chainage_m=_number(row, "chainage_m"),
                      role=section.role(side).value, inclination=section.rail_inclination)
    else:
        for name in ("vehicle", "wheelset"):
            if not row[name]:
                raise ValueError(f"{name} is empty (a wheel row names its vehicle and wheelset)")
        diameter = _number(row, "diameter_mm")
        if not 300.0 <= diameter <= 1500.0:
            raise ValueError(f"diameter_mm {diameter:g} is outside 300 .. 1500 mm")
        nominal = row["nominal"]
        fields = dict(vehicle=row["vehicle"], wheelset=row["wheelset"], diameter_mm=diameter)
    if row["file"]:
        path = base / row["file"]
        if not path.is_file():
            raise ValueError(f"file {row['file']!r} not found (looked for {path})")
        profile = read_profile(path, kind=kind, side=side)
        source = {"file": row["file"], "format": profile.meta.get("format", "")}
    elif nominal:
        profile = standard_profile(nominal)
        if profile.kind is not kind:
            raise ValueError(f"nominal {nominal!r} is a {profile.kind.value} profile, not a {kind.value} profile")
        source = {"file": "", "format": "standard"}
    else:
        raise ValueError("file is empty and no nominal profile is named to stand in for it")
    cleaned, report = clean_profile(profile)
    return st.Measurement(
        measurement_id=_measurement_id(row), kind=_KINDS[row["kind"]], y_mm=np.asarray(profile.y_mm),
        z_mm=np.asarray(profile.z_mm), side=side.value, nominal_profile=nominal, device=row.get("device") or "file import",
        stamp_ns=int(round(time_s * 1e9)), campaign=campaign_label(time_s), cleaned_y_mm=np.asarray(cleaned.y_mm),
        cleaned_z_mm=np.asarray(cleaned.z_mm), cleaning_report=report.to_dict(), meta={"source": source}, **fields)


def _irregularity(row: dict, base: Path, sections: dict[str, Section]) -> st.IrregularityRecord:
    if row["section_id"] not in sections:
        raise ValueError(f"unknown section {row['section_id']!r}; add it to {SECTIONS_FILE}")
    time_s = _time_s(row["measured_at"])
    path = base / row["file"]
    g = read_irregularity_csv(path)
    extra = _measured_gauge_and_cross_level(path, g.s_m.size)
    mid = row.get("measurement_id") or (
        f"irregularity-{Path(row['file']).stem}-"
        f"{hashlib.sha256(repr((row['section_id'], row['file'], row['measured_at'])).encode()).hexdigest()[:10]}")
    gauge, cross = extra if extra is not None else (g.lateral_left_mm - g.lateral_right_mm,
                                                     g.vertical_left_mm - g.vertical_right_mm)
    irr = Irregularity(mid, row["section_id"], float(g.s_m[0]), g.ds_m, g.lateral_left_mm, g.lateral_right_mm,
                       g.vertical_left_mm, g.vertical_right_mm, gauge, cross, time_s)
    band = [_number(row, n, required=False) or 0.0 for n in ("min_wavelength_m", "max_wavelength_m")]
    return st.IrregularityRecord(irr, *band, device=row.get("device") or "file import",
                                 stamp_ns=int(round(time_s * 1e9)), campaign=campaign_label(time_s))


def _measured_gauge_and_cross_level(path: Path, n: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The optional ``gauge_deviation_mm`` and ``cross_level_mm`` columns of an irregularity file
    (as ``campaign export`` writes them), else None (derived from the rails' alignment and level)."""
    rows = list(csv.DictReader(path.read_text(encoding="utf-8-sig").splitlines()))
    if not rows or not {"gauge_deviation_mm", "cross_level_mm"} <= set(rows[0]):
        return None
    try:
        out = tuple(np.array([float(r[c]) for r in rows]) for c in ("gauge_deviation_mm", "cross_level_mm"))
    except (TypeError, ValueError):
        raise ValueError(f"{path.name}: a gauge_deviation_mm or cross_level_mm value is not a number") from None
    if out[0].size != n:
        raise ValueError(f"{path.name}: {out[0].size} gauge/cross-level rows for {n} chainages")
    return out


def _each(path: Path, rows: list[tuple[int, dict]], build, problems: list[str]) -> list:
    out = []
    for line, row in rows:
        try:
            out.append(build(row))
        except (ValueError, RailprofError) as exc:
            problems.append(f"{path}, line {line}: {exc}")
    return out


def import_campaign(manifest: str | Path, store: st.CampaignStore, sections_path: str | Path | None = None,
                    irregularities_path: str | Path | None = None) -> ImportSummary:
    """Read a manifest, its sections and irregularities and the files they name, then store them.

    Everything is read and checked first; with any bad row nothing is written and
    :class:`ManifestError` lists every problem. ``sections_path`` default: ``sections.csv`` next to
    the manifest; ``irregularities_path``: ``irregularities.csv`` there, if it exists. Rows may also
    refer to sections already in the store.
    """
    manifest = Path(manifest)
    base = manifest.parent
    sections_path = Path(sections_path) if sections_path is not None else base / SECTIONS_FILE
    problems: list[str] = []
    rows = _rows(manifest, MANIFEST_COLUMNS, OPTIONAL_MANIFEST_COLUMNS)
    stored = {s.section_id: s for s in store.sections()}
    new_sections = [_merged(s, stored.get(s.section_id))
                    for s in _each(sections_path, _rows(sections_path, SECTION_COLUMNS), _section, problems)]
    sections = stored | {s.section_id: s for s in new_sections}
    records = _each(manifest, rows, lambda r: _measurement(r, base, sections), problems)
    irr_path = Path(irregularities_path) if irregularities_path is not None else base / IRREGULARITIES_FILE
    irregularities = []
    if irregularities_path is not None or irr_path.is_file():
        irr_rows = _rows(irr_path, IRREGULARITY_COLUMNS, OPTIONAL_IRREGULARITY_COLUMNS)
        irregularities = _each(irr_path, irr_rows, lambda r: _irregularity(r, irr_path.parent, sections), problems)
    ids = [m.measurement_id for m in records] + [g.measurement_id for g in irregularities]
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    if repeated:
        problems.append(f"{manifest}: rows give the same measurement twice ({', '.join(repeated)}); "
                        "remove the repeated rows or give them distinct measurement_id values")
    if problems:
        raise ManifestError(f"{len(problems)} problem(s), nothing imported: " + "; ".join(problems))
    for s in new_sections:
        store.put_section(s)
    outcomes = store.add_measurements(records) + [store.add_irregularity(g) for g in irregularities]
    return ImportSummary(tuple(s.section_id for s in new_sections),
                         tuple(o.measurement_id for o in outcomes if not o.duplicate),
                         tuple(o.measurement_id for o in outcomes if o.duplicate and not o.conflict),
                         tuple(o.measurement_id for o in outcomes if o.conflict))


def _file_name(measurement_id: str) -> str:
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", measurement_id).strip("._") or "m"
    return f"{safe}-{hashlib.sha256(measurement_id.encode()).hexdigest()[:6]}.csv"


def _write_csv(path: Path, header: tuple[str, ...], rows: list[list], comment: str = "") -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        if comment:
            fh.write(f"# {comment}\n")
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)


def _fmt(v) -> str:
    return "" if v is None else (repr(float(v)) if isinstance(v, float) else str(v))


def export_campaign(store: st.CampaignStore, out: str | Path) -> dict:
    """Write the store as the import layout into ``out``: ``manifest.csv`` (with ``measurement_id``
    and ``device``, so importing it into the same store stores nothing twice), ``sections.csv``,
    ``irregularities.csv`` (when there are any) and the points as received under ``profiles/`` and
    ``irregularities/`` (two-column CSV, ``y_mm,z_mm``, marked as in the profile frame so that the
    readers take them as they are). Returns the counts."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ManifestError(f"{out} is a file; give a directory to export into")
    (out / "profiles").mkdir(parents=True, exist_ok=True)
    sections = store.sections()
    srows = []
    for s in sections:
        if s.transition_in_length_m != s.transition_out_length_m:
            raise ManifestError(f"section {s.section_id!r}: transitions of {s.transition_in_length_m:g} and "
                                f"{s.transition_out_length_m:g} m; {SECTIONS_FILE} has one transition_length_m")
        srows.append([s.section_id, _fmt(float(s.radius_m)), _fmt(float(s.cant_mm)), _fmt(float(s.circular_length_m)),
                      _fmt(float(s.transition_in_length_m)), s.track_type.value, s.rail_profile,
                      _fmt(float(s.rail_inclination)), _fmt(float(s.gauge_mm)), _fmt(s.flange_back_mm),
                      _fmt(float(s.line_speed_kmh)), _fmt(s.passes_per_day()), _fmt(s.axle_load_kn() or 137.3)])
    _write_csv(out / SECTIONS_FILE, SECTION_COLUMNS, srows)
    mrows = []
    for m in store.measurements():
        name = f"profiles/{_file_name(m.measurement_id)}"
        _write_csv(out / name, ("y_mm", "z_mm"), [[repr(float(a)), repr(float(b))] for a, b in zip(m.y_mm, m.z_mm)],
                   f"{m.measurement_id}: {PROFILE_FRAME_MARK} (y to the field side, z down, mm), points as stored")
        rail = m.kind == "rail_profile"
        mrows.append(["rail" if rail else "wheel", name, m.section_id or "", m.side or "",
                      _fmt(m.chainage_m) if rail else "", _iso(m.stamp_ns * 1e-9),
                      "" if rail else m.vehicle or "", "" if rail else m.wheelset or "",
                      "" if rail else _fmt(m.diameter_mm), m.nominal_profile, m.measurement_id, m.device])
    _write_csv(out / MANIFEST_FILE, MANIFEST_COLUMNS + OPTIONAL_MANIFEST_COLUMNS, mrows)
    irows = []
    for s in sections:
        for rec in store.irregularities(s.section_id):
            g = rec.irregularity
            (out / "irregularities").mkdir(exist_ok=True)
            name = f"irregularities/{_file_name(g.measurement_id)}"
            _write_csv(out / name, ("s_m", "lateral_left_mm", "lateral_right_mm", "vertical_left_mm",
                                    "vertical_right_mm", "gauge_deviation_mm", "cross_level_mm"),
                       [[repr(float(v)) for v in r] for r in zip(g.chainage_m, g.alignment_left_mm, g.alignment_right_mm,
                                                                 g.vertical_left_mm, g.vertical_right_mm,
                                                                 g.gauge_deviation_mm, g.cross_level_mm)])
            irows.append([s.section_id, name, _iso(rec.stamp_ns * 1e-9), g.measurement_id, rec.device,
                          _fmt(float(rec.min_wavelength_m)), _fmt(float(rec.max_wavelength_m))])
    if irows:
        _write_csv(out / IRREGULARITIES_FILE, IRREGULARITY_COLUMNS + OPTIONAL_IRREGULARITY_COLUMNS, irows)
    return {"sections": len(srows), "measurements": len(mrows), "irregularities": len(irows)}


__all__ = ["IRREGULARITY_COLUMNS", "ImportSummary", "MANIFEST_COLUMNS", "ManifestError", "OPTIONAL_IRREGULARITY_COLUMNS",
           "OPTIONAL_MANIFEST_COLUMNS", "SECTION_COLUMNS",
           "export_campaign", "import_campaign"]
