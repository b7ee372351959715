"""Process environment for real ROS 2 (rclpy from the PyPI wheels) inside the project venv.

Import this module (or call :func:`prepare`) before ``rclpy`` is imported. Nothing has to be
sourced by hand:

* ``AMENT_PREFIX_PATH`` gets the venv prefix prepended, so the ament index finds the rmw
  implementation, the message packages from the wheels and ``railprof_msgs`` built into the venv.
* ``RMW_IMPLEMENTATION`` defaults to ``rmw_fastrtps_cpp`` (the one the wheels ship).
* DDS scope: unless ``RAILPROF_DDS_SCOPE=network``, DDS is confined to this machine whatever the
  caller's environment says: the shipped Fast DDS profile ``config/fastdds_localhost.xml`` (shared
  memory + UDP bound to 127.0.0.1, unicast discovery to 127.0.0.1, no multicast, built-in
  transports off) with ``ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT``, which lets that profile
  govern alone, and ``RMW_IMPLEMENTATION=rmw_fastrtps_cpp`` (the profile is Fast DDS's). Variables
  that would widen it are removed (:data:`WIDENING_VARIABLES`: static peers, a discovery server,
  Fast DDS's built-in transport choice, the legacy ``ROS_LOCALHOST_ONLY``) and a user's own
  profile file is replaced. Why never ``LOCALHOST``: for LOCALHOST (and SUBNET) rmw_fastrtps
  appends its own unrestricted UDPv4 transport, which binds sockets on 0.0.0.0 and on every
  interface address (measured here: the node listened on eth0). ``RAILPROF_DDS_SCOPE=network`` is
  the one way out: then the DDS variables are left as the user set them.
* ``ROS_DOMAIN_ID`` is left alone unless asked for (``domain_id=...`` or ``"auto"`` for a
  per-run id derived from the pid, probing for a domain nobody on this host is using).

The wheels' ``ros_wheels_bootstrapper.pth`` re-executes Python with ``LD_LIBRARY_PATH`` set;
:func:`ensure_library_path` does the same for an interpreter that missed it (entry points call it).
"""
from __future__ import annotations

import errno
import os
import socket
import sys
from pathlib import Path

#: Repository root (the package is installed editable; ``config/`` and ``msg_defs/`` live there).
PROJECT_ROOT = Path(__file__).resolve().parent.parent
#: Fast DDS profile keeping traffic on the host.
FASTDDS_LOCALHOST_PROFILE = PROJECT_ROOT / "config" / "fastdds_localhost.xml"
#: Source of truth of the wire contract (read by rosbags, built by scripts/build_msgs.sh).
MSG_PACKAGE_DIR = PROJECT_ROOT / "msg_defs" / "railprof_msgs"

_BOOTSTRAP_GUARD = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"
# Domain ids 1..100 stay clear of the Linux ephemeral port range with the default RTPS port mapping.
_DOMAIN_LO, _DOMAIN_HI = 1, 100


def venv_prefix() -> Path:
    """The prefix the ROS wheels and railprof_msgs are installed into (the running venv)."""
    return Path(sys.prefix)


def _prepend_path(var: str, entry: str) -> None:
    parts = [p for p in os.environ.get(var, "").split(os.pathsep) if p]
    if entry not in parts:
        os.environ[var] = os.pathsep.join([entry, *parts])


def rtps_discovery_port(domain_id: int, participant_id: int = 0) -> int:
    """Unicast discovery port of a participant (RTPS 2.x default port mapping: PB=7400, DG=250)."""
    return 7400 + 250 * domain_id + 10 + 2 * participant_id


def port_in_use(port: int) -> bool:
    """Whether a UDP port on 127.0.0.1 is bound by another socket (a DDS participant's)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError as exc:
            return exc.errno == errno.EADDRINUSE
    return False


def pick_domain_id(seed: int | None = None) -> int:
    """A domain id for this run: derived from ``seed`` (default: the pid), skipping domains whose
    first participant's discovery port is already bound on this host (another run is using it)."""
    seed = os.getpid() if seed is None else seed
    span = _DOMAIN_HI - _DOMAIN_LO + 1
    start = seed % span
    for k in range(span):
        d = _DOMAIN_LO + (start + k) % span
        if not port_in_use(rtps_discovery_port(d)):
            return d
    return _DOMAIN_LO + start


#: Variables through which the caller's environment could widen DDS beyond this host; removed in
#: the local scope.
WIDENING_VARIABLES = ("ROS_STATIC_PEERS", "ROS_LOCALHOST_ONLY", "ROS_DISCOVERY_SERVER",
                      "ROS_SUPER_CLIENT", "FASTDDS_BUILTIN_TRANSPORTS",
                      "FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_ENVIRONMENT_FILE")


