"""Fixtures for launch-free ROS 2 tests on real rclpy and Fast DDS, confined to this machine.

The environment is fixed here, before anything imports rclpy: Fast DDS profile with shared memory
and 127.0.0.1-only UDP (no multicast), and one ROS_DOMAIN_ID for this pytest process, derived from
the pid and probed free, so concurrent runs on the same host do not see each other. Under
pytest-xdist every worker is its own process with its own domain: worker ``gwN`` of ``W`` takes its
id only from the ids ``d`` with ``(d - 1) % W == N`` (and ``W <= 100``), so two workers of one run
never share a domain whatever the probe finds, and the probe keeps them off other runs' domains.
"""
from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterator

import pytest

from railprof_ros import env


def _xdist_domain_id() -> int | None:
    """This xdist worker's domain id (None outside xdist): from its own residue class of 1..100,
    starting at an offset derived from the run's pid, skipping domains in use on this host."""
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    if not worker.startswith("gw"):
        return None
    index, count = int(worker[2:]), int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if not 1 <= count <= 100:
        raise RuntimeError(f"{count} xdist workers: at most 100 get a ROS domain id each in 1..100")
    ids = [d for d in range(1, 101) if (d - 1) % count == index % count]
    start = os.getppid() % len(ids)  # the controller's pid: concurrent runs start apart
    order = ids[start:] + ids[:start]
    for d in order:
        if not env.port_in_use(env.rtps_discovery_port(d)):
            return d
    return order[0]


_WORKER_DOMAIN = _xdist_domain_id()
DDS_ENV = env.prepare(localhost=True, domain_id="auto" if _WORKER_DOMAIN is None else _WORKER_DOMAIN,
                      force=True)

_REQUIRED = bool(os.environ.get("RAILPROF_REQUIRE_ROS") or os.environ.get("CI"))
ROS_MISSING = ""
try:
    import rclpy
    import rclpy.executors
    from rclpy.context import Context
    from rclpy.node import Node
    from railprof_msgs.msg import RailProfile, WheelProfile  # built by scripts/build_msgs.py
except ImportError as exc:  # pragma: no cover - only without the ROS bootstrap
    if _REQUIRED:
        raise ImportError(
            f"ROS 2 is required here but not importable ({exc}); run `make test`, which installs "
            "railprof[ros] and builds railprof_msgs into .venv") from exc
    ROS_MISSING = str(exc)
    collect_ignore_glob = ["test_*.py"]


def pytest_configure(config):
    # rosidl_parser's pinned lark-parser 0.12 imports the deprecated sre_parse module
    config.addinivalue_line("filterwarnings", "ignore:module 'sre_:DeprecationWarning")


def pytest_report_header(config):
    if ROS_MISSING:
        return f"railprof ROS 2 tests NOT collected: {ROS_MISSING} (`make test` bootstraps ROS)"
    return "railprof ROS 2: " + ", ".join(f"{k}={v}" for k, v in DDS_ENV.items()
                                            if k != "AMENT_PREFIX_PATH")


@pytest.fixture
def ros_context() -> Iterator[Context]:
    """A fresh, initialised rclpy context (its own DDS participant), shut down afterwards."""
    ctx = Context()
    rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        yield ctx
    finally:
        if ctx.ok():
            rclpy.shutdown(context=ctx)


@pytest.fixture
def ros_context_factory() -> Iterator[Callable[[], Context]]:
    """Make further contexts in the same test (separate participants = real discovery + transport)."""
    made: list[Context] = []

    def make() -> Context:
        ctx = Context()
        rclpy.init(context=ctx, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
        made.append(ctx)
        return ctx

    yield make
    for ctx in reversed(made):
        if ctx.ok():
            rclpy.shutdown(context=ctx)


@pytest.fixture
def node_factory() -> Iterator[Callable[..., Node]]:
    """Create nodes (``node_factory(name, context)``); all are destroyed after the test."""
    nodes: list[Node] = []

    def make(name: str, context: Context, **kw) -> Node:
        n = Node(name, context=context, namespace=kw.pop("namespace", "/railprof"), **kw)
        nodes.append(n)
        return n

    yield make
    for n in reversed(nodes):
        n.destroy_node()


def spin_until(executors, predicate: Callable[[], bool], timeout_s: float = 10.0,
               step_s: float = 0.02) -> bool:
    """Spin each executor in turn until ``predicate()`` is true or ``timeout_s`` passes."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        for ex in executors:
            ex.spin_once(timeout_sec=step_s)
    return predicate()


@pytest.fixture
def spin():
    """``spin(executors, predicate, timeout_s)``: see :func:`spin_until`."""
    return spin_until


# --- message builders (real railprof_msgs types, plausible values) ---------------------------

def _rail_profile(measurement_id: str = "m-0001", side: int = 1, n: int = 121) -> RailProfile:
    """A circular-arc rail head (R300) from y = -35 to +35 mm, as a cleaned measurement."""
    m = RailProfile()
    m.header.frame_id = "rail_profile"
    m.header.stamp.sec = 1_700_000_000
    m.measurement_id = measurement_id
    m.section_id = "C-017"
    m.chainage_m = 12_345.5
    m.side = side
    m.role = RailProfile.HIGH
    m.stage = RailProfile.CLEANED
    ys = [-35.0 + 70.0 * i / (n - 1) for i in range(n)]
    m.y_mm = ys
    m.z_mm = [300.0 - math.sqrt(300.0**2 - y * y) for y in ys]
    m.inclination = 0.025
    m.nominal_profile = "60E1"
    m.device = "MiniProf BT 2127"
    return m


def _wheel_profile(side: int = 1, n: int = 81) -> WheelProfile:
    """A 1:40 conical tread from y = -30 to +50 mm."""
    w = WheelProfile()
    w.measurement_id = f"w-7216-1-{side}"
    w.vehicle = "7216"
    w.wheelset = "1"
    w.side = side
    ys = [-30.0 + 80.0 * i / (n - 1) for i in range(n)]
    w.y_mm = ys
    w.z_mm = [y / 40.0 for y in ys]
    w.diameter_mm = 840.0
    w.nominal_profile = "conical 1/40"
    return w


@pytest.fixture
def make_rail_profile():
    """``make_rail_profile(measurement_id, side, n)`` -> RailProfile (R300 arc head, cleaned)."""
    return _rail_profile


@pytest.fixture
def make_wheel_profile():
    """``make_wheel_profile(side, n)`` -> WheelProfile (1:40 conical tread, 840 mm)."""
    return _wheel_profile
