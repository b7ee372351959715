"""The main job's wall time (issue 13 §5): `railprof advise` on the bundled sample campaign
(bags/sample_campaign: three curves, two campaigns), full mode (hindcast, calibration, intervals to
the limit for current, standard-template and recommended rails) or ``--quick``. Prints one JSON
object: mode, wall time, and per section the calibration factors and the three P50 intervals (days,
None beyond the horizon). Run: ``.venv/bin/python benchmarks/advise.py [--quick]``.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

from railprof_ros.cli import main


def run(quick: bool) -> dict:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        rc = main(["advise", "--out", out, "--no-progress", *(["--quick"] if quick else [])])
        wall = time.perf_counter() - t0
        doc = json.loads((Path(out) / "advice.json").read_text())
    sections = {}
    for s in doc["sections"]:
        if s.get("status") != "advised":
            continue
        cal = s["calibration"]
        sections[s["section_id"]] = {
            "calibrated": cal["calibrated"], "factor_high": cal["high"]["factor"], "factor_low": cal["low"]["factor"],
            **{f"interval_days_{k}": s["interval"][k]["days"] for k in ("current", "standard", "recommended")},
            "recommended_vs_standard": s["interval"]["recommended_vs_standard"],
        }
    return {"benchmark": "advise_sample_campaign", "mode": "quick" if quick else "full", "exit_status": rc,
            "wall_s": round(wall, 1), "sections": sections}


if __name__ == "__main__":
    print(json.dumps(run("--quick" in sys.argv[1:]), indent=1))
