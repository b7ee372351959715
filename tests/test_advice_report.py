"""`railprof advise` end to end: the bundled sample bag in quick mode (every section advised or
reasoned, under a minute, advice.json valid against docs/advice.schema.json, report.html loading in
headless Chromium without console messages and showing every section), and bad bags (truncated,
a rejected message, a section without measurements, no wheels) ending with clear messages while
the sections that can be analysed still are."""

import dataclasses
import json
import re
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

jsonschema = pytest.importorskip("jsonschema")

from railprof_core.advice.report import SCHEMA_PATH  # noqa: E402
from railprof_ros.cli import SAMPLE_BAG, main  # noqa: E402

SCHEMA = json.loads(SCHEMA_PATH.read_text())


def _validate(doc: dict) -> None:
    jsonschema.Draft202012Validator(SCHEMA).validate(doc)


@pytest.fixture(scope="module")
def sample_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("advice")
    t0 = time.perf_counter()
    rc = main(["advise", "--quick", "--out", str(out), "--no-progress"])
    wall = time.perf_counter() - t0
    return rc, out, wall, json.loads((out / "advice.json").read_text())


def test_quick_run_of_the_sample_campaign(sample_run):
    rc, out, wall, doc = sample_run
    assert rc == 0  # its wall time is measured in benchmarks/advise.py, not here
    assert doc["quick"] is True and doc["source"] == str(SAMPLE_BAG)
    ids = [s["section_id"] for s in doc["sections"]]
    assert ids == ["S1-R300", "S2-R450", "S3-R650"]
    for s in doc["sections"]:
        assert s["status"] == "advised"
        assert s["rationale"]
        if s["grinding_needed"]:
            assert s["rationale"].startswith("Grind")
            assert any(s[r]["max_removal_mm"] > 0.0 for r in ("high", "low"))
        else:
            assert s["reasons"]  # a reasoned "no grinding"
        for r in ("high", "low"):
            assert s[r]["min_clearance_to_current_mm"] >= 0.0
    # the R300 curve is the clearly worn one against the hollow wheels (sample.py): its contact jumps
    # exceed the limit; the advice either removes them or says that grinding cannot
    s1 = doc["sections"][0]
    limit = s1["contact"]["contact_jump_limit_mm"]
    assert max(s1[r]["max_contact_jump_mm_current"] for r in ("high", "low")) > limit
    if s1["grinding_needed"]:
        assert max(s1[r]["max_contact_jump_mm_recommended"] for r in ("high", "low")) <= limit
    else:
        assert "cannot fix" in s1["rationale"] and s1["design_schemes"]
    for name in ("advice.json", "report.html", "S1-R300_profiles.png", "S3-R650_removal.png", "S2-R450_rrd.png",
                 "S1-R300_contacts.png", "S1-R300_wear.png"):
        assert (out / name).stat().st_size > 0


def test_advice_json_validates_against_its_schema(sample_run):
    doc = sample_run[3]
    _validate(doc)
    broken = json.loads(json.dumps(doc))
    broken["sections"][0]["high"]["min_clearance_to_current_mm"] = -0.1
    with pytest.raises(jsonschema.ValidationError):
        _validate(broken)
    del broken["sections"][0]["interval"]
    with pytest.raises(jsonschema.ValidationError):
        _validate(broken)


def test_report_loads_in_headless_chromium(sample_run, tmp_path):
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("headless Chromium is not installed (Debian package 'chromium'): the browser test cannot run")
    out, doc = sample_run[1], sample_run[3]
    page = (out / "report.html").resolve()
    res = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0",
                          f"--user-data-dir={tmp_path / 'profile'}", "--dump-dom", page.as_uri()],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    console = [line for line in res.stderr.splitlines() if "CONSOLE" in line]
    assert not console, console
    dom = res.stdout
    for s in doc["sections"]:
        assert f'id="{s["section_id"]}"' in dom
    assert "Campaign summary" in dom and "Quick mode" in dom
    assert len(re.findall(r'<img alt="[^"]+" src="data:image/png;base64,', dom)) == 5 * len(doc["sections"])


