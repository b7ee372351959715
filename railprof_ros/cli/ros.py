"""`railprof bag`, `replay`, `nodes`: the ROS 2 layer (rclpy imported lazily)."""

from __future__ import annotations

import argparse
import json

from railprof_ros.cli._output import DIR


def cmd_bag_info(args) -> int:
    from railprof_ros.bags import bag_info, format_info

    info = bag_info(args.bag)
    print(json.dumps(info, indent=1) if args.json else format_info(info))
    return 0


def cmd_bag_make_sample(args) -> int:
    from railprof_ros.bags import make_sample

    for storage, path in make_sample(args.out, args.seed).items():
        print(f"{storage}: {path}")
    return 0


def cmd_replay(args) -> int:
    from railprof_ros import env

    env.require_ros()
    from railprof_ros.replay import NotAcknowledged, main_replay

    res = main_replay(args.bag, args.rate, args.topics, args.wait_subscribers)
    print(json.dumps({"published": res.published, "per_topic": res.per_topic, "wall_s": round(res.wall_s, 3),
                      "all_acked": res.all_acked, "unacked": res.unacked}))
    if res.unacked:
        raise NotAcknowledged(f"{res.unacked} of {res.published} messages were not acknowledged (on "
                              f"{', '.join(res.unacked_topics)}: no subscriber, or no ack within 10 s); is "
                              "`railprof nodes` running on this host?")
    return 0


def cmd_nodes(args) -> int:
    from railprof_ros import env

    env.require_ros()
    from railprof_ros.nodes import run_all

    run_all(None if args.ros_args is None else ["--ros-args", *args.ros_args])
    return 0


def add_parsers(sub) -> None:
    """Register this module's subcommands."""
    b = sub.add_parser("bag", help="rosbag2 campaigns: info, make-sample")
    bsub = b.add_subparsers(dest="bag_command", required=True)
    bi = bsub.add_parser("info", help="summarise a bag (topics, counts, QoS, sections, campaigns)")
    bi.add_argument("bag", help="bag directory (MCAP or sqlite3)")
    bi.add_argument("--json", action="store_true")
    bi.set_defaults(func=cmd_bag_info)
    bm = bsub.add_parser("make-sample", help="regenerate the sample campaign bags (MCAP and sqlite3)")
    bm.add_argument("--out", default="bags", help="directory to write sample_campaign[_sqlite3] into")
    bm.add_argument("--seed", type=int, default=7)
    bm.set_defaults(func=cmd_bag_make_sample, outputs={"out": DIR})
    rp = sub.add_parser("replay", help="republish a bag onto the live topics with its timing and QoS")
    rp.add_argument("bag")
    rp.add_argument("--rate", type=float, default=1.0, help="speed factor (0: as fast as possible)")
    rp.add_argument("--topics", nargs="+", help="only these topics")
    rp.add_argument("--wait-subscribers", type=int, default=1,
                    help="wait (up to 10 s) for this many subscribers per topic before starting")
    rp.set_defaults(func=cmd_replay)
    nd = sub.add_parser("nodes", help="run the whole node set in one process (MultiThreadedExecutor)")
    nd.add_argument("--ros-args", dest="ros_args", nargs=argparse.REMAINDER, default=None,
                    help="ROS arguments for every node, e.g. --ros-args -p store_path:=campaign.sqlite3")
    nd.set_defaults(func=cmd_nodes)
