"""The process environment for ROS 2: venv prefix, DDS confined to this host, per-run domain."""
from __future__ import annotations

import importlib
import json
import os
import socket
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from railprof_ros import env

NS = {"f": "http://www.eprosima.com"}


def test_environment_is_set_for_this_run():
    assert str(env.venv_prefix()) in os.environ["AMENT_PREFIX_PATH"].split(os.pathsep)
    assert os.environ["RMW_IMPLEMENTATION"] == "rmw_fastrtps_cpp"
    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert Path(os.environ["FASTDDS_DEFAULT_PROFILES_FILE"]) == env.FASTDDS_LOCALHOST_PROFILE
    assert 1 <= int(os.environ["ROS_DOMAIN_ID"]) <= 100
    assert env.library_path_ok()


def test_fastdds_profile_is_loopback_only():
    root = ET.parse(env.FASTDDS_LOCALHOST_PROFILE).getroot()
    assert root.find(".//f:metatrafficMulticastLocatorList", NS) is None
    assert root.find(".//f:defaultMulticastLocatorList", NS) is None
    part = root.find(".//f:participant[@is_default_profile='true']", NS)
    assert part.find("f:rtps/f:useBuiltinTransports", NS).text == "false"
    kinds = {t.find("f:transport_id", NS).text: t for t in root.iterfind(".//f:transport_descriptor", NS)}
    used = [t.text for t in part.iterfind("f:rtps/f:userTransports/f:transport_id", NS)]
    assert used and set(used) <= set(kinds)
    for tid in used:
        desc = kinds[tid]
        kind = desc.find("f:type", NS).text
        assert kind in ("SHM", "UDPv4")
        if kind == "UDPv4":
            assert [a.text for a in desc.iterfind("f:interfaceWhiteList/f:address", NS)] == ["127.0.0.1"]
    for addr in part.iterfind(".//f:address", NS):
        assert addr.text == "127.0.0.1"


