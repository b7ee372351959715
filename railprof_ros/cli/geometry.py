"""`railprof contact`, `conicity`, `profile show`, `demo`: contact geometry and profiles."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from railprof_core.errors import ParameterError
from railprof_ros.cli._output import DIR, IMAGE


DEMO_DATA = Path(__file__).resolve().parents[2] / "tests" / "data" / "reference"


def _contact_setup(args):
    """Wheelset and Track from the `contact` options."""
    from railprof_core.contact.geometry import Track, Wheelset
    from railprof_core.frames import parse_inclination
    from railprof_core.profiles import ProfileKind
    from railprof_core.profiles.resolve import load_profile

    wl = load_profile(args.wheel, ProfileKind.WHEEL)
    wr = load_profile(args.wheel_right, ProfileKind.WHEEL) if args.wheel_right else wl
    rl = load_profile(args.rail, ProfileKind.RAIL)
    rr = load_profile(args.rail_right, ProfileKind.RAIL) if args.rail_right else rl
    d_right = args.wheel_diameter_right or args.wheel_diameter
    wheelset = Wheelset(wl, wr, args.flange_back, 0.5 * args.wheel_diameter, 0.5 * d_right)
    track = Track(rl, rr, args.gauge, parse_inclination(args.inclination))
    return wheelset, track


def cmd_contact(args) -> int:
    from railprof_core.contact.diagnostics import diagnose_contact

    wheelset, track = _contact_setup(args)
    diag = diagnose_contact(wheelset, track, args.y_max, args.dy, args.yaw_mrad * 1e-3, roll=not args.no_roll)
    if args.plot:
        from railprof_core.plots import plot_contact

        plot_contact(diag, wheelset, track, args.plot, f"{wheelset.left.name} on {track.left.name}")
    if args.json:
        print(json.dumps(diag.to_dict(), indent=1))
    else:
        t = diag.table
        print(f"wheel {wheelset.left.name} / {wheelset.right.name} on rail {track.left.name} / {track.right.name}")
        print(f"equivalent conicity (EN 15302, 3 mm): {diag.equivalent_conicity:.4f}")
        j = diag.jump
        print(f"largest contact jump: {j.size_mm:.2f} mm ({j.side} {j.surface}, y {j.y_from_mm:+.1f} -> {j.y_to_mm:+.1f} mm)")
        for y in (-10.0, -5.0, -3.0, 0.0, 3.0, 5.0, 10.0):
            i = int(np.argmin(np.abs(t.y_mm - y)))
            if abs(t.y_mm[i] - y) < 1e-6:
                print(f"  y {y:+6.1f} mm  Δr {t.rrd_mm[i]:+8.3f} mm  roll {t.roll_rad[i] * 1e3:+7.3f} mrad")
    return 0


def cmd_conicity(args) -> int:
    from railprof_core.contact.conicity import equivalent_conicity_curve

    y, rrd = _read_rrd(Path(args.rrd), args.y_min, args.dy)
    curve = equivalent_conicity_curve(y, rrd, None, r0_mm=0.5 * args.wheel_diameter, method=args.method)
    if args.json:
        print(json.dumps({
            "equivalent_conicity": _finite(curve.at(3.0)) if curve.amplitude_mm[-1] >= 3.0 else None,
            "equivalent_conicity_curve": [
                {"amplitude_mm": float(a), "conicity": _finite(c)} for a, c in zip(curve.amplitude_mm, curve.conicity)
            ],
            "method": args.method,
        }, indent=1))
    else:
        for a, c in zip(curve.amplitude_mm, curve.conicity):
            print(f"amplitude {a:5.2f} mm   tan γe {c:.4f}")
    return 0


def _finite(v) -> float | None:
    v = float(v)
    return v if np.isfinite(v) else None


def _read_rrd(path: Path, y_min: float, dy: float) -> tuple[np.ndarray, np.ndarray]:
    """Δr from a file: two columns (y, Δr in mm; comma or whitespace) or one column on a grid."""
    from railprof_core.budget import POINTS, read_text

    lines = read_text(path, "Δr file").splitlines()
    POINTS.check(len(lines), f"Δr file {str(path)!r}", "give fewer lines")
    rows = []
    for n, line in enumerate(lines, 1):
        line = line.split("#")[0].strip()
        if not line:
            continue
        parts = line.replace(",", " ").replace(";", " ").split()
        try:
            rows.append([float(p) for p in parts])
        except ValueError:
            raise ParameterError(f"{path}:{n}: {line!r} is not numeric") from None
    widths = {len(r) for r in rows}
    if not rows or len(widths) != 1 or widths.pop() not in (1, 2):
        raise ParameterError(f"{path}: expected one or two numeric columns on every line (y, Δr in mm)")
    data = np.array(rows)
    if data.shape[1] == 2:
        return data[:, 0], data[:, 1]
    return y_min + dy * np.arange(data.shape[0]), data[:, 0]


def cmd_profile_show(args) -> int:
    from railprof_core.profiles.report import profile_report

    region = None
    if args.align_region:
        try:
            region = tuple(float(v) for v in args.align_region.split(","))
        except ValueError:
            region = ()
        if len(region) != 2:
            raise ParameterError(f"--align-region {args.align_region!r} must be two numbers 'Y0,Y1' in mm")
    report = profile_report(args.profile, nominal=args.nominal, plot=args.plot, align_region_mm=region)
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        for k, v in report.items():
            if k != "cleaning":
                print(f"{k}: {v}")
        print("cleaning:", json.dumps(report["cleaning"]))
    return 0


def cmd_demo(args) -> int:
    from railprof_core.demo import run_demo

    summary = run_demo(Path(args.out), Path(args.data))
    print(json.dumps(summary, indent=1))
    return 0


def add_parsers(sub) -> None:
    """Register this module's subcommands."""
    c = sub.add_parser("contact", help="rigid wheel–rail contact geometry, Δr and EN 15302 conicity")
    c.add_argument("--wheel", required=True, help="standard name (S1002, LM, LMA, cone-1/40) or profile file")
    c.add_argument("--wheel-right", help="right wheel if different (default: the left one)")
    c.add_argument("--rail", required=True, help="standard name (60E1, CHN60, 54E1, 49E1) or profile file")
    c.add_argument("--rail-right", help="right rail if different")
    c.add_argument("--inclination", default="1/40", help="rail inclination 1/40, 1/20, 0, or none (data include it)")
    c.add_argument("--gauge", type=float, default=1435.0, help="track gauge at 14 mm below the running surface (mm)")
    c.add_argument("--flange-back", type=float, default=1360.0, help="flange-back spacing (mm)")
    c.add_argument("--wheel-diameter", type=float, default=920.0, help="rolling-circle diameter (mm)")
    c.add_argument("--wheel-diameter-right", type=float, help="right wheel diameter if different (mm)")
    c.add_argument("--y-max", type=float, default=20.0, help="largest lateral displacement (mm)")
    c.add_argument("--dy", type=float, default=0.1, help="displacement step (mm)")
    c.add_argument("--yaw-mrad", type=float, default=0.0, help="wheelset yaw angle (mrad)")
    c.add_argument("--no-roll", action="store_true",
                   help="keep the wheelset level (the convention of the EN 15302 reference results)")
    c.add_argument("--json", action="store_true", help="print the JSON result")
    c.add_argument("--plot", help="write a PNG of Δr, contact angles and contact positions")
    c.set_defaults(func=cmd_contact, outputs={"plot": IMAGE})

    k = sub.add_parser("conicity", help="EN 15302 equivalent conicity from a given Δr function")
    k.add_argument("--rrd", required=True, help="file: two columns y, Δr (mm), or one column on the --y-min/--dy grid")
    k.add_argument("--y-min", type=float, default=-6.8, help="first y of a one-column file (mm)")
    k.add_argument("--dy", type=float, default=0.1, help="grid step of a one-column file (mm)")
    k.add_argument("--wheel-diameter", type=float, default=920.0, help="nominal rolling-circle diameter (mm)")
    k.add_argument("--method", choices=("en15302", "regression"), default="en15302")
    k.add_argument("--json", action="store_true")
    k.set_defaults(func=cmd_conicity)

    pr = sub.add_parser("profile", help="profile files: show")
    psub = pr.add_subparsers(dest="profile_command", required=True)
    s = psub.add_parser("show", help="parse, clean and summarise a profile; wear against a nominal rail")
    s.add_argument("profile", help="profile file or standard name")
    s.add_argument("--nominal", help="nominal rail (e.g. 60E1) to measure wear against")
    s.add_argument("--align-region", help="lateral range 'Y0,Y1' (mm, nominal frame) fitted for alignment; default the field side")
    s.add_argument("--plot", help="write a PNG of the profile (and nominal)")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_profile_show, outputs={"plot": IMAGE})

    d = sub.add_parser("demo", help="the main job on the bundled sample data; writes JSON and PNG to --out")
    d.add_argument("--out", default="out")
    d.add_argument("--data", default=str(DEMO_DATA), help="reference data folder (default: the bundled one)")
    d.set_defaults(func=cmd_demo, outputs={"out": DIR})
