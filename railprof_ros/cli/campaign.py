"""`railprof campaign import|export`: measurement files <-> the campaign store (no ROS runtime)."""

from __future__ import annotations

import json


def cmd_import(args) -> int:
    from railprof_ros.manifest import import_campaign
    from railprof_ros.store import open_store

    with open_store(args.store) as store:
        summary = import_campaign(args.manifest, store, args.sections, args.irregularities)
    if args.json:
        print(json.dumps(summary.to_dict(), indent=1))
    else:
        print(f"{args.store}: section(s) {', '.join(summary.sections) or 'none'} written (new or updated), "
              f"{len(summary.stored)} measurement(s) stored, {len(summary.duplicates)} already stored, "
              f"{len(summary.conflicts)} in conflict (kept as stored)")
        for mid in summary.conflicts:
            print(f"  conflict: {mid} was stored before with other content; the stored version is kept")
    return 0


def cmd_export(args) -> int:
    from pathlib import Path

    from railprof_ros.manifest import export_campaign
    from railprof_ros.store import open_store
    from railprof_core.errors import ParameterError

    if not Path(args.store).is_file():
        raise ParameterError(f"{args.store}: no such campaign store")
    with open_store(args.store) as store:
        counts = export_campaign(store, args.out)
    print(json.dumps(counts) if args.json else
          f"wrote {args.out}/manifest.csv ({counts['measurements']} measurements), sections.csv "
          f"({counts['sections']})" + (f", irregularities.csv ({counts['irregularities']})" if counts["irregularities"]
                                       else "; no irregularities"))
    return 0


def add_parsers(sub) -> None:
    """Register this module's subcommands."""
    c = sub.add_parser("campaign", help="measurement files (manifest, sections.csv) <-> campaign store")
    csub = c.add_subparsers(dest="campaign_command", required=True)
    im = csub.add_parser("import", help="store the files a manifest lists (then: railprof advise STORE)")
    im.add_argument("manifest", help="manifest CSV (kind,file,section_id,side,chainage_m,measured_at,vehicle,...)")
    im.add_argument("--store", required=True, help="campaign store file (created if new)")
    im.add_argument("--sections", help="sections CSV (default: sections.csv next to the manifest)")
    im.add_argument("--irregularities", help="irregularities CSV (default: irregularities.csv there, if any)")
    im.add_argument("--json", action="store_true")
    im.set_defaults(func=cmd_import)
    ex = csub.add_parser("export", help="write a store back as manifest.csv, sections.csv and profile files")
    ex.add_argument("store", help="campaign store file")
    ex.add_argument("--out", required=True, help="directory to write into")
    ex.add_argument("--json", action="store_true")
    ex.set_defaults(func=cmd_export)
