"""Message <-> core conversion: round trips and every validation error (rosbags messages; the
same functions read rclpy messages, see test_nodes.py)."""
from __future__ import annotations

import numpy as np
import pytest

from railprof_core.campaign.sample import sample_campaign
from railprof_core.contact.diagnostics import diagnose_contact
from railprof_core.contact.geometry import Track, Wheelset
from railprof_core.frames import Side
from railprof_core.profiles import standard_profile
from railprof_ros import convert as cv

B = cv.RosbagsBuilder()


@pytest.fixture(scope="module")
def campaign():
    return sample_campaign(7)


def _rail_msg(campaign, **change):
    r = campaign.rails[0]
    m = cv.rail_to_msg(r, B, section=campaign.section(r.section_id))
    for k, v in change.items():
        setattr(m, k, v)
    return m


def test_round_trip_sample(campaign):
    sections = {s.section_id: s for s in campaign.sections}
    for s in campaign.sections:
        assert cv.section_from_msg(cv.section_to_msg(s, B)) == s
    r = campaign.rails[5]
    msg = cv.rail_to_msg(r, B, section=campaign.section(r.section_id))
    assert msg.role == (cv.HIGH if campaign.section(r.section_id).role(r.side).value == "high" else cv.LOW)
    conv = cv.rail_from_msg(msg, sections)
    back = conv.value
    assert (back.measurement_id, back.section_id, back.chainage_m, back.side) == (r.measurement_id, r.section_id,
                                                                                r.chainage_m, r.side)
    assert abs(back.time_s - r.time_s) < 1e-6 and conv.report is not None  # RAW: cleaned
    np.testing.assert_allclose(back.profile.y_mm, r.profile.y_mm)
    w = campaign.wheels[3]
    wb = cv.wheel_from_msg(cv.wheel_to_msg(w, B)).value
    assert (wb.vehicle, wb.wheelset, wb.side, wb.diameter_mm) == (w.vehicle, w.wheelset, w.side, w.diameter_mm)
    g = campaign.irregularities[2]
    gb = cv.irregularity_from_msg(cv.irregularity_to_msg(g, B), sections)
    np.testing.assert_array_equal(gb.cross_level_mm, g.cross_level_mm)
    assert gb.chainage_m[-1] == pytest.approx(g.chainage_m[-1])


def test_sample_sections_and_irregularities_through_the_store(campaign, tmp_path):
    """The store keeps the core records: the sample's sections come back equal, its track geometry
    channel for channel, with the message's wavelength band and device as store metadata."""
    from railprof_ros.store import CampaignStore

    sections = {s.section_id: s for s in campaign.sections}
    with CampaignStore(tmp_path / "c.sqlite3") as store:
        for s in campaign.sections:
            store.put_section(s)
        assert store.sections() == sorted(campaign.sections, key=lambda s: s.section_id)
        g = campaign.irregularities[2]
        msg = cv.irregularity_to_msg(g, B, device="TRC-1", band_m=(3.0, 25.0))
        assert store.add_irregularity(cv.irregularity_to_store(msg, cv.irregularity_from_msg(msg, sections))).stored
        (rec,) = store.irregularities(g.section_id)
        assert (rec.device, rec.min_wavelength_m, rec.max_wavelength_m) == ("TRC-1", 3.0, 25.0)
        for n in g.CHANNELS:
            np.testing.assert_array_equal(getattr(rec.irregularity, n), getattr(g, n))
        assert rec.irregularity.time_s == pytest.approx(g.time_s, abs=1e-6)
        back = cv.campaign_from_store(store, g.section_id)
        assert back.irregularities_of(g.section_id)[0].measurement_id == g.measurement_id


@pytest.mark.parametrize("change, words", [
    ({"side": 0}, "side is 0 (unset)"),
    ({"y_mm": np.zeros(0), "z_mm": np.zeros(0)}, "at least 4"),
    ({"z_mm": np.zeros(10)}, "they must pair up"),
    ({"measurement_id": ""}, "without measurement_id"),
    ({"section_id": "S9-NOWHERE"}, "unknown section 'S9-NOWHERE'"),
    ({"y_mm": np.linspace(-35, 35, 30_000), "z_mm": np.zeros(30_000)}, "more than the 20000 accepted"),
    ({"inclination": 1 / 5}, "inclination"),
    ({"chainage_m": float("nan")}, "chainage_m is nan"),
])
def test_rail_profile_errors(campaign, change, words):
    sections = {s.section_id: s for s in campaign.sections}
    with pytest.raises(cv.MessageError, match=words.replace("(", r"\(").replace(")", r"\)")):
        cv.rail_from_msg(_rail_msg(campaign, **change), sections)


