"""Campaign store: SQLite (WAL) holding sections, measurements, irregularities and results.

The store belongs to the nodes (railprof_core never touches it) and does not import rclpy, so it
can be used and tested without a ROS runtime. Contract the nodes rely on:

* **commit before ack** — every ``add_*`` call returns only after its transaction has been
  committed (``synchronous=FULL`` by default: durable across a process kill and a power loss);
  a node publishes or acknowledges a measurement only after that return.
* **idempotent** — measurements and irregularities are keyed by their ``measurement_id``; adding
  the same id again stores nothing and reports ``duplicate=True`` (``conflict=True`` when the
  content differs: the first, acknowledged version is kept).
* **resumable** — everything needed after a restart (the ids seen, the latest results per
  section) is read back from the file.
* **never foreign** — a store carries ``PRAGMA application_id`` :data:`APPLICATION_ID`; any other
  existing file (another application's database, an empty file, not SQLite) is refused untouched.
* **versioned** — ``PRAGMA user_version`` is the schema version; :data:`MIGRATIONS` bring an older
  file up to date in one transaction; a file from a newer railprof is refused.

Profiles are stored as little-endian float64 blobs, raw (as received, NaN included) and cleaned.
Sections and track irregularities are the core records of :mod:`railprof_core.campaign.model`
(an irregularity with the store's metadata around it); measurements have a store record of their
own (see :class:`Measurement`).
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import sqlite3
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from railprof_core.campaign.model import Irregularity, Section, TrackType, Traffic
from railprof_core.errors import RailprofError

#: Largest number of points accepted for one profile or irregularity array.
MAX_POINTS = 200_000
KINDS = ("rail_profile", "wheel_profile")
SIDES = ("left", "right")
ROLES = ("tangent", "high", "low")
RESULT_KINDS = ("contact_diagnostics", "wear_prediction", "grinding_recommendation",
                "maintenance_advice")


class StoreError(RailprofError):
    """The campaign store cannot do what was asked (bad record, unknown section, newer schema)."""


def default_path() -> Path:
    """``$RAILPROF_STORE``, else ``$XDG_DATA_HOME/railprof/campaign.sqlite3``
    (``~/.local/share/railprof/campaign.sqlite3``)."""
    if os.environ.get("RAILPROF_STORE"):
        return Path(os.environ["RAILPROF_STORE"]).expanduser()
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "railprof" / "campaign.sqlite3"


#: ``PRAGMA application_id`` of a campaign store ("RPRF"): railprof writes only into files carrying it,
#: into new files, and into stores from before it (migration 4 stamps them).
APPLICATION_ID = 0x52505246


# --------------------------------------------------------------------------------------------
# Schema and migrations. Append only: never edit a released migration, add the next one.

MIGRATIONS: list[tuple[int, str, str]] = [
    (1, "base schema: sections, measurements, irregularities, results", """
    CREATE TABLE sections (
        section_id              TEXT PRIMARY KEY,
        line                    TEXT NOT NULL DEFAULT '',
        start_chainage_m        REAL,
        end_chainage_m          REAL,
        radius_m                REAL NOT NULL DEFAULT 0,
        cant_mm                 REAL NOT NULL DEFAULT 0,
        transition_in_length_m  REAL NOT NULL DEFAULT 0,
        circular_length_m       REAL NOT NULL DEFAULT 0,
        transition_out_length_m REAL NOT NULL DEFAULT 0,
        gauge_mm                REAL NOT NULL DEFAULT 1435,
        rail_inclination        REAL NOT NULL DEFAULT 0,
        rail_profile            TEXT NOT NULL DEFAULT '',
        rail_grade              TEXT NOT NULL DEFAULT '',
        track_type              TEXT NOT NULL DEFAULT '',
        line_speed_kmh          REAL NOT NULL DEFAULT 0,
        traffic_json            TEXT NOT NULL DEFAULT '[]',
        updated_at              REAL NOT NULL
    );
    CREATE TABLE measurements (
        measurement_id   TEXT PRIMARY KEY,
        kind             TEXT NOT NULL CHECK (kind IN ('rail_profile', 'wheel_profile')),
        section_id       TEXT REFERENCES sections(section_id),
        chainage_m       REAL,
        side             TEXT CHECK (side IN ('left', 'right')),
        role             TEXT CHECK (role IS NULL OR role IN ('tangent', 'high', 'low')),
        vehicle          TEXT,
        wheelset         TEXT,
        diameter_mm      REAL,
        inclination      REAL NOT NULL DEFAULT 0,
        nominal_profile  TEXT NOT NULL DEFAULT '',
        device           TEXT NOT NULL DEFAULT '',
        stamp_ns         INTEGER NOT NULL DEFAULT 0,
        received_at      REAL NOT NULL,
        n_raw            INTEGER NOT NULL,
        raw_y_mm         BLOB NOT NULL,
        raw_z_mm         BLOB NOT NULL,
        n_cleaned        INTEGER,
        cleaned_y_mm     BLOB,
        cleaned_z_mm     BLOB,
        cleaning_report  TEXT,
        content_hash     TEXT NOT NULL,
        meta_json        TEXT NOT NULL DEFAULT '{}'
    );
    CREATE TABLE irregularities (
        measurement_id      TEXT PRIMARY KEY,
        section_id          TEXT NOT NULL REFERENCES sections(section_id),
        start_chainage_m    REAL NOT NULL,
        spacing_m           REAL NOT NULL CHECK (spacing_m > 0),
        n                   INTEGER NOT NULL,
        alignment_left_mm   BLOB NOT NULL,
        alignment_right_mm  BLOB NOT NULL,
        vertical_left_mm    BLOB NOT NULL,
        vertical_right_mm   BLOB NOT NULL,
        gauge_deviation_mm  BLOB NOT NULL,
        cross_level_mm      BLOB NOT NULL,
        min_wavelength_m    REAL NOT NULL DEFAULT 0,
        max_wavelength_m    REAL NOT NULL DEFAULT 0,
        device              TEXT NOT NULL DEFAULT '',
        stamp_ns            INTEGER NOT NULL DEFAULT 0,
        received_at         REAL NOT NULL,
        content_hash        TEXT NOT NULL
    );
    CREATE TABLE results (
        result_id         TEXT PRIMARY KEY,
        kind              TEXT NOT NULL,
        section_id        TEXT REFERENCES sections(section_id),
        created_at        REAL NOT NULL,
        inputs_hash       TEXT NOT NULL DEFAULT '',
        software_version  TEXT NOT NULL DEFAULT '',
        payload_type      TEXT NOT NULL DEFAULT '',
        payload           BLOB,
        summary_json      TEXT NOT NULL DEFAULT '{}'
    );
    """),
    (2, "campaigns and lookup indexes", """
    ALTER TABLE measurements ADD COLUMN campaign TEXT NOT NULL DEFAULT '';
    ALTER TABLE irregularities ADD COLUMN campaign TEXT NOT NULL DEFAULT '';
    CREATE INDEX measurements_by_section ON measurements(section_id, kind, campaign, chainage_m);
    CREATE INDEX measurements_by_vehicle ON measurements(kind, vehicle, wheelset);
    CREATE INDEX irregularities_by_section ON irregularities(section_id, campaign);
    CREATE INDEX results_latest ON results(kind, section_id, created_at);
    CREATE TABLE schema_log (
        version     INTEGER PRIMARY KEY,
        description TEXT NOT NULL,
        applied_at  REAL NOT NULL
    );
    """),
    (3, "sections: flange-back spacing of the wheelsets (campaign import)", """
    ALTER TABLE sections ADD COLUMN flange_back_mm REAL;
    """),
    (4, "railprof's application id in the file header", f"""
    PRAGMA application_id = {APPLICATION_ID};
    """),
]
SCHEMA_VERSION = MIGRATIONS[-1][0]


def schema_version(conn: sqlite3.Connection) -> int:
    return int(conn.execute("PRAGMA user_version").fetchone()[0])


def _ownership(conn: sqlite3.Connection) -> str:
    """'ours' (railprof's application id, or a railprof store from before it), 'empty' (no
    schema at all) or 'foreign'; reads only."""
    app = int(conn.execute("PRAGMA application_id").fetchone()[0])
    tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    if app == APPLICATION_ID or (app == 0 and schema_version(conn) >= 1 and {"sections", "measurements"} <= tables):
        return "ours"
    return "empty" if app == 0 and schema_version(conn) == 0 and not tables else "foreign"


def check_ownership(conn: sqlite3.Connection, path: Path, existed: bool, wait_s: float = 2.0) -> None:
    """Refuse (:class:`StoreError` naming the file) to go on with a file railprof did not create: a
    store must carry :data:`APPLICATION_ID` or be new. An existing empty file is looked at again for
    ``wait_s``, so a store another process is creating right now is not mistaken for a foreign one."""
    deadline = time.monotonic() + wait_s
    try:
        state = _ownership(conn)
        while state == "empty" and existed and time.monotonic() < deadline:
            time.sleep(0.05)
            state = _ownership(conn)
    except sqlite3.DatabaseError as exc:
        raise StoreError(f"{path} is not a railprof campaign store ({exc}); give the path of a store "
                         "railprof wrote, or a new file name") from None
    if state == "foreign" or (state == "empty" and existed):
        what = "an empty file" if state == "empty" else "an SQLite database of another application"
        raise StoreError(f"{path} is {what}, not a railprof campaign store; railprof writes only into stores it "
                         "created: give the path of one, or a new file name")


def migrate(conn: sqlite3.Connection, target: int = SCHEMA_VERSION) -> list[int]:
    """Apply the migrations above the file's version up to ``target``, all in one transaction.

    Returns the versions applied. A file newer than this railprof raises :class:`StoreError`.
    """
    current = schema_version(conn)
    if current > SCHEMA_VERSION:
        raise StoreError(f"the campaign store has schema version {current}, newer than this railprof "
                         f"understands ({SCHEMA_VERSION}); upgrade railprof or use another store file")
    todo = [m for m in MIGRATIONS if current < m[0] <= target]
    if not todo:
        return []
    conn.execute("BEGIN IMMEDIATE")
    try:
        if schema_version(conn) != current:  # another process migrated meanwhile
            conn.execute("ROLLBACK")
            return migrate(conn, target)
        for version, description, sql in todo:
            for stmt in (s.strip() for s in sql.split(";")):
                if stmt:
                    conn.execute(stmt)
            conn.execute(f"PRAGMA user_version = {version}")
        has_log = conn.execute(
            "SELECT 1 FROM sqlite_master WHERE type='table' AND name='schema_log'").fetchone()
        if has_log:
            now = time.time()
            for version, description, _ in MIGRATIONS:
                if version <= schema_version(conn):
                    conn.execute("INSERT OR IGNORE INTO schema_log VALUES (?, ?, ?)",
                                 (version, description, now))
        conn.execute("COMMIT")
    except BaseException:
        conn.execute("ROLLBACK")
        raise
    return [m[0] for m in todo]


# --------------------------------------------------------------------------------------------
# Records


def _arr(values: Any, name: str) -> np.ndarray:
    a = np.asarray(values, dtype=float).reshape(-1)
    if a.size > MAX_POINTS:
        raise StoreError(f"{name} has {a.size} points, more than the {MAX_POINTS} accepted")
    return a


def _blob(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype="<f8").tobytes()


def _unblob(b: bytes | None) -> np.ndarray | None:
    return None if b is None else np.frombuffer(b, dtype="<f8").copy()


def _opt_float(x: float | None) -> float | None:
    return None if x is None else float(x)


@dataclass(frozen=True)
class Measurement:
    """A rail or wheel profile measurement (raw points as received; cleaned points if known).

    Not the core :class:`~railprof_core.campaign.model.RailMeasurement` /
    :class:`~railprof_core.campaign.model.WheelMeasurement`: those hold one cleaned, valid
    :class:`~railprof_core.profiles.Profile`, while the store must keep what arrived — raw points
    with their defects (NaN, outliers), the cleaned points only once cleaning has run, and the
    cleaning report — for both kinds in one table, with the wire's header stamp (ns), the
    campaign label and the content hash that makes a repeated id a duplicate or a conflict.
    :func:`railprof_ros.convert.campaign_from_store` builds the core records from the cleaned points.
    """

    measurement_id: str
    kind: str                      # "rail_profile" or "wheel_profile"
    y_mm: np.ndarray
    z_mm: np.ndarray
    side: str | None = None        # "left" / "right"
    section_id: str | None = None  # rail profiles: the section (must be in the store)
    chainage_m: float | None = None
    role: str | None = None        # rail profiles: "tangent" / "high" / "low"
    vehicle: str | None = None     # wheel profiles
    wheelset: str | None = None
    diameter_mm: float | None = None
    inclination: float = 0.0
    nominal_profile: str = ""
    device: str = ""
    stamp_ns: int = 0
    campaign: str = ""
    cleaned_y_mm: np.ndarray | None = None
    cleaned_z_mm: np.ndarray | None = None
    cleaning_report: dict | None = None
    meta: dict = field(default_factory=dict)
    received_at: float | None = None  # set by the store

    def content_hash(self) -> str:
        """Hash of what was measured (not of the cleaning): equal ids with unequal hashes conflict."""
        h = hashlib.sha256()
        key = (self.kind, self.side, self.section_id, self.chainage_m, self.role, self.vehicle,
               self.wheelset, self.diameter_mm, self.inclination, self.nominal_profile, self.device,
               self.stamp_ns)
        h.update(json.dumps(key).encode())
        h.update(_blob(_arr(self.y_mm, "y_mm")))
        h.update(_blob(_arr(self.z_mm, "z_mm")))
        return h.hexdigest()


@dataclass(frozen=True)
class IrregularityRecord:
    """A stored track-irregularity measurement: the core
    :class:`~railprof_core.campaign.model.Irregularity` plus what only the store keeps — the
    recording car's wavelength band (m) and device, the header stamp as received (ns, exact; the
    core record's ``time_s`` is the same instant in s), the campaign label and when the store
    received it (set by the store)."""

    irregularity: Irregularity
    min_wavelength_m: float = 0.0
    max_wavelength_m: float = 0.0
    device: str = ""
    stamp_ns: int = 0
    campaign: str = ""
    received_at: float | None = None

    @property
    def measurement_id(self) -> str:
        return self.irregularity.measurement_id

    def content_hash(self) -> str:
        g = self.irregularity
        h = hashlib.sha256()
        h.update(json.dumps((g.section_id, g.start_chainage_m, g.spacing_m, self.min_wavelength_m,
                             self.max_wavelength_m, self.device, self.stamp_ns)).encode())
        for name in Irregularity.CHANNELS:
            h.update(_blob(_arr(getattr(g, name), name)))
        return h.hexdigest()


@dataclass(frozen=True)
class Result:
    """An analysis result: its message serialized (e.g. CDR) plus a JSON summary."""

    result_id: str
    kind: str
    section_id: str | None
    payload: bytes | None = None
    payload_type: str = ""          # e.g. "cdr:railprof_msgs/msg/GrindingRecommendation"
    summary: dict = field(default_factory=dict)
    inputs_hash: str = ""
    software_version: str = ""
    created_at: float | None = None


@dataclass(frozen=True)
class AddOutcome:
    """What an ``add_*`` did. ``stored`` is true once the record is durably in the store (now or
    before); only then may the caller acknowledge it."""

    measurement_id: str
    stored: bool
    duplicate: bool = False
    conflict: bool = False
    message: str = ""


# --------------------------------------------------------------------------------------------


class CampaignStore:
    """Thread-safe handle on one campaign store file (one connection, serialised by a lock;
    other processes may open the same file: WAL lets readers run while one writes)."""

    def __init__(self, path: str | os.PathLike | None = None, *, synchronous: str = "FULL",
                 timeout_s: float = 10.0):
        self.path = Path(path) if path is not None else default_path()
        if str(self.path) != ":memory:":
            self.path.parent.mkdir(parents=True, exist_ok=True)
        if synchronous.upper() not in ("FULL", "NORMAL", "EXTRA"):
            raise StoreError(f"synchronous must be FULL, NORMAL or EXTRA, not {synchronous!r}")
        self._lock = threading.RLock()
        memory = str(self.path) == ":memory:"
        if not memory and self.path.is_dir():
            raise StoreError(f"{self.path} is a directory, not a campaign store file")
        existed = not memory and self.path.exists()
        try:
            self._conn = sqlite3.connect(str(self.path), timeout=timeout_s, isolation_level=None,
                                         check_same_thread=False)
        except sqlite3.Error as exc:
            raise StoreError(f"cannot open the campaign store {self.path}: {exc}") from None
        self._conn.row_factory = sqlite3.Row
        if not memory:
            try:
                check_ownership(self._conn, self.path, existed)
            except StoreError:
                self._conn.close()
                raise
        mode = self._conn.execute("PRAGMA journal_mode=WAL").fetchone()[0]
        if mode.lower() != "wal" and str(self.path) != ":memory:":
            raise StoreError(f"could not put {self.path} in WAL mode (got {mode!r}); is it on a "
                             "file system without shared-memory support (network share)?")
        self._conn.execute(f"PRAGMA synchronous={synchronous.upper()}")
        self._conn.execute("PRAGMA foreign_keys=ON")
        self._conn.execute(f"PRAGMA busy_timeout={int(timeout_s * 1000)}")
        with self._lock:
            self.migrated = migrate(self._conn)

    # -- lifecycle ------------------------------------------------------------------------

    def close(self) -> None:
        with self._lock:
            self._conn.close()

    def __enter__(self) -> "CampaignStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def schema_version(self) -> int:
        with self._lock:
            return schema_version(self._conn)

    def _tx(self):
        return _Transaction(self._conn, self._lock)

    # -- sections -------------------------------------------------------------------------

    def put_section(self, s: Section) -> None:
        """Insert or update a section (the latest SectionInfo wins). Committed on return."""
        for name in ("radius_m", "cant_mm", "gauge_mm", "rail_inclination"):
            if not math.isfinite(getattr(s, name)):
                raise StoreError(f"section {s.section_id}: {name} is not a finite number")
        cols = ("section_id", "line", "start_chainage_m", "end_chainage_m", "radius_m", "cant_mm",
                "transition_in_length_m", "circular_length_m", "transition_out_length_m",
                "gauge_mm", "rail_inclination", "rail_profile", "rail_grade", "track_type",
                "line_speed_kmh", "traffic_json", "flange_back_mm", "updated_at")
        vals = (s.section_id, s.line, float(s.start_chainage_m), float(s.end_chainage_m),
                s.radius_m, s.cant_mm, s.transition_in_length_m, s.circular_length_m,
                s.transition_out_length_m, s.gauge_mm, s.rail_inclination, s.rail_profile,
                s.rail_grade, s.track_type.value, s.line_speed_kmh, json.dumps([asdict(t) for t in s.traffic]),
                _opt_float(s.flange_back_mm), time.time())
        updates = ", ".join(f"{c}=excluded.{c}" for c in cols[1:])
        with self._tx() as c:
            c.execute(f"INSERT INTO sections ({', '.join(cols)}) VALUES ({', '.join('?' * len(cols))}) "
                      f"ON CONFLICT(section_id) DO UPDATE SET {updates}", vals)

    def section(self, section_id: str) -> Section | None:
        with self._lock:
            r = self._conn.execute("SELECT * FROM sections WHERE section_id=?", (section_id,)).fetchone()
        return None if r is None else _section_from_row(r)

    def sections(self) -> list[Section]:
        with self._lock:
            rows = self._conn.execute("SELECT * FROM sections ORDER BY section_id").fetchall()
        return [_section_from_row(r) for r in rows]

    # -- measurements ---------------------------------------------------------------------

    def add_measurement(self, m: Measurement) -> AddOutcome:
        """Store a measurement (raw, and cleaned if given) unless its id is already there.

        Committed before it returns; raises :class:`StoreError` for a record that cannot be stored
        (nothing is written then).
        """
        return self.add_measurements([m])[0]

    def add_measurements(self, ms: Iterable[Measurement]) -> list[AddOutcome]:
        """Store several measurements in one transaction (one fsync): all or, on error, none."""
        prepared = [self._check_measurement(m) for m in ms]
        out: list[AddOutcome] = []
        now = time.time()
        with self._tx() as c:
            for m, chash in prepared:
                if m.section_id is not None and c.execute(
                        "SELECT 1 FROM sections WHERE section_id=?", (m.section_id,)).fetchone() is None:
                    raise StoreError(f"measurement {m.measurement_id}: unknown section "
                                     f"{m.section_id!r}; send its SectionInfo first")
                cur = c.execute(
                    "INSERT INTO measurements (measurement_id, kind, section_id, chainage_m, side, "
                    "role, vehicle, wheelset, diameter_mm, inclination, nominal_profile, device, "
                    "stamp_ns, received_at, n_raw, raw_y_mm, raw_z_mm, n_cleaned, cleaned_y_mm, "
                    "cleaned_z_mm, cleaning_report, content_hash, meta_json, campaign) "
                    "VALUES (?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?) "
                    "ON CONFLICT(measurement_id) DO NOTHING",
                    (m.measurement_id, m.kind, m.section_id, _opt_float(m.chainage_m), m.side, m.role,
                     m.vehicle, m.wheelset, _opt_float(m.diameter_mm), float(m.inclination),
                     m.nominal_profile, m.device, int(m.stamp_ns), now, len(m.y_mm), _blob(m.y_mm),
                     _blob(m.z_mm),
                     None if m.cleaned_y_mm is None else len(m.cleaned_y_mm),
                     None if m.cleaned_y_mm is None else _blob(m.cleaned_y_mm),
                     None if m.cleaned_z_mm is None else _blob(m.cleaned_z_mm),
                     None if m.cleaning_report is None else json.dumps(m.cleaning_report),
                     chash, json.dumps(m.meta), m.campaign))
                out.append(self._outcome(c, cur.rowcount, "measurements", m.measurement_id, chash))
        return out

    def _check_measurement(self, m: Measurement) -> tuple[Measurement, str]:
        if not m.measurement_id:
            raise StoreError("a measurement needs a non-empty measurement_id")
        if m.kind not in KINDS:
            raise StoreError(f"measurement {m.measurement_id}: kind {m.kind!r} is not one of {KINDS}")
        if m.side is not None and m.side not in SIDES:
            raise StoreError(f"measurement {m.measurement_id}: side {m.side!r} is not left/right")
        if m.role is not None and m.role not in ROLES:
            raise StoreError(f"measurement {m.measurement_id}: role {m.role!r} is not one of {ROLES}")
        y, z = _arr(m.y_mm, "y_mm"), _arr(m.z_mm, "z_mm")
        if y.size != z.size:
            raise StoreError(f"measurement {m.measurement_id}: y_mm has {y.size} points but z_mm "
                             f"{z.size}")
        if m.kind == "rail_profile" and not m.section_id:
            raise StoreError(f"rail profile {m.measurement_id} has no section_id")
        cy = cz = None
        if (m.cleaned_y_mm is None) != (m.cleaned_z_mm is None):
            raise StoreError(f"measurement {m.measurement_id}: cleaned y and z must come together")
        if m.cleaned_y_mm is not None:
            cy, cz = _arr(m.cleaned_y_mm, "cleaned_y_mm"), _arr(m.cleaned_z_mm, "cleaned_z_mm")
            if cy.size != cz.size:
                raise StoreError(f"measurement {m.measurement_id}: cleaned y has {cy.size} points, "
                                 f"cleaned z {cz.size}")
        m = replace(m, y_mm=y, z_mm=z, cleaned_y_mm=cy, cleaned_z_mm=cz)
        return m, m.content_hash()

    @staticmethod
    def _outcome(c, rowcount: int, table: str, mid: str, chash: str) -> AddOutcome:
        if rowcount == 1:
            return AddOutcome(mid, stored=True)
        (old,) = c.execute(f"SELECT content_hash FROM {table} WHERE measurement_id=?", (mid,)).fetchone()
        if old == chash:
            return AddOutcome(mid, stored=True, duplicate=True,
                              message=f"{mid} was already stored; duplicate ignored")
        return AddOutcome(mid, stored=True, duplicate=True, conflict=True,
                          message=f"{mid} was already stored with different content; the first "
                                  "version is kept (use a new measurement_id for a new measurement)")

    def set_cleaned(self, measurement_id: str, y_mm, z_mm, report: dict | None = None) -> None:
        """Replace the cleaned points of a stored measurement (the raw points never change)."""
        y, z = _arr(y_mm, "cleaned_y_mm"), _arr(z_mm, "cleaned_z_mm")
        if y.size != z.size:
            raise StoreError(f"cleaned y has {y.size} points, cleaned z {z.size}")
        with self._tx() as c:
            cur = c.execute("UPDATE measurements SET n_cleaned=?, cleaned_y_mm=?, cleaned_z_mm=?, "
                            "cleaning_report=? WHERE measurement_id=?",
                            (y.size, _blob(y), _blob(z), None if report is None else json.dumps(report),
                             measurement_id))
            if cur.rowcount != 1:
                raise StoreError(f"no measurement {measurement_id!r} in the store")

    def measurement(self, measurement_id: str) -> Measurement | None:
        with self._lock:
            r = self._conn.execute("SELECT * FROM measurements WHERE measurement_id=?",
                                   (measurement_id,)).fetchone()
        return None if r is None else _measurement_from_row(r)

    def measurements(self, *, kind: str | None = None, section_id: str | None = None,
                     campaign: str | None = None, side: str | None = None,
                     vehicle: str | None = None) -> list[Measurement]:
        """Measurements matching every given filter, by section, chainage and id."""
        where, args = [], []
        for col, val in (("kind", kind), ("section_id", section_id), ("campaign", campaign),
                         ("side", side), ("vehicle", vehicle)):
            if val is not None:
                where.append(f"{col}=?")
                args.append(val)
        sql = "SELECT * FROM measurements"
        if where:
            sql += " WHERE " + " AND ".join(where)
        sql += " ORDER BY section_id, chainage_m, measurement_id"
        with self._lock:
            rows = self._conn.execute(sql, args).fetchall()
        return [_measurement_from_row(r) for r in rows]

    def measurement_ids(self) -> set[str]:
        """Every measurement and irregularity id in the store (for resuming after a restart)."""
        with self._lock:
            a = self._conn.execute("SELECT measurement_id FROM measurements").fetchall()
            b = self._conn.execute("SELECT measurement_id FROM irregularities").fetchall()
        return {r[0] for r in a} | {r[0] for r in b}

    def count(self, table: str = "measurements") -> int:
        if table not in ("measurements", "irregularities", "sections", "results"):
            raise StoreError(f"no table {table!r}")
        with self._lock:
            return int(self._conn.execute(f"SELECT COUNT(*) FROM {table}").fetchone()[0])

    def campaigns(self, section_id: str | None = None) -> list[str]:
        sql, args = "SELECT DISTINCT campaign FROM measurements", []
        if section_id is not None:
            sql, args = sql + " WHERE section_id=?", [section_id]
        with self._lock:
            return sorted(r[0] for r in self._conn.execute(sql, args).fetchall())

    # -- irregularities -------------------------------------------------------------------

    def add_irregularity(self, rec: IrregularityRecord) -> AddOutcome:
        """Store track irregularities unless the id is there already. Committed on return."""
        g = rec.irregularity
        if not g.measurement_id:
            raise StoreError("an irregularity record needs a non-empty measurement_id")
        if not math.isfinite(g.spacing_m):
            raise StoreError(f"irregularity {g.measurement_id}: spacing_m must be finite, got {g.spacing_m}")
        arrays = {n: _arr(getattr(g, n), n) for n in Irregularity.CHANNELS}
        chash = rec.content_hash()
        with self._tx() as c:
            if c.execute("SELECT 1 FROM sections WHERE section_id=?", (g.section_id,)).fetchone() is None:
                raise StoreError(f"irregularity {g.measurement_id}: unknown section {g.section_id!r}; "
                                 "send its SectionInfo first")
            cur = c.execute(
                "INSERT INTO irregularities (measurement_id, section_id, start_chainage_m, spacing_m, n, "
                f"{', '.join(Irregularity.CHANNELS)}, min_wavelength_m, max_wavelength_m, device, "
                "stamp_ns, received_at, content_hash, campaign) "
                f"VALUES ({', '.join('?' * 18)}) ON CONFLICT(measurement_id) DO NOTHING",
                (g.measurement_id, g.section_id, float(g.start_chainage_m), float(g.spacing_m),
                 g.alignment_left_mm.size, *(_blob(arrays[n]) for n in Irregularity.CHANNELS),
                 float(rec.min_wavelength_m), float(rec.max_wavelength_m), rec.device, int(rec.stamp_ns),
                 time.time(), chash, rec.campaign))
            return self._outcome(c, cur.rowcount, "irregularities", g.measurement_id, chash)

    def irregularities(self, section_id: str, campaign: str | None = None) -> list[IrregularityRecord]:
        sql, args = "SELECT * FROM irregularities WHERE section_id=?", [section_id]
        if campaign is not None:
            sql, args = sql + " AND campaign=?", args + [campaign]
        with self._lock:
            rows = self._conn.execute(sql + " ORDER BY start_chainage_m", args).fetchall()
        return [IrregularityRecord(
            Irregularity(r["measurement_id"], r["section_id"], r["start_chainage_m"], r["spacing_m"],
                         **{n: _unblob(r[n]) for n in Irregularity.CHANNELS}, time_s=r["stamp_ns"] * 1e-9),
            min_wavelength_m=r["min_wavelength_m"], max_wavelength_m=r["max_wavelength_m"],
            device=r["device"], stamp_ns=r["stamp_ns"], campaign=r["campaign"],
            received_at=r["received_at"]) for r in rows]

    # -- results --------------------------------------------------------------------------

    def add_result(self, res: Result) -> None:
        """Store an analysis result (replacing one with the same id). Committed on return."""
        if not res.result_id:
            raise StoreError("a result needs a non-empty result_id")
        if res.kind not in RESULT_KINDS:
            raise StoreError(f"result kind {res.kind!r} is not one of {RESULT_KINDS}")
        with self._tx() as c:
            c.execute("INSERT OR REPLACE INTO results (result_id, kind, section_id, created_at, "
                      "inputs_hash, software_version, payload_type, payload, summary_json) "
                      "VALUES (?,?,?,?,?,?,?,?,?)",
                      (res.result_id, res.kind, res.section_id,
                       res.created_at if res.created_at is not None else time.time(),
                       res.inputs_hash, res.software_version, res.payload_type, res.payload,
                       json.dumps(res.summary)))

    def latest_result(self, kind: str, section_id: str | None = None) -> Result | None:
        """The newest result of ``kind`` (for ``section_id``, if given): what a restarted node
        re-publishes on its latched topic."""
        sql, args = "SELECT * FROM results WHERE kind=?", [kind]
        if section_id is not None:
            sql, args = sql + " AND section_id=?", args + [section_id]
        with self._lock:
            r = self._conn.execute(sql + " ORDER BY created_at DESC, rowid DESC LIMIT 1", args).fetchone()
        return None if r is None else _result_from_row(r)

    def results(self, kind: str | None = None, section_id: str | None = None) -> list[Result]:
        where, args = [], []
        if kind is not None:
            where, args = where + ["kind=?"], args + [kind]
        if section_id is not None:
            where, args = where + ["section_id=?"], args + [section_id]
        sql = "SELECT * FROM results" + (" WHERE " + " AND ".join(where) if where else "")
        with self._lock:
            rows = self._conn.execute(sql + " ORDER BY created_at, rowid", args).fetchall()
        return [_result_from_row(r) for r in rows]


class _Transaction:
    """``with`` block: lock, BEGIN IMMEDIATE, COMMIT on success (durable on exit), ROLLBACK else."""

    def __init__(self, conn: sqlite3.Connection, lock: threading.RLock):
        self.conn, self.lock = conn, lock

    def __enter__(self) -> sqlite3.Connection:
        self.lock.acquire()
        try:
            self.conn.execute("BEGIN IMMEDIATE")
        except BaseException:
            self.lock.release()
            raise
        return self.conn

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if exc_type is None:
                self.conn.execute("COMMIT")
            else:
                self.conn.execute("ROLLBACK")
        finally:
            self.lock.release()
        if isinstance(exc, sqlite3.IntegrityError):
            raise StoreError(f"the store rejected the record: {exc}") from exc


def _section_from_row(r: sqlite3.Row) -> Section:
    """The core section of a row; a row written with the schema's defaults (no start chainage, no
    track type) reads as starting at 0 m on ballasted track. ``end_chainage_m`` and ``updated_at``
    are stored for queries only: the core section derives its end from the lengths."""
    return Section(section_id=r["section_id"], line=r["line"], start_chainage_m=r["start_chainage_m"] or 0.0,
                   radius_m=r["radius_m"], cant_mm=r["cant_mm"], transition_in_length_m=r["transition_in_length_m"],
                   circular_length_m=r["circular_length_m"], transition_out_length_m=r["transition_out_length_m"],
                   gauge_mm=r["gauge_mm"], rail_inclination=r["rail_inclination"], rail_profile=r["rail_profile"],
                   rail_grade=r["rail_grade"], track_type=TrackType(r["track_type"] or TrackType.BALLASTED.value),
                   line_speed_kmh=r["line_speed_kmh"],
                   traffic=tuple(Traffic(**t) for t in json.loads(r["traffic_json"])),
                   flange_back_mm=r["flange_back_mm"])


def _measurement_from_row(r: sqlite3.Row) -> Measurement:
    return Measurement(
        measurement_id=r["measurement_id"], kind=r["kind"], y_mm=_unblob(r["raw_y_mm"]),
        z_mm=_unblob(r["raw_z_mm"]), side=r["side"], section_id=r["section_id"],
        chainage_m=r["chainage_m"], role=r["role"], vehicle=r["vehicle"], wheelset=r["wheelset"],
        diameter_mm=r["diameter_mm"], inclination=r["inclination"],
        nominal_profile=r["nominal_profile"], device=r["device"], stamp_ns=r["stamp_ns"],
        campaign=r["campaign"], cleaned_y_mm=_unblob(r["cleaned_y_mm"]),
        cleaned_z_mm=_unblob(r["cleaned_z_mm"]),
        cleaning_report=None if r["cleaning_report"] is None else json.loads(r["cleaning_report"]),
        meta=json.loads(r["meta_json"]), received_at=r["received_at"])


def _result_from_row(r: sqlite3.Row) -> Result:
    return Result(result_id=r["result_id"], kind=r["kind"], section_id=r["section_id"],
                  payload=r["payload"], payload_type=r["payload_type"],
                  summary=json.loads(r["summary_json"]), inputs_hash=r["inputs_hash"],
                  software_version=r["software_version"], created_at=r["created_at"])


def open_store(path: str | os.PathLike | None = None, **kw) -> CampaignStore:
    """Open (create, migrate) the campaign store at ``path`` (default :func:`default_path`)."""
    return CampaignStore(path, **kw)


__all__: Sequence[str] = (
    "APPLICATION_ID", "AddOutcome", "CampaignStore", "IrregularityRecord", "MAX_POINTS", "MIGRATIONS", "Measurement",
    "Result", "SCHEMA_VERSION", "StoreError", "default_path", "migrate", "open_store",
)