def localhost_settings() -> dict[str, str]:
    """The variables that confine DDS to this machine (see the module docstring)."""
    if not FASTDDS_LOCALHOST_PROFILE.is_file():
        from railprof_core.errors import RailprofError
        raise RailprofError(f"the Fast DDS profile {FASTDDS_LOCALHOST_PROFILE} that keeps DDS on this "
                            "machine is missing: reinstall railprof, or set RAILPROF_DDS_SCOPE=network "
                            "and configure DDS yourself")
    return {"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp",
            "FASTDDS_DEFAULT_PROFILES_FILE": str(FASTDDS_LOCALHOST_PROFILE),
            "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT"}


def dds_scope() -> str:
    """``"network"`` when ``RAILPROF_DDS_SCOPE=network``, else ``"localhost"``."""
    scope = os.environ.get("RAILPROF_DDS_SCOPE", "localhost").strip().lower()
    return "network" if scope == "network" else "localhost"


def prepare(*, localhost: bool | None = None, domain_id: int | str | None = None,
            force: bool = False) -> dict[str, str]:
    """Set the environment rclpy and Fast DDS read. Idempotent; call before importing rclpy.

    ``localhost``: confine DDS to this host (default: yes unless ``RAILPROF_DDS_SCOPE=network``);
    confinement overrides whatever DDS variables the caller set.
    ``domain_id``: an int, ``"auto"`` (:func:`pick_domain_id` unless already set) or None (leave).
    ``force``: with ``"auto"``, pick a fresh domain even when ``ROS_DOMAIN_ID`` is set (tests).
    Returns the ROS/DDS variables as now set.
    """
    prefix = str(venv_prefix())
    _prepend_path("AMENT_PREFIX_PATH", prefix)
    os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")

    if localhost is None:
        localhost = dds_scope() == "localhost"
    if localhost:
        for k in WIDENING_VARIABLES:
            os.environ.pop(k, None)
        os.environ.update(localhost_settings())

    if domain_id == "auto":
        if force or "ROS_DOMAIN_ID" not in os.environ:
            os.environ["ROS_DOMAIN_ID"] = str(pick_domain_id())
    elif domain_id is not None:
        d = int(domain_id)
        if not 0 <= d <= 232:
            raise ValueError(f"ROS_DOMAIN_ID must be in 0..232, got {d}")
        os.environ["ROS_DOMAIN_ID"] = str(d)

    keys = ("AMENT_PREFIX_PATH", "RMW_IMPLEMENTATION", "ROS_AUTOMATIC_DISCOVERY_RANGE",
            "FASTDDS_DEFAULT_PROFILES_FILE", "ROS_DOMAIN_ID", *WIDENING_VARIABLES)
    return {k: os.environ[k] for k in keys if k in os.environ}


def library_path_ok() -> bool:
    """True when the venv's ``lib`` is on ``LD_LIBRARY_PATH`` (needed before the process starts)."""
    lib = str(venv_prefix() / "lib")
    return lib in os.environ.get("LD_LIBRARY_PATH", "").split(os.pathsep)


def ensure_library_path() -> None:
    """Re-execute this interpreter with the venv's ROS library dirs on ``LD_LIBRARY_PATH`` if the
    wheels' ``.pth`` bootstrap did not (e.g. its guard variable leaked in from another venv)."""
    if library_path_ok():
        return
    site = venv_prefix() / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"
    dirs = [str(venv_prefix() / "lib"), *(str(p) for p in sorted(site.glob("ros_*.libs")) if p.is_dir())]
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(dirs + [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p])
    env[_BOOTSTRAP_GUARD] = "1"
    os.execve(sys.executable, sys.orig_argv, env)


def msgs_available() -> bool:
    """True when the generated ``railprof_msgs`` Python package can be imported."""
    import importlib.util
    return importlib.util.find_spec("railprof_msgs") is not None


def require_ros() -> None:
    """Raise a :class:`~railprof_core.errors.RailprofError` saying how to fix a missing ROS 2
    runtime or interface build (for the CLI and node entry points, before importing rclpy)."""
    import importlib.util

    from railprof_core.errors import RailprofError

    if importlib.util.find_spec("rclpy") is None:
        raise RailprofError("rclpy is not installed: run `make test` (or `pip install -e '.[ros]'` "
                            "in the venv), or source a ROS 2 installation (docs/ros.md)")
    if not msgs_available():
        raise RailprofError("the railprof_msgs interface package is not built: run "
                            "`.venv/bin/python scripts/build_msgs.py` (make does it), or build it "
                            "with colcon in your ROS 2 workspace (docs/ros.md)")


prepare()
