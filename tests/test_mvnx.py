"""MVNX write / read round trip, files with a real MVN export's structure (versions 3 and 4, with and without the
namespace, calibration frames of every type, finger segments), ``inspect --json``, and the strict parser's one-line
errors."""

import json

import numpy as np
import pytest
from _mvn_export import CALIBRATION_TYPES, MVN_SEGMENTS, finger_segments, write_mvn_export

from synergrasp.cli import main
from synergrasp.demonstration.mvnx import MvnxRecording, read_mvnx, write_mvnx
from synergrasp.errors import FileFormatError
from synergrasp.spatial import quat_normalize


def _recording(frames=7):
    rng = np.random.default_rng(0)
    segments = ("T8", "RightUpperArm", "RightForeArm", "RightHand")
    return MvnxRecording(segments=segments, frame_rate=60.0, time=np.arange(frames) * 1000 / 60, index=np.arange(frames),
                         orientation=quat_normalize(rng.normal(size=(frames, 4, 4))),
                         position=rng.normal(size=(frames, 4, 3)), subject="s1", comment="test")


def test_mvnx_round_trip_is_identical(tmp_path):
    rec = _recording()
    write_mvnx(tmp_path / "a.mvnx", rec)
    back = read_mvnx(tmp_path / "a.mvnx")
    assert back.segments == rec.segments and back.frame_rate == rec.frame_rate and back.subject == "s1"
    for name in ("time", "index", "orientation", "position"):
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
    assert "http://www.xsens.com/mvn/mvnx" in (tmp_path / "a.mvnx").read_text()


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("</mvnx>", ""), "malformed XML"),
    (lambda t: t.replace("http://www.xsens.com/mvn/mvnx", "urn:other"), "namespace"),
    (lambda t: t.replace("<position>", "<position>1 ", 1), "expected 12"),
    (lambda t: t.replace('frameRate="60.0"', 'frameRate="fast"'), "frameRate"),
    (lambda t: t.replace(' version="4">', ' version="5">', 1), "MVNX version '5'"),
])
def test_malformed_mvnx_gives_one_line_error(tmp_path, edit, message):
    write_mvnx(tmp_path / "a.mvnx", _recording())
    path = tmp_path / "b.mvnx"
    path.write_text(edit((tmp_path / "a.mvnx").read_text()))
    with pytest.raises(FileFormatError, match=message) as info:
        read_mvnx(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)


@pytest.mark.parametrize("version, namespace", [("4", True), ("4", False), ("3", True), ("3", False)])
def test_an_mvn_export_reads_its_motion_and_lists_what_it_skipped(tmp_path, version, namespace):
    rec = _recording()
    path = write_mvn_export(tmp_path / "export.mvnx", rec, version=version, namespace=namespace)
    back = read_mvnx(path)
    assert back.segments == MVN_SEGMENTS and back.version == version and back.software == "2019.0.0"
    assert back.calibration == dict.fromkeys(CALIBRATION_TYPES, 1)
    for k, label in enumerate(rec.segments):  # the recording's segments, to the bit, among the full body
        np.testing.assert_array_equal(back.orientation[:, back.segment(label)], rec.orientation[:, k])
        np.testing.assert_array_equal(back.position[:, back.segment(label)], rec.position[:, k])
    np.testing.assert_array_equal(back.time, rec.time)
    if version == "4":  # glove recordings: 20 finger segments a hand, every normal frame
        assert set(back.fingers) == {"Left", "Right"}
        assert back.fingers["Right"].segments == finger_segments("Right")
        assert back.fingers["Left"].orientation.shape == (rec.frames, 20, 4)
    else:
        assert back.fingers == {}


def test_inspect_json_reports_version_frame_types_duration_and_segments(tmp_path, capsys):
    rec = _recording(frames=61)
    path = write_mvn_export(tmp_path / "export.mvnx", rec)
    assert main(["inspect", str(path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["mvnx_version"] == "4" and report["mvn_version"] == "2019.0.0"
    assert report["frame_types"] == {"normal": 61, **dict.fromkeys(CALIBRATION_TYPES, 1)}
    assert report["calibration_frames_skipped"] == 4 and report["frames"] == 61
    assert report["duration"] == pytest.approx(1.0) and report["frame_rate"] == 60.0
    assert report["segments"] == list(MVN_SEGMENTS) and len(report["finger_segments"]["Left"]) == 20
