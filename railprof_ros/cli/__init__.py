"""The `railprof` command: one module per command group, each with ``add_parsers(sub)``.

Core commands run without ROS; ROS commands import rclpy lazily. Errors raised on purpose
(:class:`~railprof_core.errors.RailprofError`) print one line and exit 2.
"""

from __future__ import annotations

import argparse
import sys

from railprof_core import __version__
from railprof_core.errors import RailprofError
from railprof_ros.cli import advise, campaign, dynamics, geometry, optimise, patch, ros, wear
from railprof_ros.cli.advise import SAMPLE_BAG

__all__ = ["SAMPLE_BAG", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="railprof", description="Rail re-profiling advice: contact, wear, optimisation, ROS 2 nodes.")
    p.add_argument("--version", action="version", version=f"railprof {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for group in (geometry, patch, dynamics, wear, optimise, advise, campaign, ros):
        group.add_parsers(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except RailprofError as exc:
        print(f"railprof: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 0
