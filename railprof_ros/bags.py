"""rosbag2 campaigns with ``rosbags`` (MCAP and sqlite3): write, read back, summarise.

No rclpy here (the offline advisor reads bags without a ROS runtime); messages are typed by
:func:`railprof_ros.typestore.typestore` from the ``.msg`` files. Replay through rclpy is in
:mod:`railprof_ros.replay`.

Layout of a campaign bag: ``/railprof/section_info`` first, then per campaign the rail profiles
(RAW stage), track irregularities and wheel profiles, in the order they were measured. The
header stamps carry the measurement times (months apart); the bag's own receive timestamps are
those of one upload session, ``UPLOAD_SPACING_S`` apart, so a bag replays in seconds.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

from railprof_core.budget import BAG_BYTES
from railprof_core.campaign import Campaign
from railprof_core.errors import RailprofError
from railprof_ros import convert as cv
from railprof_ros.typestore import typestore

TOPICS = {
    "section_info": ("/railprof/section_info", "railprof_msgs/msg/SectionInfo"),
    "rail_profile": ("/railprof/rail_profile", cv.RAIL),
    "wheel_profile": ("/railprof/wheel_profile", cv.WHEEL),
    "track_irregularity": ("/railprof/track_irregularity", "railprof_msgs/msg/TrackIrregularity"),
}
#: Spacing (s) of the bag receive timestamps of a written campaign.
UPLOAD_SPACING_S = 0.1
#: QoS the measurement topics are offered with (reliable, volatile, keep last 100).
MEASUREMENT_QOS = Qos(QosHistory.KEEP_LAST, 100, QosReliability.RELIABLE, QosDurability.VOLATILE,
                      QosTime(0, 0), QosTime(0, 0), QosLiveliness.AUTOMATIC, QosTime(0, 0), False)
#: SectionInfo is latched (TRANSIENT_LOCAL), so a late subscriber still learns every section.
SECTION_QOS = MEASUREMENT_QOS._replace(durability=QosDurability.TRANSIENT_LOCAL)
STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


def campaign_messages(campaign: Campaign, ts=None) -> list[tuple[str, object]]:
    """``(key of TOPICS, rosbags message)`` of a campaign in bag order."""
    build = cv.RosbagsBuilder(ts)
    t_sections = min((r.time_s for r in campaign.rails), default=0.0)
    out = [("section_info", cv.section_to_msg(s, build, t_sections)) for s in campaign.sections]
    timed = [(r.time_s, "rail_profile", cv.rail_to_msg(r, build, section=campaign.section(r.section_id)))
             for r in campaign.rails]
    timed += [(g.time_s, "track_irregularity",
               cv.irregularity_to_msg(g, build, device="track recording car", band_m=(3.0, 25.0)))
              for g in campaign.irregularities]
    timed += [(w.time_s, "wheel_profile", cv.wheel_to_msg(w, build)) for w in campaign.wheels]
    timed.sort(key=lambda t: t[0])
    return out + [(k, m) for _, k, m in timed]


def write_campaign(campaign: Campaign, path: str | Path, storage: str = "mcap",
                   start_ns: int | None = None) -> Path:
    """Write ``campaign`` as a rosbag2 directory at ``path`` (must not exist)."""
    if storage not in STORAGES:
        raise cv.MessageError(f"storage {storage!r}: use one of {', '.join(STORAGES)}")
    ts = typestore()
    msgs = campaign_messages(campaign, ts)
    if start_ns is None:
        start_ns = int(max((r.time_s for r in campaign.rails), default=0.0) * 1e9) + 86_400 * 10**9
    path = Path(path)
    with Writer(path, version=9, storage_plugin=STORAGES[storage]) as w:
        conns = {}
        for key, (topic, msgtype) in TOPICS.items():
            qos = SECTION_QOS if key == "section_info" else MEASUREMENT_QOS
            conns[key] = w.add_connection(topic, msgtype, typestore=ts, offered_qos_profiles=[qos])
        for i, (key, m) in enumerate(msgs):
            w.write(conns[key], start_ns + int(i * UPLOAD_SPACING_S * 1e9),
                    ts.serialize_cdr(m, TOPICS[key][1]))
    return path


@dataclass(frozen=True)
class BagMessage:
    topic: str
    msgtype: str
    timestamp_ns: int
    data: bytes


class BagError(RailprofError):
    """A bag is missing, not a rosbag2 directory, truncated or garbled."""


@contextmanager
def _reading(path: Path):
    """Open a bag with ``Reader``; whatever a missing, foreign, truncated or garbled bag raises
    while it is read becomes a :class:`BagError` naming it."""
    if not path.exists():
        raise BagError(f"{path}: no such bag; give a rosbag2 directory (metadata.yaml and .mcap or .db3 files)")
    if not path.is_dir():
        raise BagError(f"{path} is a file; a bag is a rosbag2 directory (metadata.yaml and .mcap or .db3 files)")
    try:
        with Reader(path) as r:
            yield r
    except RailprofError:
        raise
    except Exception as exc:  # rosbags, sqlite3, mcap, CDR and YAML errors of a damaged bag
        raise BagError(f"cannot read the bag {path}: {type(exc).__name__}: {exc}; is it a complete rosbag2 "
                       "directory?") from None


def bag_messages(path: str | Path, topics: list[str] | None = None) -> tuple[list[BagMessage], dict]:
    """All messages (raw CDR, in time order) and ``{topic: (msgtype, [Qos])}`` of a bag; ``topics``
    must all be in it."""
    if Path(path).is_dir():
        BAG_BYTES.check(sum(f.stat().st_size for f in Path(path).iterdir() if f.is_file()), f"the bag {path}",
                        "split the bag (e.g. per campaign)")
    with _reading(Path(path)) as r:
        missing = sorted(set(topics or ()) - {c.topic for c in r.connections})
        if missing:
            raise BagError(f"{path} has no topic {', '.join(missing)}; its topics: "
                           + ", ".join(sorted({c.topic for c in r.connections})))
        conns = [c for c in r.connections if topics is None or c.topic in topics]
        info = {c.topic: (c.msgtype, list(getattr(c.ext, "offered_qos_profiles", []) or [])) for c in conns}
        msgs = [BagMessage(c.topic, c.msgtype, t, bytes(d)) for c, t, d in r.messages(connections=conns)]
    return msgs, info


def read_campaign(path: str | Path, *, strict: bool = True) -> Campaign:
    """A bag back into a :class:`Campaign` (RAW profiles cleaned as the ingest does).

    ``strict``: a bad message raises :class:`~railprof_ros.convert.MessageError` naming it; else
    it is skipped and listed in ``campaign.meta["rejected"]``. Repeated measurement ids keep the
    first message.
    """
    ts = typestore()
    msgs, _ = bag_messages(path)
    by_type: dict[str, list] = {}
    for m in msgs:
        by_type.setdefault(m.msgtype, []).append(m)
    rejected: list[str] = []

    def each(msgtype: str, fn):
        out, seen = [], set()
        for m in by_type.get(msgtype, []):
            try:
                try:
                    msg = ts.deserialize_cdr(m.data, msgtype)
                except Exception as exc:  # a garbled CDR payload
                    raise cv.MessageError(f"cannot decode it as {msgtype} ({type(exc).__name__}: {exc})") from None
                value = fn(msg)
            except cv.MessageError as exc:
                if strict:
                    raise cv.MessageError(f"{path}: {m.topic} at {m.timestamp_ns} ns: {exc}") from None
                rejected.append(f"{m.topic} at {m.timestamp_ns} ns: {exc}")
                continue
            key = getattr(value, "measurement_id", getattr(value, "section_id", None))
            if key not in seen:
                seen.add(key)
                out.append(value)
        return out

    sections = {s.section_id: s for s in each(TOPICS["section_info"][1], cv.section_from_msg)}
    rails = each(cv.RAIL, lambda m: cv.rail_from_msg(m, sections, source=str(path), dropouts=True).value)
    wheels = each(cv.WHEEL, lambda m: cv.wheel_from_msg(m, source=str(path), dropouts=True).value)
    irr = each(TOPICS["track_irregularity"][1], lambda m: cv.irregularity_from_msg(m, sections))
    return Campaign(tuple(sections.values()), tuple(rails), tuple(wheels), tuple(irr), name=Path(path).name,
                    meta={"source": str(path), "rejected": rejected})


def bag_info(path: str | Path) -> dict:
    """Summary of a bag: storage, duration, counts, types and offered QoS per topic, and what
    the railprof messages in it cover (sections, campaigns, measurement times)."""
    path = Path(path)
    ts = typestore()
    with _reading(path) as r:
        topics = {}
        for c in r.connections:
            qos = [q._asdict() for q in (getattr(c.ext, "offered_qos_profiles", []) or [])]
            topics[c.topic] = {"type": c.msgtype, "count": c.msgcount,
                               "qos": [{k: (v.name if hasattr(v, "name") else (list(v) if isinstance(v, tuple) else v))
                                        for k, v in q.items()} for q in qos]}
        files = sorted(f for f in path.iterdir() if f.suffix in (".mcap", ".db3"))
        info = {"path": str(path), "storage": "mcap" if files and files[0].suffix == ".mcap" else "sqlite3",
                "files": [f.name for f in files], "size_bytes": sum(f.stat().st_size for f in files),
                "messages": r.message_count, "start_ns": r.start_time, "end_ns": r.end_time,
                "duration_s": (r.end_time - r.start_time) * 1e-9 if r.message_count else 0.0, "topics": topics}
        stamps, sections, campaigns = [], set(), set()
        for c, _, data in r.messages():
            if c.msgtype.startswith("railprof_msgs/"):
                m = ts.deserialize_cdr(data, c.msgtype)
                if hasattr(m, "measurement_id"):
                    stamps.append(cv.stamp_s(m))
                    campaigns.add(cv.campaign_label(cv.stamp_s(m)))
                if getattr(m, "section_id", ""):
                    sections.add(m.section_id)
    info["sections"] = sorted(sections)
    info["campaigns"] = sorted(c for c in campaigns if c)
    if stamps:
        info["measured_from"], info["measured_to"] = min(stamps), max(stamps)
    return info


def format_info(info: dict) -> str:
    lines = [f"bag {info['path']} ({info['storage']}, {info['size_bytes'] / 1e6:.2f} MB, {len(info['files'])} file(s))",
             f"{info['messages']} messages over {info['duration_s']:.2f} s"]
    for topic, t in sorted(info["topics"].items()):
        q = t["qos"][0] if t["qos"] else {}
        qs = f"{q.get('reliability', '?')}/{q.get('durability', '?')}/depth {q.get('depth', '?')}" if q else "no QoS recorded"
        lines.append(f"  {topic:34s} {t['count']:5d}  {t['type']}  [{qs}]")
    lines.append(f"sections: {', '.join(info['sections']) or '-'}; campaigns: {', '.join(info['campaigns']) or '-'}")
    return "\n".join(lines)


def make_sample(out: str | Path, seed: int = 7) -> dict[str, Path]:
    """Write the sample campaign (:func:`railprof_core.campaign.sample.sample_campaign`) as
    ``OUT/sample_campaign`` (MCAP) and ``OUT/sample_campaign_sqlite3``."""
    from railprof_core.campaign.sample import sample_campaign

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    c = sample_campaign(seed)
    paths = {"mcap": out / "sample_campaign", "sqlite3": out / "sample_campaign_sqlite3"}
    for storage, p in paths.items():
        if p.exists():
            raise cv.MessageError(f"{p} exists; remove it first (bags are never overwritten)")
        write_campaign(c, p, storage)
    return paths


__all__ = ["MEASUREMENT_QOS", "SECTION_QOS", "TOPICS", "bag_info", "bag_messages", "campaign_messages",
           "format_info", "make_sample", "read_campaign", "write_campaign"]

