"""Replay a rosbag2 onto the live topics through rclpy, with its recorded timing and QoS.

Messages are published as the recorded CDR bytes (no re-serialisation). Each topic gets a
publisher with the first QoS profile the bag says it was offered with (reliable/volatile keep
last 100 when the bag has none).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from railprof_ros import env  # noqa: F401  (DDS confinement before rclpy)

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from railprof_core.errors import RailprofError
from railprof_ros.bags import MEASUREMENT_QOS, bag_messages
from railprof_ros.convert import MessageError, RclpyBuilder


class NotAcknowledged(RailprofError):
    """A replay ended with messages no subscriber acknowledged."""


def qos_from_bag(q) -> QoSProfile:
    """An rclpy QoSProfile from a rosbags ``Qos`` (durations 0 = unspecified)."""
    def dur(t):
        return Duration(seconds=t.sec, nanoseconds=t.nsec)

    def code(policy) -> int:
        return int(getattr(policy, "value", policy))

    h, r, d, lv = code(q.history), code(q.reliability), code(q.durability), code(q.liveliness)
    profile = QoSProfile(
        history=HistoryPolicy(h) if h in (1, 2) else HistoryPolicy.KEEP_LAST,
        depth=max(int(q.depth), 1),
        reliability=ReliabilityPolicy(r) if r in (1, 2) else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy(d) if d in (1, 2) else DurabilityPolicy.VOLATILE,
        liveliness=LivelinessPolicy(lv) if lv in (1, 2, 3) else LivelinessPolicy.AUTOMATIC)
    for name in ("deadline", "lifespan", "liveliness_lease_duration"):
        t = getattr(q, name)
        if t.sec or t.nsec:
            setattr(profile, name, dur(t))
    return profile


@dataclass(frozen=True)
class ReplayResult:
    published: int
    per_topic: dict
    wall_s: float           # from the first publication to the last acknowledgement
    all_acked: bool
    started: float          # time.monotonic() of the first publication
    unacked: int = 0        # messages on topics without a subscriber or not acknowledged in time
    unacked_topics: tuple[str, ...] = ()


def replay(node: Node, bag: str | Path, *, rate: float = 1.0, topics: list[str] | None = None,
           wait_for_subscribers: int = 0, discovery_timeout_s: float = 10.0,
           ack_timeout_s: float = 10.0) -> ReplayResult:
    """Publish the messages of ``bag`` from ``node`` at ``rate`` × recorded speed (``rate <= 0``:
    as fast as possible). ``wait_for_subscribers``: before starting, wait (up to
    ``discovery_timeout_s``) until every topic has that many subscribers. Returns once all
    reliable messages were acknowledged by the subscribers (or ``ack_timeout_s`` passed)."""
    msgs, info = bag_messages(bag, topics)
    if not msgs:
        raise MessageError(f"{bag}: no messages" + (f" on {', '.join(topics)}" if topics else ""))
    cls = RclpyBuilder().cls
    pubs = {}
    for topic, (msgtype, qos) in info.items():
        pubs[topic] = node.create_publisher(cls(msgtype), topic, qos_from_bag(qos[0] if qos else MEASUREMENT_QOS))
    deadline = time.monotonic() + discovery_timeout_s
    while wait_for_subscribers and time.monotonic() < deadline and any(
            p.get_subscription_count() < wait_for_subscribers for p in pubs.values()):
        time.sleep(0.02)
    t0_bag, t0 = msgs[0].timestamp_ns, time.monotonic()
    counts: dict[str, int] = {}
    for m in msgs:
        if rate > 0:
            delay = (m.timestamp_ns - t0_bag) * 1e-9 / rate - (time.monotonic() - t0)
            if delay > 0:
                time.sleep(delay)
        pubs[m.topic].publish(m.data)
        counts[m.topic] = counts.get(m.topic, 0) + 1
    ack_deadline = time.monotonic() + ack_timeout_s
    # a publisher without subscribers is "all acked" to DDS: nobody received those messages
    missing = tuple(topic for topic, p in pubs.items() if p.get_subscription_count() == 0 or not p.wait_for_all_acked(
        Duration(seconds=max(ack_deadline - time.monotonic(), 0.0))))
    wall = time.monotonic() - t0
    for p in pubs.values():
        node.destroy_publisher(p)
    unacked = sum(counts.get(t, 0) for t in missing)
    return ReplayResult(len(msgs), counts, wall, not missing, t0, unacked, missing)


def main_replay(bag: str, rate: float = 1.0, topics: list[str] | None = None,
                wait_for_subscribers: int = 0) -> ReplayResult:
    """``railprof replay``: own context and node ``/railprof/replay``."""
    rclpy.init()
    try:
        node = rclpy.create_node("replay", namespace="/railprof")
        try:
            return replay(node, bag, rate=rate, topics=topics, wait_for_subscribers=wait_for_subscribers)
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown()
