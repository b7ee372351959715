"""Issue 14 §2: the European set-up (gauge 1435 mm, flange back 1360 mm, a measured S1002-class
MiniProf wheel on 60E1 at 1:40): the displacement range follows the pair's flangeway clearance and
flange-climb limit, and the optimiser gives a design that only removes metal. (The advice on a
campaign of the real MiniProf files: tests/test_campaign_import.py.)"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from railprof_core.contact.diagnostics import flange_limits
from railprof_core.contact.geometry import Track, Wheelset
from railprof_core.frames import Side
from railprof_core.profiles import read_profile, standard_profile
from railprof_ros.cli import main

WHEEL = Path(__file__).parent / "data" / "reference" / "miniprof" / "Car7216_0001r.whl"


@pytest.mark.parametrize("wheel, flange_back, rail, clearance, climb", [
    (WHEEL, 1360.0, "60E1", 5.25, 9.0),     # the measured wheel: its flange is worn thinner
    ("S1002", 1360.0, "60E1", 6.5, 10.0),
    ("S1002", 1360.0, "54E1", 6.25, 10.0),
    ("LM", 1353.0, "CHN60", 9.25, 12.5),    # seed 000's Chinese metro pair
])
def test_flangeway_clearance_and_flange_climb_limit(wheel, flange_back, rail, clearance, climb):
    w = read_profile(wheel) if isinstance(wheel, Path) else standard_profile(wheel)
    r = standard_profile(rail)
    ws, track = Wheelset(w, w, flange_back, 460.0, 460.0), Track(r, r, 1435.0, 1 / 40)
    for side in (Side.LEFT, Side.RIGHT):  # symmetric pair: the same both ways
        limits = flange_limits(ws, track, side)
        assert (limits.clearance_mm, limits.climb_mm) == (clearance, climb)


def test_european_optimise_with_a_measured_miniprof_wheel(capsys):
    """The issue's command (it stopped with "the start design cannot be evaluated"), with a short
    evaluation budget: the range ends at the pair's flange-climb limit (9 mm, not 20 mm) and the
    design lies on or below the rails everywhere."""
    argv = ["optimise", "--wheel-left", str(WHEEL), "--wheel-right", str(WHEEL), "--rail-low", "60E1",
            "--rail-high", "60E1", "--curve-radius", "650", "--cant-mm", "120", "--target", "reference:S1002/60E1",
            "--control-points", "8", "--seed", "1", "--max-evaluations", "80", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["inputs"]["flange_back_mm"] == 1360.0 and out["inputs"]["gauge_mm"] == 1435.0
    assert out["y_mm"][0] == 0.0 and out["y_mm"][-1] == 9.0
    assert np.all(np.isfinite(out["rrd_mm_before"])) and np.all(np.isfinite(out["rrd_mm_after"]))
    assert out["objective"] <= out["objective_before"]
    rail = standard_profile("60E1")
    for role in ("low", "high"):
        r = out["rails"][role]
        y, z = np.array(r["profile"]["y_mm"]), np.array(r["profile"]["z_mm"])
        assert r["min_clearance_to_current_mm"] >= 0.0 and np.all(z >= rail.z(y) - 1e-9)  # no metal added
        assert 0.0 <= r["max_removal_mm"] <= 1.0 + 1e-6


def test_european_wheelset_in_simulate(capsys):
    """`simulate --flange-back 1360`: on R650 at 80 km/h the measured wheels run against their flanges,
    at the pair's flangeway clearance (5.25 mm) and short of its flange-climb limit (9 mm)."""
    argv = ["simulate", "--vehicle", "metro-b", "--wheel", str(WHEEL), "--rail", "60E1", "--curve-radius", "650",
            "--cant-mm", "120", "--curve-length", "40", "--transition-length", "30", "--tangent-length", "15",
            "--speed-kmh", "80", "--dt", "2e-4", "--flange-back", "1360", "--json"]
    assert main(argv) == 0
    out = json.loads(capsys.readouterr().out)
    assert all(4.5 < y < 5.25 + 0.5 for y in out["max_lateral_displacement_mm"])
    assert out["diagnostics"]["out_of_table"] == 0
    assert main([*argv[:-2], "1500", "--json"]) == 2
    assert "flange-back spacing 1500.0 mm" in capsys.readouterr().err
