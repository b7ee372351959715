"""The `railprof` command: one module per command group, each with ``add_parsers(sub)``.

Core commands run without ROS; ROS commands import rclpy lazily. Errors raised on purpose
(:class:`~railprof_core.errors.RailprofError`) print one line and exit 2.
"""

from __future__ import annotations

import argparse
import sys

from railprof_core import __version__
from railprof_core.errors import RailprofError
from railprof_ros.cli import advise, campaign, dynamics, geometry, hindcast, optimise, patch, ros, wear
from railprof_ros.cli._output import check_outputs
from railprof_ros.cli.advise import SAMPLE_BAG

__all__ = ["SAMPLE_BAG", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="railprof", description="Rail re-profiling advice: contact, wear, optimisation, ROS 2 nodes.")
    p.add_argument("--version", action="version", version=f"railprof {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for group in (geometry, patch, dynamics, wear, optimise, advise, hindcast, campaign, ros):
        group.add_parsers(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        check_outputs(args)
        return args.func(args)
    except RailprofError as exc:
        text = " ".join(line.strip() for line in str(exc).splitlines())  # one line, whatever the message
        print(f"railprof: error: {text}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
    except OSError as exc:  # a path the checks up front could not foresee (full disk, lost permission, ...)
        where = f" {exc.filename}" if exc.filename else ""
        print(f"railprof: error: cannot access{where}: {exc.strerror or exc}; check the path and its permissions",
              file=sys.stderr)
        return 2
