"""profile_ingest: measured profiles, irregularities and sections in; stored, cleaned, diagnosed out.

Subscribes (reliable) ``rail_profile``, ``wheel_profile``, ``track_irregularity``,
``section_info`` and (sensor-data QoS) ``rail_scan`` (``sensor_msgs/PointCloud2``, fields y, z or
x, y, z, height 1, metres per REP 103 in the rail profile frame) and ``rail_laser_scan``
(``sensor_msgs/LaserScan`` of a profile laser, :func:`railprof_ros.convert.laser_scan_points`);
section, chainage and side of scans from the ``scan_*`` parameters. Every input is validated and converted
(:mod:`railprof_ros.convert`), committed to the campaign store, and only then acknowledged on
``measurement_ack`` and republished cleaned on ``rail_profile_cleaned`` / ``wheel_profile_cleaned``.
When both rails of one chainage are stored, the contact of the reference wheelset on them is
published on ``contact_diagnostics`` (in its own callback group: diagnosis never delays
ingestion). Rejections: ``measurement_ack`` with ``stored=false`` and an ERROR on ``/diagnostics``.
"""
from __future__ import annotations

import queue
from types import SimpleNamespace

import numpy as np

from railprof_ros.nodes.common import (NAMESPACE, RELIABLE_QOS, SENSOR_QOS, Health, declare, guarded,
                                       overrides, run_main)

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from sensor_msgs.msg import LaserScan, PointCloud2

from railprof_core.contact.diagnostics import diagnose_contact
from railprof_core.contact.geometry import Track, Wheelset
from railprof_core.errors import RailprofError
from railprof_core.frames import Side
from railprof_core.profiles import ProfileKind
from railprof_core.profiles.resolve import load_profile
from railprof_msgs.msg import (ContactDiagnostics, MeasurementAck, RailProfile, SectionInfo, TrackIrregularity,
                               WheelProfile)
from railprof_ros import convert as cv
from railprof_ros.store import CampaignStore, default_path

_FLOAT_TYPES = {7: np.dtype("float32"), 8: np.dtype("float64")}  # PointField.FLOAT32 / FLOAT64


