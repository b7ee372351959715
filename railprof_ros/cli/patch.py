"""`railprof patch`: one contact patch (normal, tangential, wear, indices)."""

from __future__ import annotations

import json

from railprof_ros.cli._output import IMAGE



def cmd_patch(args) -> int:
    from railprof_core.contact.patch import analyse_patch, parse_creep, plot_patch
    from railprof_core.frames import parse_inclination
    from railprof_core.profiles import ProfileKind
    from railprof_core.profiles.resolve import load_profile

    analysis = analyse_patch(
        wheel=load_profile(args.wheel, ProfileKind.WHEEL) if args.wheel else None,
        rail=load_profile(args.rail, ProfileKind.RAIL) if args.rail else None,
        y_mm=args.y_mm, load_n=None if args.load_kn is None else 1e3 * args.load_kn,
        wheel_radius_mm=0.5 * args.wheel_diameter, inclination=parse_inclination(args.inclination),
        gauge_mm=args.gauge, flange_back_mm=args.flange_back, a_mm=args.a_mm, b_mm=args.b_mm,
        curvature_a_per_mm=args.curvature_a_per_mm, curvature_b_per_mm=args.curvature_b_per_mm, fn_n=args.fn_n,
        creep=parse_creep(args.creep), mu=args.mu, model=args.model, tangential=args.tangential, wear=args.wear,
        speed_kmh=args.speed_kmh, worn_material=args.material, g_pa=args.g_pa, nu=args.nu,
    )
    if args.plot:
        plot_patch(analysis, args.plot)
    out = analysis.to_dict()
    if args.json:
        print(json.dumps(out, indent=1))
    else:
        for key in ("a_mm", "b_mm", "p0_mpa", "approach_mm", "fx_n", "fy_n", "mz_nmm", "stick_fraction",
                    "wear_number_n", "fatigue_index", "n_contacts"):
            print(f"{key}: {out[key]:.6g}")
        print(f"max wear depth per pass: {max(r['depth_um'] for r in out['wear_depth_um_per_pass']):.4g} µm")
    return 0


def add_parsers(sub) -> None:
    """Register this module's subcommands."""
    pa = sub.add_parser("patch", help="one contact patch: normal contact, creep forces, stick/slip, wear, indices")
    pa.add_argument("--wheel", help="wheel: standard name or profile file (with --rail, --y-mm, --load-kn)")
    pa.add_argument("--rail", help="rail: standard name or profile file")
    pa.add_argument("--inclination", default="1/40", help="rail inclination 1/40, 1/20, 0, or none")
    pa.add_argument("--gauge", type=float, default=1435.0, help="track gauge (mm)")
    pa.add_argument("--flange-back", type=float, default=1360.0, help="flange-back spacing (mm)")
    pa.add_argument("--wheel-diameter", type=float, default=920.0, help="rolling-circle diameter (mm)")
    pa.add_argument("--y-mm", type=float, help="lateral displacement of the wheelset (mm); the left wheel is analysed")
    pa.add_argument("--load-kn", type=float, help="vertical wheel load (kN)")
    pa.add_argument("--a-mm", type=float, help="given ellipse: semi-axis along the rolling direction (mm)")
    pa.add_argument("--b-mm", type=float, help="given ellipse: lateral semi-axis (mm)")
    pa.add_argument("--curvature-a-per-mm", type=float, help="Hertz gap h = A·x² + B·y²: A (1/mm)")
    pa.add_argument("--curvature-b-per-mm", type=float, help="Hertz gap: B (1/mm)")
    pa.add_argument("--fn-n", type=float, help="normal force of a given ellipse or gap (N)")
    pa.add_argument("--creep", default="0,0,0", help="creepages XI,ETA,PHI_PER_MM of the wheel (default 0,0,0)")
    pa.add_argument("--mu", type=float, default=0.3, help="friction coefficient")
    pa.add_argument("--model", choices=("hertz", "kp"), default="hertz", help="normal contact: Hertz or Kik–Piotrowski")
    pa.add_argument("--tangential", choices=("fastsim", "kalker", "she", "polach"), default="fastsim")
    pa.add_argument("--wear", choices=("archard", "tgamma-u75v", "tgamma-usfd"), default="archard")
    pa.add_argument("--material", help="worn rail steel (U75V, R260, R350HT; default by wear law)")
    pa.add_argument("--speed-kmh", type=float, default=60.0, help="rolling speed (km/h)")
    pa.add_argument("--g-pa", type=float, default=82e9, help="shear modulus (Pa)")
    pa.add_argument("--nu", type=float, default=0.28, help="Poisson's ratio")
    pa.add_argument("--json", action="store_true", help="print the JSON result")
    pa.add_argument("--plot", help="write a PNG of the pressure, traction and stick/slip maps")
    pa.set_defaults(func=cmd_patch, outputs={"plot": IMAGE})