def test_rail_profile_units_frame_and_nan(campaign):
    sections = {s.section_id: s for s in campaign.sections}
    m = _rail_msg(campaign)
    metres = _rail_msg(campaign, y_mm=np.asarray(m.y_mm) / 1000.0, z_mm=np.asarray(m.z_mm) / 1000.0)
    with pytest.raises(cv.MessageError, match="metres"):
        cv.rail_from_msg(metres, sections)
    z_up = _rail_msg(campaign, z_mm=-np.asarray(m.z_mm))
    with pytest.raises(cv.MessageError, match="track frame"):
        cv.rail_from_msg(z_up, sections)
    # RAW: a few dropouts are cleaned and reported; too many reject the scan; CLEANED must be finite
    z = np.asarray(m.z_mm).copy()
    z[::50] = np.nan
    conv = cv.rail_from_msg(_rail_msg(campaign, z_mm=z), sections, dropouts=True)
    assert conv.report.nonfinite_removed == np.isnan(z).sum()
    assert cv.dropout_note(conv) == f"{np.isnan(z).sum()} laser dropout(s) (NaN z) dropped"
    with pytest.raises(cv.MessageError, match=r"z_mm\[0\] is nan .*only a RAW profile on a profile topic"):
        cv.rail_from_msg(_rail_msg(campaign, z_mm=z), sections)  # a service request: no dropouts
    z[::3] = np.nan
    with pytest.raises(cv.MessageError, match="unusable"):
        cv.rail_from_msg(_rail_msg(campaign, z_mm=z), sections, dropouts=True)
    with pytest.raises(cv.MessageError, match="NaN or inf"):
        cv.rail_from_msg(_rail_msg(campaign, z_mm=z, stage=cv.CLEANED), sections)


def test_wheel_and_section_errors(campaign):
    w = cv.wheel_to_msg(campaign.wheels[0], B)
    w.diameter_mm = 0.84
    with pytest.raises(cv.MessageError, match="metres"):
        cv.wheel_from_msg(w)
    w = cv.wheel_to_msg(campaign.wheels[0], B)
    w.z_mm = -np.asarray(w.z_mm)
    with pytest.raises(cv.MessageError, match="no flange below the tread"):
        cv.wheel_from_msg(w)
    s = cv.section_to_msg(campaign.sections[0], B)
    s.track_type = 0
    with pytest.raises(cv.MessageError, match="track_type"):
        cv.section_from_msg(s)
    s = cv.section_to_msg(campaign.sections[0], B)
    s.end_chainage_m += 30.0
    with pytest.raises(cv.MessageError, match="add up to"):
        cv.section_from_msg(s)
    g = cv.irregularity_to_msg(campaign.irregularities[0], B)
    g.cross_level_mm = np.asarray(g.cross_level_mm)[:-1]
    with pytest.raises(cv.MessageError, match="one non-zero length"):
        cv.irregularity_from_msg(g)


def test_service_slots():
    p = standard_profile("60E1")
    msg = B("railprof_msgs/msg/RailProfile", header=cv.header(B, 0.0), measurement_id="", section_id="",
            chainage_m=0.0, side=0, role=0, stage=cv.TARGET, y_mm=p.y_mm, z_mm=p.z_mm, inclination=0.0,
            nominal_profile="60E1", device="")
    assert cv.rail_from_msg(msg, slot=Side.RIGHT).value.side is Side.RIGHT
    msg.side = cv.LEFT
    with pytest.raises(cv.MessageError, match="swapped"):
        cv.rail_from_msg(msg, slot=Side.RIGHT)


def test_diagnosis_message_matches_core():
    w, r = standard_profile("S1002"), standard_profile("60E1")
    d = diagnose_contact(Wheelset(w, w, 1360.0, 460.0, 460.0), Track(r, r, 1435.0, 0.025))
    m = cv.diagnosis_to_msg(d, B, section_id="T", limits=cv.DiagnosticLimits(jump_mm=5.0))
    assert m.equivalent_conicity == d.equivalent_conicity
    np.testing.assert_array_equal(m.rrd_mm, d.table.rrd_mm)
    assert m.max_contact_jump_mm == d.jump.size_mm > 5.0
    assert m.flags & 2 and any("contact-point jump" in s for s in m.warnings)
    assert 0.0 < m.flange_clearance_mm < 20.0