class ProfileIngest(Node):
    """Validate, store (commit before ack), clean, diagnose."""

    def __init__(self, *, context=None, parameters: dict | None = None, **kw) -> None:
        super().__init__("profile_ingest", namespace=NAMESPACE, context=context,
                         parameter_overrides=overrides(parameters), **kw)
        store_path = declare(self, "store_path", str(default_path()), "campaign store (SQLite) file", read_only=True)
        self.scan_section = declare(self, "scan_section_id", "", "section of rail_scan point clouds")
        self.scan_chainage = declare(self, "scan_chainage_m", 0.0, "chainage of rail_scan point clouds, m",
                                     lo=-1e7, hi=1e7)
        self.scan_side = declare(self, "scan_side", 1, "rail of rail_scan clouds: 1 left, 2 right", lo=1, hi=2)
        self.scan_scale = declare(self, "scan_scale_to_mm", 1000.0, "factor from cloud units to mm (1000: metres)",
                                  lo=1.0, hi=1000.0)
        self.scan_inclination = declare(self, "scan_inclination", 0.0, "inclination still to apply to scans",
                                        lo=0.0, hi=0.1)
        self.diagnose = declare(self, "contact_diagnostics", True, "publish contact_diagnostics for each stored "
                                "rail pair", read_only=True)
        wheel = declare(self, "reference_wheel", "S1002", "wheel profile of the contact diagnostics (name or file)",
                        read_only=True)
        diameter = declare(self, "reference_wheel_diameter_mm", 920.0, "its rolling-circle diameter, mm",
                           read_only=True, lo=400.0, hi=1400.0)
        self.flange_back = declare(self, "flange_back_mm", 1360.0, "flange-back spacing of the reference wheelset",
                                   read_only=True, lo=1300.0, hi=1400.0)
        self.section_wait = declare(self, "unknown_section_wait_s", 2.0, "how long a measurement of a section not "
                                    "yet known waits for its SectionInfo (topics are not ordered across each "
                                    "other) before it is rejected, s", lo=0.0, hi=600.0)
        period = declare(self, "diagnostics_period_s", 1.0, "period of the /diagnostics status", read_only=True,
                         lo=0.05, hi=60.0)
        w = load_profile(wheel, ProfileKind.WHEEL)
        self.wheelset = Wheelset(w, w, self.flange_back, 0.5 * diameter, 0.5 * diameter)

        self.store = CampaignStore(store_path)
        self.sections = {s.section_id: s for s in self.store.sections()}
        self._rails: dict[tuple, dict] = {}      # (section, chainage, campaign) -> {side: RailMeasurement}
        self._todo: queue.SimpleQueue = queue.SimpleQueue()
        self._waiting: dict[str, list] = {}      # section_id -> [(deadline, handler, msg)]
        self.build = cv.RclpyBuilder()

        ingest = MutuallyExclusiveCallbackGroup()   # store writes in arrival order
        work = MutuallyExclusiveCallbackGroup()     # contact diagnosis and health
        self.health = Health(self, period, work)
        self.ack_pub = self.create_publisher(MeasurementAck, "measurement_ack", RELIABLE_QOS)
        self.rail_pub = self.create_publisher(RailProfile, "rail_profile_cleaned", RELIABLE_QOS)
        self.wheel_pub = self.create_publisher(WheelProfile, "wheel_profile_cleaned", RELIABLE_QOS)
        self.diag_pub = self.create_publisher(ContactDiagnostics, "contact_diagnostics", RELIABLE_QOS)
        for msg_type, topic, fn, qos in (
                (SectionInfo, "section_info", self.on_section, RELIABLE_QOS),
                (RailProfile, "rail_profile", self.on_rail, RELIABLE_QOS),
                (WheelProfile, "wheel_profile", self.on_wheel, RELIABLE_QOS),
                (TrackIrregularity, "track_irregularity", self.on_irregularity, RELIABLE_QOS),
                (PointCloud2, "rail_scan", self.on_scan, SENSOR_QOS),
                (LaserScan, "rail_laser_scan", self.on_laser_scan, SENSOR_QOS)):
            self.create_subscription(msg_type, topic, guarded(self.health, topic, fn), qos, callback_group=ingest)
        self.create_timer(0.05, guarded(self.health, "contact diagnosis", self._diagnose_pending), callback_group=work)
        self.create_timer(0.1, guarded(self.health, "waiting measurements", self._expire_waiting),
                          callback_group=ingest)
        self.get_logger().info(f"store {self.store.path}: {len(self.sections)} sections, "
                               f"{self.store.count()} measurements")

    # -- acknowledgement -------------------------------------------------------------------

    def _ack(self, mid: str, kind: str, stored: bool, duplicate: bool = False, message: str = "") -> None:
        ack = MeasurementAck(measurement_id=mid, kind=kind, stored=stored, duplicate=duplicate, message=message)
        ack.header.stamp = self.get_clock().now().to_msg()
        self.ack_pub.publish(ack)
        self.health.count("duplicate" if duplicate else ("stored" if stored else "rejected_ack"))

    def _reject(self, mid: str, kind: str, exc: Exception) -> None:
        self.health.error(f"{kind} {mid!r} rejected: {exc}", measurement_id=mid)
        self._ack(mid, kind, False, message=str(exc))

    # -- callbacks -------------------------------------------------------------------------

    def on_section(self, msg) -> None:
        try:
            s = cv.section_from_msg(msg)
            self.store.put_section(s)
        except RailprofError as exc:
            return self._reject(msg.section_id, "section_info", exc)
        self.sections[s.section_id] = s
        self._ack(s.section_id, "section_info", True)
        for _, handler, m in self._waiting.pop(s.section_id, []):
            handler(m)

    def _wait_for_section(self, msg, handler, wait: bool) -> bool:
        """Park a measurement of a not yet known section (True) unless waiting is off or over."""
        if not wait or msg.section_id in self.sections or not msg.section_id or self.section_wait <= 0.0:
            return False
        now = self.get_clock().now().nanoseconds * 1e-9
        self._waiting.setdefault(msg.section_id, []).append((now + self.section_wait, handler, msg))
        return True

    def _expire_waiting(self) -> None:
        now = self.get_clock().now().nanoseconds * 1e-9
        for sid in list(self._waiting):
            due = [w for w in self._waiting[sid] if w[0] <= now]
            self._waiting[sid] = [w for w in self._waiting[sid] if w[0] > now]
            if not self._waiting[sid]:
                del self._waiting[sid]
            for _, handler, m in due:
                handler(m, False)

    def on_rail(self, msg, wait: bool = True) -> None:
        if self._wait_for_section(msg, self.on_rail, wait):
            return
        try:
            conv = cv.rail_from_msg(msg, self.sections, source=f"topic {NAMESPACE}/rail_profile", dropouts=True)
            r = conv.value
            out = self.store.add_measurement(cv.rail_to_store(msg, conv, self.sections[r.section_id]))
        except RailprofError as exc:
            return self._reject(msg.measurement_id, "rail_profile", exc)
        self._ack(r.measurement_id, "rail_profile", out.stored, out.duplicate, out.message or cv.dropout_note(conv))
        if out.duplicate:
            return
        self.rail_pub.publish(cv.rail_to_msg(r, self.build, section=self.sections[r.section_id], stage=cv.CLEANED,
                                             frame_id=msg.header.frame_id))
        key = (r.section_id, round(r.chainage_m, 1), cv.campaign_label(r.time_s))
        pair = self._rails.setdefault(key, {})
        pair[r.side] = r
        if len(pair) == 2:
            pair = self._rails.pop(key)
            if self.diagnose:
                self._todo.put(pair)

    def on_wheel(self, msg) -> None:
        try:
            conv = cv.wheel_from_msg(msg, source=f"topic {NAMESPACE}/wheel_profile", dropouts=True)
            out = self.store.add_measurement(cv.wheel_to_store(msg, conv))
        except RailprofError as exc:
            return self._reject(msg.measurement_id, "wheel_profile", exc)
        self._ack(msg.measurement_id, "wheel_profile", out.stored, out.duplicate, out.message or cv.dropout_note(conv))
        if not out.duplicate:
            self.wheel_pub.publish(cv.wheel_to_msg(conv.value, self.build, frame_id=msg.header.frame_id))

    def on_irregularity(self, msg, wait: bool = True) -> None:
        if self._wait_for_section(msg, self.on_irregularity, wait):
            return
        try:
            g = cv.irregularity_from_msg(msg, self.sections)
            out = self.store.add_irregularity(cv.irregularity_to_store(msg, g))
        except RailprofError as exc:
            return self._reject(msg.measurement_id, "track_irregularity", exc)
        self._ack(msg.measurement_id, "track_irregularity", out.stored, out.duplicate, out.message)

    def on_scan(self, cloud: PointCloud2) -> None:
        self._on_points(cloud, self._cloud_points)

    def on_laser_scan(self, scan: LaserScan) -> None:
        self._on_points(scan, lambda m: cv.laser_scan_points(m, self.scan_scale))

    def _on_points(self, cloud, points) -> None:
        """A scan (PointCloud2 or LaserScan) as a RAW rail profile of the ``scan_*`` parameters."""
        mid = f"{cloud.header.frame_id or 'scan'}-{cloud.header.stamp.sec}.{cloud.header.stamp.nanosec:09d}"
        try:
            y, z = points(cloud)
        except RailprofError as exc:
            return self._reject(mid, "rail_profile", exc)
        msg = SimpleNamespace(header=cloud.header, measurement_id=mid, section_id=self.scan_section,
                              chainage_m=self.scan_chainage, side=self.scan_side, role=0, stage=cv.RAW,
                              y_mm=y, z_mm=z, inclination=self.scan_inclination, nominal_profile="",
                              device=cloud.header.frame_id)
        self.on_rail(msg)

    def _cloud_points(self, cloud: PointCloud2) -> tuple[np.ndarray, np.ndarray]:
        fields = {f.name: f for f in cloud.fields}
        if cloud.height != 1:
            raise cv.MessageError(f"point cloud has height {cloud.height}; a profile scan must be one row (height 1)")
        if "y" not in fields or "z" not in fields:
            raise cv.MessageError(f"point cloud fields {sorted(fields)} lack y and z")
        if cloud.width > cv.MAX_PROFILE_POINTS:
            raise cv.MessageError(f"point cloud has {cloud.width} points, more than the {cv.MAX_PROFILE_POINTS} accepted")
        data = np.frombuffer(bytes(cloud.data), dtype=np.uint8)
        if data.size < cloud.width * cloud.point_step:
            raise cv.MessageError(f"point cloud data has {data.size} bytes, fewer than width x point_step")
        out = []
        for name in ("y", "z"):
            f = fields[name]
            if f.datatype not in _FLOAT_TYPES:
                raise cv.MessageError(f"point cloud field {name} has datatype {f.datatype}; use FLOAT32 or FLOAT64")
            dt = _FLOAT_TYPES[f.datatype].newbyteorder(">" if cloud.is_bigendian else "<")
            rows = data[: cloud.width * cloud.point_step].reshape(cloud.width, cloud.point_step)
            out.append(rows[:, f.offset: f.offset + dt.itemsize].copy().view(dt).reshape(-1).astype(float)
                       * self.scan_scale)
        return out[0], out[1]

    # -- contact diagnostics (work group) ----------------------------------------------------

    def _diagnose_pending(self) -> None:
        while not self._todo.empty():
            pair = self._todo.get()
            left, right = pair[Side.LEFT], pair[Side.RIGHT]
            s = self.sections[left.section_id]
            inc = float(left.profile.meta.get("inclination", s.rail_inclination))
            try:
                d = diagnose_contact(self.wheelset, Track(left.profile, right.profile, s.gauge_mm, inc))
            except RailprofError as exc:
                self.health.error(f"contact diagnosis of {left.measurement_id}/{right.measurement_id}: {exc}")
                continue
            self.diag_pub.publish(cv.diagnosis_to_msg(
                d, self.build, time_s=max(left.time_s, right.time_s), section_id=s.section_id,
                chainage_m=left.chainage_m, ids=(left.measurement_id, right.measurement_id, "", "")))
            self.health.count("diagnosed")

    def destroy_node(self) -> None:
        super().destroy_node()
        self.store.close()


def main(args=None) -> None:
    run_main(lambda: [ProfileIngest()], args)