def _udp_sockets(pid: str = "self") -> list[str]:
    """Local addresses of the UDP sockets process ``pid`` holds (from /proc; no traffic sent)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    local = []
    for table, family in ((f"/proc/{pid}/net/udp", 4), (f"/proc/{pid}/net/udp6", 6)):
        for line in Path(table).read_text().splitlines()[1:]:
            cols = line.split()
            if cols[9] not in inodes:
                continue
            hexaddr, hexport = cols[1].split(":")
            raw = bytes.fromhex(hexaddr)
            if family == 4:
                addr = socket.inet_ntop(socket.AF_INET, raw[::-1])
            else:
                raw = b"".join(raw[i:i + 4][::-1] for i in range(0, 16, 4))
                addr = socket.inet_ntop(socket.AF_INET6, raw)
            local.append(f"{addr}:{int(hexport, 16)}")
    return local


def test_dds_sockets_bind_loopback_only(ros_context, node_factory, spin):
    from std_msgs.msg import String

    node = node_factory("socket_probe", ros_context)
    node.create_publisher(String, "probe", 10)
    socks = _udp_sockets()
    assert socks, "the DDS participant opened no UDP socket (discovery runs over 127.0.0.1)"
    assert all(s.startswith("127.0.0.1:") for s in socks), socks


_DDS_VARS = ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTDDS_DEFAULT_PROFILES_FILE", "RMW_IMPLEMENTATION",
             "RAILPROF_DDS_SCOPE", *env.WIDENING_VARIABLES)
#: What a user may have in their shell: each must end confined in the default (local) scope.
USER_SETTINGS = [
    {},
    {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
    {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},
    {"ROS_AUTOMATIC_DISCOVERY_RANGE": "OFF"},
    {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT"},
    {"ROS_LOCALHOST_ONLY": "1"},
    {"ROS_STATIC_PEERS": "192.168.1.20;10.0.0.7"},
    {"ROS_DISCOVERY_SERVER": "10.0.0.1:11811"},
    {"FASTDDS_BUILTIN_TRANSPORTS": "LARGE_DATA"},
    {"FASTDDS_DEFAULT_PROFILES_FILE": "/somewhere/own.xml"},
    {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp", "RAILPROF_DDS_SCOPE": "LocalHost"},
]


def _confined(out: dict[str, str]) -> bool:
    return (out.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "SYSTEM_DEFAULT"
            and out.get("FASTDDS_DEFAULT_PROFILES_FILE") == str(env.FASTDDS_LOCALHOST_PROFILE)
            and out.get("RMW_IMPLEMENTATION") == "rmw_fastrtps_cpp"
            and not any(k in out for k in env.WIDENING_VARIABLES))


@pytest.mark.parametrize("user", USER_SETTINGS, ids=lambda u: ",".join(f"{k}={v}" for k, v in u.items()) or "unset")
def test_local_scope_is_confined_whatever_the_user_set(monkeypatch, user):
    for k in _DDS_VARS:
        monkeypatch.delenv(k, raising=False)
    for k, v in user.items():
        monkeypatch.setenv(k, v)
    out = env.prepare()
    assert _confined(out), out
    assert env.prepare() == out   # idempotent


def test_network_scope_leaves_dds_to_the_user(monkeypatch):
    for k in _DDS_VARS:
        monkeypatch.delenv(k, raising=False)
    monkeypatch.setenv("RAILPROF_DDS_SCOPE", "network")
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
    monkeypatch.setenv("ROS_STATIC_PEERS", "192.168.1.20")
    out = env.prepare()
    assert out["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"
    assert out["ROS_STATIC_PEERS"] == "192.168.1.20"
    assert "FASTDDS_DEFAULT_PROFILES_FILE" not in out


def test_domain_id(monkeypatch):
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert env.prepare(domain_id="auto")["ROS_DOMAIN_ID"] == "42"
    with pytest.raises(ValueError):
        env.prepare(domain_id=300)


def test_pick_domain_id_skips_a_domain_in_use():
    seed = 4242
    first = env.pick_domain_id(seed)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", env.rtps_discovery_port(first)))
        second = env.pick_domain_id(seed)
    assert second != first and 1 <= second <= 100


def test_interface_build_matches_the_sources():
    """The railprof_msgs installed in this venv was built from the .msg/.srv/.action files as
    they are now (the stamp hash of scripts/build_msgs.py)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("build_msgs", env.PROJECT_ROOT / "scripts" / "build_msgs.py")
    build_msgs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(build_msgs)
    assert build_msgs.up_to_date(env.venv_prefix(), build_msgs.inputs_digest()), (
        "railprof_msgs in the venv is stale: run `.venv/bin/python scripts/build_msgs.py`")
    env.require_ros()
    for src in ("msg", "srv", "action"):
        names = {p.stem for p in (env.MSG_PACKAGE_DIR / src).iterdir()}
        mod = importlib.import_module(f"railprof_msgs.{src}")
        assert names and all(hasattr(mod, n) for n in names), src


@pytest.mark.parametrize("user_range", [None, "LOCALHOST"], ids=["unset", "LOCALHOST"])
def test_node_set_binds_loopback_only_in_a_users_environment(tmp_path, user_range):
    """`railprof nodes` started from a user's shell (discovery range unset, or LOCALHOST as ROS 2's
    docs advise) binds UDP on 127.0.0.1 only. The computed settings are checked first, before any
    node starts, so a confinement failure cannot send traffic off the host."""
    user_env = {k: v for k, v in os.environ.items() if k not in _DDS_VARS}
    if user_range:
        user_env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = user_range
    probe = subprocess.run([sys.executable, "-c", "import json; from railprof_ros import env; "
                            "print(json.dumps(env.prepare()))"],
                           env=user_env, capture_output=True, text=True, timeout=60, check=True)
    computed = json.loads(probe.stdout.splitlines()[-1])
    assert _confined(computed), computed

    railprof = Path(sys.executable).parent / "railprof"
    proc = subprocess.Popen([str(railprof), "nodes", "--ros-args", "-p",
                             f"store_path:={tmp_path / 'campaign.sqlite3'}"],
                            env=user_env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        socks, stable_since, deadline = [], time.monotonic(), time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None:
            now = _udp_sockets(str(proc.pid))
            if now != socks:
                socks, stable_since = now, time.monotonic()
            elif socks and time.monotonic() - stable_since > 3.0:
                break
            time.sleep(0.2)
        assert proc.poll() is None, "railprof nodes exited early"
        assert socks, "the node set opened no UDP socket within 60 s"
        assert all(s.startswith("127.0.0.1:") for s in socks), socks
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
