"""Profile file readers: MiniProf (.whl, .ban, .mpt), SIMPACK (.prw, .prr) and two-column text.

Every reader returns :class:`Profile` objects in the profile frame of :mod:`railprof_core.frames`
(y towards the field side, z downward, mm). What each format means, as established from the files
in ``tests/data/reference`` (and CONTACT's reader for the keys):

* **MiniProf wheel (.whl)**: free-text header (``#MINIWHEELPROF``, ``MINIPROF 2020``, ...) or
  ``Key=Value`` lines, a blank line, then ``X Y`` columns. X runs from the flange back (X ≈ 0 on
  the back face) towards the field side; Y is positive towards the flange tip (the tip at
  Y ≈ +27, the tread near Y = 0 around X = 70, the back and rim faces down to Y ≈ -22).
* **MiniProf rail (.ban)** and **multi-profile (.mpt)**: ``Key=Value`` header (``ColumnDef=X,Y[,A,C]``
  names the columns, ``XYPoints`` their number, ``XOffset``/``YOffset`` are added), a blank line
  (in .mpt: ``[ProfileNInfo]`` / ``[ProfileNPoints]`` sections), then the columns. X is positive
  towards the **gauge** side: the canted UIC60 of the Manchester benchmark has its 1:40 (gauge)
  flank at +X and is the SIMPACK ``.prr`` with X = -y; the averaged high rail ``avg_HR.BAN`` is
  measured 25 mm deep on the +X (gauge) face and only 1.5 mm on the field side. Y is up in some
  files and down in others (``avg_HR.BAN`` up, ``MBench_UIC60_v3.ban`` down): detected from the
  shape (the crown lies above both ends of the head). Lines starting with ``"`` (or ``!``, ``%``,
  ``#``) are switched off, but still counted in ``XYPoints``.
* **SIMPACK (.prw wheel, .prr rail)**: ``header.begin … type = 0|1 … header.end``, then
  ``spline.begin`` keys and ``point.begin … point.end`` with ``y z [weight]``; ``!`` starts a
  comment. Applied as SIMPACK numbers them: ``shift.y/z`` added, ``bound.y`` limits (points
  outside dropped), ``bound.z`` limits (clipped), ``mirror.y/z`` sign flips, then ``units.len.f``
  (user length units per metre) converts to mm. After that the coordinates are railprof's frame:
  the S1002 ``.prw`` (``mirror.y = 1``, y_file = -S) gives y = S exactly. ``rotate ≠ 0`` is refused.
* **Two-column text / CSV** (``.csv .txt .dat .tsv`` and anything numeric): y and z separated by
  commas, semicolons (then a decimal comma is allowed), tabs or spaces; ``#`` comments; one
  optional header line, whose column names may state the unit (``y_mm``, ``y [m]``, ``z (in)``:
  then the data are scaled to mm). Defaults: lateral coordinate already towards the field for a
  rail (``y_to_field=True``), z direction detected (the EN 15302 files ``RUIC519*``/``SUIC519A``
  have z up); a ``# railprof profile frame`` comment (:data:`PROFILE_FRAME_MARK`) says the points
  are in railprof's frame, origin included, and are taken as they are.

Origins. **Rails**: the crown, the highest point of the head, taken as the vertex of the parabola
fitted (to its spline on a 0.1 mm grid) within :data:`CROWN_HALF_WIDTH_MM` of the highest measured
point: the axis of symmetry of a symmetric head, the highest point as laid for a head whose
inclination is in the data (``meta["inclination_included"]`` is True when the file says so).
**Wheels**: y = 0 at :data:`~railprof_core.frames.ROLLING_CIRCLE_FROM_FLANGE_BACK_MM` from the
flange back, z = 0 on the profile there. The flange back is the median y of a measured back face
(points within :data:`BACK_FACE_BAND_MM` of the innermost one, after a 5-point running median,
spanning more than :data:`BACK_FACE_MIN_HEIGHT_MM` of height; the profile starts there, points
beyond it are scatter on the face), else the innermost point (a flange back drawn as an arc
ending in a vertical tangent, as in the EN 15302 files). SIMPACK wheels keep the file's origin:
the format references wheel profiles to the nominal rolling circle (and the S1002 file omits the
back face).

Kind: fixed by .whl / .ban and SIMPACK's ``type``; otherwise ``kind``, otherwise the lateral
extent (:data:`WHEEL_MIN_EXTENT_MM`). Orientation of wheels: from the flange (tip towards +z,
flange towards -y). Only the single-valued part z(y) of a file is kept
(:func:`~railprof_core.profiles.cleaning.trace_single_valued`: the field face of a wheel rim and
an undercut gauge face are cut where they turn back); ``meta["from_file"]`` records the transform
``y = y_sign * u + y_offset``, ``z = z_sign * v + z_offset`` from file coordinates (u, v) in mm,
``meta["points_dropped"]`` how many of the file's ``meta["points_in_file"]`` point lines each step
left out (``switched_off`` MiniProf lines, SIMPACK points ``outside_bounds``, ``nonfinite``,
``not_single_valued``, the wheel's ``flange_back_face``); a MiniProf data line may end in a comment
(``-52.77 -27.86 1.57 -0.04 " zig-zag pattern``), kept in ``meta["comments"]`` as (line, text).
:func:`~railprof_core.profiles.cleaning.clean_profile` reports both. Readers do not remove spikes: use
:func:`~railprof_core.profiles.cleaning.clean_profile`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import make_interp_spline
from scipy.ndimage import median_filter

from ..errors import ParameterError, ProfileError, ProfileFormatError
from ..frames import ROLLING_CIRCLE_FROM_FLANGE_BACK_MM, Side
from .cleaning import FLANGE_MIN_HEIGHT_MM, check_kind_shape, check_lateral_extent, trace_single_valued
from .profile import MIN_POINTS, Profile, ProfileKind

FORMATS = ("miniprof-wheel", "miniprof-rail", "miniprof-multi", "simpack", "columns")
"""Names returned by :func:`detect_format`."""
CROWN_HALF_WIDTH_MM = 2.0
"""Half-width (mm) of the neighbourhood of a rail head's highest point in which the crown
parabola is fitted (it averages out measurement scatter on a flat crown)."""
WHEEL_MIN_EXTENT_MM = 100.0
RAIL_MAX_EXTENT_MM = 90.0
"""Without a format or ``kind`` saying otherwise, a profile wider than WHEEL_MIN_EXTENT_MM is a
wheel (flange back to rim face: 120–140 mm) and one narrower than RAIL_MAX_EXTENT_MM a rail head."""
BACK_FACE_BAND_MM = 0.3
BACK_FACE_MIN_HEIGHT_MM = 5.0
"""A measured flange back face: points within BACK_FACE_BAND_MM (mm) of the innermost one that
span more than BACK_FACE_MIN_HEIGHT_MM (mm) in z."""
PROFILE_FRAME_MARK = "railprof profile frame"
"""A two-column file with a ``#`` comment containing this text (as ``railprof campaign export``
writes) holds points in the profile frame already: read as they are, origin included."""
_MINIPROF_COMMENT = "!\"%#"
_EXTENSIONS = {
    ".whl": "miniprof-wheel",
    ".ban": "miniprof-rail",
    ".mpt": "miniprof-multi",
    ".prw": "simpack",
    ".prr": "simpack",
    ".csv": "columns",
    ".txt": "columns",
    ".dat": "columns",
    ".tsv": "columns",
}
_UNITS_MM = {"mm": 1.0, "m": 1000.0, "cm": 10.0, "um": 1e-3, "µm": 1e-3, "in": 25.4}


@dataclass
class _Raw:
    """Points of one profile in file coordinates (u lateral, v vertical, mm) and what is known."""

    u: np.ndarray
    v: np.ndarray
    name: str
    kind: ProfileKind | None = None
    y_sign: float | None = None  # fixed by the format (None: default / detect)
    z_sign: float | None = None
    keep_origin: bool = False
    side: Side | None = None
    dropped: dict = field(default_factory=dict)  # point lines the parser left out, per reason
    meta: dict = field(default_factory=dict)


# --------------------------------------------------------------------------------------------------
# Format detection and entry points
# --------------------------------------------------------------------------------------------------


def _read_text(path: Path) -> str:
    try:
        data = path.read_bytes()
    except FileNotFoundError:
        raise ProfileFormatError(f"profile file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise ProfileFormatError(f"{str(path)!r} is a directory, not a profile file") from None
    if b"\0" in data[:4096]:
        raise ProfileFormatError(f"{path}: binary file; not a profile format railprof reads ({', '.join(FORMATS)})")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = data.decode("cp1252", errors="replace")  # MiniProf writes Windows text ("Chars=Win")
    if not text.strip():
        raise ProfileFormatError(f"{path}: the file is empty")
    return text


def _sniff(text: str) -> str | None:
    """Format from content markers, or None when the content says nothing definite."""
    head = text[:20000]
    if re.search(r"^\s*point\.begin", head, re.M) or re.search(r"^\s*header\.begin", head, re.M):
        return "simpack"
    if re.search(r"^\[(?:FileInfo|Profile\d+(?:Info|Points))\]", head, re.M):
        return "miniprof-multi"
    if re.search(r"MINIWHEELPROF|^MINIPROF", head, re.M | re.I):
        return "miniprof-wheel"
    if re.search(r'^"?ColumnDef=', head, re.M) or len(re.findall(r"^\w+=", head[:3000], re.M)) >= 3:
        return "miniprof-rail"
    return None


def detect_format(path: str | Path) -> str:
    """The format of a profile file, one of :data:`FORMATS`.

    Content markers decide (SIMPACK ``point.begin``, MiniProf ``[ProfileNPoints]``, ``MINIPROF``,
    ``Key=Value`` headers; ``.whl`` and ``.ban`` share one layout, so there the extension says
    wheel or rail); a ``.whl`` without a header is plain columns of a wheel; otherwise numeric
    two-column text.
    """
    path = Path(path)
    return _detect(path, _read_text(path))


def _detect(path: Path, text: str) -> str:
    sniffed = _sniff(text)
    by_ext = _EXTENSIONS.get(path.suffix.lower())
    single = ("miniprof-wheel", "miniprof-rail")
    if sniffed in single and by_ext in single:
        return by_ext
    if sniffed is not None:
        return sniffed
    if by_ext == "miniprof-wheel":
        return by_ext
    if by_ext not in (None, "columns"):
        raise ProfileFormatError(
            f"{path}: extension {path.suffix!r} means {by_ext}, but the file has none of its markers "
            "(SIMPACK point.begin / MiniProf Key=Value header); the file is cut short or not that format"
        )
    number = r"(?:[-+]?\d*[.,]?\d+(?:[eE][-+]?\d+)?|[-+]?(?:nan|inf))"  # NaN is a number here: cleaning reports it
    if re.search(rf"^\s*{number}\s*[,;\t ]\s*{number}", text, re.M | re.I):
        return "columns"
    raise ProfileFormatError(
        f"{path}: unknown profile format; railprof reads MiniProf .whl/.ban/.mpt, SIMPACK .prw/.prr "
        "and two-column text (y z in mm)"
    )


def _enum(cls, value, what: str):
    if value is None:
        return None
    try:
        return cls(value)
    except ValueError:
        choices = ", ".join(repr(m.value) for m in cls)
        raise ParameterError(f"{what} {value!r} is not one of {choices}") from None


def read_profiles(
    path: str | Path,
    kind: ProfileKind | str | None = None,
    side: Side | str | None = None,
    *,
    z_up: bool | None = None,
    y_to_field: bool | None = None,
) -> list[Profile]:
    """All profiles in a file (an ``.mpt`` holds several; other formats one), in railprof's frame.

    ``kind``: wheel or rail, when neither the format nor the header says (else checked against it;
    two-column and .mpt files fall back to the lateral extent, see :data:`WHEEL_MIN_EXTENT_MM`).
    ``side``: left or right, stored in ``Profile.side``. ``z_up``: the file's vertical axis points
    up (away from the rail foot, away from a wheel's flange tip); ``y_to_field``: its lateral axis
    points to the field side. They override the format's convention or the detection for rails;
    for wheels, whose orientation the flange fixes, they must agree with it. SIMPACK headers
    define the orientation, so the two are refused there.
    """
    path = Path(path)
    text = _read_text(path)
    fmt = _detect(path, text)
    if fmt == "simpack" and (z_up is not None or y_to_field is not None):
        raise ParameterError(
            f"{path}: a SIMPACK file's orientation is given by its mirror.y/mirror.z keys; drop z_up/y_to_field"
        )
    raws = _PARSERS[fmt](text, path)
    want = _enum(ProfileKind, kind, "profile kind")
    want_side = _enum(Side, side, "side")
    profiles = []
    for raw in raws:
        raw.meta["format"] = fmt
        profiles.append(_to_profile(raw, path, want, want_side, z_up, y_to_field))
    return profiles


def read_profile(
    path: str | Path,
    kind: ProfileKind | str | None = None,
    side: Side | str | None = None,
    *,
    z_up: bool | None = None,
    y_to_field: bool | None = None,
) -> Profile:
    """The one profile in a file (see :func:`read_profiles` for the parameters)."""
    profiles = read_profiles(path, kind, side, z_up=z_up, y_to_field=y_to_field)
    if len(profiles) != 1:
        names = ", ".join(p.name for p in profiles)
        raise ProfileFormatError(f"{path} holds {len(profiles)} profiles ({names}); use read_profiles")
    return profiles[0]


# --------------------------------------------------------------------------------------------------
# Number parsing shared by the formats
# --------------------------------------------------------------------------------------------------


def _numbers(fields: list[str], path: Path, lineno: int, line: str) -> list[float]:
    try:
        return [float(f) for f in fields]
    except ValueError:
        bad = next(f for f in fields if not _is_float(f))
        raise ProfileFormatError(f"{path}, line {lineno}: {bad!r} is not a number (line: {line.strip()!r})") from None


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _columns(rows: list[tuple[int, str, list[float]]], ncol: int, what: str, path: Path) -> np.ndarray:
    """Stack parsed rows of exactly ``ncol`` values (error names the first line that differs)."""
    if not rows:
        raise ProfileFormatError(f"{path}: no data points found ({what})")
    for lineno, line, values in rows:
        if len(values) != ncol:
            cut = " (the file may be cut short)" if lineno == rows[-1][0] else ""
            raise ProfileFormatError(
                f"{path}, line {lineno}: {len(values)} values where {ncol} are expected ({what}){cut}: {line.strip()!r}"
            )
    return np.array([r[2] for r in rows], dtype=float)


# --------------------------------------------------------------------------------------------------
# MiniProf
# --------------------------------------------------------------------------------------------------


def _miniprof_block(lines: list[tuple[int, str]], path: Path, label: str, header: dict) -> _Raw:
    """Points of one MiniProf profile from its data lines and parsed header keys."""
    coldef = header.get("ColumnDef")
    names = [c.strip().upper() for c in coldef.split(",")] if coldef else ["X", "Y"]
    if "X" not in names or "Y" not in names:
        raise ProfileFormatError(f"{path}: ColumnDef={coldef!r} ({label}) has no X and Y columns")
    rows, switched_off, comments = [], 0, []
    for lineno, line in lines:
        s = line.strip()
        if not s:
            continue
        if s[0] in _MINIPROF_COMMENT:
            switched_off += 1
            continue
        cut = re.search(f"[{re.escape(_MINIPROF_COMMENT)}]", s)
        if cut:  # a trailing comment on a data line: kept in the report, not a value
            comments.append((lineno, s[cut.start():].lstrip(_MINIPROF_COMMENT).strip()))
            s = s[:cut.start()].strip()
        rows.append((lineno, line, _numbers(s.split(), path, lineno, line)))
    data = _columns(rows, len(names), f"ColumnDef {','.join(names)}", path)
    declared = header.get("XYPoints")
    if declared:
        try:
            n_declared = int(float(declared))
        except ValueError:
            raise ProfileFormatError(f"{path}: XYPoints={declared!r} ({label}) is not a number") from None
        if len(rows) + switched_off < n_declared:
            raise ProfileFormatError(
                f"{path}: {label} declares XYPoints={n_declared} but holds {len(rows) + switched_off} "
                "point lines; the file is cut short"
            )
    offsets = []
    for key in ("XOffset", "YOffset"):
        value = header.get(key) or header.get(key[0] + "offset") or "0"
        try:
            offsets.append(float(value))
        except ValueError:
            raise ProfileFormatError(f"{path}: {key}={value!r} ({label}) is not a number") from None
    u = data[:, names.index("X")] + offsets[0]
    v = data[:, names.index("Y")] + offsets[1]
    side = None
    for key in ("Side", "Rail"):
        word = header.get(key, "").strip().lower()
        if word in ("l", "left", "r", "right"):
            side = Side.LEFT if word.startswith("l") else Side.RIGHT
    kept = {k: v for k, v in header.items() if not k.startswith("MPD")}
    return _Raw(u, v, label, side=side, dropped={"switched_off": switched_off},
                meta={"header": kept, "columns": names, "comments": comments})


def _key_values(lines: list[tuple[int, str]]) -> tuple[dict, list[str]]:
    """``Key=Value`` pairs (comment lines skipped) and the remaining free-text lines."""
    header, text = {}, []
    for _, line in lines:
        s = line.strip()
        if not s or s[0] in _MINIPROF_COMMENT:
            continue
        key, eq, value = s.partition("=")
        if eq and re.fullmatch(r"[\w.\- ]+", key):
            header[key.strip()] = value.strip()
        else:
            text.append(s)
    return header, text


def _parse_miniprof(text: str, path: Path, kind: ProfileKind) -> list[_Raw]:
    """A single-profile MiniProf file (.whl, .ban): header, blank line, columns.

    Without a blank line the data start at the first numeric line.
    """
    lines = list(enumerate(text.splitlines(), 1))
    first_text = next(k for k, (_, line) in enumerate(lines) if line.strip())
    split = next((k for k, (_, line) in enumerate(lines) if k > first_text and not line.strip()), None)
    if split is None:
        first = next(
            (k for k, (_, line) in enumerate(lines) if line.strip() and all(map(_is_float, line.split()))), None
        )
        if first is None:
            raise ProfileFormatError(f"{path}: a MiniProf header but no data lines; the file is cut short")
        split = first
    header, free_text = _key_values(lines[:split])
    raw = _miniprof_block(lines[split:], path, path.stem, header)
    raw.kind = kind
    raw.meta["header_text"] = free_text
    if kind is ProfileKind.RAIL:
        raw.y_sign = -1.0  # X positive towards the gauge side
    return [raw]


def _parse_mpt(text: str, path: Path) -> list[_Raw]:
    """MiniProf multi-profile file: ``[ProfileNInfo]`` keys and ``[ProfileNPoints]`` columns."""
    sections: dict[str, list[tuple[int, str]]] = {}
    current = None
    for lineno, line in enumerate(text.splitlines(), 1):
        m = re.fullmatch(r"\s*\[([^\]]+)\]\s*", line)
        if m:
            current = m.group(1).strip()
            sections[current] = []
        elif current is not None:
            sections[current].append((lineno, line))
    points = sorted(
        (int(m.group(1)), name) for name in sections if (m := re.fullmatch(r"Profile(\d+)Points", name))
    )
    if not points:
        raise ProfileFormatError(f"{path}: no [ProfileNPoints] section")
    raws = []
    for number, name in points:
        header, _ = _key_values(sections.get(f"Profile{number}Info", []))
        raw = _miniprof_block(sections[name], path, f"{path.stem}/Profile{number}", header)
        raw.y_sign = -1.0
        raws.append(raw)
    file_info, _ = _key_values(sections.get("FileInfo", []))
    for raw in raws:
        raw.meta["file_info"] = file_info
    return raws


# --------------------------------------------------------------------------------------------------
# SIMPACK
# --------------------------------------------------------------------------------------------------


def _parse_simpack(text: str, path: Path) -> list[_Raw]:
    keys: dict[str, str] = {}
    rows: list[tuple[int, str, list[float]]] = []
    block = None
    ended = False
    for lineno, line in enumerate(text.splitlines(), 1):
        s = line.split("!", 1)[0].strip()
        if not s:
            continue
        if s in ("header.begin", "spline.begin", "point.begin"):
            block = s.split(".")[0]
            continue
        if s == "point.end":
            block, ended = "spline", True
            continue
        if s in ("header.end", "spline.end"):
            block = None
            continue
        if block == "point":
            rows.append((lineno, line, _numbers(s.split(), path, lineno, line)))
        elif "=" in s:
            key, _, value = s.partition("=")
            keys[f"{block}.{key.strip()}" if block == "header" else key.strip()] = value.strip().strip("'\"")
    if not ended:
        raise ProfileFormatError(f"{path}: no point.end after the profile points; the file is cut short")
    for lineno, line, values in rows:
        if len(values) not in (2, 3):
            raise ProfileFormatError(
                f"{path}, line {lineno}: {len(values)} values where 'y z [weight]' is expected: {line.strip()!r}"
            )
    if not rows:
        raise ProfileFormatError(f"{path}: no points between point.begin and point.end")
    data = np.array([r[2][:2] for r in rows])

    def number(key: str, default: float) -> float:
        try:
            return float(keys.get(key, default))
        except ValueError:
            raise ProfileFormatError(f"{path}: {key} = {keys[key]!r} is not a number") from None

    kind_code = keys.get("header.type")
    suffix_kind = {".prw": ProfileKind.WHEEL, ".prr": ProfileKind.RAIL}.get(path.suffix.lower())
    if kind_code in ("0", "1"):
        kind = ProfileKind.WHEEL if kind_code == "1" else ProfileKind.RAIL
    elif suffix_kind is not None:
        kind = suffix_kind
    else:
        raise ProfileFormatError(f"{path}: header type must be 0 (rail) or 1 (wheel), got {kind_code!r}")
    if abs(number("rotate", 0.0)) > 0.0:
        raise ProfileFormatError(f"{path}: rotate = {keys['rotate']} is not supported; rotate the points before export")
    y = data[:, 0] + number("shift.y", 0.0)
    z = data[:, 1] + number("shift.z", 0.0)
    outside = 0
    for axis, vals in (("y", y), ("z", z)):
        lo, hi = number(f"bound.{axis}.min", 1.0), number(f"bound.{axis}.max", 0.0)
        if lo < hi:
            if axis == "y":
                outside = int(np.count_nonzero((y < lo) | (y > hi)))
                inside = (y >= lo) & (y <= hi)
                y, z = y[inside], z[inside]
            else:
                z = np.clip(z, lo, hi)
    y_sign = -1.0 if number("mirror.y", 0.0) == 1.0 else 1.0
    z_sign = -1.0 if number("mirror.z", 0.0) == 1.0 else 1.0
    per_m = number("units.len.f", 1000.0)
    if not per_m > 0.0:
        raise ProfileFormatError(f"{path}: units.len.f = {keys.get('units.len.f')!r} must be positive")
    scale = 1000.0 / per_m
    comment = keys.get("comment", "")
    inclined = bool(re.search(r"\bcant(ed)?\b|inclin", comment, re.I)) or None
    meta = {"header": keys, "units_to_mm": scale, "inclination_included": inclined}
    return [
        _Raw(y * scale, z * scale, path.stem, kind=kind, y_sign=y_sign, z_sign=z_sign,
             keep_origin=kind is ProfileKind.WHEEL, dropped={"outside_bounds": outside}, meta=meta)
    ]


# --------------------------------------------------------------------------------------------------
# Two-column text
# --------------------------------------------------------------------------------------------------


def _unit_of(name: str) -> float | None:
    m = re.search(r"(?:[\[(]\s*|_|\s)(mm|cm|m|um|µm|in)\s*[\])]?\s*$", name.strip(), re.I)
    return _UNITS_MM[m.group(1).lower()] if m else None


def _parse_columns(text: str, path: Path) -> list[_Raw]:
    rows: list[tuple[int, str, list[float]]] = []
    header = None
    for lineno, line in enumerate(text.splitlines(), 1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        if ";" in s:
            fields = [f.strip().replace(",", ".") for f in s.split(";")]
        else:
            fields = [f for f in re.split(r"[,\s]+", s) if f]
        if not all(map(_is_float, fields)):
            if header is None and not rows:
                header = (lineno, [f.strip() for f in re.split(r"[,;\t]" if re.search(r"[,;\t]", s) else r"\s+", s)])
                continue
            _numbers(fields, path, lineno, line)
        rows.append((lineno, line, [float(f) for f in fields]))
    data = _columns(rows, 2, "two columns: y z", path)
    scale = [1.0, 1.0]
    meta: dict = {}
    if header is not None:
        lineno, names = header
        if len(names) != 2:
            raise ProfileFormatError(f"{path}, line {lineno}: header {names} should name two columns (y, z)")
        units = [_unit_of(n) for n in names]
        scale = [u if u is not None else 1.0 for u in units]
        meta = {"columns": names, "units_to_mm": scale}
    raw = _Raw(data[:, 0] * scale[0], data[:, 1] * scale[1], path.stem, meta=meta)
    if re.search(rf"^\s*#.*{PROFILE_FRAME_MARK}", text, re.M | re.I):
        raw.y_sign, raw.z_sign, raw.keep_origin = 1.0, 1.0, True
    return [raw]


_PARSERS = {
    "miniprof-wheel": lambda text, path: _parse_miniprof(text, path, ProfileKind.WHEEL),
    "miniprof-rail": lambda text, path: _parse_miniprof(text, path, ProfileKind.RAIL),
    "miniprof-multi": _parse_mpt,
    "simpack": _parse_simpack,
    "columns": _parse_columns,
}


# --------------------------------------------------------------------------------------------------
# From file coordinates to the profile frame
# --------------------------------------------------------------------------------------------------


def _wheel_orientation(u: np.ndarray, v: np.ndarray, label: str) -> tuple[float, float, int]:
    """(y_sign, z_sign, index of the flange tip) of a wheel profile in file coordinates.

    The tread level is the median height of the middle 40 % of the lateral extent; the flange tip
    is the point, outside that band and more than 3 mm inside the lateral ends (where the back
    and rim faces are), farthest from the tread level. The tip must be at least
    :data:`FLANGE_MIN_HEIGHT_MM` beyond the tread; it fixes both axes: z positive towards the tip,
    y positive away from the flange.
    """
    lo, hi = float(u.min()), float(u.max())
    width = hi - lo
    middle = (u > lo + 0.3 * width) & (u < hi - 0.3 * width)
    if not middle.any():
        raise ProfileFormatError(f"{label}: no points on the middle of the wheel (tread); cannot orient it")
    tread = float(np.median(v[middle]))
    candidates = np.flatnonzero(~middle & (u > lo + 3.0) & (u < hi - 3.0))
    if candidates.size == 0:
        raise ProfileFormatError(f"{label}: no flange found; railprof reads flanged wheel profiles")
    i_tip = int(candidates[np.argmax(np.abs(v[candidates] - tread))])
    height = float(v[i_tip] - tread)
    if abs(height) < FLANGE_MIN_HEIGHT_MM:
        raise ProfileFormatError(
            f"{label}: the highest flange-like point is {abs(height):.1f} mm from the tread "
            f"(< {FLANGE_MIN_HEIGHT_MM:g} mm); no flange found, so the wheel cannot be oriented. "
            "Is this a rail? pass kind='rail'"
        )
    y_sign = 1.0 if u[i_tip] < 0.5 * (lo + hi) else -1.0
    return y_sign, float(np.sign(height)), i_tip


def _flange_back(y: np.ndarray, z: np.ndarray, i_tip: int) -> float:
    """Lateral position (mm, oriented file frame) of a wheel's flange back: the median y of a
    measured back face (points within BACK_FACE_BAND_MM of the innermost one spanning more than
    BACK_FACE_MIN_HEIGHT_MM in z), else the innermost point (an arc ending in a vertical tangent)."""
    inner = np.flatnonzero(y < y[i_tip])
    y_min = float(np.min(median_filter(y, size=5, mode="nearest")[inner]))
    face = inner[y[inner] <= y_min + BACK_FACE_BAND_MM]
    if face.size and np.ptp(z[face]) > BACK_FACE_MIN_HEIGHT_MM:
        return float(np.median(y[face]))
    return float(y[inner].min())


def _rail_z_sign(v: np.ndarray) -> float:
    """+1 if a rail file's vertical axis points down, -1 if up: the crown lies above both ends of
    the head, so the mean of the end values lies below (up axis) or above (down axis) the median."""
    return 1.0 if 0.5 * (v[0] + v[-1]) > float(np.median(v)) else -1.0


def _crown(y: np.ndarray, z: np.ndarray, i_top: int) -> tuple[float, float]:
    """Crown (y, z) of a traced rail head: vertex of the least-squares parabola through the head
    (its cubic spline every 0.1 mm) within CROWN_HALF_WIDTH_MM of its highest point ``i_top``."""
    grid = np.arange(y[i_top] - CROWN_HALF_WIDTH_MM, y[i_top] + CROWN_HALF_WIDTH_MM + 1e-9, 0.1)
    grid = grid[(grid >= y[0]) & (grid <= y[-1])]
    if grid.size >= 5:
        ym = grid.mean()
        c2, c1, c0 = np.polyfit(grid - ym, make_interp_spline(y, z, k=3)(grid), 2)
        if c2 > 0.0 and abs(c1 / (2.0 * c2)) <= CROWN_HALF_WIDTH_MM:
            return float(ym - c1 / (2.0 * c2)), float(c0 - c1 * c1 / (4.0 * c2))
    return float(y[i_top]), float(z[i_top])


def crown_of(y_mm: np.ndarray, z_mm: np.ndarray) -> tuple[float, float]:
    """Crown (y, z; mm) of rail-head points in the profile frame's orientation (y to the field,
    z down; any origin, any order, NaN ignored): the readers' origin of a rail (:func:`_crown` at
    the highest point of a 5-point running median)."""
    y, z = np.asarray(y_mm, dtype=float), np.asarray(z_mm, dtype=float)
    ok = np.isfinite(y) & np.isfinite(z)
    order = np.argsort(y[ok], kind="stable")
    y, z = y[ok][order], z[ok][order]
    keep = np.concatenate(([True], np.diff(y) > 0.0))
    y, z = y[keep], z[keep]
    if y.size < MIN_POINTS:
        raise ProfileError(f"{y.size} finite points; at least {MIN_POINTS} are needed to find the crown")
    return _crown(y, z, int(np.argmin(median_filter(z, size=5, mode="nearest"))))


def _to_profile(
    raw: _Raw,
    path: Path,
    want: ProfileKind | None,
    side: Side | None,
    z_up: bool | None,
    y_to_field: bool | None,
) -> Profile:
    label = f"{path} ({raw.name})" if raw.name != path.stem else str(path)
    finite = np.isfinite(raw.u) & np.isfinite(raw.v)
    u, v = raw.u[finite], raw.v[finite]
    if u.size < MIN_POINTS:
        dropped = f" ({raw.u.size - u.size} of {raw.u.size} are not finite numbers: NaN or inf)" if u.size < raw.u.size else ""
        raise ProfileFormatError(f"{label}: {u.size} finite points{dropped}; at least {MIN_POINTS} are needed")
    try:
        check_lateral_extent(u, label)
    except ProfileError as err:
        raise ProfileFormatError(str(err)) from None
    kind = raw.kind
    if kind is None:
        width = float(np.ptp(u))
        if want is not None:
            kind = want
        elif width > WHEEL_MIN_EXTENT_MM:
            kind = ProfileKind.WHEEL
        elif width < RAIL_MAX_EXTENT_MM:
            kind = ProfileKind.RAIL
        else:
            raise ProfileFormatError(
                f"{label}: {width:.1f} mm wide, neither clearly a wheel nor a rail head; pass kind"
            )
    elif want is not None and want is not kind:
        raise ProfileFormatError(f"{label}: the file holds a {kind.value} profile, not a {want.value} profile")

    asked_y = None if y_to_field is None else (1.0 if y_to_field else -1.0)
    asked_z = None if z_up is None else (-1.0 if z_up else 1.0)
    if kind is ProfileKind.WHEEL:
        y_sign, z_sign, start = _wheel_orientation(u, v, label)
        if raw.z_sign is not None and (raw.y_sign, raw.z_sign) != (y_sign, z_sign):
            raise ProfileFormatError(
                f"{label}: with the header's mirroring the flange is not on the gauge side with its tip "
                "downward; the mirror keys do not fit the data"
            )
        if (asked_y is not None and asked_y != y_sign) or (asked_z is not None and asked_z != z_sign):
            raise ProfileFormatError(
                f"{label}: z_up={z_up}, y_to_field={y_to_field} contradict the flange in the data "
                f"(it gives z_up={z_sign < 0}, y_to_field={y_sign > 0}); the flange fixes a wheel's orientation"
            )
    elif raw.z_sign is not None:
        y_sign, z_sign = raw.y_sign, raw.z_sign
        if z_sign != _rail_z_sign(v):
            raise ProfileFormatError(
                f"{label}: with the header's mirroring the rail head is upside down (z must point down)"
            )
    else:
        y_sign = asked_y if asked_y is not None else (raw.y_sign if raw.y_sign is not None else 1.0)
        z_sign = asked_z if asked_z is not None else _rail_z_sign(v)
    y, z = y_sign * u, z_sign * v
    if kind is ProfileKind.RAIL:
        start = int(np.argmin(median_filter(z, size=5, mode="nearest")))
    try:
        idx = trace_single_valued(y, z, start)
    except ProfileError as err:
        raise ProfileFormatError(f"{label}: {err}") from None
    if idx.size < 0.5 * y.size:
        raise ProfileFormatError(
            f"{label}: only {idx.size} of {y.size} points form a single-valued profile from the "
            f"{'flange tip' if kind is ProfileKind.WHEEL else 'crown'}; the points are not one cross-section "
            "in measurement order (for unordered points use profiles.clean_profile, which sorts)"
        )
    traced = idx.size
    if raw.keep_origin:
        y_off = z_off = 0.0
    elif kind is ProfileKind.WHEEL:
        back = _flange_back(y, z, start)
        idx = idx[y[idx] >= back]
        y_off = -ROLLING_CIRCLE_FROM_FLANGE_BACK_MM - back
        z_off = -float(np.interp(0.0, y[idx] + y_off, z[idx]))
    else:
        yc, zc = _crown(y[idx], z[idx], int(np.flatnonzero(idx == start)[0]))
        y_off, z_off = -yc, -zc
    meta = dict(raw.meta)
    dropped = {**raw.dropped, "nonfinite": int(np.count_nonzero(~finite)), "not_single_valued": int(y.size - traced)}
    if kind is ProfileKind.WHEEL:
        dropped["flange_back_face"] = int(traced - idx.size)
    meta.update(
        points_in_file=int(raw.u.size) + sum(raw.dropped.values()),
        points_dropped=dropped,
        from_file={"y_sign": y_sign, "z_sign": z_sign, "y_offset_mm": y_off, "z_offset_mm": z_off},
    )
    try:
        check_kind_shape(y[idx] + y_off, z[idx] + z_off, kind, label)
    except ProfileError as err:
        raise ProfileFormatError(str(err)) from None
    return Profile(
        y[idx] + y_off, z[idx] + z_off, kind, name=raw.name,
        side=side if side is not None else raw.side, source=str(path), meta=meta,
    )