# --------------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------------


def _write_bag(campaign, path: Path, tamper=None) -> Path:
    """A campaign bag like railprof_ros.bags.write_campaign, with ``tamper(key, msg)`` applied to
    every message (return None to drop it)."""
    from rosbags.rosbag2 import Writer

    from railprof_ros.bags import MEASUREMENT_QOS, SECTION_QOS, STORAGES, TOPICS, campaign_messages
    from railprof_ros.typestore import typestore

    ts = typestore()
    with Writer(path, version=9, storage_plugin=STORAGES["mcap"]) as w:
        conns = {k: w.add_connection(t, m, typestore=ts, offered_qos_profiles=[SECTION_QOS if k == "section_info"
                                                                               else MEASUREMENT_QOS])
                 for k, (t, m) in TOPICS.items()}
        for i, (key, msg) in enumerate(campaign_messages(campaign, ts)):
            msg = tamper(key, msg) if tamper else msg
            if msg is not None:
                w.write(conns[key], 10**9 + i * 10**8, ts.serialize_cdr(msg, TOPICS[key][1]))
    return path


def test_truncated_bag_gives_a_clear_message(tmp_path, capsys):
    bag = tmp_path / "bag"
    shutil.copytree(SAMPLE_BAG, bag)
    mcap = next(bag.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    assert main(["advise", str(bag), "--quick", "--out", str(tmp_path / "out"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert f"cannot read the bag {bag}" in err and "Traceback" not in err
    assert main(["advise", str(tmp_path / "nothing"), "--quick"]) == 2
    assert "no such bag or campaign store" in capsys.readouterr().err


def test_bad_messages_and_missing_measurements(tmp_path, capsys):
    """S2 has no rail measurements, one S3 rail message is invalid (rejected and listed): S2 is
    not analysed and says why, S3 still is."""
    from railprof_core.campaign.sample import sample_campaign

    c = sample_campaign(7)
    c = dataclasses.replace(c, rails=tuple(r for r in c.rails if r.section_id != "S2-R450"))
    bad_id = next(r.measurement_id for r in c.rails if r.section_id == "S3-R650")

    def tamper(key, msg):
        if key == "rail_profile" and msg.measurement_id == bad_id:
            return dataclasses.replace(msg, z_mm=np.ascontiguousarray(msg.z_mm[:-5]))  # y and z differ in length
        return msg

    bag = _write_bag(c, tmp_path / "bag", tamper)
    out = tmp_path / "out"
    assert main(["advise", str(bag), "--quick", "--out", str(out), "--sections", "S2-R450,S3-R650",
                 "--no-progress"]) == 0
    doc = json.loads((out / "advice.json").read_text())
    _validate(doc)
    assert len(doc["input_errors"]) == 1 and "rail_profile" in doc["input_errors"][0]
    s2, s3 = doc["sections"]
    assert s2["status"] == "not analysed" and "S2-R450" in s2["error"] and "no rail profile measurements" in s2["error"]
    assert s3["status"] == "advised"
    assert bad_id not in [m["measurement_id"] for r in ("high", "low") for m in s3[r]["measurements"]]
    assert "not analysed" in (out / "report.html").read_text()
    printed = capsys.readouterr().out
    assert "S2-R450: not analysed" in printed


def test_bag_without_wheels(tmp_path, capsys):
    from railprof_core.campaign.sample import sample_campaign

    c = dataclasses.replace(sample_campaign(7), wheels=())
    bag = _write_bag(c, tmp_path / "bag")
    out = tmp_path / "out"
    assert main(["advise", str(bag), "--quick", "--out", str(out), "--no-progress"]) == 1  # nothing analysable
    doc = json.loads((out / "advice.json").read_text())
    _validate(doc)
    for s in doc["sections"]:
        assert s["status"] == "not analysed" and "wheel profiles" in s["error"]
